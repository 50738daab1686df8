"""Cutting campaigns: a CSV of conditions, run cut by cut, collected into one table.

Columns: test_id, feed_mm, speed_m_min, width_mm, rake_deg, clearance_deg,
optional edge_radius_um, wear_land_um, cut_order, tool_id, cut_length_mm (the length of
workpiece the tool cut for the test's record: a measured campaign's record length, which the
library loop counts in library cuts; a DEM cut's own length is its duration x speed).  Values
are parsed as numbers (no eval).
"""
from __future__ import annotations

import sys
from pathlib import Path

from slipcast.errors import SpecError
from slipcast.io import parse_number
from slipcast.results import read_summary
from .cut import FC_MEAN, FT_MEAN
from .tool import DEFAULT_FRICTION

REQUIRED = ["test_id", "feed_mm", "speed_m_min", "width_mm", "rake_deg", "clearance_deg"]
OPTIONAL = ["edge_radius_um", "wear_land_um", "cut_order", "tool_id", "cut_length_mm"]
TABLE_KEYS = [FC_MEAN, FT_MEAN, "Fc_mean_N", "Ft_mean_N", "Ft_over_Fc", "tensile_fraction",
              "n_chips", "subsurface_damage_um", "Ra_um"]


def load_campaign(path):
    from slipcast.io import read_csv_rows
    path = Path(path)
    cols, records = read_csv_rows(path, "campaign file", comments=True)
    missing = [c for c in REQUIRED if c not in cols]
    if missing:
        raise SpecError(f"{path}: missing column '{missing[0]}'")
    unknown = [c for c in cols if c not in REQUIRED + OPTIONAL]
    if unknown:
        raise SpecError(f"{path}: unknown column '{unknown[0]}' (allowed: {', '.join(REQUIRED + OPTIONAL)})")
    rows, seen = [], set()
    for n, r in records:
        tid = r["test_id"]
        if not tid:
            raise SpecError(f"{path}: line {n}: empty test_id")
        if tid in seen:
            raise SpecError(f"{path}: line {n}: duplicate test_id '{tid}'")
        seen.add(tid)
        row = {"test_id": tid}
        for c in cols:
            if c in ("test_id", "tool_id"):
                continue
            v = r[c]
            if v == "" and c in OPTIONAL:
                continue
            row[c] = parse_number(v, path, n, c)
        if "cut_order" in row and not (row["cut_order"] >= 1 and row["cut_order"] == int(row["cut_order"])):
            raise SpecError(f"{path}: line {n}: column 'cut_order' must be a whole number >= 1 "
                            f"(got {r['cut_order']})")
        if "cut_length_mm" in row and not row["cut_length_mm"] > 0:
            raise SpecError(f"{path}: line {n}: column 'cut_length_mm' must be > 0 (got {r['cut_length_mm']})")
        if r.get("tool_id"):
            row["tool_id"] = r["tool_id"]
        rows.append(row)
    if not rows:
        raise SpecError(f"{path}: no rows")
    return rows


def select(rows, ids, source, option="--tests"):
    """The rows whose test_id is in the comma-separated *ids* (all rows for None)."""
    if ids is None:
        return rows
    wanted = [t.strip() for t in ids.split(",") if t.strip()]
    if not wanted:
        raise SpecError(f"{source}: {option} names no test_id (got {ids!r})")
    known = {r["test_id"] for r in rows}
    for t in wanted:
        if t not in known:
            raise SpecError(f"{source}: {option} names unknown test_id '{t}' (known: {', '.join(sorted(known))})")
    return [r for r in rows if r["test_id"] in wanted]


def spec_for_row(row, preset, params=None, seed=1, duration_ms=None, mass_scaling=1.0, source="campaign",
                 bond=None, timestep_safety=None, max_steps=None):
    """The cut of a campaign row; an error names *source* (the campaign file), the test and the
    column (or, for the settings given on the command line, the option)."""
    from .spec_build import cut_spec, column_labels
    from .bounds import DEFAULT_MAX_STEPS
    return cut_spec(preset, feed_mm=row["feed_mm"], speed_m_min=row["speed_m_min"], rake_deg=row["rake_deg"],
                    clearance_deg=row["clearance_deg"], edge_radius_um=row.get("edge_radius_um", 0.0),
                    wear_land_um=row.get("wear_land_um", 0.0), friction=row.get("friction", DEFAULT_FRICTION),
                    width_mm=row["width_mm"], params=params,
                    seed=seed, duration_ms=duration_ms, mass_scaling=mass_scaling,
                    source=f"{source}: test '{row['test_id']}'", bond=bond, timestep_safety=timestep_safety,
                    labels=column_labels(row), max_steps=max_steps or DEFAULT_MAX_STEPS)


def effect_spec(row, preset, bond0, effects, strength_scale, ctx, seed, source, **cut):
    """The cut of campaign test *row* as the model sees it with *effects* ({name: value}) and the
    bond strengths x *strength_scale*: each effect's ``cut_change`` with the campaign's part
    *ctx* (effects.Context), then :func:`spec_for_row` (*cut*: duration_ms, timestep_safety,
    max_steps).  The one place the loop and the library's confirmation build such a cut."""
    from .effects import apply as apply_effects
    row, bond = apply_effects(row, bond0.with_strength_scale(strength_scale), effects, ctx)
    return spec_for_row(row, preset, seed=seed, bond=bond, source=source, **cut)


def campaign_specs(rows, preset, params=None, seed=1, duration_ms=None, mass_scaling=1.0, timestep_safety=None,
                   source="campaign", max_steps=None):
    """Every row's cut spec (all validated: the first bad row is a one-line SpecError)."""
    return [spec_for_row(r, preset, params, seed, duration_ms, mass_scaling, source=source,
                         timestep_safety=timestep_safety, max_steps=max_steps) for r in rows]


def run_campaign(rows, preset, params=None, seed=1, duration_ms=None, mass_scaling=1.0, out=None, quiet=False,
                 timestep_safety=None, source="campaign", max_steps=None):
    """Run every row (cached by spec hash); return a list of result dicts."""
    from slipcast import launcher
    from slipcast.io import atomic_write_json, atomic_write_text, check_output_dir
    specs = campaign_specs(rows, preset, params, seed, duration_ms, mass_scaling, timestep_safety, source,
                           max_steps)       # validate all first
    if out:
        check_output_dir(out)
    for r, sp in zip(rows, specs):
        warn = sp.window_warning()
        if warn and not quiet:
            print(f"campaign: test '{r['test_id']}': warning: {warn}", file=sys.stderr)
    table = []
    # the cuts run side by side (launcher.run_many: two YADE processes at a time, cached)
    for r, d in zip(rows, launcher.run_many(specs, quiet=quiet)):
        summ = read_summary(d)
        table.append({"test_id": r["test_id"], "feed_mm": r["feed_mm"], **{k: summ[k] for k in TABLE_KEYS},
                      "run_dir": str(d)})
    if out:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "campaign_results.json", table)
        cols = ["test_id", "feed_mm"] + TABLE_KEYS + ["run_dir"]
        atomic_write_text(out / "campaign_results.csv", ",".join(cols) + "\n" + "".join(
            ",".join(str(t[c]) for c in cols) + "\n" for t in table))
    return table


def format_table(table):
    hdr = f"{'test':<8}{'h_mm':>7}{'Fc_N/mm':>9}{'Ft_N/mm':>9}{'Ft/Fc':>7}{'tens%':>7}{'chips':>6}{'dmg_um':>8}{'Ra_um':>7}"
    lines = [hdr]
    for t in table:
        lines.append(f"{t['test_id']:<8}{t['feed_mm']:>7.3f}{t[FC_MEAN]:>9.3f}{t[FT_MEAN]:>9.3f}"
                     f"{t['Ft_over_Fc']:>7.2f}{100 * t['tensile_fraction']:>7.1f}{t['n_chips']:>6d}"
                     f"{t['subsurface_damage_um']:>8.1f}{t['Ra_um']:>7.1f}")
    return "\n".join(lines)
