"""Two sets of same-spec cuts compared on one steady mean force: no DEM cut.

    python3 -m cutting.force_sets --force Ft --feed-mm 0.06 \\
        --first campaign:cutting/loopchecks/tiny_k3/campaigns/clean/c4 \\
        --second library:cutting/libraries/tiny_baseline runs:out/h06 [--out FILE.json]

Each set is a list of sources, each one of:

- ``runs:PATH`` -- a run directory of ``cutting run`` (its ``summary.json``), or a folder
  whose sub-folders are run directories (every one of them is read);
- ``library:DIR[:ARM]`` -- the rows of one arm (default the baseline) of an effect library;
- ``campaign:DIR`` -- a loop-check campaign folder (``.../campaigns/<case>/<cN>``): every
  record cut into its packings' parts (:func:`cutting.signature_check.campaign_cuts`, the
  answer file beside it, ``.../answers/<case>/<cN>.json``, names the packings).

Only cuts at ``--feed-mm`` are kept from a library or a campaign; a run directory at another
feed is refused (a set is meant to be one spec).  Prints, per set, n, mean +- its standard
error, median, range, and the two-sided Mann-Whitney U p-value between the sets (the statistic
the tests fixed before their cuts in ``docs/preregistered.md`` use), and each cut by its label
and seed; ``--out`` writes the same as JSON.  The forces are N per mm of width.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipcast.cli_util import main_guard
from slipcast.errors import SpecError
from slipcast.io import load_json_file

FORCES = ("Fc", "Ft")
#: two feeds closer than this are the same feed (mm; the specs store metres)
FEED_TOL_MM = 1e-9
KINDS = ("runs", "library", "campaign")


def _feed_ok(feed_mm, want_mm):
    return abs(float(feed_mm) - float(want_mm)) <= FEED_TOL_MM


def run_cut(run_dir, force, feed_mm):
    """(label, seed, value) of one ``cutting run`` directory."""
    run_dir = Path(run_dir)
    spec = load_json_file(run_dir / "spec.json", f"spec of run {run_dir}")
    summary = load_json_file(run_dir / "summary.json", f"summary of run {run_dir}")
    try:
        feed = 1e3 * float(spec["spec"]["feed_m"])
        seed = int(spec["spec"]["packing"]["seed"])
    except (KeyError, TypeError, ValueError):
        raise SpecError(f"{run_dir / 'spec.json'}: not a cut's spec (no spec.feed_m / spec.packing.seed)") from None
    if not _feed_ok(feed, feed_mm):
        raise SpecError(f"{run_dir / 'spec.json'}: feed_m is {feed:g} mm, not --feed-mm {feed_mm:g}")
    key = f"{force}_mean_N_per_mm"
    if key not in summary:
        raise SpecError(f"{run_dir / 'summary.json'}: no field '{key}'")
    return (f"run {run_dir.name}", seed, float(summary[key]))


def runs_cuts(path, force, feed_mm):
    path = Path(path)
    if (path / "spec.json").is_file():
        return [run_cut(path, force, feed_mm)]
    dirs = sorted(p for p in path.iterdir() if (p / "spec.json").is_file()) if path.is_dir() else []
    if not dirs:
        raise SpecError(f"runs:{path}: no run directory there (no spec.json in it or its sub-folders)")
    return [run_cut(d, force, feed_mm) for d in dirs]


def library_cuts(arg, force, feed_mm):
    from .library import BASELINE, load as load_library
    folder, _, arm = arg.partition(":")
    arm = arm or BASELINE
    _, rows = load_library(folder)
    got = [r for r in rows if r["arm"] == arm]
    if not got:
        raise SpecError(f"library:{folder}: no arm '{arm}' (arms: {', '.join(sorted({r['arm'] for r in rows}))})")
    return [(f"library {Path(folder).name} {arm}", int(r["seed"]), float(r[f"{force}_N_per_mm"]))
            for r in got if _feed_ok(r["feed_mm"], feed_mm)]


def campaign_answer(folder):
    """The answer file of a loop-check campaign folder .../campaigns/<case>/<cN>."""
    folder = Path(folder)
    if folder.parent.parent.name != "campaigns":
        raise SpecError(f"campaign:{folder}: not a loop-check campaign folder (.../campaigns/<case>/<cN>)")
    return folder.parent.parent.parent / "answers" / folder.parent.name / f"{folder.name}.json"


def campaign_parts(folder, force, feed_mm):
    from . import measured
    from .signature_check import campaign_cuts
    answer = campaign_answer(folder)
    cuts = campaign_cuts(measured.load(folder), load_json_file(answer, f"answer file of {folder}"))
    i = FORCES.index(force)
    return [(f"campaign {Path(folder).parent.name}/{Path(folder).name} {tid}", seed, float(v[3][i]))
            for (tid, seed), v in sorted(cuts.items()) if _feed_ok(v[0], feed_mm)]


def read_source(source, force, feed_mm):
    """[(label, seed, value)] of one ``KIND:ARG`` source."""
    kind, sep, arg = source.partition(":")
    if not sep or kind not in KINDS or not arg:
        raise SpecError(f"source '{source}': expected KIND:PATH with KIND one of {', '.join(KINDS)}")
    reader = {"runs": runs_cuts, "library": library_cuts, "campaign": campaign_parts}[kind]
    return reader(arg, force, feed_mm)


def stats(values):
    x = np.asarray(values, float)
    se = float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else float("nan")
    return {"n": int(len(x)), "mean": float(x.mean()), "se": se, "median": float(np.median(x)),
            "min": float(x.min()), "max": float(x.max())}


def compare(first, second):
    """{first, second: stats, p_mann_whitney} of two lists of (label, seed, value)."""
    from scipy.stats import mannwhitneyu
    for name, cuts in (("--first", first), ("--second", second)):
        if len(cuts) < 1:
            raise SpecError(f"{name}: no cut at this feed in its sources")
    a, b = [c[2] for c in first], [c[2] for c in second]
    return {"first": stats(a), "second": stats(b),
            "p_mann_whitney": float(mannwhitneyu(a, b, alternative="two-sided").pvalue)}


def _line(name, s):
    return (f"{name}: n {s['n']}, mean {s['mean']:.3f} +- {s['se']:.3f}, median {s['median']:.3f}, "
            f"range {s['min']:.3f}-{s['max']:.3f} N/mm")


def _main(argv=None):
    from slipcast.cli_util import OneLineParser, finite_float
    from slipcast.io import atomic_write_json
    ap = OneLineParser(prog="cutting.force_sets")
    ap.add_argument("--force", choices=FORCES, required=True)
    ap.add_argument("--feed-mm", type=finite_float, required=True)
    ap.add_argument("--first", nargs="+", required=True, metavar="KIND:PATH")
    ap.add_argument("--second", nargs="+", required=True, metavar="KIND:PATH")
    ap.add_argument("--out", default=None, help="a JSON file for the result")
    args = ap.parse_args(argv)
    sets = {name: [c for s in getattr(args, name) for c in read_source(s, args.force, args.feed_mm)]
            for name in ("first", "second")}
    res = compare(sets["first"], sets["second"])
    res.update({"force": args.force, "feed_mm": args.feed_mm,
                "sources": {"first": args.first, "second": args.second},
                "cuts": {k: [{"label": lab, "seed": s, "value_N_per_mm": v} for lab, s, v in cuts]
                         for k, cuts in sets.items()}})
    for k in ("first", "second"):
        for lab, s, v in sets[k]:
            print(f"  {k} | {lab} | seed {s} | {args.force} {v:.3f}")
    print(_line("first", res["first"]))
    print(_line("second", res["second"]))
    print(f"two-sided Mann-Whitney U on {args.force} at h {args.feed_mm:g} mm: p = {res['p_mann_whitney']:.4g}")
    if args.out:
        atomic_write_json(args.out, res)
    return 0


main = main_guard(_main, "cutting.force_sets")


if __name__ == "__main__":
    raise SystemExit(main())
