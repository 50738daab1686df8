"""The test's call on a loop-check's campaigns under each measured-covariance rule: no DEM cut.

    python3 -m cutting.covariance_check --library cutting/libraries/tiny \\
        --loopcheck cutting/loopchecks/tiny_k3 [--out DIR]

For every campaign of a library loop-check folder (``campaigns/``, ``answers/``) the noise-aware
test (:func:`cutting.gls.test_campaign`, threshold from its own seed-split null) is run twice:
with each record's own batch-means covariance (the loop's default) and with the pooled one
(:func:`cutting.uncertainty.pooled_covariances`).  Per case and rule it counts what the test
alone decides -- over the threshold, named first, value within 25 %, false alarms, "below the
limit" calls -- and the median estimate.  The loop-check's other columns (the error after, the
DEM gate) need the confirmation cuts and are not here: a call here is the test's, before any
DEM cut could refuse it.  Writes covariance.md/.json (default: into the loop-check folder).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipcast.cli_util import main_guard
from slipcast.errors import SpecError
from slipcast.io import load_json_file

from . import gls
from .library_loop import library_cut_mm, library_windows
from .scale import ASINH, LINEAR, SCALES, campaign_on_scale, transform_model
from .scale import record_packings as record_packings_of
from .scores import PARAM_TOL, first_named, tol_text
from .signature_check import CLEAN
from .uncertainty import CAMPAIGN_RULES, COVARIANCE_RULES, pooled_covariances


def campaign_means(folder, rule):
    """(tests, means) of one campaign folder under a covariance *rule* that needs the campaign
    alone (CAMPAIGN_RULES; the library's rules are applied by :func:`check`)."""
    from . import measured
    if rule not in CAMPAIGN_RULES:
        raise SpecError(f"covariance rule '{rule}': expected one of {', '.join(CAMPAIGN_RULES)} (a campaign alone)")
    camp = measured.load(folder)
    means = measured.measured_means(camp)
    return camp["tests"], (pooled_covariances(camp["tests"], means) if rule == "pooled" else means)


def call(model, tests, means, calibration):
    """{found: [names over the threshold, strongest first], value of each candidate, evidence,
    threshold, calls}: the test's own decision on one campaign."""
    res = gls.test_campaign(model, tests, means, calibration=calibration, rng=np.random.default_rng(0))
    cands = res["candidates"]
    return {"found": [c["name"] for c in cands if c["evidence"] > res["threshold"]],
            "first": ({"name": cands[0]["name"], "value": cands[0]["value"]}
                      if cands and cands[0]["evidence"] > res["threshold"] else None),
            "values": {c["name"]: c["value"] for c in cands},
            "evidence": {c["name"]: c["evidence"] for c in cands},
            "calls": {c["name"]: c["call"] for c in cands}, "threshold": res["threshold"],
            "chi2_per_dof": res["chi2_per_dof"]}


def score(hidden, c):
    """One campaign's columns from :func:`call`'s result *c* and its answer's hidden effects."""
    if not hidden:
        return {"over": bool(c["found"]), "false_alarm": bool(c["found"])}
    name, truth, first, named, rel = first_named(hidden, [c["first"]] if c["first"] else [])
    return {"over": name in c["found"], "named": named, "within": rel is not None and rel <= PARAM_TOL,
            "below": not c["found"] and c["calls"].get(name) == "below the detection limit",
            "estimate": c["values"].get(name), "truth": truth}


def check(model, loopcheck, cases=None, log=print, scale=LINEAR, record_packings=1, window_um=None,
          rules=None, null=gls.DEFAULT_NULL, cut_mm=None):
    """{case: {rule: [per-campaign rows]}} of every campaign of *loopcheck* (of its case
    folders *cases* only, if given; clean whenever the folder holds clean campaigns), the test run on *scale*
    (:mod:`cutting.scale`: both the library and every record transformed alike); with
    *record_packings* K > 1 the model is one of records averaging K packings
    (:meth:`cutting.gls.LibraryModel.grouped`).  *window_um* ({feed_mm: um}, the library's cut
    windows) is what the rule "shrunk" needs to scale the library's per-cut scatter to a record;
    *rules*: the measured-covariance rules to run (default all; with the records null, own); *null*: the seed-split null's
    design (:data:`cutting.gls.NULL_DESIGNS`).  The records null gives its pseudo-records their
    own errors, the rule "own": with it only that rule is run, and every clean campaign's records
    must join *record_packings* library cuts (the design it draws), and so must every effect
    campaign whose tests state their cut length (*cut_mm*: the library cut's tool travel; a hidden
    effect changes a cut's steady window, so without a stated length an effect case's window does
    not count its cuts)."""
    rules = tuple(rules) if rules else ("own",) if null == gls.NULL_RECORDS else COVARIANCE_RULES
    if null == gls.NULL_RECORDS and rules != ("own",):
        raise SpecError("--null records: the null at the design is the own rule's; other rules are not judged by it")
    if scale not in SCALES:
        raise SpecError(f"--scale '{scale}': expected one of {', '.join(SCALES)}")
    if record_packings != 1:
        model = model.grouped(record_packings)
    test_model = transform_model(model) if scale == ASINH else model
    loopcheck = Path(loopcheck)
    camp_root, ans_root = loopcheck / "campaigns", loopcheck / "answers"
    case_dirs = sorted(p for p in camp_root.iterdir() if p.is_dir() and p.name != CLEAN) if camp_root.is_dir() else []
    has_clean = (camp_root / CLEAN).is_dir()       # a folder of effect campaigns alone is checked as it is
    if not (has_clean or case_dirs):
        raise SpecError(f"{camp_root}: no campaigns, clean or of a case (not a library loop-check folder?)")
    calibrations = {}
    out = {}
    if cases:
        unknown = sorted(set(cases) - {p.name for p in case_dirs} - {CLEAN})
        if unknown:
            raise SpecError(f"--cases: no case folder {', '.join(unknown)} in {camp_root}")
        case_dirs = [p for p in case_dirs if p.name in cases]
    for case_dir in ([camp_root / CLEAN] if has_clean else []) + case_dirs:
        for cdir in sorted(p for p in case_dir.iterdir() if p.is_dir()):
            answer = load_json_file(ans_root / case_dir.name / f"{cdir.name}.json", f"answer file of {cdir}")
            hidden = answer.get("hidden_effects") or {}
            if len(hidden) > 1:
                raise SpecError(f"{ans_root / case_dir.name / (cdir.name + '.json')}: more than one hidden "
                                f"effect ({hidden}); this check scores single-effect cases")
            own_tests, own = campaign_means(cdir, "own")           # read once; each rule pools on the test's scale
            stated = cut_mm and all(t.get("cut_length_mm") is not None for t in own_tests)
            if null == gls.NULL_RECORDS and (case_dir.name == CLEAN or stated):    # an effect changes a cut's window
                k = record_packings_of(own_tests, own, window_um or {}, source=str(cdir), cut_mm=cut_mm)
                if k != record_packings:
                    raise SpecError(f"{cdir}: its records join {k} library cuts, the null at the design draws "
                                    f"{record_packings} (--record-packings)")
            for rule in rules:
                tests, means = campaign_on_scale(scale, model, own_tests, own, rule=rule, window_um=window_um,
                                                 packings=record_packings)
                key = tuple((t["test_id"], float(t["feed_mm"]), float(t["width_mm"])) for t in tests)
                if key not in calibrations:                  # the split null depends on the design (and null) only
                    calibrations[key] = gls.calibrate(test_model, tests, design=null)
                c = call(test_model, tests, means, calibrations[key])
                row = {"campaign": cdir.name, **score(hidden, c), "found": c["found"],
                       "threshold": c["threshold"], "chi2_per_dof": c["chi2_per_dof"]}
                out.setdefault(case_dir.name, {}).setdefault(rule, []).append(row)
            log(f"[covariance_check] {case_dir.name}/{cdir.name}: "
                + "; ".join(f"{r}: {out[case_dir.name][r][-1].get('estimate', out[case_dir.name][r][-1]['found'])}"
                            for r in rules))
    return out


def _count(rows, key):
    return f"{sum(bool(r.get(key)) for r in rows)} / {len(rows)}"


def table(result):
    """Markdown lines: one row per case and rule."""
    lines = ["| case | rule | campaigns | over the threshold | named first | value within " + tol_text()
             + " | false alarms | below-limit calls | median estimate (truth) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for case, by_rule in result.items():
        for rule, rows in by_rule.items():
            if case == CLEAN:
                cells = [_count(rows, "over"), "-", "-", _count(rows, "false_alarm"), "-", "-"]
            else:
                est = [r["estimate"] for r in rows if r["estimate"] is not None]
                med = f"{np.median(est):.3g} ({rows[0]['truth']:g})" if est else "-"
                cells = [_count(rows, "over"), _count(rows, "named"), _count(rows, "within"), "-",
                         _count(rows, "below"), med]
            lines.append(f"| {case} | {rule} | {len(rows)} | " + " | ".join(cells) + " |")
    return lines


def _main(argv=None):
    from slipcast.cli_util import OneLineParser, count_at_least_one
    from slipcast.io import atomic_write_json, atomic_write_text
    from .library import (add_extension_options, extension_option, load as load_library, load_extension,
                          resolve_extension, seeds_in_range)
    ap = OneLineParser(prog="cutting.covariance_check")
    ap.add_argument("--library", required=True, help="the effect library the loop-check ran on")
    ap.add_argument("--loopcheck", required=True, help="a library loop-check folder (campaigns/, answers/)")
    ap.add_argument("--out", default=None, help="where covariance.md/.json go (default: the loop-check folder)")
    ap.add_argument("--cases", nargs="+", default=None, metavar="FOLDER",
                    help="case folders under campaigns/ to check (default all; clean too whenever the folder holds clean campaigns)")
    ap.add_argument("--scale", choices=SCALES, default=LINEAR,
                    help="the scale the test runs on (cutting.scale; default linear, the loop's)")
    ap.add_argument("--record-packings", type=count_at_least_one, default=1, metavar="K",
                    help="model the records as averages of K packings: the library's seeds in disjoint "
                         "groups of K (gls.LibraryModel.grouped; default 1, single cuts)")
    ap.add_argument("--null", choices=gls.NULL_DESIGNS, default=gls.DEFAULT_NULL,
                    help="the seed-split null: model and pseudo-measured halves drawn at random (random_halves, the "
                         "default; docs/preregistered.md, test 18), the first halves in lexicographic order (halves, "
                         "the default before test 18), or one seed per test as a single-cut record with its own "
                         "error, the model on the rest (records)")
    ap.add_argument("--model-seeds", default=None, metavar="FIRST-LAST",
                    help="the library's seeds from FIRST to LAST only (default: all its complete seeds)")
    add_extension_options(ap, "the test's model")
    args = ap.parse_args(argv)
    args.baseline_extension = resolve_extension(args.library, args.baseline_extension)
    design, rows = load_library(args.library)
    model = gls.LibraryModel.from_library(
        rows, load_extension(design, args.baseline_extension) if args.baseline_extension else None,
        seeds=None if args.model_seeds is None else seeds_in_range(rows, args.model_seeds))
    # everything computed before anything is written
    result = check(model, args.loopcheck, args.cases, scale=args.scale, record_packings=args.record_packings,
                   window_um=library_windows(rows), null=args.null, cut_mm=library_cut_mm(design))
    lines = ["# The test's calls under each measured-covariance rule", "",
             f"Library {args.library} ({len(model.seeds)} model seeds, {model.seeds[0]}-{model.seeds[-1]}"
             + (f"; its baseline on {len(model.baseline_seeds)} seeds with the extension {args.baseline_extension}"
                if args.baseline_extension else "") + f"); campaigns of {args.loopcheck}. "
             "`own`: each record's batch-means covariance; `pooled`: one noise level per cutting "
             "condition (cutting.uncertainty.pooled_covariances); `shrunk`: the record's own pooled with the "
             "library's per-record scatter on the test's scale, weighted by degrees of freedom "
             "(cutting.uncertainty.shrunk_covariances). The test alone, before any DEM "
             "confirmation: `python3 -m cutting.covariance_check --library "
             f"{args.library} --loopcheck {args.loopcheck}"
             + (f" --cases {' '.join(args.cases)}" if args.cases else "")
             + (f" --model-seeds {args.model_seeds}" if args.model_seeds else "")
             + extension_option(args.library, args.baseline_extension)
             + (f" --scale {args.scale}" if args.scale != LINEAR else "")
             + (f" --record-packings {args.record_packings}" if args.record_packings != 1 else "")
             + f" --null {args.null}`."     # always named: the default has changed once (test 18)
             + (" The threshold from the null at the campaign's design (one seed per test as a single-cut record "
                "with its own error; cutting.gls.split_null)." if args.null == gls.NULL_RECORDS else "")
             + (" The threshold from the halves null with its halves drawn at random (cutting.gls.split_null; "
                "docs/preregistered.md, test 18)." if args.null == gls.NULL_RANDOM_HALVES else "")
             + (" The test on the asinh scale (cutting.scale), library and records alike." if args.scale != LINEAR else ""),
             ""] + table(result)
    out = Path(args.out or args.loopcheck)
    atomic_write_json(out / "covariance.json", {"library": str(args.library), "loopcheck": str(args.loopcheck),
                                                "scale": args.scale, "record_packings": args.record_packings,
                                                "null": args.null,
                                                "baseline_extension": args.baseline_extension or None,
                                                "cases": result})
    atomic_write_text(out / "covariance.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


main = main_guard(_main, "cutting.covariance_check")


if __name__ == "__main__":
    raise SystemExit(main())
