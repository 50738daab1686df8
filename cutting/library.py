"""The effect library: a designed ensemble of DEM cuts on common random numbers.

Every arm of the design (the baseline, and one level of one candidate effect:
edge radius, wear land, friction, strength scale) is cut at every feed on the
SAME model packing seeds, so an effect's signature is a paired difference
(arm - baseline on one seed) and the seed-to-seed scatter of the packing
largely cancels in it.  The library is cut once; the loop reads it.

One row per cut (``library.csv``): its arm, feed, seed, spec hash, the steady
mean forces and their within-cut standard errors (batch means over the steady
window of the cut's own history).  ``library.json`` holds the design and the
provenance.  :func:`load` rebuilds every row's spec with the current code and
refuses a row whose hash differs (a library made by other code) in one line.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from slipcast.errors import SpecError

#: model packing seeds start here: no campaign default uses them (the synthetic
#: campaigns start at seed 1), so the loop's model never shares a packing with the
#: data it is judged on
MODEL_SEED_BASE = 1001
#: arm name of the reference cuts (no effect, strength scale 1)
BASELINE = "baseline"
#: the effects a library arm can carry, with the cut_spec keyword (user units) each sets;
#: the repository (a design's params file inside it is stored relative to it)
REPO = Path(__file__).resolve().parent.parent
#: strength_scale multiplies the bond strengths (sigma_c and c together)
ARM_KEYWORD = {"edge_radius": "edge_radius_um", "wear_land": "wear_land_um", "friction": "friction",
               "strength_scale": None}
ARM_UNIT = {"edge_radius": "um", "wear_land": "um", "friction": "1", "strength_scale": "1"}
COLUMNS = ["arm", "effect", "level", "unit", "feed_mm", "seed", "spec_hash", "Fc_N_per_mm", "Ft_N_per_mm",
           "Fc_se_N_per_mm", "Ft_se_N_per_mm", "window_um", "cracks_tensile", "cracks_shear", "n_chips"]
#: the last column: 0 for a cut run in one process, else the step of the checkpoint its last
#: process resumed from (provenance.json).  A cut checkpointed on wall time and resumed is a
#: statistically equivalent continuation, not the same numbers (cutting.cut.CutSpec
#: checkpoint_every_steps); empty in rows built before it was recorded (not known).  Optional
#: on loading, so libraries written without it still load.
RESUMED = "resumed_from_step"


@dataclasses.dataclass(frozen=True)
class Arm:
    effect: str           # BASELINE or a key of ARM_KEYWORD
    level: float = 0.0

    @property
    def name(self):
        return BASELINE if self.effect == BASELINE else f"{self.effect}={self.level:g}"


@dataclasses.dataclass(frozen=True)
class LibraryDesign:
    """What the library cuts: arms x feeds x seeds, and the conditions they share."""
    preset: str = "tiny"
    feeds_mm: tuple = (0.03, 0.06)
    arms: tuple = (Arm(BASELINE), Arm("edge_radius", 60.0), Arm("strength_scale", 1.2),
                   Arm("wear_land", 40.0), Arm("edge_radius", 30.0))
    seeds: tuple = (MODEL_SEED_BASE, MODEL_SEED_BASE + 1, MODEL_SEED_BASE + 2, MODEL_SEED_BASE + 3)
    speed_m_min: float = 120.0
    duration_ms: float = 0.15
    width_mm: float = 2.5
    rake_deg: float = 5.0
    clearance_deg: float = 7.0
    timestep_safety: float | None = None       # None: the CutSpec default
    #: the bond parameter file every cut uses (None: cutting.spec_build.default_params()); a
    #: path inside the repository is kept relative to it, so a clone finds it
    params: str | None = None

    def __post_init__(self):
        if not self.feeds_mm:
            raise SpecError("library design: feeds_mm must name at least one feed")
        from .gls import MIN_MODEL_SEEDS
        if len(self.seeds) < MIN_MODEL_SEEDS:
            raise SpecError(f"library design: seeds must hold at least {MIN_MODEL_SEEDS} packing seeds "
                            f"(got {len(self.seeds)}): the paired test's model scatter needs them")
        if not any(a.effect == BASELINE for a in self.arms):
            raise SpecError("library design: arms must include the baseline")
        for a in self.arms:
            if a.effect != BASELINE and a.effect not in ARM_KEYWORD:
                raise SpecError(f"library design: arm effect '{a.effect}' unknown "
                                f"(choose from {', '.join([BASELINE, *ARM_KEYWORD])})")

    def to_json(self):
        d = dataclasses.asdict(self)
        d["arms"] = [dataclasses.asdict(a) for a in self.arms]
        return d

    @classmethod
    def from_json(cls, d, source="library.json"):
        try:
            d = dict(d)
            d["arms"] = tuple(Arm(a["effect"], float(a["level"])) for a in d["arms"])
            d["feeds_mm"] = tuple(float(f) for f in d["feeds_mm"])
            d["seeds"] = tuple(int(s) for s in d["seeds"])
            return cls(**d)
        except (KeyError, TypeError, ValueError) as exc:
            raise SpecError(f"{source}: design: {exc}") from None


def parse_arms(text, option="--arms"):
    """Arms from 'baseline,edge_radius=60,...' (one line naming the bad item otherwise)."""
    arms = []
    for item in (x.strip() for x in text.split(",") if x.strip()):
        if item == BASELINE:
            arms.append(Arm(BASELINE))
            continue
        name, _, val = item.partition("=")
        try:
            arms.append(Arm(name.strip(), float(val)))
        except ValueError:
            raise SpecError(f"{option}: '{item}' is not baseline or NAME=VALUE") from None
    return tuple(arms)


def params_path(design: LibraryDesign):
    """The design's bond parameter file as an absolute path (None: the default set)."""
    if design.params is None:
        return None
    path = Path(design.params)
    return path if path.is_absolute() else REPO / path


def bond_of(design: LibraryDesign):
    """The BondSpec of the design's parameter file (the default set without one)."""
    from slipcast.bond import load_params
    from .spec_build import default_params
    return load_params(params_path(design) or default_params())


def params_field(params):
    """The design's `params` for a file given on the command line: relative to the repository
    when inside it (a clone finds it), absolute otherwise; None stays None."""
    if params is None:
        return None
    path = Path(params).resolve()
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


def cut_of(design: LibraryDesign, arm: Arm, feed_mm: float, seed: int, bond=None):
    """The CutSpec of one cell of the design (validated; errors name the arm)."""
    from .spec_build import cut_spec
    bond = bond or bond_of(design)
    kw = {}
    if arm.effect == "strength_scale":
        bond = bond.with_strength_scale(arm.level)
    elif arm.effect != BASELINE:
        kw[ARM_KEYWORD[arm.effect]] = arm.level
    return cut_spec(design.preset, feed_mm=feed_mm, speed_m_min=design.speed_m_min, rake_deg=design.rake_deg,
                    clearance_deg=design.clearance_deg, width_mm=design.width_mm, seed=seed,
                    duration_ms=design.duration_ms, bond=bond, timestep_safety=design.timestep_safety,
                    source=f"library arm {arm.name}", **kw)


def cells(design: LibraryDesign, bond=None):
    """[(arm, feed, seed, spec)] seed-major: a library cut part-way still holds complete pairs."""
    return [(a, f, s, cut_of(design, a, f, s, bond)) for s in design.seeds for a in design.arms
            for f in design.feeds_mm]


def row_of(arm: Arm, feed_mm, seed, spec, run_dir):
    """The library row of one finished cut."""
    from slipcast.results import read_summary
    from .cut import FC_MEAN, FT_MEAN, STEADY_WINDOW, steady_mask
    res = read_summary(run_dir)
    summ, hist = res.summary, res.history()
    from .uncertainty import mean_with_covariance
    w = summ[STEADY_WINDOW]
    sel = steady_mask(hist["time_s"].to_numpy(), summ)
    err = mean_with_covariance(hist["Fc_N_per_mm"].to_numpy()[sel], hist["Ft_N_per_mm"].to_numpy()[sel])
    return {"arm": arm.name, "effect": arm.effect, "level": arm.level, "unit": ARM_UNIT.get(arm.effect, ""),
            "feed_mm": feed_mm, "seed": seed, "spec_hash": spec.hash,
            "Fc_N_per_mm": summ[FC_MEAN], "Ft_N_per_mm": summ[FT_MEAN],
            "Fc_se_N_per_mm": err["Fc_se_N"], "Ft_se_N_per_mm": err["Ft_se_N"],      # per mm in, per mm out
            "window_um": (w[1] - w[0]) * spec.speed_m_s * 1e6,
            "cracks_tensile": summ["cracks_tensile"], "cracks_shear": summ["cracks_shear"],
            "n_chips": summ["n_chips"], RESUMED: resumed_from_step(res.provenance)}


def resumed_from_step(prov):
    """0 for a run its provenance shows run in one process, the step its last process resumed
    from otherwise; None without a provenance (not known)."""
    return None if prov is None else int(prov.get("resumed_from_step", 0))


def resumed_note(rows):
    """One sentence on the rows resumed from a checkpoint ("" when none is and all are known)."""
    resumed = [r for r in rows if r.get(RESUMED)]
    unknown = sum(r.get(RESUMED) is None for r in rows)
    known = len(rows) - unknown
    if not resumed and not unknown:
        return ""
    if unknown == len(rows):
        return "Whether a cut was resumed from a checkpoint is not recorded in these rows (built before it was)."
    text = (f"{len(resumed)} of the {known} cuts with a record of it {'was' if len(resumed) == 1 else 'were'} "
            "resumed from a checkpoint"
            + (" (" + ", ".join(f"{r['arm']} h={r['feed_mm']:g} seed {r['seed']}" for r in resumed) + ")"
               if resumed else "")
            + "; a wall-time resume is a statistically equivalent continuation, not the same numbers.")
    if unknown:
        text += (f" {unknown} row{'s' if unknown > 1 else ''}, built before this was recorded, "
                 f"{'say' if unknown > 1 else 'says'} nothing of it.")
    return text


def _cell_text(v):
    return "" if v is None else repr(v) if isinstance(v, float) else str(v)


def write(design, rows, out):
    """library.csv and library.json (atomic; design + provenance)."""
    from slipcast import launcher
    from slipcast.io import atomic_write_json, atomic_write_text
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines = [",".join(COLUMNS + [RESUMED])] + [",".join([_cell_text(r[c]) for c in COLUMNS] + [_cell_text(r.get(RESUMED))])
                                               for r in rows]
    atomic_write_text(out / "library.csv", "\n".join(lines) + "\n")
    atomic_write_json(out / "library.json", {"design": design.to_json(), "n_rows": len(rows),
                                             "n_cells": len(design.arms) * len(design.feeds_mm) * len(design.seeds),
                                             "git_commit": launcher.git_commit(), "columns": COLUMNS + [RESUMED]})


#: the library.csv columns kept as text; "seed" is an integer, every other one a float
TEXT_COLUMNS = ("arm", "effect", "unit", "spec_hash")


def _typed(r):
    """A library.csv row (strings) as the row build() writes (KeyError/ValueError if bad)."""
    row = {c: r[c] if c in TEXT_COLUMNS else int(r[c]) if c == "seed" else float(r[c]) for c in COLUMNS}
    resumed = r.get(RESUMED)
    row[RESUMED] = int(resumed) if resumed not in (None, "") else None
    return row


def _existing_rows(out, todo):
    """Rows of an earlier (partial) build in *out* whose spec hash is still the one the current
    code builds for their cell: a library is extended, not re-cut."""
    if not (Path(out) / "library.csv").is_file():
        return {}
    import csv
    wanted = {sp.hash for *_, sp in todo}
    with open(Path(out) / "library.csv", newline="") as fh:
        return {r["spec_hash"]: r for r in csv.DictReader(fh) if r.get("spec_hash") in wanted}


def build(design: LibraryDesign, out, log=print, bond=None, workers=None):
    """Cut the design seed-major (cached by spec hash), *workers* cuts side by side (default
    :func:`slipcast.launcher.default_workers`), and rewrite the library after every finished
    cut, so an interrupted build keeps what it cut; rows already in *out* for the same spec are
    kept."""
    from slipcast import launcher
    todo = cells(design, bond)                        # every spec validated before the first cut
    have = _existing_rows(out, todo)
    done = {sp.hash: _typed(have[sp.hash]) for _, _, _, sp in todo if sp.hash in have}
    workers = launcher.default_workers() if workers is None else workers

    def in_order():                                   # every row known so far, cut or kept, in cell order
        return [done[sp.hash] for _, _, _, sp in todo if sp.hash in done]
    left = [(k, c) for k, c in enumerate(todo, start=1) if c[3].hash not in done]
    # each cut stored as it finishes, and a free core starts the next cell at once (cells are
    # started in order, so a build stopped part-way still holds complete seeds but the last few)
    with launcher.completed([c[3] for _, c in left], workers=workers, quiet=True) as runs:
        for j, d in runs:
            k, (a, f, s, sp) = left[j]
            done[sp.hash] = row_of(a, f, s, sp, d)
            log(f"[library] {k}/{len(todo)}: {a.name} h={f:g} mm seed {s}: Fc {done[sp.hash]['Fc_N_per_mm']:.3g}, "
                f"Ft {done[sp.hash]['Ft_N_per_mm']:.3g} N/mm ({sp.hash})", flush=True)
            write(design, in_order(), out)            # an interrupted extension keeps every earlier row
    rows = in_order()
    write(design, rows, out)
    return rows


def load(folder, bond=None, check=True):
    """(design, rows) of a library folder; with *check* every row's spec hash must be the one
    the current code builds for its cell (one line naming the row otherwise)."""
    import csv
    folder = Path(folder)
    meta_path, csv_path = folder / "library.json", folder / "library.csv"
    for p in (meta_path, csv_path):
        if not p.is_file():
            raise SpecError(f"{p}: no such library file")
    try:
        meta = json.loads(meta_path.read_text())
    except json.JSONDecodeError as exc:
        raise SpecError(f"{meta_path}: not JSON ({exc})") from None
    design = LibraryDesign.from_json(meta.get("design", {}), str(meta_path))
    arms = {a.name: a for a in design.arms}
    rows = []
    with open(csv_path, newline="") as fh:
        for k, r in enumerate(csv.DictReader(fh), start=2):
            try:
                row = _typed(r)
            except (KeyError, TypeError, ValueError) as exc:
                raise SpecError(f"{csv_path}: line {k}: bad or missing column ({exc})") from None
            if row["arm"] not in arms:
                raise SpecError(f"{csv_path}: line {k}: arm '{row['arm']}' is not in the design")
            if check:
                want = cut_of(design, arms[row["arm"]], row["feed_mm"], row["seed"], bond).hash
                if want != row["spec_hash"]:
                    raise SpecError(f"{csv_path}: line {k}: row {row['arm']} h={row['feed_mm']} seed {row['seed']} "
                                    f"has spec hash {row['spec_hash']}, the current code builds {want} "
                                    f"(a library made by other code: rebuild it)")
            rows.append(row)
    return design, rows


#: the design fields a baseline extension shares with the library it extends (docs/preregistered.md,
#: test 17): the same cuts but for the seed; its arms are the baseline alone and its seeds others
EXTENSION_SHARED = ("preset", "feeds_mm", "speed_m_min", "duration_ms", "width_mm", "rake_deg", "clearance_deg",
                    "timestep_safety", "params")


def load_extension(design: LibraryDesign, folder, bond=None):
    """The rows of *folder*, a library of the baseline arm alone on other seeds made with *design*'s
    cut conditions (EXTENSION_SHARED): a baseline extension of the library of *design*.  Every
    row checked as :func:`load` checks it; one line naming the field otherwise."""
    ext, rows = load(folder, bond)
    meta = Path(folder) / "library.json"
    for field in EXTENSION_SHARED:
        if getattr(ext, field) != getattr(design, field):
            raise SpecError(f"{meta}: design field '{field}' is {getattr(ext, field)!r}, the library's is "
                            f"{getattr(design, field)!r}: not a baseline extension of it")
    if tuple(ext.arms) != (Arm(BASELINE),):
        raise SpecError(f"{meta}: design field 'arms' is {', '.join(a.name for a in ext.arms)}: a baseline "
                        "extension holds the baseline arm alone")
    overlap = sorted(set(ext.seeds) & set(design.seeds))
    if overlap:
        raise SpecError(f"{meta}: design field 'seeds' shares {overlap[:5]} with the library: a baseline "
                        "extension's seeds are others")
    have = {(float(r["feed_mm"]), int(r["seed"])) for r in rows}
    missing = [(f, s) for s in ext.seeds for f in ext.feeds_mm if (float(f), int(s)) not in have]
    if missing:                        # a part-built extension would move the baseline's level silently
        raise SpecError(f"{Path(folder) / 'library.csv'}: {len(missing)} of its design's {len(ext.seeds) * len(ext.feeds_mm)} "
                        f"cells are not cut (first: h {missing[0][0]:g} mm, seed {missing[0][1]}): a baseline "
                        "extension is used complete; build it to the end first")
    return rows


#: the file in a library folder that names its baseline extension: ``{"folder": DIR}``, DIR relative
#: to the library folder.  The loop and its checks use the named extension unless told otherwise
#: (``--no-baseline-extension``): docs/preregistered.md, tests 17 and 18 made it tiny24's default
EXTENSION_FILE = "baseline_extension.json"
#: an explicit "no baseline extension" (``--no-baseline-extension``); None means "the library's own"
NO_EXTENSION = ""


def named_extension(folder):
    """The baseline extension folder the library *folder* names in :data:`EXTENSION_FILE`
    (normalised, relative to the working directory as *folder* is), or None if it names none."""
    import os
    from slipcast.io import load_json_file
    path = Path(folder) / EXTENSION_FILE
    if not path.is_file():
        return None
    meta = load_json_file(path, "baseline extension file")
    rel = meta.get("folder") if isinstance(meta, dict) else None
    if not isinstance(rel, str) or not rel or Path(rel).is_absolute():
        raise SpecError(f"{path}: field 'folder' must be the extension's library folder, relative to "
                        f"{folder} (got {rel!r})")
    target = os.path.normpath(Path(folder) / rel)
    if not (Path(target) / "library.json").is_file():
        raise SpecError(f"{path}: field 'folder' names {target}, which holds no library.json")
    return target


def resolve_extension(folder, extension=None):
    """The baseline extension a run on the library *folder* uses: *extension* when given as a folder,
    none when it is :data:`NO_EXTENSION`, else the one *folder* names (:func:`named_extension`).
    The result is a folder or NO_EXTENSION, so resolving it again gives it back."""
    if extension == NO_EXTENSION:
        return NO_EXTENSION
    if extension is not None:
        return str(extension)
    return (named_extension(folder) if folder else None) or NO_EXTENSION


def add_extension_options(parser, what="the model"):
    """``--baseline-extension DIR`` and ``--no-baseline-extension``, one help text for every CLI
    that builds a library model (resolved by :func:`resolve_extension`)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--baseline-extension", default=None, metavar="DIR",
                       help=f"with --library: a library folder of the baseline arm alone on other seeds (e.g. "
                            f"cutting/libraries/tiny_baseline72) whose cuts join the baseline's level and scatter in "
                            f"{what}, the signatures staying paired (docs/preregistered.md, test 17); default: the "
                            f"one the library names in its {EXTENSION_FILE}, if any")
    group.add_argument("--no-baseline-extension", dest="baseline_extension", action="store_const",
                       const=NO_EXTENSION, help="with --library: the library's paired seeds alone, even if it "
                                                "names an extension")


def extension_option(folder, extension):
    """The command-line text that reproduces the resolved *extension* on the library *folder*:
    the folder named explicitly, ``--no-baseline-extension`` where the library names one not used,
    nothing where there is none to name."""
    if extension:
        return f" --baseline-extension {extension}"
    return " --no-baseline-extension" if named_extension(folder) else ""


def load_model(folder, extension=None, seeds=None, bond=None):
    """(design, rows, model): a library folder, its rows and its :class:`cutting.gls.LibraryModel`
    (on *seeds* only, if given), extended by the baseline extension folder *extension* when given
    (:func:`load_extension`; docs/preregistered.md, test 17)."""
    from .gls import LibraryModel
    design, rows = load(folder, bond)
    ext_rows = load_extension(design, extension, bond) if extension else None
    return design, rows, LibraryModel.from_library(rows, ext_rows, seeds=seeds)


def extension_identity(folder, bond=None):
    """What a result computed with the baseline extension *folder* must match to be kept: the
    hash of its cut set and how the seed-split null shares its seeds among a campaign's tests
    (:data:`cutting.gls.EXTENSION_SHARES`); None without one."""
    if not folder:
        return None
    from .gls import EXTENSION_SHARES
    return f"{rows_hash(load(folder, bond)[1])}/{EXTENSION_SHARES}"


def by_cell(rows):
    """{(arm, feed_mm, seed): row} of library rows: each cut looked up by its cell."""
    return {(r["arm"], float(r["feed_mm"]), int(r["seed"])): r for r in rows}


def rows_hash(rows):
    """One hash of a library's cut set (its rows' spec hashes)."""
    import hashlib
    return hashlib.sha256(",".join(sorted(r["spec_hash"] for r in rows)).encode()).hexdigest()[:12]


def seeds_in_range(rows, text, option="--model-seeds"):
    """The library's seeds from FIRST to LAST of *text* ("FIRST-LAST"), sorted; at least two
    (a model scatter needs them), else one line naming *option*."""
    try:
        lo, hi = (int(x) for x in str(text).split("-"))
    except ValueError:
        raise SpecError(f"{option}: expected FIRST-LAST, two integers (got {text!r})") from None
    seeds = tuple(sorted({int(r["seed"]) for r in rows if lo <= int(r["seed"]) <= hi}))
    if len(seeds) < 2:
        raise SpecError(f"{option} {text}: {len(seeds)} of the library's seeds in that range (at least 2 needed)")
    return seeds


def paired_values(rows, arm, baseline=BASELINE):
    """{feed: (arm [n, 2], baseline [n, 2])}: (Fc, Ft) N/mm of *arm* and the baseline on the
    seeds both hold, seed by seed."""
    base = {(r["feed_mm"], r["seed"]): r for r in rows if r["arm"] == baseline}
    out = {}
    for r in rows:
        if r["arm"] != arm or (r["feed_mm"], r["seed"]) not in base:
            continue
        b = base[(r["feed_mm"], r["seed"])]
        a_, b_ = out.setdefault(r["feed_mm"], ([], []))
        a_.append([r["Fc_N_per_mm"], r["Ft_N_per_mm"]])
        b_.append([b["Fc_N_per_mm"], b["Ft_N_per_mm"]])
    return {f: (np.array(a_).reshape(-1, 2), np.array(b_).reshape(-1, 2)) for f, (a_, b_) in sorted(out.items())}


def paired_differences(rows, arm, baseline=BASELINE):
    """{feed: (dFc array, dFt array)} of *arm* - baseline on the seeds both hold (N/mm)."""
    return {f: tuple((a_ - b_).T) for f, (a_, b_) in paired_values(rows, arm, baseline).items()}


def pairing_gain(arm_values, base_values):
    """(correlation of the arm with the baseline over their common seeds, variance of the paired
    difference / variance of an unpaired one): what the common random numbers buy for one force
    (1 - 2 r sa sb / (sa^2 + sb^2); below 1 pairing helps, near 1 each cut is its own draw)."""
    a_, b_ = np.asarray(arm_values, float), np.asarray(base_values, float)
    if len(a_) < 3 or a_.std() == 0 or b_.std() == 0:
        return float("nan"), float("nan")
    r = float(np.corrcoef(a_, b_)[0, 1])
    return r, float(np.var(a_ - b_, ddof=1) / (np.var(a_, ddof=1) + np.var(b_, ddof=1)))


def summarise(rows):
    """Per arm and feed: n seeds, mean and seed-to-seed SD of Fc, Ft; paired mean difference
    to the baseline with its standard error, and the SD an unpaired difference would have."""
    out = []
    arms = sorted({r["arm"] for r in rows}, key=lambda a: (a != BASELINE, a))
    for arm in arms:
        for feed in sorted({r["feed_mm"] for r in rows if r["arm"] == arm}):
            sel = [r for r in rows if r["arm"] == arm and r["feed_mm"] == feed]
            d = {"arm": arm, "feed_mm": feed, "n": len(sel)}
            for k in ("Fc", "Ft"):
                v = np.array([r[f"{k}_N_per_mm"] for r in sel])
                d[f"{k}_mean_N_per_mm"] = float(v.mean())
                d[f"{k}_sd_N_per_mm"] = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
                d[f"{k}_within_se_N_per_mm"] = float(np.sqrt(np.nanmean([r[f"{k}_se_N_per_mm"] ** 2 for r in sel])))
            if arm != BASELINE:
                pv = paired_values(rows, arm).get(feed)
                pd_ = None if pv is None else tuple((pv[0] - pv[1]).T)
                if pd_ is not None and len(pd_[0]) > 0:
                    for j, (k, v) in enumerate(zip(("Fc", "Ft"), pd_)):
                        d[f"{k}_r_with_baseline"], d[f"d{k}_paired_over_unpaired_var"] = pairing_gain(
                            pv[0][:, j], pv[1][:, j])
                        d[f"d{k}_N_per_mm"] = float(v.mean())
                        d[f"d{k}_se_N_per_mm"] = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float("nan")
                        d[f"d{k}_paired_sd_N_per_mm"] = float(v.std(ddof=1)) if len(v) > 1 else float("nan")
            out.append(d)
    return out


def design_from_options(args):
    """The LibraryDesign of the `cutting library` options (one line naming a bad option)."""
    from .gls import MIN_MODEL_SEEDS
    first = getattr(args, "first_model_seed", None)
    first = MODEL_SEED_BASE if first is None else first
    if first < MODEL_SEED_BASE:
        raise SpecError(f"--first-model-seed must be >= {MODEL_SEED_BASE} (got {first}): the seeds below are "
                        f"the measured campaigns' (docs/loop.md section 2)")
    kw = {"preset": args.preset, "seeds": tuple(first + k for k in range(args.seeds))}
    if args.seeds < MIN_MODEL_SEEDS:
        raise SpecError(f"--seeds must be >= {MIN_MODEL_SEEDS} (got {args.seeds}): the paired test's model "
                        f"scatter needs them")
    if args.arms is not None:
        kw["arms"] = parse_arms(args.arms)
    if args.feeds_mm is not None:
        try:
            kw["feeds_mm"] = tuple(float(f) for f in args.feeds_mm.split(",") if f.strip())
        except ValueError:
            raise SpecError(f"--feeds-mm: not a comma-separated list of numbers ({args.feeds_mm!r})") from None
    for k in ("speed_m_min", "duration_ms", "timestep_safety"):
        if getattr(args, k, None) is not None:
            kw[k] = getattr(args, k)
    # options of the shared cut parser that a library does not take: refused, never ignored
    if getattr(args, "mass_scaling", 1.0) != 1.0:
        raise SpecError(f"--mass-scaling: a library cuts unscaled masses (got {args.mass_scaling:g})")
    if getattr(args, "seed", 1) != 1:
        raise SpecError(f"--seed: a library's packings are its model seeds {MODEL_SEED_BASE}, ... (--seeds N), "
                        f"not one seed (got {args.seed})")
    if getattr(args, "params", None) is not None:
        if not Path(args.params).is_file():
            raise SpecError(f"--params {args.params}: no such bond parameter file")
        kw["params"] = params_field(args.params)
    return LibraryDesign(**kw)
