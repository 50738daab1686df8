"""Detection check of the loop on generated campaigns: correct, wrong, missed, false alarm.

    python3 -m cutting.loopcheck --library cutting/libraries/tiny --campaigns 10 --out DIR
        [--packings K --first-seed S --cases auto --confirm-seeds N] [--split-from DIR] [--table-only]
    python3 -m cutting.loopcheck --preset tiny --duration-ms 0.1 --timestep-safety 1.0 --out DIR
        [--cases edge_radius=30 wear_land=10 clean]

With ``--library`` (``make loop-check``): the noise-aware loop on the effect library, many
campaigns per case (:mod:`cutting.library_check`).  Without it, the re-simulating loop
(:func:`cutting.loop.run_loop`) on one campaign per case, as follows.

For every case a synthetic campaign is generated from DEM cuts
(:mod:`cutting.synthetic`, hidden effect as given, the true strength
``CASE_STRENGTH`` x nominal so that updating has work to do), the loop is run
on it without the answer, and the verdict is scored against the answer:

* correct: the hidden effect is the first one named and its parameter is
  within ``PARAM_TOL`` of the truth;
* wrong: another effect is named first, or the right one with a parameter
  outside the tolerance;
* missed: an effect was hidden and none is named;
* false alarm: nothing was hidden and an effect is named.

Writes ``loopcheck.json`` and ``loopcheck.md`` (one row per case, with the
errors before and after).
"""
from __future__ import annotations

import time
from pathlib import Path

from slipcast.cli_util import OneLineParser, count_at_least_one, count_at_least_zero, finite_float, main_guard
from slipcast.packing import PRESETS

from .gls import DEFAULT_NULL, NULL_DESIGNS
from .library import add_extension_options
from .scale import LINEAR, SCALES
from .scores import PARAM_TOL, first_named
from .uncertainty import COVARIANCE_RULES

#: the generated material is this much stronger than the nominal one
CASE_STRENGTH = 1.2
DEFAULT_CASES = ["edge_radius=30", "wear_land=10", "clean"]
CAMPAIGN = Path(__file__).resolve().parent / "campaigns" / "synthetic_tiny.csv"


def score(hidden: dict, rep: dict) -> dict:
    found = rep["effects_found"]
    if not hidden:
        return {"outcome": "false alarm" if found else "correct", "named": [f["name"] for f in found]}
    _, truth, first, named, err = first_named(hidden, found)
    if not found:       # "not resolvable" (model scatter above the effect) is a miss too, with its reason
        return {"outcome": "missed", "named": [],
                "reason": "not resolvable at this scale" if rep.get("not_resolvable") else ""}
    ok = named and err is not None and err <= PARAM_TOL
    return {"outcome": "correct" if ok else "wrong", "named": [f["name"] for f in found],
            "value": first["value"], "truth": truth, "relative_error": err}


def _main(argv=None):
    from slipcast.io import atomic_write_json, atomic_write_text
    from . import pipeline, synthetic
    from .campaign import load_campaign
    ap = OneLineParser(prog="cutting.loopcheck")
    ap.add_argument("--preset", default="tiny", choices=PRESETS)
    ap.add_argument("--duration-ms", type=finite_float, default=None)
    ap.add_argument("--timestep-safety", type=finite_float, default=None)
    ap.add_argument("--cases", nargs="*", default=None,
                    help=f"clean and NAME=VALUE (default {' '.join(DEFAULT_CASES)}; with --library: auto, "
                         "from the library's detection limits, and any case may take its own first measured "
                         "seed as CASE@SEED, the others --first-seed's)")
    ap.add_argument("--campaign", default=str(CAMPAIGN))
    ap.add_argument("--out", required=True)
    ap.add_argument("--library", default=None, help="an effect library folder: the library loop-check")
    ap.add_argument("--campaigns", type=count_at_least_one, default=10, help="campaigns per case (--library)")
    ap.add_argument("--packings", type=count_at_least_one, default=1,
                    help="K packings joined in each test's record (--library)")
    ap.add_argument("--first-seed", type=count_at_least_zero, default=1,
                    help="first measured packing seed (--library; campaigns take disjoint seeds from it)")
    ap.add_argument("--confirm-seeds", type=count_at_least_zero, default=2,
                    help="model seeds of the DEM confirmation cuts (--library)")
    ap.add_argument("--scale", choices=SCALES, default=LINEAR,
                    help="the scale of the loop's test (--library; cutting.scale): linear (default) or asinh")
    ap.add_argument("--estimate-scale", choices=SCALES, default=None,
                    help="the scale the decided candidate is valued on (--library; default the test's own)")
    ap.add_argument("--measured-covariance", choices=COVARIANCE_RULES, default=COVARIANCE_RULES[0],
                    help="each record's measured covariance in the loop (--library; cutting.uncertainty): its own "
                         "batch means (default), pooled over its condition, or shrunk with the library's scatter")
    ap.add_argument("--null", choices=NULL_DESIGNS, default=DEFAULT_NULL,
                    help="with --library: the loop's seed-split null (cutting.gls.NULL_DESIGNS; default random_halves, "
                         "docs/preregistered.md, test 18; halves: the lexicographic halves used before it)")
    add_extension_options(ap, "the loop's model")
    ap.add_argument("--split-from", default=None,
                    help="a library loop-check folder at a multiple of --packings: its records split into "
                         "campaigns of --packings packings, no new measured cut (--library; cutting.split_check)")
    ap.add_argument("--campaigns-only", action="store_true",
                    help="with --split-from: write the derived campaign folders and run nothing (no loop, no cut)")
    ap.add_argument("--table-only", action="store_true",
                    help="run nothing: the table of the stored results that still hold (--library)")
    ap.add_argument("--backend", choices=["local", "dask"], default="local",
                    help="where the cuts run: YADE processes here, or a dask cluster (one task per cut)")
    ap.add_argument("--scheduler", default=None,
                    help="dask scheduler address (default with --backend dask: a LocalCluster on 127.0.0.1)")
    args = ap.parse_args(argv)
    from slipcast import launcher
    launcher.use_backend(args.backend, args.scheduler)
    if args.campaigns_only and not args.split_from:
        from slipcast.errors import SpecError
        raise SpecError("--campaigns-only needs --split-from (the campaigns it derives)")
    if args.baseline_extension and (not args.library or args.split_from):
        from slipcast.errors import SpecError
        raise SpecError("--baseline-extension needs --library and no --split-from (it extends the library loop-check's model)")
    if args.split_from and not args.library:
        from slipcast.errors import SpecError
        raise SpecError("--split-from needs --library (the library the split campaigns are scored on)")
    if args.scale != LINEAR and not args.library:
        from slipcast.errors import SpecError
        raise SpecError(f"--scale {args.scale} needs --library (the test on a scale runs on an effect library)")
    if args.estimate_scale is not None and not args.library:
        from slipcast.errors import SpecError
        raise SpecError(f"--estimate-scale {args.estimate_scale} needs --library (the estimate on a scale runs on "
                        "an effect library)")
    if args.library:
        from . import library_check, split_check
        return (split_check if args.split_from else library_check).main(args)
    if args.cases is None:
        args.cases = DEFAULT_CASES
    out = Path(args.out)
    # every case, its cuts and the output place: checked before any run
    from slipcast.errors import SpecError
    from slipcast.cli_util import check_outputs
    rows = load_campaign(args.campaign)
    if not args.cases:
        raise SpecError("--cases names no case (NAME=VALUE or clean)")
    if len(set(args.cases)) != len(args.cases):
        raise SpecError(f"--cases names a case twice ({' '.join(args.cases)})")
    seeded = next((c for c in args.cases if "@" in c), None)
    if seeded:
        raise SpecError(f"--cases {seeded}: a case's own first seed (@SEED) is the library loop-check's "
                        "(--library); this check cuts one campaign per case")
    cases = [(c, {} if c == "clean" else synthetic.parse_hidden([c], "--cases")) for c in args.cases]
    for _, hidden in cases:
        synthetic.plan(rows, args.preset, hidden, strength_scale=CASE_STRENGTH, duration_ms=args.duration_ms,
                       timestep_safety=args.timestep_safety, source=args.campaign)
    check_outputs(out)
    results = []
    for label, hidden in cases:
        t0 = time.time()
        tag = label.replace("=", "_")
        camp_dir, answer = out / "campaigns" / tag, out / "answers" / f"{tag}.json"
        synthetic.generate(rows, args.preset, hidden, camp_dir, answer, strength_scale=CASE_STRENGTH,
                           duration_ms=args.duration_ms, timestep_safety=args.timestep_safety)
        plan = pipeline.plan(camp_dir, args.preset, duration_ms=args.duration_ms,
                             timestep_safety=args.timestep_safety)
        rep = pipeline.execute(plan, out / "loops" / tag)["report"]
        scatter = rep["model_scatter"]
        res = {"case": label, "hidden": hidden, **score(hidden, rep), "verdict": rep["verdict"],
               "before": {k: rep["baseline"][k] for k in ("Fc_mape", "Ft_mape")},
               "after": {k: rep["after"][k] for k in ("Fc_mape", "Ft_mape")},
               "dem_cuts": rep["dem_cuts"], "model_scatter": scatter, "wall_s": time.time() - t0}
        results.append(res)
        print(f"[loopcheck] {label}: {res['outcome']} ({rep['verdict']})", flush=True)
        atomic_write_json(out / "loopcheck.json", results)
    lines = ["# Loop detection check", "", "| case | outcome | named | value / truth | Fc MAPE before -> after | "
             "Ft MAPE before -> after | DEM cuts | wall s |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        vt = f"{r['value']:.3g} / {r['truth']:.3g}" if r.get("value") is not None else ""
        lines.append(f"| {r['case']} | {r['outcome']} | {', '.join(r['named']) or '-'} | {vt} | "
                     f"{r['before']['Fc_mape']:.1f} -> {r['after']['Fc_mape']:.1f} | "
                     f"{r['before']['Ft_mape']:.1f} -> {r['after']['Ft_mape']:.1f} | {r['dem_cuts']} | {r['wall_s']:.0f} |")
    atomic_write_text(out / "loopcheck.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


main = main_guard(_main, "cutting.loopcheck")

if __name__ == "__main__":
    raise SystemExit(main())
