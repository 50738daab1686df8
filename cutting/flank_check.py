"""Where an arm's force comes from: the flank (wear land, clearance face) against the rest of the tool.

    python3 -m cutting.flank_check --library cutting/libraries/tiny --arm wear_land=120 \\
        --feed-mm 0.06 [--seeds 1001-1012] [--length-mm L --duration-ms D] --out DIR

The effect library stores each cut's total Fc and Ft.  A wear land's signature there is not a
shift of every cut (docs/loop.md section 2: on some packings the land leaves Ft at the sharp
tool's level, on one it sends it to 22 N/mm), and the total cannot say why.  This check re-cuts
the library's own cells of one arm and its baseline at one feed (the same specs, so each re-cut
must reproduce its library row: a row that does not is named), now with the force on the flank
recorded apart (:func:`cutting.post.flank_stats`), and splits each seed's paired difference

    dF = (F_flank,arm - F_flank,baseline) + (F_rest,arm - F_rest,baseline)

into what the flank itself bears and what the rest of the tool bears (a land that changes how the
chip breaks moves the second term).  Per seed it reports the share of the steady window in which
the flank touches anything.  Cached runs recorded before the flank force was are cut again: the
run directory is redone in place (the launcher's ``force``), and library.csv keeps the numbers it
had, against which the re-cut is checked.  The faces are YADE facets whose triangles meet at the
edge: a particle touching a sharp tool at its very tip may be counted on the clearance face's
side, so a sharp tool's "flank" carries some of the tip's force (the baseline column shows how much).
With ``--length-mm L --duration-ms D`` the same specs are cut on a specimen L mm long for D ms
instead (a longer path behind the entry: does the land come to bear once the cut has settled?);
those are not library cells, so there is nothing to reproduce.
Last, the cells are read as a one-feed library of the baseline and the arm alone
(:func:`one_feed_limits`): the detection limit of the arm's effect for a campaign of
library_report.CAMPAIGN_TESTS tests at this feed, the loop's seed-split null.  It has no strength arm, so no
strength change is fitted beside the effect: a pilot figure for choosing a design (is the limit
finite at all on this specimen?), optimistic beside a library's own report.
Writes flank.json and flank.md; no threshold is set here, the table is descriptive.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from slipcast.cli_util import main_guard
from slipcast.errors import SpecError

from . import library
from .baseline_check import parse_seed_ranges
from .gls import GROWS_PER_CUT, MIN_MODEL_SEEDS
from .library_report import CAMPAIGN_TESTS

#: the summary keys the flank split needs (cuts recorded before them are cut again)
FLANK_KEYS = ("Fc_flank_mean_N_per_mm", "Ft_flank_mean_N_per_mm", "flank_contact_fraction")
#: a re-cut reproduces its library row when both forces agree to this relative tolerance: a cut
#: is deterministic given its spec (same packing seed, same engine), so only float formatting
#: of the CSV separates them
REPRODUCE_RTOL = 1e-9
FORCES = ("Fc", "Ft")
#: the record lengths (packings per test) the one-feed limit is given for
ONE_FEED_PACKINGS = (1, 3)


def longer(spec, length_mm, duration_ms):
    """*spec* on a specimen *length_mm* long (the packing's width, along the cut) cut for
    *duration_ms*: the same material, tool and seed, a longer path (not a library cell)."""
    from slipcast.units import MM
    return spec.replace(packing=spec.packing.replace(width_m=round(length_mm * MM, 12)),
                        duration_s=duration_ms * 1e-3)


def cells_of(design, rows, arm, feed_mm, seeds, length_mm=None, duration_ms=None):
    """[(seed, arm spec, baseline spec)]: the library's cells of *arm* and the baseline at
    *feed_mm* on *seeds*; each must be in library.csv with the spec hash the current code gives.
    With *length_mm* and *duration_ms*: those cells on a longer specimen (:func:`longer`)."""
    by_cell = library.by_cell(rows)
    base = library.Arm(library.BASELINE)
    out = []
    for s in seeds:
        pair = []
        for a in (arm, base):
            sp = library.cut_of(design, a, feed_mm, s)
            if length_mm is not None:
                pair.append(longer(sp, length_mm, duration_ms))
                continue
            r = by_cell.get((a.name, float(feed_mm), int(s)))
            if r is None:
                raise SpecError(f"library.csv: no row for arm {a.name}, feed {feed_mm:g} mm, seed {s}")
            if r["spec_hash"] != sp.hash:
                raise SpecError(f"library.csv: the row of arm {a.name}, feed {feed_mm:g} mm, seed {s} has spec_hash "
                                f"{r['spec_hash']}, the current code builds {sp.hash}")
            pair.append(sp)
        out.append((s, *pair))
    return out


def split_row(seed, lib_arm, lib_base, arm, base):
    """One seed's row: library and re-cut totals, the flank's part, the paired split.
    *lib_arm*, *lib_base*: library rows; *arm*, *base*: the re-cuts' summaries."""
    row = {"seed": int(seed)}
    reproduced = True if lib_arm is not None else None       # None: not library cells (a longer specimen)
    for f in FORCES:
        tot_a, tot_b = arm[f"{f}_mean_N_per_mm"], base[f"{f}_mean_N_per_mm"]
        fl_a, fl_b = arm[f"{f}_flank_mean_N_per_mm"], base[f"{f}_flank_mean_N_per_mm"]
        for lib, cut in ((lib_arm, tot_a), (lib_base, tot_b)) if lib_arm is not None else ():
            lv = float(lib[f"{f}_N_per_mm"])
            reproduced &= math.isclose(lv, cut, rel_tol=REPRODUCE_RTOL, abs_tol=1e-12)
        row.update({f"{f}_arm_N_per_mm": tot_a, f"{f}_baseline_N_per_mm": tot_b,
                    f"{f}_flank_arm_N_per_mm": fl_a, f"{f}_flank_baseline_N_per_mm": fl_b,
                    f"d{f}_N_per_mm": tot_a - tot_b, f"d{f}_flank_N_per_mm": fl_a - fl_b,
                    f"d{f}_rest_N_per_mm": (tot_a - fl_a) - (tot_b - fl_b)})
    row["flank_contact_arm"] = arm["flank_contact_fraction"]
    row["flank_contact_baseline"] = base["flank_contact_fraction"]
    row["reproduced"] = reproduced if reproduced is None else bool(reproduced)
    return row


def summarise(rows):
    """Medians of the split over seeds, the seeds the arm raises Ft on, and how dFt goes with
    its flank part dFt_flank (Pearson r over seeds; nan below three seeds); "reproduced" counts
    the seeds whose re-cuts reproduce their library rows (None when they are not library cells)."""
    def med(k):
        return float(np.median([r[k] for r in rows]))
    d = np.array([r["dFt_N_per_mm"] for r in rows])
    fl = np.array([r["dFt_flank_N_per_mm"] for r in rows])
    r = float(np.corrcoef(d, fl)[0, 1]) if len(rows) >= 3 and d.std() > 0 and fl.std() > 0 else math.nan
    own = all(r_["reproduced"] is not None for r_ in rows)
    return {"seeds": len(rows), "reproduced": sum(bool(r_["reproduced"]) for r_ in rows) if own else None,
            "Ft_raised_on": int((d > 0).sum()),
            **{f"median_{k}": med(k) for k in ("dFt_N_per_mm", "dFt_flank_N_per_mm", "dFt_rest_N_per_mm",
                                                "dFc_N_per_mm", "dFc_flank_N_per_mm", "dFc_rest_N_per_mm",
                                                "flank_contact_arm", "flank_contact_baseline")},
            "pearson_dFt_vs_flank": r}


def table(rows, arm_name):
    head = ("| seed | Ft arm | Ft baseline | dFt | of it: flank | of it: rest | dFc | of it: flank | "
            f"flank touches ({arm_name}) | flank touches (baseline) | reproduces its library rows |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(f"| {r['seed']} | {r['Ft_arm_N_per_mm']:.2f} | {r['Ft_baseline_N_per_mm']:.2f} | "
                     f"{r['dFt_N_per_mm']:+.2f} | {r['dFt_flank_N_per_mm']:+.2f} | {r['dFt_rest_N_per_mm']:+.2f} | "
                     f"{r['dFc_N_per_mm']:+.2f} | {r['dFc_flank_N_per_mm']:+.2f} | {r['flank_contact_arm']:.2f} | "
                     f"{r['flank_contact_baseline']:.2f} | "
                     f"{'-' if r['reproduced'] is None else 'yes' if r['reproduced'] else 'NO'} |")
    return lines


def one_feed_limits(lib_rows, packings=ONE_FEED_PACKINGS):
    """{K: limit} of the arm's effect, *lib_rows* (library rows of the baseline and one arm at
    one feed) read as a library: library_report.CAMPAIGN_TESTS tests at that feed, records of K packings, the
    loop's null (gls.DEFAULT_NULL) split from these seeds.  inf: no value is detected with the
    design power."""
    from . import gls, library_report
    model = gls.LibraryModel.from_rows(lib_rows)
    if len(model.candidates) != 1 or len(model.feeds) != 1:
        raise ValueError("one_feed_limits: rows of one arm beside the baseline at one feed")
    tests = library_report.design_tests(model)      # CAMPAIGN_TESTS tests, all at the one feed
    (effect,) = model.candidates
    return {K: d[effect] for K, d in library_report.detection_limits(model, tests, packings).items()}


def _limit_unit(effect):
    # a wear land's value is its growth per cut of the campaign's cut order (gls.LibraryModel.per_cut)
    return library.ARM_UNIT.get(effect, "") + (" per cut" if effect in GROWS_PER_CUT else "")


def _cut(specs, workers, log):
    """({hash: summary}, {hash: run directory}) of *specs*, cut (or re-cut where a cached run
    lacks the flank force)."""
    from slipcast import launcher
    from slipcast.results import read_summary
    dirs = dict(zip((sp.hash for sp in specs), launcher.run_many(specs, workers=workers)))
    summ = {h: read_summary(d).summary for h, d in dirs.items()}
    # a cut recorded before the flank was lacks its keys; one resumed from such a cut's checkpoint
    # has them as NaN (its earlier rows carry no flank force): both are cut again
    stale = [sp for sp in specs if any(not math.isfinite(summ[sp.hash].get(k, math.nan)) for k in FLANK_KEYS)]
    if stale:
        log(f"[flank] {len(stale)} cached cut(s) recorded before the flank force: cut again")
        for sp, d in zip(stale, launcher.run_many(stale, workers=workers, force=True)):
            summ[sp.hash], dirs[sp.hash] = read_summary(d).summary, d
    return summ, dirs


def _main(argv=None):
    from slipcast.cli_util import OneLineParser, check_outputs, count_at_least_one, finite_float
    from slipcast.io import atomic_write_json, atomic_write_text
    ap = OneLineParser(prog="cutting.flank_check")
    ap.add_argument("--library", required=True, help="the effect library whose cells are re-cut")
    ap.add_argument("--arm", required=True, help="the arm, as library.csv names it (e.g. wear_land=120)")
    ap.add_argument("--feed-mm", required=True, type=float, help="the library feed (mm)")
    ap.add_argument("--seeds", default=None, metavar="A-B[,C-D]", help="a subset of the library's seeds")
    ap.add_argument("--length-mm", type=finite_float, default=None,
                    help="re-cut on a specimen this long instead (not the library's cells: nothing to reproduce)")
    ap.add_argument("--duration-ms", type=finite_float, default=None, help="with --length-mm: the cut's duration")
    ap.add_argument("--workers", type=count_at_least_one, default=None, help="cuts side by side")
    ap.add_argument("--out", required=True, help="where flank.md/.json go")
    args = ap.parse_args(argv)
    design, rows = library.load(args.library)
    arm = next((a for a in design.arms if a.name == args.arm), None)
    if arm is None or arm.effect == library.BASELINE:
        raise SpecError(f"--arm {args.arm}: not an arm of {Path(args.library) / 'library.json'} "
                        f"(its arms: {', '.join(a.name for a in design.arms if a.effect != library.BASELINE)})")
    feed = next((f for f in design.feeds_mm if math.isclose(args.feed_mm, f)), None)
    if feed is None:
        raise SpecError(f"--feed-mm {args.feed_mm:g}: not a feed of {Path(args.library) / 'library.json'} "
                        f"({', '.join(f'{f:g}' for f in design.feeds_mm)})")
    args.feed_mm = feed                        # the design's own value: specs and rows are keyed by it
    seeds = list(design.seeds)
    if args.seeds:
        wanted = [s for lo, hi in parse_seed_ranges(args.seeds, "--seeds") for s in range(lo, hi + 1)]
        missing = [s for s in wanted if s not in seeds]
        if missing:
            raise SpecError(f"--seeds {args.seeds}: seed {missing[0]} is not one of the library's")
        if len(set(wanted)) != len(wanted):
            raise SpecError(f"--seeds {args.seeds}: the ranges overlap (a seed counted twice would weigh twice)")
        seeds = wanted
    if (args.length_mm is None) != (args.duration_ms is None):
        raise SpecError("--length-mm and --duration-ms: give both or neither")
    for opt, v in (("--length-mm", args.length_mm), ("--duration-ms", args.duration_ms)):
        if v is not None and not v > 0:
            raise SpecError(f"{opt} must be > 0 (got {v:g})")
    cells = cells_of(design, rows, arm, args.feed_mm, seeds, args.length_mm, args.duration_ms)   # all checked first
    out = check_outputs(Path(args.out))
    summ, dirs = _cut([sp for _, a, b in cells for sp in (a, b)], args.workers, print)
    by_cell = library.by_cell(rows)
    own = args.length_mm is None               # the library's own cells: each re-cut must reproduce its row
    split = [split_row(s, by_cell[(arm.name, float(args.feed_mm), s)] if own else None,
                       by_cell[(library.BASELINE, float(args.feed_mm), s)] if own else None,
                       summ[a.hash], summ[b.hash]) for s, a, b in cells]
    res = summarise(split)
    base = library.Arm(library.BASELINE)
    limits = (one_feed_limits([library.row_of(a_, args.feed_mm, s, sp, dirs[sp.hash])
                               for s, a, b in cells for a_, sp in ((arm, a), (base, b))])
              if len(cells) >= MIN_MODEL_SEEDS else None)      # the paired test's fewest seeds
    res["one_feed_limit"] = None if limits is None else {str(K): v for K, v in limits.items()}
    cmd = (f"python3 -m cutting.flank_check --library {args.library} --arm {args.arm} --feed-mm {args.feed_mm:g}"
           + (f" --seeds {args.seeds}" if args.seeds else "")
           + (f" --length-mm {args.length_mm:g} --duration-ms {args.duration_ms:g}" if not own else "")
           + f" --out {args.out}")
    lib_length_mm = library.cut_of(design, arm, args.feed_mm, seeds[0]).packing.width_m * 1e3
    where = ("the library's own cells" if own else
             f"the library's specs on a specimen {args.length_mm:g} mm long, cut for {args.duration_ms:g} ms "
             f"(the library's: {lib_length_mm:g} mm, {design.duration_ms:g} ms)")
    lines = [f"# Where the {args.arm} arm's force comes from (h {args.feed_mm:g} mm)", "",
             f"`{cmd}`", "", f"Cuts: {where}.", "",
             "Each seed's paired difference from the baseline (N/mm, steady-window means), split into the "
             "flank's part (wear land and clearance face) and the rest of the tool's; \"flank touches\": the "
             "share of the steady window in which the flank carries any force (a particle at a sharp tool's very "
             "tip may count on the clearance face's side: the baseline's flank carries some of the tip's force).",
             ""] + table(split, args.arm) + [
             "", f"Over {res['seeds']} seeds: Ft raised on {res['Ft_raised_on']}; median dFt "
             f"{res['median_dFt_N_per_mm']:+.2f} N/mm, of it flank {res['median_dFt_flank_N_per_mm']:+.2f} and rest "
             f"{res['median_dFt_rest_N_per_mm']:+.2f}; the flank touches in a median "
             f"{res['median_flank_contact_arm']:.2f} of the window ({res['median_flank_contact_baseline']:.2f} for the "
             f"baseline); Pearson r of dFt with its flank part {res['pearson_dFt_vs_flank']:.2f}; "
             + (f"{res['reproduced']} / {res['seeds']} seeds reproduce their library rows." if own else
                "no library rows to reproduce."),
             "", (f"Not read as a one-feed library: {res['seeds']} seeds, the paired test needs {MIN_MODEL_SEEDS}."
                  if limits is None else
             f"Read as a one-feed library of the baseline and {args.arm} alone ({res['seeds']} seeds; "
             f"{CAMPAIGN_TESTS} tests at h {args.feed_mm:g} mm, cut orders 1-{CAMPAIGN_TESTS}; the loop's seed-split "
             f"null; no strength change fitted, so optimistic beside a library's own report): the detection limit of "
             f"{arm.effect} is " + ", ".join((f"{v:.3g} {_limit_unit(arm.effect)}" if math.isfinite(v) else "inf") + f" at K = {K}"
                                             for K, v in limits.items()) + ".")]
    atomic_write_json(out / "flank.json", {"library": str(args.library), "arm": args.arm, "feed_mm": args.feed_mm,
                                           "length_mm": args.length_mm, "duration_ms": args.duration_ms,
                                           "command": cmd, "seeds": split, "summary": res})
    atomic_write_text(out / "flank.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


main = main_guard(_main, "cutting.flank_check")

if __name__ == "__main__":
    raise SystemExit(main())
