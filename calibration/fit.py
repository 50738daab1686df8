"""Automatic calibration of the micro-parameters to a material card.

Physics-guided secant iteration in log space (one evaluation = the
laboratory tests the card needs, run through the launcher and cached):

==========  ===========  =============================================
parameter   its target   why (first-order dependence)
==========  ===========  =============================================
Ec_Pa       E_GPa        E scales with Ec at fixed kn/ks (linear)
kn_over_ks  nu           nu is governed by the stiffness ratio
sigma_c_Pa  T_MPa        direct tension breaks bonds in tension
cohesion_Pa UCS_MPa      compression fails where shear strength binds
==========  ===========  =============================================

Each parameter p_i is updated from its target's error,
    log p_i <- log p_i + (log y*_j - log y_j) / s_ij,
where s_ij = d log y_j / d log p_i starts at the physical guess of
``INITIAL_SLOPES`` and is replaced by the secant of the last two evaluations
once p_i has moved.  Steps are capped at ``MAX_STEP_FACTOR``.  MOR has no
parameter of its own here (it follows sigma_c like T): it is reported, and
named out of reach if it misses the tolerance.  A target is declared out of
reach when its parameter sits at a bound while the error still pushes
beyond it, or when ``STALL_EVALS`` evaluations bring no improvement.  An
out-of-reach target's parameter stays at its bound and the fit goes on with
the other targets, so that the closest achievable set is the one reported:
the evaluation whose worst error over the reachable targets is smallest.
``max_evals`` bounds the loop.
"""
from __future__ import annotations

import math
import time

from slipcast.bond import BondSpec

PARAM_FOR = {"E_GPa": "Ec_Pa", "nu": "kn_over_ks", "T_MPa": "sigma_c_Pa", "UCS_MPa": "cohesion_Pa"}
INITIAL_SLOPES = {"Ec_Pa": 1.0, "kn_over_ks": 0.5, "sigma_c_Pa": 1.0, "cohesion_Pa": 0.7}
#: parameter bounds: cohesion relative to sigma_c is bounded above (beyond ~25x,
#: shear no longer fails in compression), kn/ks >= 1 (ks <= kn)
BOUNDS = {"Ec_Pa": (1e9, 1e12), "kn_over_ks": (1.0, 10.0), "sigma_c_Pa": (1e5, 1e10), "cohesion_Pa": (1e5, 1e11)}
COHESION_MAX_OVER_SIGMA = 25.0
MAX_STEP_FACTOR = 3.0
STALL_EVALS = 3
#: a parameter's secant slope is kept within this factor of its physical guess: every
#: parameter moves in the same step, so a secant from one target and its own parameter
#: also carries the others' moves (seen at tiny scale: kn/ks 1.95 -> 1 lowered T by ~20 % while
#: sigma_c moved -3 %, a "slope" of 7.7 whose next step in sigma_c was all but nil)
SECANT_RANGE = 2.0
TEST_FOR = {"E_GPa": "biaxial", "nu": "biaxial", "UCS_MPa": "ucs", "T_MPa": "tension", "MOR_MPa": "bending"}

#: the relative error on every target at which a fit stops (3 %: a card's literature values are
#: themselves known to a few per cent; every shipped fit used it). The demo reports against it.
DEFAULT_TOLERANCE = 0.03


def _bounds(name, bond):
    lo, hi = BOUNDS[name]
    if name == "cohesion_Pa":
        hi = min(hi, COHESION_MAX_OVER_SIGMA * bond.sigma_c_Pa)
    return lo, hi


def _secant_steps(targets, bond, macro, prev, slopes, out_of_reach):
    """{parameter: new value}: a secant step in log space for each target still in reach
    (*slopes* carries each parameter's last secant; *prev* = (bond, macro) of the last step)."""
    new = {}
    for t, name in PARAM_FOR.items():
        if t not in targets or t in out_of_reach:      # out of reach: its parameter stays at its bound
            continue
        p = getattr(bond, name)
        s = slopes.get(name, INITIAL_SLOPES[name])
        if prev is not None:
            dp = math.log(p) - math.log(getattr(prev[0], name))
            if abs(dp) > 1e-6 and prev[1][t] > 0 and macro[t] > 0:
                sec = (math.log(macro[t]) - math.log(prev[1][t])) / dp
                g = INITIAL_SLOPES[name]
                if sec > 0.05:      # keep the physically signed, non-degenerate secant, within range
                    s = min(max(sec, g / SECANT_RANGE), g * SECANT_RANGE)
        slopes[name] = s
        y = max(macro[t], 1e-12)
        step = (math.log(targets[t]) - math.log(y)) / s
        step = max(-math.log(MAX_STEP_FACTOR), min(math.log(MAX_STEP_FACTOR), step))
        new[name] = p * math.exp(step)
    return new


def _clamp(new, bond):
    """{parameter: bounded value} of the *new* values outside their bounds, checked before the
    spec is built (a BondSpec refuses values outside them); the cohesion bound depends on the
    new sigma_c, so sigma_c is clamped first."""
    clamped = {}
    for name in sorted(new, key=lambda n: n == "cohesion_Pa"):
        sig = {**new, **clamped}.get("sigma_c_Pa", bond.sigma_c_Pa)
        lo, hi = _bounds(name, bond.replace(sigma_c_Pa=sig))
        c = min(max(new[name], lo), hi)
        if c != new[name]:
            clamped[name] = c
    return clamped


def fit(targets: dict, evaluate, start: BondSpec, tol=None, max_evals=20, log=print, on_evaluation=None):
    """Fit *start* to *targets* ({E_GPa, nu, UCS_MPa, T_MPa, MOR_MPa} subset).

    *evaluate(bond) -> macro dict* runs the DEM tests; *on_evaluation(history)*,
    when given, is called after each evaluation (the CLI checkpoints a long fit
    with it).  Returns a dict with params, achieved, relative_errors,
    n_evaluations, history, out_of_reach.  One iteration (evaluate, stop rules, step,
    bounds, out-of-reach bookkeeping) reads top to bottom here; the arithmetic is in
    :func:`_secant_steps` and :func:`_clamp`.
    """
    tol = DEFAULT_TOLERANCE if tol is None else tol
    t0 = time.time()
    bond = start
    history = []
    slopes = {}
    prev = None
    out_of_reach = {}
    since = 0       # the evaluations since a parameter last went to its bound: the fit's candidates
    at_bound = set()    # targets whose parameter sits at a bound: they alone leave the score

    def reach_score(ev):
        """Worst |error| over the targets a parameter can still move (0 when none is left); a
        target that merely stalled (noise at the tolerance) still counts in the choice."""
        return max([abs(e) for t, e in ev["relative_errors"].items()
                    if t in PARAM_FOR and t not in at_bound] or [0.0])

    def best_so_far():
        return min(history[since:] or history, key=lambda ev: (reach_score(ev), ev["max_abs_error"]))
    for k in range(max_evals):
        macro = evaluate(bond)
        errs = {t: (macro[t] - v) / v for t, v in targets.items()}
        history.append({"evaluation": k + 1, "params": bond.to_dict(), "achieved": {t: macro[t] for t in targets},
                        "relative_errors": errs, "max_abs_error": max(abs(e) for e in errs.values())})
        log(f"[fit] eval {k + 1}: " + "  ".join(f"{t} {100 * e:+.1f}%" for t, e in errs.items()))
        if on_evaluation:
            on_evaluation(history)
        if reach_score(history[-1]) <= tol:
            break
        # stall: the best reachable score has not improved in the last STALL_EVALS evaluations
        best = best_so_far()
        if len(history) - since > STALL_EVALS and best["evaluation"] <= len(history) - STALL_EVALS:
            for t, e in best["relative_errors"].items():
                if abs(e) > tol:
                    out_of_reach.setdefault(t, "no improvement in %d evaluations" % STALL_EVALS)
            break
        reset = False
        new = _secant_steps(targets, bond, macro, prev, slopes, out_of_reach)
        clamped = _clamp(new, bond)
        new.update(clamped)
        cand = bond.replace(**new) if new else bond
        if clamped:
            for t, name in PARAM_FOR.items():
                if name in clamped and t in targets and abs(errs[t]) > tol and \
                        math.isclose(getattr(bond, name), clamped[name], rel_tol=1e-9):
                    out_of_reach[t] = f"{name} at its bound {clamped[name]:.4g} and {t} still {100 * errs[t]:+.1f}%"
                    log(f"[fit] {t} out of reach ({out_of_reach[t]}); fitting the others")
                    # the others' slopes change with that parameter: fresh stall count and
                    # secants from the next evaluation on, which is held there
                    since, reset, slopes = len(history), True, {}
                    at_bound.add(t)
        if all(t in out_of_reach or t not in PARAM_FOR for t in targets) or cand == bond:
            break                    # nothing left to move
        prev = None if reset else (bond, macro)
        bond = cand
    final = best_so_far()
    for t, e in final["relative_errors"].items():
        if abs(e) > tol and t not in out_of_reach and t not in PARAM_FOR:
            out_of_reach[t] = f"no parameter of its own; {100 * e:+.1f}% at the best set"
    final = best_so_far()
    left = [t for t in final["relative_errors"] if t in PARAM_FOR and t not in at_bound]
    reachable_ok = bool(left) and reach_score(final) <= tol
    return {"params": final["params"], "achieved": final["achieved"], "relative_errors": final["relative_errors"],
            "n_evaluations": len(history), "wall_s": time.time() - t0, "history": history,
            "converged": final["max_abs_error"] <= tol, "tolerance": tol,
            "out_of_reach": out_of_reach,
            "best_evaluation": final["evaluation"],
            "message": ("converged" if final["max_abs_error"] <= tol else
                        "out of reach: " + "; ".join(f"{t} ({why})" for t, why in out_of_reach.items()) +
                        ("; the other targets within tolerance" if reachable_ok else "")
                        if out_of_reach else f"not converged in {len(history)} evaluations")}
