"""The residual loop on the effect library: update, test every candidate against the noise,
report what was found, what is below the detection limit, and the error before and after.

1. The campaign's measured means and their covariance (``cutting.measured``: from each
   record itself) against the library's paired model (``cutting.gls``).
2. Updating: the strength change a (ln s) that the generalised least squares fit gives
   with no effect, kept only if it lowers the training error of Fc and of Ft (each: :func:`lowers_both`)
   (otherwise s = 1 and the report says why).
3. The test (:func:`cutting.gls.test_campaign`): threshold from the null of the library's
   own seed splits, at most ALPHA false alarms per campaign over all candidates; every
   candidate's value, interval, evidence, p-value, detection limit and call.
   On ``test_scale`` "asinh" (:mod:`cutting.scale`) the test runs on the transformed library
   and records (a record of K packings against K-seed groups); the predictions and errors are
   the scale's location mapped back to N.
4. Confirmation in DEM (``confirm_seeds`` > 0): every test cut at the estimated value on
   the model seeds, beside the updated baseline on the same seeds; the errors before and
   after then come from those cuts, not from the library's interpolation.  The effect is
   kept only if its DEM cuts lower the noise-weighted squared error of the training forces
   (GATE_RULE, :func:`confirms`: every Fc and Ft weighted by its variance, the record's plus
   the confirmation mean's); otherwise it is reported as NOT_CONFIRMED, nothing is kept, and
   the errors after are those before.  (A gate was added after a clean loop-check campaign at
   K = 1 "found" a wear land whose DEM cuts raised the Fc error 60 -> 84 %: that campaign's
   score stands as scored.  Of four rules resampled from the 12-seed library -- Fc's and Ft's
   MAPE each falling, their sum falling, the squared error in N, the noise-weighted squared
   error -- the last follows from the test's own noise model; at K = 3 it keeps a true edge of
   10 / 20 / 60 um in 0.44 / 0.91 / 0.94 of campaigns against the MAPE sum's 0.31 / 0.67 / 0.86
   and passes a wrong 40 um wear land in 0.21 of clean ones against 0.32: docs/loop.md
   section 4.)
"""
from __future__ import annotations

import math

import numpy as np

from slipcast.errors import SpecError
from slipcast.units import M_PER_MIN

from . import gls
from .library import MODEL_SEED_BASE, load_model
from .scale import LINEAR, SCALES, back_to_newtons, on_scale, other_scale, record_packings, seed_location
from .uncertainty import own_covariances, pooled_covariances

#: what the report calls each source of the before/after errors
FROM_LIBRARY = "library interpolation (paired model, not re-cut)"
FROM_DEM = "DEM cuts at the estimated value on the model seeds"
#: the call of a candidate over the threshold whose DEM confirmation did not lower the
#: noise-weighted squared error of the training forces (:func:`confirms`)
NOT_CONFIRMED = "not confirmed in DEM"
#: the call of a candidate the test decided on whose value on the estimate scale is no effect
#: (its null level, 0): there is nothing to confirm or keep (test 14 met it on two clean
#: campaigns, where a confirmation at 0 re-cut the baseline and the gate's tie kept "0 um/cut")
VALUED_AT_NONE = "over the threshold, but valued at no effect on the estimate scale"
#: the DEM-confirmation gate in words (part of every loop-check result's identity)
GATE_RULE = ("its DEM cuts do not raise the squared error of the training forces Fc and Ft, each weighted "
             "by its variance (the record's plus the confirmation mean's)")


#: two MAPEs (%) this close are equal (rounding of the same forces summed in another order)
MAPE_TIE = 1e-12
#: two weighted squared errors this close, relative, are equal (the same rounding)
WSE_TIE = 1e-12


def lowers_both(after, before):
    """Whether *after* ({Fc_mape, Ft_mape}) is no worse than *before* in Fc and in Ft."""
    return (after["Fc_mape"] <= before["Fc_mape"] + MAPE_TIE
            and after["Ft_mape"] <= before["Ft_mape"] + MAPE_TIE)


def confirms(after, before):
    """The DEM-confirmation gate (GATE_RULE): whether *after* lowers the noise-weighted squared
    error (``weighted_sse``, :func:`weighted_sse`) of *before*, or keeps it.  Weighted by each
    force's variance, the sum is the Gaussian log-likelihood's comparison of the two
    predictions (covariances between forces left out: the record's are estimated from a few
    batches); scale-free, so the largest forces do not decide it alone, and noise-aware, so a
    noisy record's miss counts for less than a quiet one's."""
    return after["weighted_sse"] <= before["weighted_sse"] * (1 + WSE_TIE)


def gate_variance(var_record_N2, var_cut_N2, n_seeds):
    """[2n] variance (N^2) of (record - confirmation mean) per force: the record's own
    (*var_record_N2*, the diagonal of its covariance) plus one model cut's
    (:func:`cutting.gls.per_cut_variance`) over the *n_seeds* seeds the confirmation averages."""
    return np.asarray(var_record_N2, float) + np.asarray(var_cut_N2, float) / n_seeds


def force_rows(idx):
    """The rows of tests *idx* in a force vector [Fc_0, Ft_0, Fc_1, Ft_1, ...]."""
    return [k for i in idx for k in (2 * i, 2 * i + 1)]


def weighted_sse(pred, y, var, idx):
    """Sum over tests *idx* of (pred - y)^2 / var for Fc and Ft (dimensionless)."""
    rows = force_rows(idx)
    r = np.asarray(pred, float)[rows] - np.asarray(y, float)[rows]
    return float((r ** 2 / np.asarray(var, float)[rows]).sum())


def mape(pred, y, idx):
    """{Fc_mape, Ft_mape} (%) of the predicted forces *pred* [2n] against *y* over tests *idx*."""
    fc = [abs(pred[2 * i] - y[2 * i]) / abs(y[2 * i]) * 100 for i in idx]
    ft = [abs(pred[2 * i + 1] - y[2 * i + 1]) / abs(y[2 * i + 1]) * 100 for i in idx]
    return {"Fc_mape": float(np.mean(fc)) if fc else math.nan, "Ft_mape": float(np.mean(ft)) if ft else math.nan}


def _strength_fit(y, mu, Ci, g, idx):
    """GLS strength change a on the forces of tests *idx* only."""
    rows = force_rows(idx)
    Cs = np.linalg.inv(np.linalg.inv(Ci)[np.ix_(rows, rows)])
    gs, rs = g[rows], (y - mu)[rows]
    den = float(gs @ Cs @ gs)
    return float(gs @ Cs @ rs) / den if den > 0 else 0.0


def _identity(v):
    return v


def errors(y, mu, Ci, g, train_idx, all_idx, to_newtons=_identity, y_newtons=None):
    """Errors with a fitted on the training tests, and leave-one-out held-out errors.  *y*, *mu*,
    *Ci*, *g* are on the test's scale; the errors are of the predictions *to_newtons* maps
    into N against the measured forces *y_newtons* (default: the scale is N, *y* itself)."""
    y_n = y if y_newtons is None else y_newtons
    a = _strength_fit(y, mu, Ci, g, train_idx)
    pred = to_newtons(mu + a * g)
    held = []
    for i in all_idx:
        others = [j for j in train_idx if j != i] or [j for j in all_idx if j != i]
        ai = _strength_fit(y, mu, Ci, g, others)
        held.append(to_newtons(mu + ai * g)[2 * i:2 * i + 2])
    held = np.concatenate(held) if held else np.array([])
    return a, pred, {**mape(pred, y_n, all_idx), "held_out": mape(held, y_n, range(len(all_idx)))}


def library_windows(rows):
    """{feed_mm: the baseline cuts' mean steady window (um)} of a library's rows."""
    by_feed = {}
    for r in rows:
        if r["arm"] == "baseline" and r.get("window_um") not in (None, ""):
            by_feed.setdefault(float(r["feed_mm"]), []).append(float(r["window_um"]))
    return {f: float(np.mean(v)) for f, v in by_feed.items()}


def library_cut_mm(design):
    """The tool travel of one library cut (mm): its cutting speed x its duration (m/s x ms = mm)."""
    return design.speed_m_min * M_PER_MIN * design.duration_ms


def _test(model, tests, means, test_scale, log, covariance="own", window_um=None, packings=1, null=gls.DEFAULT_NULL):
    """(the test's result, its Fixed, the measured vector on its scale, the map of a prediction
    on that scale back to N): on *test_scale* (:mod:`cutting.scale`) the decision, estimate,
    limits, chi2/dof and the strength fit are the scale's; the forces reported (predictions,
    errors) are that scale's location mapped back to N.  *model*: the records' model (on a
    non-linear scale already grouped to the records' packings, *packings* of them a seed).
    The rule "shrunk" pools each record's covariance with the model's per-record scatter on the
    test's scale (*window_um*: the library's cut windows).  *null*: the seed-split null's design
    (:data:`cutting.gls.NULL_DESIGNS`)."""
    if test_scale == LINEAR:
        if covariance == "shrunk":
            means = gls.shrink_to_library(model, tests, means, window_um, packings)
        cal = gls.calibrate(model, tests, design=null)
        log(f"[loop] seed-split null: {len(cal.max_evidence)} splits, inflation {cal.inflation:.2f}")
        res = gls.test_campaign(model, tests, means, calibration=cal)
        return res, res.pop("fixed"), gls.measured_vector(tests, means)[0], _identity
    zmodel, ztests, zmeans = on_scale(test_scale, model, tests, means, rule=covariance, window_um=window_um,
                                      packings=packings)
    cal = gls.calibrate(zmodel, ztests, design=null)
    log(f"[loop] seed-split null on the {test_scale} scale: {len(cal.max_evidence)} splits, "
        f"inflation {cal.inflation:.2f}")
    res = gls.test_campaign(zmodel, ztests, zmeans, calibration=cal)
    return res, res.pop("fixed"), gls.measured_vector(ztests, zmeans)[0], back_to_newtons(model, tests)


def estimate_on(scale_name, model, tests, means, name, log, window_um, k, null=gls.DEFAULT_NULL):
    """The value and 95 % interval of candidate *name* fitted alone on *scale_name* (the same
    test as the loop's, own rule, a record of *k* packings against k-seed groups there), for a
    loop that decides on one scale and estimates on another: {scale, value, ci_low, ci_high,
    evidence, call, record_packings} (evidence and call are the estimate scale's, for the report)."""
    own = own_covariances(means)
    records = model.grouped(k) if k > 1 else model
    res = _test(records, tests, own, scale_name, log, "own", window_um, k, null)[0]
    c = next(c for c in res["candidates"] if c["name"] == name)
    return {"scale": scale_name, "value": c["value"], "ci_low": c["ci_low"], "ci_high": c["ci_high"],
            "evidence": c["evidence"], "call": c["call"], "record_packings": k}


def run(tests, means, library_dir, train_ids=None, confirm_seeds=0, log=print, test_scale=LINEAR,
        covariance="own", estimate_scale=None, baseline_extension=None, null=gls.DEFAULT_NULL, confirm_ledger=None):
    """The report of the library loop (module docstring); *test_scale*: the scale the test
    runs on (cutting.scale.SCALES).  On the linear scale *means* carry the rule "pooled"
    already (the pipeline pooled them); on another, *means* hold each record's own covariance
    and *covariance* "pooled" pools it on that scale (the errors reported in N and the DEM
    gate's variances are pooled in N, as on the linear scale).  "shrunk" is applied here, on
    the test's scale, and in N for the gate and the report.  *estimate_scale* (another of
    SCALES, or None): the test decides on *test_scale*, and the candidate it decides on is
    then valued on *estimate_scale* (:func:`estimate_on`; value and interval reported, the
    errors after and the DEM confirmation at that value; docs/preregistered.md, test 14).
    *baseline_extension*: a library folder of the baseline arm alone on other seeds, whose cuts
    join the baseline's level and scatter (:func:`cutting.library.load_model`; test 17), already
    resolved (None or ``""``: none here; :func:`cutting.pipeline.plan` resolves the one a library
    names, :func:`cutting.library.resolve_extension`).  *null*: the
    seed-split null's design (:data:`cutting.gls.NULL_DESIGNS`; NULL_RANDOM_HALVES: test 18).
    *confirm_ledger*: the cut ledger of the DEM confirmation (:func:`confirm`; None: none)."""
    if null not in gls.NULL_DESIGNS:
        raise SpecError(f"--null '{null}': expected one of {', '.join(gls.NULL_DESIGNS)}")
    if test_scale not in SCALES:
        raise SpecError(f"test scale '{test_scale}': expected one of {', '.join(SCALES)}")
    if estimate_scale is not None and estimate_scale not in SCALES:
        raise SpecError(f"--estimate-scale '{estimate_scale}': expected one of {', '.join(SCALES)}")
    design, rows, model = load_model(library_dir, baseline_extension)
    for t in tests:
        model.feed_weights(t)                         # a test the library cannot predict: one line
    log(f"[loop] library {library_dir}: {len(model.seeds)} paired seeds, feeds {list(model.feeds)}, "
        f"candidates {', '.join(model.candidates)}"
        + (f"; the baseline on {len(model.baseline_seeds)} seeds with {baseline_extension}" if baseline_extension else ""))
    windows = library_windows(rows)

    def packings_on(sc):                              # a record of K packings on a non-linear scale
        return 1 if sc == LINEAR else record_packings(tests, means, windows, cut_mm=library_cut_mm(design))
    k_rec = packings_on(test_scale)
    k_est = packings_on(estimate_scale) if other_scale(test_scale, estimate_scale) else None   # refused before the test
    records = model.grouped(k_rec) if k_rec > 1 else model  # a record of K packings: K-seed groups
    if k_rec > 1:
        log(f"[loop] records of {k_rec} library-length cuts: the model's {len(records.seeds)} groups of {k_rec} seeds")
    res, fx, y_t, to_n = _test(records, tests, means, test_scale, log, covariance, windows, k_rec, null)
    y, C_meas_N = gls.measured_vector(tests, means)
    if test_scale != LINEAR and covariance == "pooled":     # the gate and the report in N: pooled in N,
        C_meas_N = gls.measured_vector(tests, pooled_covariances(tests, means))[1]   # as on the linear scale
    if covariance == "shrunk":                              # in N, with the single-cut library
        C_meas_N = gls.measured_vector(tests, gls.shrink_to_library(model, tests, means, windows))[1]
    idx = list(range(len(tests)))
    train = [i for i, t in enumerate(tests) if train_ids is None or t["test_id"] in train_ids]
    Ci0 = fx.inv0[0]
    a0, pred0, before = errors(y_t, fx.mu0, Ci0, fx.g, train, idx, to_n, y)
    raw = mape(to_n(fx.mu0), y, train)
    kept = lowers_both(before, raw)
    if not kept:
        before = {**mape(to_n(fx.mu0), y, idx), "held_out": mape(to_n(fx.mu0), y, idx)}
        a0 = 0.0
    strength_note = (f"strength scale {math.exp(a0):.3f} kept: it lowers the training error of Fc and Ft" if kept
                     else "strength update rejected (it did not lower the training error of Fc and of Ft, each): s = 1")
    found = res["effect_found"]
    estimate = None
    if found and k_est is not None:                           # decided here, valued on the other scale
        estimate = estimate_on(estimate_scale, model, tests, means, found["name"], log, windows, k_est, null)
        estimate["value_on_test_scale"] = found["value"]
        log(f"[loop] {found['name']} decided on the {test_scale} scale at {found['value']:.3g}; valued on the "
            f"{estimate_scale} scale: {estimate['value']:.3g} [{estimate['ci_low']:.3g}, {estimate['ci_high']:.3g}]")
        found = dict(found, value=estimate["value"], ci_low=estimate["ci_low"], ci_high=estimate["ci_high"])
    unvalued = None
    if estimate and estimate["value"] == 0.0:                   # the estimate scale reads no effect
        unvalued = (f"{found['name']} over the threshold on the {test_scale} scale (evidence {found['evidence']:.3g}) "
                    f"but valued at 0 (no effect) on the {estimate_scale} scale; nothing kept")
        for c in res["candidates"]:
            if c["name"] == found["name"]:
                c["call"] = VALUED_AT_NONE
        log(f"[loop] {unvalued}")
        found = None
    after, a1 = before, a0
    if found:
        xs, mus, _, invs = fx.grids[found["name"]]
        k = int(np.argmin(np.abs(xs - found["value"])))
        a1, _, after = errors(y_t, mus[k], invs[k][0], fx.g, train, idx, to_n, y)
    source = FROM_LIBRARY
    dem_cuts, runs, library_errors = 0, {}, None
    pred1 = to_n(a1 * fx.g + (mus[k] if found else fx.mu0))
    se_t = np.sqrt(np.clip(np.diag(fx.C0 - fx.C_meas), 0.0, None))   # the model mean's, on the test's scale
    before_pred = to_n(fx.mu0 + a0 * fx.g)
    se_meas = np.sqrt(np.diag(C_meas_N))
    se_model = np.abs(to_n(fx.mu0 + se_t) - to_n(fx.mu0 - se_t)) / 2     # in N (linear: se_t itself)
    per_test = []
    for i, t in enumerate(tests):
        r = {"test_id": t["test_id"], "feed_mm": t["feed_mm"]}
        for j, f in enumerate(("Fc", "Ft")):
            k2 = 2 * i + j
            r.update({f"{f}_N_measured": float(y[k2]), f"{f}_se_N_measured": float(se_meas[k2]),
                      f"{f}_N_before": float(before_pred[k2]), f"{f}_se_N_model": float(se_model[k2]),
                      f"{f}_N_after": float(pred1[k2])})
        per_test.append(r)
    if found and confirm_seeds > 0:
        library_errors = {"baseline": before, "after": after}
        var = gate_variance(np.diag(C_meas_N), gls.per_cut_variance(model, tests), confirm_seeds)
        before, after, dem_cuts, runs = confirm(tests, means, found, a0, a1, design, confirm_seeds, train, log,
                                                rows=rows, var=var, ledger=confirm_ledger,
                                                location=_seed_mean if test_scale == LINEAR
                                                else seed_location(records, tests))
        source = FROM_DEM
    cands = res["candidates"]
    rejected, gate = None, None
    if found and confirm_seeds > 0:
        gate = {"rule": GATE_RULE, "weighted_sse_before": before["train"]["weighted_sse"],
                "weighted_sse_after": after["train"]["weighted_sse"],
                "kept": confirms(after["train"], before["train"]), "variance_N2": [float(v) for v in var]}
    if gate and not gate["kept"]:
        rejected = (f"{found['name']} {found['value']:.3g} over the threshold (evidence {found['evidence']:.3g}) "
                    f"but {NOT_CONFIRMED}: its cuts raised the noise-weighted squared error of the training forces "
                    f"({before['train']['weighted_sse']:.3g} -> {after['train']['weighted_sse']:.3g}; Fc {before['train']['Fc_mape']:.1f} "
                    f"-> {after['train']['Fc_mape']:.1f} %, Ft {before['train']['Ft_mape']:.1f} -> "
                    f"{after['train']['Ft_mape']:.1f} %); nothing kept")
        for c in cands:
            if c["name"] == found["name"]:
                c["call"] = NOT_CONFIRMED
        log(f"[loop] {rejected}")
        dem_after, after, a1, found = after, before, a0, None
        for r in per_test:
            for f in ("Fc", "Ft"):
                r[f"{f}_N_after"] = r[f"{f}_N_before"]
    lead = cands[0] if cands else None
    if rejected or unvalued:
        verdict = f"no missing effect kept ({rejected or unvalued})"
    elif found:
        verdict = f"missing effect found: {found['name']}"
    elif any(c["call"] == "below the detection limit" for c in cands) and res["chi2_flag"] == "":
        verdict = "no significant missing effect (" + ", ".join(
            f"{c['name']} below its detection limit {c['detection_limit']:.3g}" for c in cands
            if c["call"] == "below the detection limit") + ")"
    elif res["chi2_flag"]:
        verdict = f"residual: {res['chi2_flag']}" + (f"; leading candidate {lead['name']}" if lead else "")
    else:
        verdict = "no significant missing effect"
    from .effects import all_effects
    units = {e.name: (e.parameter, e.unit) for e in all_effects()}
    effects_found = [{"name": found["name"], "parameter": units.get(found["name"], ("", ""))[0],
                      "value": found["value"], "unit": units.get(found["name"], ("", ""))[1],
                      "ci_low": found["ci_low"], "ci_high": found["ci_high"], "evidence": found["evidence"],
                      "p_value": found["p_value"]}] if found else []
    return {"baseline": before, "after": after, "errors_from": source, "effects_found": effects_found,
            "verdict": verdict, "strength_scale": math.exp(a1), "strength_update": strength_note,
            "detection_limit": {c["name"]: c["detection_limit"] for c in cands},
            "candidates": cands, "chi2_per_dof": res["chi2_per_dof"], "chi2_flag": res["chi2_flag"],
            "threshold": res["threshold"], "alpha": res["alpha"], "false_alarm_rate": res["false_alarm_rate"],
            "null": {**res["null"], "design": null}, "test_scale": test_scale, "record_packings": k_rec, "dem_cuts": dem_cuts,
            "estimate_scale": estimate_scale or test_scale, "estimate": estimate,
            "per_test": per_test,
            "library_errors": library_errors, "confirmation_runs": runs, "gate": gate,
            "not_confirmed": ({"errors_after": dem_after, "verdict": rejected} if rejected else None),
            "library": {"dir": str(library_dir), "seeds": list(model.seeds), "design": design.to_json(),
                        **({"baseline_extension": {"dir": str(baseline_extension),
                                                   "seeds": list(model.extension.seeds)}}
                           if baseline_extension else {})}}


def _seed_mean(i, V):
    return np.mean(np.asarray(V, dtype=float), axis=0)


def confirm(tests, means, found, a0, a1, design, n_seeds, train, log, *, var, rows=(), location=_seed_mean,
            ledger=None):
    """Errors before (updated baseline) and after (effect at its estimate) from DEM cuts of
    every test on the first *n_seeds* model seeds (paired; the training errors with the
    gate's ``weighted_sse`` under the forces' variances *var* [2n]), the number of new cuts and the
    run directories cut ({arm: [dir]}).  A cut whose spec hash is a
    library row's (the baseline at s = 1, an effect at a library level) is that row: the
    library holds its result, so it is not cut again; tests at the same conditions share a cut.
    *location*(i, V [seeds, 2] N/mm) -> [2]: how test i's cuts over the seeds make one prediction
    (the mean; on the asinh scale its location, :func:`cutting.scale.seed_location`).
    *ledger*: a cut ledger file (:mod:`cutting.ledger`): a cut it holds is taken from it, and
    each new cut's means go into it as that cut finishes, so a confirmation stopped part-way
    keeps its finished cuts where the run cache does not outlive the machine."""
    from slipcast import launcher
    from . import ledger as cut_ledger
    from slipcast.results import read_summary
    from .campaign import effect_spec
    from .cut import FC_MEAN, FT_MEAN
    from .library import bond_of
    from .loop import contexts
    bond0 = bond_of(design)             # the library's own model: the parameters it was cut with
    seeds = [MODEL_SEED_BASE + k for k in range(n_seeds)]
    ctx = contexts(tests, means)

    def specs(effects, a):
        return [effect_spec(t, design.preset, bond0, effects, math.exp(a), ctx[t["test_id"]], s, "confirmation",
                            duration_ms=design.duration_ms, timestep_safety=design.timestep_safety)
                for t in tests for s in seeds]
    arms = {"before": specs({}, a0), "after": specs({found["name"]: found["value"]}, a1)}
    y, _ = gls.measured_vector(tests, means)
    held = {r["spec_hash"]: (r["Fc_N_per_mm"], r["Ft_N_per_mm"]) for r in rows}
    kept = cut_ledger.load(ledger) if ledger else {}
    out, n, runs = {}, 0, {}
    for arm, sps in arms.items():
        others = list({sp.hash: sp for sp in sps if sp.hash not in held}.values())
        todo = [sp for sp in others if sp.hash not in kept]
        for sp in others:
            if sp.hash in kept:
                held[sp.hash] = (kept[sp.hash]["Fc_N_per_mm"], kept[sp.hash]["Ft_N_per_mm"])
        fresh = sum(not launcher.is_complete(launcher.run_dir_for(sp), sp) for sp in todo)
        log(f"[loop] confirmation in DEM, {arm}: {len(sps)} test x seed cuts ({sum(sp.hash in held for sp in sps)} "
            f"held by the library{' or the ledger' if ledger else ''}; {len(todo)} distinct others, {fresh} of them new)")
        made_for = {}                                  # spec hash -> (the test ids sharing the cut, its seed)
        for k, sp in enumerate(sps):
            made_for.setdefault(sp.hash, ([], seeds[k % n_seeds]))[0].append(tests[k // n_seeds]["test_id"])
        dirs = {}
        with launcher.completed(todo, quiet=True) as finished:     # each stored the moment it is there
            for j, d in finished:
                sp = todo[j]
                v = read_summary(d)
                held[sp.hash] = (v[FC_MEAN], v[FT_MEAN])
                dirs[j] = str(d)
                if ledger:
                    kept[sp.hash] = cut_ledger.row_of(sp, v, arm, *made_for[sp.hash])
                    cut_ledger.write(ledger, kept)
        runs[arm] = [dirs[j] for j in sorted(dirs)]                 # in the specs' order, not the finishing one
        n += fresh
        pred = []
        for i, t in enumerate(tests):
            fc, ft = location(i, [held[sp.hash] for sp in sps[i * n_seeds:(i + 1) * n_seeds]])
            pred += [float(fc) * t["width_mm"], float(ft) * t["width_mm"]]
        out[arm] = {**mape(np.array(pred), y, range(len(tests))), "held_out": None,
                    "train": {**mape(np.array(pred), y, train),
                              "weighted_sse": weighted_sse(pred, y, var, train)}}
    return out["before"], out["after"], n, runs


def null_source(rep):
    """Where the report's threshold came from, in words."""
    n = rep["null"].get("splits", 0)
    if n:
        return (f"measured false-alarm rate {rep['false_alarm_rate']:.3f} over {n} splits of the library's own "
                "seeds into model and pseudo-measured halves")
    return (f"from the Gaussian null of the library's covariance, false-alarm rate {rep['false_alarm_rate']:.3f} "
            f"by construction: {len(rep['library']['seeds'])} model seeds are too few to split into halves of "
            "2 or more")


def error_row(label, e):
    """One Markdown row of an error table: | label | Fc MAPE | Ft MAPE | held-out Fc | Ft |."""
    h = e.get("held_out") or {}             # none for DEM confirmation cuts: one strength for all tests
    held = " | ".join(f"{h[k]:.1f}" if k in h else "-" for k in ("Fc_mape", "Ft_mape"))
    return f"| {label} | {e['Fc_mape']:.1f} | {e['Ft_mape']:.1f} | {held} |"


#: the residual figure of write_report
RESIDUAL_FIGURE = "residual_vs_feed.png"


def _residual_figure(rep, path, plt, save):
    """Measured - model of every test against its feed, Fc and Ft, before (updated baseline)
    and after (with the found effect); bars: measured and model standard errors combined."""
    rows = rep["per_test"]
    h = np.array([r["feed_mm"] for r in rows])
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.4), sharex=True)
    for ax, f in zip(axes, ("Fc", "Ft")):
        m = np.array([r[f"{f}_N_measured"] for r in rows])
        se = np.hypot([r[f"{f}_se_N_measured"] for r in rows], [r[f"{f}_se_N_model"] for r in rows])
        dx = 0.0006 * (1 if len(set(h)) < len(h) else 0)          # repeats at one feed side by side
        ax.errorbar(h - dx, m - np.array([r[f"{f}_N_before"] for r in rows]), yerr=se, fmt="o", color="k",
                    capsize=3, label="before")
        if rep["effects_found"]:
            ax.errorbar(h + dx, m - np.array([r[f"{f}_N_after"] for r in rows]), yerr=se, fmt="s", color="C1",
                        capsize=3, label=f"after ({rep['effects_found'][0]['name']})")
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xlabel("uncut chip thickness h (mm)")
        ax.set_ylabel(f"{f} measured - model (N)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, path, dpi=110)
    plt.close(fig)


def write_report(rep, out, tests):
    """loop_report.json, loop_report.md and the residual figure (atomic)."""
    from pathlib import Path
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from slipcast.io import atomic_save_figure, atomic_write_json, atomic_write_text
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "loop_report.json", rep)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    names = [c["name"] for c in rep["candidates"]]
    ax.bar(names, [c["evidence"] for c in rep["candidates"]], color="0.6", label="evidence")
    ax.axhline(rep["threshold"], color="r", lw=1, label=f"threshold (alpha {rep['alpha']:g} per campaign)")
    ax.set_ylabel("evidence (deviance drop)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_save_figure(fig, out / "evidence.png", dpi=110)
    plt.close(fig)
    if rep.get("per_test"):
        _residual_figure(rep, out / RESIDUAL_FIGURE, plt, atomic_save_figure)

    row = error_row
    lines = ["# Loop report (effect library)", "", f"**Verdict:** {rep['verdict']}", "",
             f"{rep['strength_update']}.", "",
             *([f"Decided on the {rep['test_scale']} scale, valued on the {rep['estimate']['scale']} scale: "
                f"{rep['estimate']['value']:.3g} [{rep['estimate']['ci_low']:.3g}, {rep['estimate']['ci_high']:.3g}] "
                f"(on the {rep['test_scale']} scale {rep['estimate']['value_on_test_scale']:.3g}); the errors after and "
                "the DEM confirmation at that value.", ""] if rep.get("estimate") else []),
             f"Errors from: {rep['errors_from']}.", "",
             *([f"DEM confirmation gate ({rep['gate']['rule']}): {rep['gate']['weighted_sse_before']:.3g} before, "
                f"{rep['gate']['weighted_sse_after']:.3g} with the effect: "
                + ("kept." if rep["gate"]["kept"] else "not kept."), ""] if rep.get("gate") else []),
             "| | Fc MAPE % | Ft MAPE % | Fc held-out % | Ft held-out % |", "|---|---|---|---|---|",
             row("before", rep["baseline"]), row("after", rep["after"]),
             *([row("before (library interpolation)", rep["library_errors"]["baseline"]),
                row("after (library interpolation)", rep["library_errors"]["after"])]
               if rep.get("library_errors") else []), "",
             f"Threshold {rep['threshold']:.2f} ({null_source(rep)}); chi2/dof {rep['chi2_per_dof']:.2f}"
             + (f" -- {rep['chi2_flag']}" if rep["chi2_flag"] else "")
             + (f"; the test on the {rep['test_scale']} scale (cutting.scale: evidence, limits and chi2/dof "
                "there, errors in N)" if rep.get("test_scale", LINEAR) != LINEAR else ""), "",
             "| candidate | value | 95 % interval | evidence | p | detection limit | call |",
             "|---|---|---|---|---|---|---|"]
    for c in rep["candidates"]:
        lines.append(f"| {c['name']} | {c['value']:.3g} | {c['ci_low']:.3g} to {c['ci_high']:.3g} | "
                     f"{c['evidence']:.2f} | {c['p_value']:.3f} | {c['detection_limit']:.3g} | {c['call']} |")
    if rep.get("per_test"):
        lines += ["", "Per test (N; se: standard error of the measured mean from its record, and of the model's "
                  "mean from the library's seeds):", "",
                  "| test | h mm | Fc meas | +- | Fc before | Fc after | +- model | Ft meas | +- | Ft before | "
                  "Ft after | +- model |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rep["per_test"]:
            lines.append(f"| {r['test_id']} | {r['feed_mm']:g} | " + " | ".join(
                f"{r[f + '_N_measured']:.2f} | {r[f + '_se_N_measured']:.2f} | {r[f + '_N_before']:.2f} | "
                f"{r[f + '_N_after']:.2f} | {r[f + '_se_N_model']:.2f}" for f in ("Fc", "Ft")) + " |")
        lines += ["", f"![residuals]({RESIDUAL_FIGURE})"]
    lines += ["", "![evidence](evidence.png)", ""]
    atomic_write_text(out / "loop_report.md", "\n".join(lines) + "\n")
