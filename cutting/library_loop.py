"""The residual loop on the effect library: update, test every candidate against the noise,
report what was found, what is below the detection limit, and the error before and after.

1. The campaign's measured means and their covariance (``cutting.measured``: from each
   record itself) against the library's paired model (``cutting.gls``).
2. Updating: the strength change a (ln s) that the generalised least squares fit gives
   with no effect, kept only if it lowers the training error of Fc and Ft together
   (otherwise s = 1 and the report says why).
3. The test (:func:`cutting.gls.test_campaign`): threshold from the null of the library's
   own seed splits, at most ALPHA false alarms per campaign over all candidates; every
   candidate's value, interval, evidence, p-value, detection limit and call.
4. Confirmation in DEM (``confirm_seeds`` > 0): every test cut at the estimated value on
   the model seeds, beside the updated baseline on the same seeds; the errors before and
   after then come from those cuts, not from the library's interpolation.
"""
from __future__ import annotations

import math

import numpy as np

from . import gls
from .library import MODEL_SEED_BASE, load as load_library

#: what the report calls each source of the before/after errors
FROM_LIBRARY = "library interpolation (paired model, not re-cut)"
FROM_DEM = "DEM cuts at the estimated value on the model seeds"


def _mape(pred, y, idx):
    fc = [abs(pred[2 * i] - y[2 * i]) / abs(y[2 * i]) * 100 for i in idx]
    ft = [abs(pred[2 * i + 1] - y[2 * i + 1]) / abs(y[2 * i + 1]) * 100 for i in idx]
    return {"Fc_mape": float(np.mean(fc)) if fc else math.nan, "Ft_mape": float(np.mean(ft)) if ft else math.nan}


def _strength_fit(y, mu, Ci, g, idx):
    """GLS strength change a on the forces of tests *idx* only."""
    rows = [k for i in idx for k in (2 * i, 2 * i + 1)]
    Cs = np.linalg.inv(np.linalg.inv(Ci)[np.ix_(rows, rows)])
    gs, rs = g[rows], (y - mu)[rows]
    den = float(gs @ Cs @ gs)
    return float(gs @ Cs @ rs) / den if den > 0 else 0.0


def errors(y, mu, Ci, g, train_idx, all_idx):
    """Errors with a fitted on the training tests, and leave-one-out held-out errors."""
    a = _strength_fit(y, mu, Ci, g, train_idx)
    pred = mu + a * g
    held = []
    for i in all_idx:
        others = [j for j in train_idx if j != i] or [j for j in all_idx if j != i]
        ai = _strength_fit(y, mu, Ci, g, others)
        held.append((mu + ai * g)[2 * i:2 * i + 2])
    held = np.concatenate(held) if held else np.array([])
    return a, pred, {**_mape(pred, y, all_idx), "held_out": _mape(held, y, range(len(all_idx)))}


def run(tests, means, library_dir, train_ids=None, confirm_seeds=0, log=print):
    """The report of the library loop (module docstring)."""
    design, rows = load_library(library_dir)
    model = gls.LibraryModel.from_rows(rows)
    for t in tests:
        model.feed_weights(t)                         # a test the library cannot predict: one line
    log(f"[loop] library {library_dir}: {len(model.seeds)} paired seeds, feeds {list(model.feeds)}, "
        f"candidates {', '.join(model.candidates)}")
    cal = gls.calibrate(model, tests)
    log(f"[loop] seed-split null: {len(cal.max_evidence)} splits, inflation {cal.inflation:.2f}")
    res = gls.test_campaign(model, tests, means, calibration=cal)
    fx = res.pop("fixed")
    y, _ = gls.measured_vector(tests, means)
    idx = list(range(len(tests)))
    train = [i for i, t in enumerate(tests) if train_ids is None or t["test_id"] in train_ids]
    Ci0 = fx.inv0[0]
    a0, pred0, before = errors(y, fx.mu0, Ci0, fx.g, train, idx)
    raw = _mape(fx.mu0, y, train)
    kept = before["Fc_mape"] <= raw["Fc_mape"] + 1e-12 and before["Ft_mape"] <= raw["Ft_mape"] + 1e-12
    if not kept:
        before = {**_mape(fx.mu0, y, idx), "held_out": _mape(fx.mu0, y, idx)}
        a0 = 0.0
    strength_note = (f"strength scale {math.exp(a0):.3f} kept: it lowers the training error of Fc and Ft" if kept
                     else "strength update rejected (it did not lower the training error of Fc and Ft together): s = 1")
    found = res["effect_found"]
    after, a1 = before, a0
    if found:
        xs, mus, _, invs = fx.grids[found["name"]]
        k = int(np.argmin(np.abs(xs - found["value"])))
        a1, _, after = errors(y, mus[k], invs[k][0], fx.g, train, idx)
    source = FROM_LIBRARY
    dem_cuts = 0
    if found and confirm_seeds > 0:
        before, after, dem_cuts = confirm(tests, means, found, a0, a1, design, confirm_seeds, train, log)
        source = FROM_DEM
    cands = res["candidates"]
    lead = cands[0] if cands else None
    if found:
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
            "null": res["null"], "dem_cuts": dem_cuts, "library": {"dir": str(library_dir),
                                                                   "seeds": list(model.seeds),
                                                                   "design": design.to_json()}}


def confirm(tests, means, found, a0, a1, design, n_seeds, train, log):
    """Errors before (updated baseline) and after (effect at its estimate) from DEM cuts of
    every test on the first *n_seeds* model seeds (paired)."""
    from slipcast import launcher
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
    out, n = {}, 0
    for arm, sps in arms.items():
        fresh = sum(not launcher.is_complete(launcher.run_dir_for(sp), sp) for sp in sps)
        log(f"[loop] confirmation in DEM, {arm}: {len(sps)} cuts ({fresh} new)")
        dirs = launcher.run_many(sps, quiet=True)
        n += fresh
        pred = []
        for i, t in enumerate(tests):
            vals = [read_summary(d) for d in dirs[i * n_seeds:(i + 1) * n_seeds]]
            pred += [float(np.mean([v[FC_MEAN] for v in vals])) * t["width_mm"],
                     float(np.mean([v[FT_MEAN] for v in vals])) * t["width_mm"]]
        out[arm] = {**_mape(np.array(pred), y, range(len(tests))), "held_out": None,
                    "train": _mape(np.array(pred), y, train)}
    return out["before"], out["after"], n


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

    def row(label, e):
        h = e.get("held_out") or {}
        return (f"| {label} | {e['Fc_mape']:.1f} | {e['Ft_mape']:.1f} | "
                f"{h.get('Fc_mape', float('nan')):.1f} | {h.get('Ft_mape', float('nan')):.1f} |")
    lines = ["# Loop report (effect library)", "", f"**Verdict:** {rep['verdict']}", "",
             f"{rep['strength_update']}.", "",
             f"Errors from: {rep['errors_from']}.", "",
             "| | Fc MAPE % | Ft MAPE % | Fc held-out % | Ft held-out % |", "|---|---|---|---|---|",
             row("before", rep["baseline"]), row("after", rep["after"]), "",
             f"Threshold {rep['threshold']:.2f} (measured false-alarm rate {rep['false_alarm_rate']:.3f} over "
             f"{rep['null'].get('splits', 0)} seed splits); chi2/dof {rep['chi2_per_dof']:.2f}"
             + (f" -- {rep['chi2_flag']}" if rep["chi2_flag"] else ""), "",
             "| candidate | value | 95 % interval | evidence | p | detection limit | call |",
             "|---|---|---|---|---|---|---|"]
    for c in rep["candidates"]:
        lines.append(f"| {c['name']} | {c['value']:.3g} | {c['ci_low']:.3g} to {c['ci_high']:.3g} | "
                     f"{c['evidence']:.2f} | {c['p_value']:.3f} | {c['detection_limit']:.3g} | {c['call']} |")
    lines += ["", "![evidence](evidence.png)", ""]
    atomic_write_text(out / "loop_report.md", "\n".join(lines) + "\n")
