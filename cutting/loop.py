"""Closing the loop: residual -> candidate missing effect -> effect added -> error before/after.

The loop works on per-test mean forces through a ``simulate(tests, effects,
strength_scale) -> {test_id: {"Fc_N", "Ft_N"}}`` callable: :func:`dem_simulator`
runs the DEM cuts (geometric effects re-simulated through their
``cut_change``); tests use analytic stand-ins.

1. Model updating: one strength scale s (bond tensile strength and cohesion
   together, as the reference study updated them) fitted on the training
   tests by a log-space secant; held-out errors by leave-one-condition-out
   (each test predicted with s fitted on the others, using the per-test
   power law F ~ s^beta measured from the two updating simulations).
2. Ranking: the residual r = measured - simulated (Fc and Ft of every test,
   weighted by 1/sigma^2, sigma = max(NOISE_FLOOR x |measured|, measured
   std, and the model's packing scatter)) is fitted by each effect's signature
   f together with a change of the strength scale (dF/d ln s = beta F_sim),
   because updating has already put part of any missing effect into the
   strength; evidence = AIC(strength change alone) - AIC(strength change +
   effect), AIC = n ln(RSS/n) + 2k.  An amplitude of unphysical sign counts
   as no evidence.
3. The best candidate with evidence > ``EVIDENCE_MIN`` is added: its physical
   parameter is found by re-simulation (secant on the signature amplitude,
   assumed proportional to the parameter), the strength scale is re-fitted,
   and the ranking repeats (at most ``MAX_EFFECTS``).
4. Verdict: effects found; or "no significant missing effect" when the
   weighted residual is consistent with noise (chi2/dof < ``CHI2_STRUCTURE``);
   or "residual has structure no candidate explains" otherwise.
History-only effects (dynamometer ringing, amplifier drift) have no mean
signature; :func:`history_checks` reports them from the measured histories.
"""
from __future__ import annotations

import math

import numpy as np
from slipcast.results import HISTORY_FILE, read_summary

from .effects import all_effects

NOISE_FLOOR = 0.03
EVIDENCE_MIN = 10.0
MAX_EFFECTS = 2
CHI2_STRUCTURE = 3.0
#: smallest credible exponent of F ~ s^beta (forces must grow with strength);
#: a smaller secant estimate is noise, and 1 (F proportional to s) is used
MIN_BETA = 0.05
#: mean |log(Fc_meas / Fc_sim)| below which the strength scale is left as it is
#: (1 %, a third of NOISE_FLOOR: a smaller update is below what the data resolve)
STRENGTH_TOL = 0.01
#: packing seeds whose reference cuts measure the model's own scatter (CLI and demo
#: default): two is the fewest that give a standard deviation
SCATTER_SEEDS = 2
#: fraction of the fluctuation power in one spectral peak that flags ringing
RINGING_POWER_FRACTION = 0.3


def _vec(tests, forces):
    return np.array([[forces[t["test_id"]]["Fc_N"], forces[t["test_id"]]["Ft_N"]] for t in tests]).ravel()


def _sigma(tests, measured, scatter=None):
    """Per-force standard error of the residual: the measurement's (NOISE_FLOOR x |F| or the
    std of its mean) and, when *scatter* is given, the model's own packing scatter
    ({"Fc": relative std, "Ft": ...} of a simulated mean force over packing seeds) in quadrature."""
    out = []
    for t in tests:
        m = measured[t["test_id"]]
        for k in ("Fc", "Ft"):
            meas = max(NOISE_FLOOR * abs(m[f"{k}_N"]), m.get(f"{k}_std_N_of_mean", 0.0), 1e-9)
            model = (scatter or {}).get(k, 0.0) * abs(m[f"{k}_N"])
            out.append(math.hypot(meas, model))
    return np.array(out)


def estimate_scatter(tests, sims):
    """The model's packing scatter from the same cuts simulated on several packing seeds.

    *sims*: [{test_id: {"Fc_N", "Ft_N"}}, ...], one per seed (>= 2).  Returns
    {"Fc": r, "Ft": r}: the relative sample standard deviation of a simulated
    mean force, pooled over the tests (root mean square), so that a few tests
    give one usable figure per force component."""
    if len(sims) < 2:
        raise ValueError("the model's scatter needs cuts on at least two packing seeds")
    out = {}
    for k in ("Fc", "Ft"):
        rel = []
        for t in tests:
            v = np.array([sim[t["test_id"]][f"{k}_N"] for sim in sims], dtype=float)
            if np.mean(v) > 0:
                rel.append(float(np.std(v, ddof=1) / np.mean(v)))
        out[k] = float(math.sqrt(np.mean(np.square(rel)))) if rel else 0.0
    return out


def errors(tests, measured, sim):
    rows = []
    for t in tests:
        m, s = measured[t["test_id"]], sim[t["test_id"]]
        rows.append({"test_id": t["test_id"], **{f"{k}_error_pct": 100 * (s[f"{k}_N"] - m[f"{k}_N"]) / m[f"{k}_N"]
                                                 for k in ("Fc", "Ft")}})
    mape = {f"{k}_mape": float(np.mean([abs(r[f"{k}_error_pct"]) for r in rows])) for k in ("Fc", "Ft")}
    return rows, mape


def strength_direction(tests, sim, betas=None):
    """dF/d(ln s) of every force (Fc, Ft per test): beta x the simulated force (F ~ s^beta)."""
    b = np.repeat([float((betas or {}).get(t["test_id"], 1.0)) for t in tests], 2)
    return b * _vec(tests, sim)


def _joint_fit(X, y, w):
    """Weighted least squares y ~ X c: (c, weighted RSS, covariance factor (X^T W X)^-1)."""
    sw = np.sqrt(w)
    A = X * sw[:, None]
    c, *_ = np.linalg.lstsq(A, y * sw, rcond=None)
    rss = float(np.sum(w * (y - X @ c) ** 2))
    return c, rss, np.linalg.pinv(A.T @ A)


def rank(tests, measured, sim, ctx=None, scatter=None, betas=None, strength_nuisance=True):
    """Candidates ranked by evidence on the residual of *sim* (module docstring, step 2).

    With *strength_nuisance* every candidate is fitted together with a change of
    the strength scale (the direction :func:`strength_direction`), and the
    reference is the strength change alone: updating on the forces has already
    absorbed part of a missing effect into the strength, and a signature is
    only evidence for what the strength cannot explain (the trap of
    Brynjarsdottir & O'Hagan 2014).  Returns (ranking, chi2/dof of the residual)."""
    r = _vec(tests, measured) - _vec(tests, sim)
    w = 1.0 / _sigma(tests, measured, scatter) ** 2
    n = len(r)
    chi2 = float(np.sum(w * r * r)) / n
    g = strength_direction(tests, sim, betas) if strength_nuisance else None
    nuis = [] if g is None or not np.any(g) else [g]
    rss0 = _joint_fit(np.column_stack(nuis), r, w)[1] if nuis else float(np.sum(w * r * r))
    out = []
    for eff in all_effects():
        f = np.asarray(eff.features(tests, sim, ctx or {}), dtype=float).ravel()
        if float(np.sum(w * f * f)) <= 0:
            continue
        c, rss1, cov = _joint_fit(np.column_stack([f] + nuis), r, w)
        theta = float(c[0])
        if eff.sign and theta * eff.sign < 0:
            theta, rss1 = 0.0, rss0
        k = 1 + len(nuis)
        evidence = (n * math.log(max(rss0, 1e-300) / n) - (n * math.log(max(rss1, 1e-300) / n) + 2.0)) if theta else 0.0
        se = math.sqrt(max(rss1, 0.0) / max(n - k, 1) * float(cov[0, 0]))
        out.append({"name": eff.name, "effect": eff, "amplitude": theta, "amplitude_se": se, "evidence": evidence,
                    "features": f, "nuisance": nuis})
    out.sort(key=lambda d: -d["evidence"])
    return out, chi2


def fit_strength(tests, measured, simulate, effects, s0=1.0, betas0=None):
    """Strength scale s on *tests*: log-space secant on mean log(Fc_meas/Fc_sim).

    Without *betas0*: up to three simulations (s0, a first guess F ~ s, the
    secant step), and the per-test exponents beta of F ~ s^beta are measured
    from the last two.  With *betas0* (exponents from an earlier fit): s0 and
    one Newton step with the known mean exponent; the exponents are kept.
    Of the scales simulated, the one with the smallest misfit is returned (a
    noisy model can make a secant step worse than where it started).
    """
    def misfit(sim):
        return float(np.mean([math.log(measured[t["test_id"]]["Fc_N"] / sim[t["test_id"]]["Fc_N"]) for t in tests]))
    tried = []

    def trial(scale):
        sim = simulate(tests, effects, scale)
        tried.append((abs(misfit(sim)), scale, sim))
        return sim

    def best(betas):
        _, scale, sim = min(tried, key=lambda x: x[0])
        return scale, sim, betas
    s1 = s0
    e1 = misfit(trial(s1))
    if abs(e1) < STRENGTH_TOL:                   # already fitted: no run needed
        return best(dict(betas0) if betas0 else {t["test_id"]: 1.0 for t in tests})
    if betas0:
        beta = float(np.mean([betas0[t["test_id"]] for t in tests if t["test_id"] in betas0]))
        trial(s1 * math.exp(e1 / beta))
        return best(dict(betas0))
    s2 = s1 * math.exp(e1)                       # first guess: F proportional to s
    sim2 = trial(s2)
    e2 = misfit(sim2)
    beta = (e1 - e2) / math.log(s2 / s1) if abs(math.log(s2 / s1)) > 1e-9 else 1.0
    beta = beta if beta > MIN_BETA else 1.0
    if abs(e2) < STRENGTH_TOL:                   # the first guess is already fitted
        return best({t["test_id"]: beta for t in tests})
    s3 = s2 * math.exp(e2 / beta)
    sim3 = trial(s3)
    # per-test exponents for leave-one-out predictions
    betas = {}
    for t in tests:
        a, b = sim2[t["test_id"]]["Fc_N"], sim3[t["test_id"]]["Fc_N"]
        ok = abs(math.log(s3 / s2)) > 1e-9 and a > 0 and b > 0
        bt = math.log(b / a) / math.log(s3 / s2) if ok else beta
        betas[t["test_id"]] = bt if bt > MIN_BETA else beta
    return best(betas)


def loo_errors(tests, measured, sim, s, betas):
    """Leave-one-condition-out: each test predicted with s fitted on the others (power law F ~ s^beta).

    The others' log misfits m_o = beta_o ln(s'/s) give ln(s'/s) by least squares,
    sum(beta_o m_o) / sum(beta_o^2): a test that hardly responds to the strength (beta
    near MIN_BETA) then carries little weight, instead of its misfit / beta blowing up
    the scale (a plain mean of m_o / beta_o does, for tests that barely respond)."""
    rows = []
    # tests outside the training set (cutting loop --train) have no measured exponent of
    # their own: they take the training tests' mean
    mean_beta = float(np.mean(list(betas.values()))) if betas else 1.0
    betas = {t["test_id"]: betas.get(t["test_id"], mean_beta) for t in tests}
    for t in tests:
        others = [o for o in tests if o["test_id"] != t["test_id"]]
        if not others:
            continue
        b = np.array([betas[o["test_id"]] for o in others], dtype=float)
        m = np.array([math.log(measured[o["test_id"]]["Fc_N"] / sim[o["test_id"]]["Fc_N"]) for o in others])
        lg = float(np.sum(b * m) / np.sum(b * b))
        scale = math.exp(lg * betas[t["test_id"]])
        pred = {k: sim[t["test_id"]][k] * scale for k in ("Fc_N", "Ft_N")}
        m = measured[t["test_id"]]
        rows.append({"test_id": t["test_id"], "Fc_error_pct": 100 * (pred["Fc_N"] - m["Fc_N"]) / m["Fc_N"],
                     "Ft_error_pct": 100 * (pred["Ft_N"] - m["Ft_N"]) / m["Ft_N"]})
    return rows, {f"{k}_mape": float(np.mean([abs(r[f"{k}_error_pct"]) for r in rows])) if rows else float("nan")
                  for k in ("Fc", "Ft")}


def fit_effect_parameter(cand, tests, measured, simulate, effects, s, scatter=None):
    """Physical value of the candidate by re-simulation.

    The signature amplitude is taken proportional to the parameter's change:
    one trial simulation at current + step gives the proportionality, from
    which the value that cancels the amplitude follows.  Returns (value,
    ci_low, ci_high), or None when the model does not respond to the effect.
    """
    eff = cand["effect"]
    lo, hi = eff.bounds
    cur = effects.get(eff.name, 0.0 if lo <= 0 <= hi else lo)
    base = simulate(tests, effects, s)
    f = cand["features"]
    w = 1.0 / _sigma(tests, measured, scatter) ** 2
    X = np.column_stack([f] + list(cand.get("nuisance", [])))
    step = 0.25 * (hi - lo) * (1 if cand["amplitude"] >= 0 or eff.sign == 0 else -1)
    if eff.sign == 0 and cand["amplitude"] < 0:
        step = -step
    trial = min(max(cur + step, lo), hi)
    if trial == cur:
        return None
    sim_t = simulate(tests, {**effects, eff.name: trial}, s)
    # the response measured as the amplitude is: on the signature, beside the strength change
    resp = float(_joint_fit(X, _vec(tests, sim_t) - _vec(tests, base), w)[0][0]) / (trial - cur)
    if not resp or resp * cand["amplitude"] * (trial - cur) == 0:
        return None
    value = min(max(cur + cand["amplitude"] / resp, lo), hi)
    half = 1.96 * cand["amplitude_se"] / abs(resp)
    return value, value - half, value + half


#: refinement passes (parameter re-estimated after the strength scale is re-fitted)
REFINE_PASSES = 3


def contexts(tests, measured):
    """{test_id: effects.Context}: what the effects' re-simulation needs from the campaign,
    the measured thrust (compliance: the tool deflects under the real force) and the
    campaign's median speed (rate dependence)."""
    from .effects import Context
    v_ref = float(np.median([t["speed_m_min"] for t in tests]))
    return {t["test_id"]: Context(measured_Ft_N=float(measured[t["test_id"]]["Ft_N"]), reference_speed_m_min=v_ref)
            for t in tests}


def run_loop(tests, measured, simulate, train_ids=None, log=print, max_effects=MAX_EFFECTS,
             refine_passes=REFINE_PASSES, scatter=None, strength_nuisance=True):
    """The loop (module docstring).  *scatter* ({"Fc", "Ft"} relative, from
    :func:`estimate_scatter`): the model's own packing scatter, added to the
    residual's standard error, so that a model noisier than the data cannot
    be read as a missing effect.  *strength_nuisance* (default on): candidates are
    ranked beside a strength change (:func:`rank`); off, on the residual alone
    (kept to show what the nuisance buys).  Its length is the
    loop of the module docstring, step for step (update, rank, fit, refine, re-update)."""
    train = [t for t in tests if (train_ids is None or t["test_id"] in train_ids)]
    effects, found = {}, []
    s, sim_train, betas = fit_strength(train, measured, simulate, effects)
    sim = simulate(tests, effects, s)
    base_rows, base_mape = errors(tests, measured, sim)
    base_loo_rows, base_loo = loo_errors(tests, measured, sim, s, betas)
    log(f"[loop] updated strength scale {s:.3f}: Fc MAPE {base_mape['Fc_mape']:.1f} %, Ft MAPE {base_mape['Ft_mape']:.1f} %")
    unrepresentable = []
    for _ in range(max_effects):
        ranking, chi2 = rank(tests, measured, sim, scatter=scatter, betas=betas, strength_nuisance=strength_nuisance)
        ranking = [r for r in ranking if r["name"] not in effects and r["name"] not in unrepresentable]
        best = next((r for r in ranking if r["evidence"] > EVIDENCE_MIN), None)
        if best is None:
            break
        res = fit_effect_parameter(best, tests, measured, simulate, effects, s, scatter)
        if res is None:        # the DEM model does not respond to it: say so, try the next
            unrepresentable.append(best["name"])
            log(f"[loop] {best['name']} has evidence {best['evidence']:.1f} but the model does not respond to it")
            continue
        evidence = best["evidence"]
        for _p in range(refine_passes):
            effects[best["name"]] = res[0]
            s, _, betas = fit_strength(train, measured, simulate, effects, s, betas)
            sim = simulate(tests, effects, s)
            again = [r for r in rank(tests, measured, sim, scatter=scatter, betas=betas, strength_nuisance=strength_nuisance)[0] if r["name"] == best["name"]]
            if not again or abs(again[0]["amplitude"]) <= again[0]["amplitude_se"]:
                break
            nxt = fit_effect_parameter(again[0], tests, measured, simulate, effects, s, scatter)
            if nxt is None:
                break
            res = (nxt[0], res[1] + nxt[0] - res[0], res[2] + nxt[0] - res[0])
        effects[best["name"]] = res[0]
        s, _, betas = fit_strength(train, measured, simulate, effects, s, betas)
        sim = simulate(tests, effects, s)
        value, lo, hi = res
        found.append({"name": best["name"], "parameter": best["effect"].parameter, "value": value,
                      "ci_low": lo, "ci_high": hi, "evidence": evidence, "unit": best["effect"].unit})
        log(f"[loop] effect {best['name']}: {best['effect'].parameter} = {value:.4g} "
            f"[{lo:.4g}, {hi:.4g}], evidence dAIC {evidence:.1f}")
    after_rows, after_mape = errors(tests, measured, sim)
    after_loo_rows, after_loo = loo_errors(tests, measured, sim, s, betas)
    final_rank, chi2 = rank(tests, measured, sim, scatter=scatter, betas=betas, strength_nuisance=strength_nuisance)
    chi2_meas = rank(tests, measured, sim)[1]          # measurement noise alone
    not_resolvable = not found and chi2 < CHI2_STRUCTURE and bool(scatter) and chi2_meas >= CHI2_STRUCTURE
    verdict = _verdict(found, not_resolvable, scatter, chi2, chi2_meas, final_rank, effects)
    return {"baseline": {**base_mape, "per_test": base_rows, "held_out": base_loo, "held_out_per_test": base_loo_rows},
            "after": {**after_mape, "per_test": after_rows, "held_out": after_loo, "held_out_per_test": after_loo_rows},
            "effects_found": found, "strength_scale": s, "unrepresentable": unrepresentable, "verdict": verdict, "chi2_per_dof_after": chi2,
            "chi2_per_dof_after_measurement_noise_only": chi2_meas, "model_scatter": scatter,
            "not_resolvable": not_resolvable,
            "ranking_after": [{"name": r["name"], "evidence": r["evidence"], "amplitude": r["amplitude"]}
                              for r in final_rank]}


def _verdict(found, not_resolvable, scatter, chi2, chi2_meas, final_rank, effects):
    """The loop's one-line verdict."""
    if found:
        return "missing effect(s) found: " + ", ".join(f["name"] for f in found)
    if not_resolvable:
        return (f"not resolvable at this scale: the residual is within the model's own packing scatter "
                f"(Fc {100 * scatter['Fc']:.0f} %, Ft {100 * scatter['Ft']:.0f} % seed to seed; chi2/dof "
                f"{chi2_meas:.1f} against the measurement noise alone) - run a larger preset")
    if chi2 < CHI2_STRUCTURE:
        return "no significant missing effect"
    lead = next((r for r in final_rank if r["evidence"] > 0 and r["name"] not in effects), None)
    return f"residual has structure no candidate explains (chi2/dof {chi2:.1f})" + (
        f"; leading candidate {lead['name']} (evidence {lead['evidence']:.1f} < {EVIDENCE_MIN:g})" if lead else "")


def history_checks(histories, steady_only=False):
    """Measurement-side effects from the histories: drift (linear trend) and ringing (spectral
    peak), over each one's steady window (*steady_only*: the whole record, as measured.py)."""
    from .measured import steady_average
    out = {}
    for tid, hist in histories.items():
        avg = steady_average(hist, steady_only=steady_only)
        a, b = np.searchsorted(hist["time_s"], avg["window_s"])
        x = hist["Fc_N"][a:b] - np.polyval(np.polyfit(hist["time_s"][a:b], hist["Fc_N"][a:b], 1), hist["time_s"][a:b])
        p = np.abs(np.fft.rfft(x)) ** 2
        p[0] = 0
        k = int(np.argmax(p))
        dt = float(np.median(np.diff(hist["time_s"])))
        frac = float(p[max(k - 1, 0):k + 2].sum() / p.sum()) if p.sum() > 0 else 0.0
        out[tid] = {"drift_fraction": avg["drift_fraction"], "drift": avg["drift_flag"],
                    "peak_frequency_Hz": k / (len(x) * dt), "peak_power_fraction": frac,
                    "ringing": frac > RINGING_POWER_FRACTION}
    return out


# --------------------------------------------------------------------------- DEM backend
def dem_scatter(tests, preset, n_seeds=SCATTER_SEEDS, seed=1, log=None, **dem_kwargs):
    """The model's packing scatter: the campaign's reference cuts (strength scale 1, no effect)
    on packing seeds seed..seed+n_seeds-1 (see :func:`estimate_scatter`).  The first seed's cuts
    are the loop's own reference cuts (cached).  Returns (scatter, new DEM cuts)."""
    sims = [dem_simulator(preset, seed=seed + k, log=log, **dem_kwargs) for k in range(n_seeds)]
    scatter = estimate_scatter(tests, [sim(tests, {}, 1.0) for sim in sims])
    if log:
        log(f"[loop] model's packing scatter over {n_seeds} seeds: Fc {100 * scatter['Fc']:.1f} %, "
            f"Ft {100 * scatter['Ft']:.1f} %")
    return scatter, sum(sim.count["runs"] for sim in sims)


def dem_simulator(preset, params=None, seed=1, duration_ms=None, timestep_safety=None, quiet=True, log=None,
                  workers=None, source="campaign", max_steps=None, contexts=None, steady_only=False):
    """simulate(tests, effects, strength_scale) running DEM cuts (cached by spec hash).

    Effects enter through their modules' ``cut_change`` (geometric effects
    re-simulated), each test with its campaign context (*contexts*, {test_id:
    effects.Context}, from :func:`contexts`); the strength scale multiplies sigma_c and c.  The simulated
    mean forces are taken from each run's history (N for the test's width)
    with :func:`cutting.measured.steady_average`, the very averaging applied
    to the measured histories, so that both sides use the same window rule
    (*steady_only*, a campaign of steady sections: each cut's own steady window,
    averaged whole, as the measured side averages such a record).
    The cuts of one call run *workers* YADE processes side by side (two on
    this 2-core machine, as the sweep runner); the packing is made first so
    the processes never race for it.  ``simulate.check(tests)`` builds (validates)
    the reference cuts' specs without running anything; errors name *source*.
    """
    from slipcast import launcher
    from slipcast.bond import load_params
    from .campaign import effect_spec
    from .cut import steady_mask
    from .measured import steady_average
    from slipcast.errors import SpecError
    from .spec_build import default_params
    from .effects import Context
    bond0 = load_params(params or default_params())
    count = {"runs": 0}
    contexts = contexts or {}

    def spec_for(t, effects, s):
        return effect_spec(t, preset, bond0, effects, s, contexts.get(t["test_id"], Context()), seed, source,
                           duration_ms=duration_ms, timestep_safety=timestep_safety, max_steps=max_steps)

    def simulate(tests, effects, s):
        specs = [spec_for(t, effects, s) for t in tests]
        fresh = [sp for sp in specs if not launcher.is_complete(launcher.run_dir_for(sp), sp)]
        dirs = launcher.run_many(specs, workers=workers or launcher.PARALLEL_RUNS, quiet=quiet)
        count["runs"] += len(fresh)
        out = {}
        for t, d in zip(tests, dirs):
            res = read_summary(d)
            hist = res.history()
            b = t["width_mm"]
            tt = hist["time_s"].to_numpy()
            sel = steady_mask(tt, res.summary) if steady_only else np.ones(len(tt), bool)
            try:
                avg = steady_average({"time_s": tt[sel], "Fc_N": hist["Fc_N_per_mm"].to_numpy()[sel] * b,
                                      "Ft_N": hist["Ft_N_per_mm"].to_numpy()[sel] * b}, steady_only=steady_only)
            except SpecError as exc:        # name the simulated cut, as the measured side names its file
                raise SpecError(f"{d / HISTORY_FILE}: simulated test '{t['test_id']}': {exc}") from None
            out[t["test_id"]] = {"Fc_N": avg["Fc_N"], "Ft_N": avg["Ft_N"], "run_dir": str(d)}
        if log:
            log(f"[loop] {len(tests)} cuts ({len(fresh)} new) at strength scale {s:.4g}, effects {effects or 'none'}")
        return out
    simulate.count = count
    simulate.check = lambda tests: [spec_for(t, {}, 1.0) for t in tests]
    return simulate


def write_report(rep, out, tests, measured):
    """loop_report.json, loop_report.md and the figures."""
    from pathlib import Path
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from slipcast.io import atomic_write_json, atomic_write_text, atomic_save_figure
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "loop_report.json", rep)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
    feeds = [t["feed_mm"] for t in tests]
    for ax, k in zip(axes, ("Fc", "Ft")):
        ax.plot(feeds, [r[f"{k}_error_pct"] for r in rep["baseline"]["per_test"]], "o-", label="before")
        ax.plot(feeds, [r[f"{k}_error_pct"] for r in rep["after"]["per_test"]], "s-", label="after")
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xlabel("feed h (mm)")
        ax.set_ylabel(f"{k} error (%)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_save_figure(fig, out / "residual_vs_feed.png", dpi=110)
    plt.close(fig)
    scatter = rep.get("model_scatter")
    lines = ["# Loop report", "", f"**Verdict:** {rep['verdict']}", "",
             f"Updated strength scale s = {rep['strength_scale']:.3f} (sigma_c and c x s).", "",
             (f"Model's packing scatter (seed to seed, relative std of a mean force): Fc {100 * scatter['Fc']:.1f} %, "
              f"Ft {100 * scatter['Ft']:.1f} %; chi2/dof after {rep['chi2_per_dof_after']:.2f} with it, "
              f"{rep['chi2_per_dof_after_measurement_noise_only']:.2f} against the measurement noise alone."
              if scatter else "Model's packing scatter not measured (measurement noise only)."), "",
             "| | Fc MAPE % | Ft MAPE % | Fc held-out % | Ft held-out % |", "|---|---|---|---|---|",
             f"| before | {rep['baseline']['Fc_mape']:.1f} | {rep['baseline']['Ft_mape']:.1f} | "
             f"{rep['baseline']['held_out']['Fc_mape']:.1f} | {rep['baseline']['held_out']['Ft_mape']:.1f} |",
             f"| after | {rep['after']['Fc_mape']:.1f} | {rep['after']['Ft_mape']:.1f} | "
             f"{rep['after']['held_out']['Fc_mape']:.1f} | {rep['after']['held_out']['Ft_mape']:.1f} |", ""]
    for e in rep["effects_found"]:
        lines.append(f"- {e['name']}: {e['parameter']} = {e['value']:.4g} {e['unit']} "
                     f"(95 % CI {e['ci_low']:.4g} to {e['ci_high']:.4g}), evidence dAIC {e['evidence']:.1f}")
    lines += ["", "![residuals](residual_vs_feed.png)", ""]
    atomic_write_text(out / "loop_report.md", "\n".join(lines) + "\n")
