"""The loop-check on the effect library: many generated DEM campaigns per case, scored.

    python3 -m cutting.loopcheck --library cutting/libraries/tiny --campaigns 10 [--packings 1]
        [--first-seed 1] [--cases auto | clean edge_radius=30 ...] [--confirm-seeds 2] --out DIR

A case is clean or one hidden effect.  ``auto`` makes them from the library design's power
curves at K packings (:func:`cutting.gls.design_power_curve`; the detection limit is where
the power stays >= 80 % up to the library's largest level, :func:`cutting.gls.band_limit`):
clean; every candidate with a finite limit at its most powerful value above the limit and
within the library's levels (its "above" case: over the threshold in about that share of
campaigns if the power calculation is right); the
candidate with the smallest limit at BELOW x it.  Every case states the design power the
table's rates are to be read against; a candidate whose limit is infinite has no "above"
case, and the table says so with its highest power and where.

Campaign c of every case is the design's tests (:func:`cutting.library_report.design_tests`:
CAMPAIGN_TESTS spread over the library's feeds: two per feed of a two-feed library, four at a
one-feed library's feed; cut order a fixed permutation) made by :mod:`cutting.synthetic` on
measured packing seeds of its own: first_seed + c n K ..., n tests of K packings each, all
below the model's seeds (MODEL_SEED_BASE), so no campaign shares a packing with the model
or with another campaign; the cases share them (clean and effect campaigns c are paired),
unless a case is given its own first seed (``--cases LABEL@SEED``: its campaigns start there,
unpaired with the others; used to tabulate campaign sets cut apart), and dynamometer noise is
drawn from rng seed c.  The loop (:mod:`cutting.library_loop`,
through :mod:`cutting.pipeline`) never sees the answer.

Each campaign's score is written to ``results/<case>/c<k>.json`` when it is known; a re-run
keeps every result whose identity (the library's rows, the case, seeds, K, settings) is
unchanged, so the check can be carried on over sessions (commit ``results/``).  A campaign
stopped part-way keeps what it cut: its campaign folder (``campaigns/<case>/c<k>``, the
measured cuts' records, re-used while its answer matches what the code would cut) and the
cut ledger of its DEM confirmation (``confirmations/<case>/c<k>.csv``, :mod:`cutting.ledger`,
written cut by cut); commit both, and a later session or machine cuts only what is missing.  The table
(``loopcheck.md`` / ``loopcheck.json``) counts per case: over the threshold (the hidden
effect's evidence, or on clean any candidate's, passed the threshold, kept or not: the rate
the design power and ALPHA predict), named correctly, value within PARAM_TOL, error after <=
ERROR_RATIO x before, false alarms, "below the detection limit" calls, each with its binomial
standard error.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from slipcast.errors import SpecError

from . import gls
from .gls import DEFAULT_NULL, NULL_HALVES
from .library_loop import NOT_CONFIRMED, VALUED_AT_NONE
from .library import rows_hash  # noqa: F401  (re-exported: loop-check identities and their tests use it here)
from .scores import ERROR_RATIO, PARAM_TOL, first_named, mean_mape, spread, tol_text
from .uncertainty import OWN_RULE

#: a "below" case at this fraction of the limit: "below the detection limit" (or not
#: significant) is the call the limit promises.  Its own design power is stated beside it
#: and need not be small when the signature is not linear in the value (tiny library, K = 3:
#: 0.34 at 11.7 um, the measured 10 um level pushing two thirds of the 20 um one)
BELOW = 0.3
#: the cases that "auto" expands to
AUTO = "auto"
#: the calls of a candidate whose evidence passed the threshold first (before the DEM
#: confirmation decides whether it is kept): what the design power predicts for an effect
#: case, and what ALPHA bounds for the clean one
OVER_CALLS = ("found", NOT_CONFIRMED, VALUED_AT_NONE)


def design_rows(design, model):
    """The campaign's tests (declared conditions) on the library's feeds and settings."""
    from .library_report import design_tests
    return [dict(t, speed_m_min=design.speed_m_min, rake_deg=design.rake_deg,
                 clearance_deg=design.clearance_deg) for t in design_tests(model, width_mm=design.width_mm)]


def auto_cases(model, tests, packings, log=print, null=DEFAULT_NULL):
    """[(label, hidden {name: value}, note, design power)], notes, limits from the design's
    power curves at K packings (module doc); the clean case's power is None (its false-alarm
    rate is the threshold's, ALPHA).  *null*: the loop's seed-split null, which sets the threshold."""
    from . import gls
    cases, notes, limits = [("clean", {}, "", None)], [], {}
    cal = gls.calibrate(model, tests, design=null)   # the loop's own threshold rule: its limit, not a laxer one
    for e in model.candidates:
        top = model.scan_range(e, tests)[1] / gls.EXTRAPOLATE     # the largest library level (per cut)
        lim, curve = gls.design_limit_and_curve(model, tests, e, packings, calibration=cal)
        limits[e] = lim
        if not math.isfinite(lim):
            notes.append(no_case_note(e, packings, top, curve))
            continue
        # within the library's levels: past the largest one the signature is a straight-line guess
        above = [c for c in curve if lim <= abs(c[0]) <= top * (1 + 1e-9)] or [c for c in curve if abs(c[0]) >= lim]
        x, m, _ = max(above, key=lambda c: c[1])
        v = float(f"{x:.3g}")
        cases.append((f"{e}={v:g}", {e: v}, f"the design's most powerful value above its detection limit "
                      f"{lim:.3g}", gls.design_power(m)))
    finite = {e: v for e, v in limits.items() if math.isfinite(v)}
    if finite:
        e = min(finite, key=finite.get)
        v = float(f"{BELOW * finite[e]:.3g}")
        m = gls.design_margin(model, tests, e, v, packings, calibration=cal)[1]    # exactly there, as given cases
        cases.append((f"{e}={v:g}", {e: v}, f"{BELOW:g} x its detection limit {finite[e]:.3g} (below)",
                      gls.design_power(m)))
    for n in notes:
        log(f"[loopcheck] {n}")
    return cases, notes, limits


def no_case_note(effect, packings, top, curve):
    """The table's note on a candidate with an infinite detection limit: no 'above' case, and the
    highest power its design curve reaches."""
    from . import gls
    best = max(curve, key=lambda c: c[1]) if curve else None
    return (f"{effect}: no 'above' case (detection limit inf at K = {packings}: the design's power "
            f"falls short of {gls.POWER:.0%} at the library's largest level {top:.3g}"
            + (f"; its highest, {gls.design_power(best[1]):.2f}, is at {abs(best[0]):.3g})" if best else ")"))


def given_cases(model, tests, packings, labels, null=DEFAULT_NULL):
    """(cases, notes, limits) of cases named on the command line: each effect case with its design
    power at exactly its value and its candidate's design limit at K packings (the numbers an
    auto case carries), so a given case's rates are read against the same prediction; *null*: the
    loop's seed-split null, which sets the threshold."""
    from . import gls
    from .synthetic import parse_hidden
    cal = gls.calibrate(model, tests, design=null)
    cases, limits = [], {}
    for c in labels:
        if c == "clean":
            cases.append((c, {}, "given", None))
            continue
        hidden = parse_hidden([c], "--cases")
        if len(hidden) != 1:
            raise SpecError(f"--cases {c}: one effect per case")
        (e, v), = hidden.items()
        if e not in model.candidates:         # an effect the loop cannot name: no power to state
            cases.append((c, hidden, "given; not a candidate of the library", None))
            continue
        if e not in limits:
            limits[e] = gls.design_limit_and_curve(model, tests, e, packings, calibration=cal)[0]
        m = gls.design_margin(model, tests, e, v, packings, calibration=cal)[1]
        side = "above" if v >= limits[e] else "below"
        cases.append((c, hidden, f"given; {side} its design limit {limits[e]:.3g}", gls.design_power(m)))
    notes = []
    for e in model.candidates:           # a candidate no case was given for: say when it cannot have one
        if e not in limits:
            lim, curve = gls.design_limit_and_curve(model, tests, e, packings, calibration=cal)
            limits[e] = lim                    # the table's "design detection limits" line names it too
            if not math.isfinite(lim):
                notes.append(no_case_note(e, packings, model.scan_range(e, tests)[1] / gls.EXTRAPOLATE, curve))
    return cases, notes, limits


def split_case_seeds(labels, first_seed):
    """(labels, {label: first seed}) of ``--cases`` entries LABEL or LABEL@SEED: a case with its
    own first measured seed takes its campaigns from there (so one check can tabulate cases whose
    campaigns were cut on different seed ranges), the others from *first_seed* (--first-seed)."""
    out, first = [], {}
    for c in labels:
        label, at, seed = c.partition("@")
        if at:
            try:
                v = int(seed)
            except ValueError:
                v = -1
            if v < 0:
                raise SpecError(f"--cases {c}: the seed after @ must be an integer >= 0 (got {seed!r})")
        out.append(label)
        first[label] = v if at else first_seed
    return out, first


def campaign_seed(first_seed, campaign, n_tests, packings):
    """First measured packing seed of campaign *campaign* (its tests take n_tests x K from it)."""
    return first_seed + campaign * n_tests * packings


def check_seeds(first_seed, campaigns, n_tests, packings, option=None):
    """Refuse measured seeds that would reach the model's; *option*: how the user gave the
    first seed (default ``--first-seed S``)."""
    from .library import MODEL_SEED_BASE
    last = campaign_seed(first_seed, campaigns, n_tests, packings) - 1
    if last >= MODEL_SEED_BASE:
        raise SpecError(f"{option or f'--first-seed {first_seed}'}: {campaigns} campaigns of {n_tests} tests x {packings} "
                        f"packings need measured seeds up to {last}, into the model's seeds "
                        f"({MODEL_SEED_BASE} on): fewer campaigns or packings, or a lower "
                        f"{'@SEED' if option and '@' in option else '--first-seed'}")


def identity(rows_hash, label, hidden, seed, packings, confirm_seeds, design, test_scale="linear",
             estimate_scale=None, covariance=OWN_RULE, extension=None, null=NULL_HALVES):
    """What a stored result must match to be kept; the test's scale is part of it when it is not
    the linear one (so results scored before the scale existed keep their identity), and so are
    the estimate's scale and the call of a decision valued at no effect when the estimate's scale
    is not the test's, the measured-covariance rule when it is not the records' own, and the hash of
    a baseline extension's cuts (*extension*, :func:`cutting.library.extension_identity`) when one is used."""
    from .library_loop import GATE_RULE
    from .scale import LINEAR, other_scale
    from .synthetic import RECORD_RULE
    return {"library_rows": rows_hash, "case": label, "hidden": hidden, "first_seed": seed, "record": RECORD_RULE,
            "gate": GATE_RULE,
            "packings": packings, "confirm_seeds": confirm_seeds, "duration_ms": design.duration_ms,
            "timestep_safety": design.timestep_safety, "preset": design.preset, "params": design.params,
            **({"test_scale": test_scale} if test_scale != LINEAR else {}),
            **({"estimate_scale": estimate_scale, "estimate_none": VALUED_AT_NONE}
               if other_scale(test_scale, estimate_scale) else {}),
            **({"measured_covariance": covariance} if covariance != OWN_RULE else {}),
            **({"baseline_extension": extension} if extension else {}),
            **({"null": null} if null != NULL_HALVES else {})}     # the null stored results were made with


def score(hidden, rep):
    """One campaign's scores from its loop report."""
    found = rep["effects_found"]
    before, after = mean_mape(rep["baseline"]), mean_mape(rep["after"])
    out = {"found": [f["name"] for f in found], "verdict": rep["verdict"], "before_mape": before,
           "after_mape": after, "errors_from": rep.get("errors_from"), "chi2_per_dof": rep["chi2_per_dof"],
           "dem_cuts": rep["dem_cuts"], "calls": {c["name"]: c["call"] for c in rep["candidates"]},
           "detection_limit": rep["detection_limit"]}
    if not hidden:
        return {**out, "false_alarm": bool(found)}
    name, truth, first, named, rel = first_named(hidden, found)
    return {**out, "named": named, "value": first["value"] if first else None, "truth": truth,
            "relative_error": rel, "within_tol": rel is not None and rel <= PARAM_TOL,
            "error_halved": named and after <= ERROR_RATIO * before,
            "wrong_name": bool(first) and not named,
            "below_call": not found and out["calls"].get(name) == "below the detection limit"}


def over_threshold(result, hidden):
    """Did the hidden effect (clean: any candidate) pass the threshold first, kept or not?
    From the stored calls, so results scored before this column existed count too."""
    calls = result.get("calls", {})
    if not hidden:
        return any(c in OVER_CALLS for c in calls.values())
    (name, _), = hidden.items()
    return calls.get(name) in OVER_CALLS


def campaign_is_current(rows, preset, hidden, camp, answer, made):
    """Is the campaign folder *camp* (with its *answer*) what :func:`cutting.synthetic.generate`
    would write now for these settings *made*?  Its answer must name the same hidden effects,
    noise draw and the cut spec hashes the current code plans (so the same DEM cuts), and every
    file the loop reads must be there.  A loop-check re-scored under a new library then re-runs
    its loops, not its measured cuts (the campaign folders are committed; the run cache is not)."""
    from . import synthetic
    from slipcast.results import run_dir_for
    try:
        ans = json.loads(Path(answer).read_text())
    except (OSError, ValueError):
        return False
    planned, specs = synthetic.plan(rows, preset, hidden, **made)
    want = {r["test_id"]: [run_dir_for(sp).name for sp in cuts] for r, cuts in zip(planned, specs)}
    files = [camp / "campaign.json", camp / "tests.csv"] + [camp / "forces" / f"{t}.csv" for t in want]
    return (ans.get("hidden_effects") == hidden and ans.get("rng_seed") == made["rng_seed"]
            and ans.get("record") == synthetic.RECORD_RULE
            and ans.get("noise") == synthetic.DEFAULT_NOISE and ans.get("run_dirs") == want
            and all(f.is_file() for f in files))


def run_campaign(lib_dir, design, rows, label, hidden, c, args, ident, out, log):
    """Generate campaign *c* of a case, run the library loop on it, return its score."""
    from . import pipeline, synthetic
    from .library import params_path
    tag = f"c{c}"
    case = label.replace("=", "_")
    camp, answer = out / "campaigns" / case / tag, out / "answers" / case / f"{tag}.json"
    made = {"seed": ident["first_seed"], "packings": args.packings, "duration_ms": design.duration_ms,
            "timestep_safety": design.timestep_safety, "rng_seed": c,
            "params": params_path(design)}                                   # the library's own material
    if campaign_is_current(rows, design.preset, hidden, camp, answer, made):
        log(f"[loopcheck] {case} {tag}: the campaign folder is the one its cuts make; re-used, not re-cut")
    else:
        synthetic.generate(rows, design.preset, hidden, camp, answer, quiet=True, log=log, **made)
    plan = pipeline.plan(camp, design.preset, duration_ms=design.duration_ms, timestep_safety=design.timestep_safety,
                         library=str(lib_dir), confirm_seeds=args.confirm_seeds, log=log,
                         test_scale=getattr(args, "scale", "linear"),
                         estimate_scale=getattr(args, "estimate_scale", None), covariance=_rule(args),
                         baseline_extension=getattr(args, "baseline_extension", None),
                         null=_null(args), confirm_ledger=out / "confirmations" / case / f"{tag}.csv")
    rep = pipeline.execute(plan, out / "loops" / case / tag)["report"]
    return {"identity": ident, **score(hidden, rep), "wall_s": rep["wall_s"]}


def _rate(flags):
    """(k, n, k / n, binomial SE) of a list of booleans."""
    n, k = len(flags), sum(bool(f) for f in flags)
    p = k / n if n else math.nan
    return k, n, p, math.sqrt(p * (1 - p) / n) if n else math.nan


def estimate_notes(model, tests, packings, cases):
    """One note per effect case: how often the loop's estimate lies within PARAM_TOL of the
    case's value on campaigns drawn from the model's own Gaussian (:func:`cutting.gls.estimate_draws`),
    about the best "value within" can do (the real loop fits the same record, so not a strict bound)."""
    out = []
    for label, hidden, _, _ in cases:
        for e, v in hidden.items():
            lo, med, hi, within = spread(gls.estimate_draws(model, tests, e, v, packings), v)
            out.append(f"{label}: where the model's own Gaussian assumptions hold, its estimate has a median of "
                       f"{med:.3g} (interquartile {lo:.3g}-{hi:.3g}) and lies within {tol_text()} of {v:g} in "
                       f"{within:.2f} of campaigns (cutting.gls.estimate_draws): about the best "
                       f"\"value within {tol_text()}\" can do")
    return out


def keep_notes(model, tests, packings, confirm_seeds, cases):
    """One note per effect case: the DEM-confirmation gate's keep rate, resampled from the
    library (:func:`cutting.library_report.keep_rate`), at the library levels either side of
    the case's value: "named correctly" is to be read against over the threshold x that."""
    from .library_report import gate_rates
    out = []
    for label, hidden, _, _ in cases:
        for e, v in hidden.items():
            levels = sorted({lv for w, lv in model.bracket(e, v * model.per_cut(e, tests))
                             if w > 0 and lv in model.levels[e]})
            both = [gate_rates(model, tests, e, lv, packings, confirm_seeds) for lv in levels]
            rates, halved = [k[0] for k, _, _ in both], [h[0] for _, h, _ in both]
            if rates:
                lv_text = " / ".join(f"{lv:g}" for lv in levels)
                out.append(f"{label}: the DEM confirmation ({confirm_seeds} model seeds) keeps the effect true at "
                           f"the library level(s) {lv_text} in "
                           f"{' / '.join(f'{r:.2f}' for r in rates)} of resampled campaigns (at best: "
                           "cutting.library_report.keep_rate): named correctly ~ over the threshold x that; its "
                           f"cuts halve the mean error in {' / '.join(f'{r:.2f}' for r in halved)} of them "
                           "(library_report.halving_rate): about the best \"error after <= half\" can do")
    return out


def table(cases, results, notes, packings, limits):
    """(markdown lines, json rows) of the scored cases."""
    lines = ["# Loop-check on the effect library", "",
             f"Campaigns of the library design's tests, each record joining K = {packings} packing(s) "
             "of its own (measured seeds disjoint from the model's and from every other campaign's). "
             "k / n (binomial SE).", "",
             "\"over the threshold\": the hidden effect's evidence (clean: any candidate's) passed the "
             "threshold first, before the DEM confirmation; compare it with the design power (clean: with "
             "the design's false-alarm rate). \"named correctly\" and \"false alarms\" count what was kept.", "",
             f"| case | why | design power | campaigns | over the threshold | named correctly | value within {tol_text()} | "
             "error after <= half | false alarms | below-limit calls | median value / truth | "
             "mean MAPE before -> after |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = []
    for label, hidden, why, power in cases:
        rs = results.get(label, [])
        if not rs:
            continue

        def cell(key):
            flags = [over_threshold(r, hidden) for r in rs] if key == "over_threshold" else [r.get(key) for r in rs]
            k, n, p, se = _rate(flags)
            return f"{k}/{n} ({se:.2f})", {"k": k, "n": n, "rate": p, "se": se}
        d = {"case": label, "hidden": hidden, "why": why, "design_power": power, "campaigns": len(rs)}
        if hidden:
            cols = {k: cell(k) for k in ("named", "within_tol", "error_halved", "wrong_name", "below_call")}
            vals = [r["value"] / r["truth"] for r in rs if r.get("named")]
            med = f"{np.median(vals):.2f}" if vals else "-"
        else:
            cols = {"false_alarm": cell("false_alarm")}
            med = "-"
        cols["over_threshold"] = cell("over_threshold")
        d.update({k: v[1] for k, v in cols.items()})
        before = float(np.mean([r["before_mape"] for r in rs]))
        after = float(np.mean([r["after_mape"] for r in rs]))
        d.update(before_mape=before, after_mape=after)
        rows.append(d)
        get = lambda k: cols[k][0] if k in cols else "-"         # noqa: E731
        pw = "-" if power is None else f"{power:.2f}"
        lines.append(f"| {label} | {why or 'no effect'} | {pw} | {len(rs)} | {get('over_threshold')} | "
                     f"{get('named')} | {get('within_tol')} | "
                     f"{get('error_halved')} | {get('false_alarm') if not hidden else get('wrong_name')} | "
                     f"{get('below_call')} | {med} | {before:.1f} -> {after:.1f} |")
    lines += ["", "Design detection limits at this K: " + ", ".join(f"{e} {v:.3g}" for e, v in limits.items())]
    lines += [f"- {n}" for n in notes]
    lines += ["", "The short table (the README's):", ""] + short_table(rows)
    return lines, rows


#: the columns of the short table the README shows, after case and campaigns: (json key, for
#: the clean case or an effect case or both)
SHORT_COLUMNS = (("over_threshold", "both"), ("named", "effect"), ("within_tol", "effect"),
                 ("error_halved", "effect"), ("false_alarm", "clean"), ("below_call", "effect"))


def short_table(rows):
    """The README's short table of a loop-check's json rows (``loopcheck.json`` "cases"):
    k / n per column, "-" where a column does not apply, and the mean MAPE before -> after.
    tests/test_readme_tables.py holds the README to the committed results with it."""
    lines = [f"| case | campaigns | over the threshold | named correctly | value within {tol_text()} | "
             "error after <= half | false alarms | below-limit calls | mean MAPE before -> after |",
             "|---|---|---|---|---|---|---|---|---|"]
    for d in rows:
        kind = "effect" if d["hidden"] else "clean"
        cells = [f"{d[k]['k']} / {d[k]['n']}" if applies in ("both", kind) and k in d else "-"
                 for k, applies in SHORT_COLUMNS]
        lines.append(f"| {d['case']} | {d['campaigns']} | " + " | ".join(cells)
                     + f" | {d['before_mape']:.1f} -> {d['after_mape']:.1f} % |")
    return lines


def main(args, log=print):
    """The CLI of the library loop-check (cutting.loopcheck --library)."""
    from slipcast.cli_util import check_outputs
    from .library import extension_identity, load_model, resolve_extension
    lib_dir = Path(args.library)
    extension = args.baseline_extension = resolve_extension(lib_dir, getattr(args, "baseline_extension", None))
    design, lib_rows, model = load_model(lib_dir, extension)
    rows = design_rows(design, model)
    if args.campaigns < 1:
        raise SpecError(f"--campaigns must be >= 1 (got {args.campaigns})")
    if args.packings < 1:
        raise SpecError(f"--packings must be an integer >= 1 (got {args.packings})")
    if args.cases in (None, [AUTO]):
        check_seeds(args.first_seed, args.campaigns, len(rows), args.packings)
        cases, notes, limits = auto_cases(model, rows, args.packings, log, null=_null(args))
        first_of = {}
    else:
        labels, first_of = split_case_seeds(args.cases, args.first_seed)
        if len(set(labels)) != len(labels):
            raise SpecError(f"--cases names a case twice ({' '.join(args.cases)})")
        for label, given in zip(labels, args.cases):
            check_seeds(first_of[label], args.campaigns, len(rows), args.packings,
                        f"--cases {given}" if "@" in given else None)
        cases, notes, limits = given_cases(model, rows, args.packings, labels, null=_null(args))
        if any(v != args.first_seed for v in first_of.values()):      # say where each case's campaigns are
            cases = [(lb, hd, f"{note}; measured seeds from {first_of[lb]}", pw) for lb, hd, note, pw in cases]
    if args.confirm_seeds > 0 and model.extension is not None:
        notes = notes + ["The resampled DEM gate's keep rates are not given: they draw the paired seeds' cuts "
                         "alone, and the model's baseline takes the extension's too."]
    elif args.confirm_seeds > 0:
        notes = notes + keep_notes(model, rows, args.packings, args.confirm_seeds, cases)
    notes = notes + estimate_notes(model, rows, args.packings, cases)
    from .scale import LINEAR
    if getattr(args, "scale", LINEAR) != LINEAR:
        notes = notes + [f"The loop's test runs on the {args.scale} scale (cutting.scale: library and records "
                         "transformed alike; errors in N); the design limits above are the linear scale's."
                         + (f" A record of K = {args.packings} packings is modelled by {args.packings}-seed groups "
                            "of the library (gls.LibraryModel.grouped; docs/preregistered.md, test 8)."
                            if args.packings > 1 else "")]
    notes = notes + estimate_scale_note(args)
    if _rule(args) != OWN_RULE:
        notes = notes + [f"Each record's measured covariance in the loop: the '{_rule(args)}' rule "
                         "(cutting.uncertainty; the test, its null and the DEM gate alike)."]
    out = Path(args.out)
    check_outputs(out)
    h = rows_hash(lib_rows)
    ext_hash = extension_identity(extension)

    def jobs():                              # campaign-major: a stopped check holds every case's first campaigns
        for c in range(args.campaigns):
            for label, hidden, _, _ in cases:
                seed = campaign_seed(first_of.get(label, args.first_seed), c, len(rows), args.packings)
                ident = identity(h, label, hidden, seed, args.packings, args.confirm_seeds, design,
                                 getattr(args, "scale", "linear"), getattr(args, "estimate_scale", None),
                                 _rule(args), ext_hash, _null(args))

                def run(label=label, hidden=hidden, c=c, seed=seed, ident=ident):
                    log(f"[loopcheck] campaign {c + 1}/{args.campaigns}, {label} (seeds from {seed})")
                    return run_campaign(lib_dir, design, rows, label, hidden, c, args, ident, out, log)
                yield label, c, ident, run
    score_campaigns(jobs(), cases, notes, args.packings, limits, out,
                    {"campaigns": args.campaigns, "library": str(lib_dir),
                     "test_scale": getattr(args, "scale", "linear"),
                     **({"estimate_scale": args.estimate_scale} if _valued_elsewhere(args) else {}),
                     **({"measured_covariance": _rule(args)} if _rule(args) != OWN_RULE else {}),
                     **({"baseline_extension": str(extension)} if extension else {}),
                     **({"null": _null(args)} if _null(args) != NULL_HALVES else {})},
                    getattr(args, "table_only", False))
    return 0


def _rule(args):
    """The loop's measured-covariance rule (cutting.uncertainty.COVARIANCE_RULES; the records' own by default)."""
    return getattr(args, "measured_covariance", OWN_RULE)


def _null(args):
    """The loop's seed-split null (cutting.gls.NULL_DESIGNS; the default's when not given)."""
    return getattr(args, "null", DEFAULT_NULL)


def _valued_elsewhere(args):
    """The scale the check's loop values its decision on, when it is not the test's (else None)."""
    from .scale import LINEAR, other_scale
    return other_scale(getattr(args, "scale", LINEAR), getattr(args, "estimate_scale", None))


def estimate_scale_note(args):
    """The loop-check table's note on a loop that values its decision on another scale ([] if not)."""
    if not _valued_elsewhere(args):
        return []
    return [f"The candidate the test decides on is valued on the {args.estimate_scale} scale "
            "(cutting.library_loop.estimate_on: fitted alone there, own rule); its DEM confirmation "
            "and the errors after are at that value (docs/preregistered.md, test 14)."]


def score_campaigns(jobs, cases, notes, packings, limits, out, meta, table_only=False):
    """Score every (label, campaign index, identity, run) of *jobs* in order: a result stored in
    ``results/<case>/c<k>.json`` with the same identity is kept, any other is run (``run()`` ->
    its score) and stored; the table (``loopcheck.md`` / ``.json``, with *meta*) is rewritten
    after each, so a stopped check holds every campaign it finished.  *table_only*: run
    nothing, tabulate the stored results that still hold (a check's state while another
    process carries it on, or after it was stopped)."""
    from slipcast.io import atomic_write_json, atomic_write_text
    results, lines = {}, []
    for label, c, ident, run in jobs:
        path = out / "results" / label.replace("=", "_") / f"c{c}.json"
        old = json.loads(path.read_text()) if path.is_file() else None
        if old and old.get("identity") == ident:
            res = old
        elif table_only:
            continue
        else:
            t0 = time.time()
            res = run()
            res["wall_s"] = time.time() - t0
            atomic_write_json(path, res)
        results.setdefault(label, []).append(res)
        lines, trows = table(cases, results, notes, packings, limits)
        atomic_write_text(out / "loopcheck.md", "\n".join(lines) + "\n")
        atomic_write_json(out / "loopcheck.json", {"cases": trows, "packings": packings, **meta,
                                                   "detection_limits": limits, "notes": notes})
    if table_only and not results:          # an empty table would read as a check with nothing in it
        import sys
        print(f"[loopcheck] --table-only: no stored result in {out} holds for these settings (the library's "
              "rows, case, seeds, K, rules, null, extension); nothing written", file=sys.stderr)
        return
    print("\n".join(lines))
