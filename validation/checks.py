"""The physics checks.  Each check runs its DEM runs through :class:`Context` (the
launcher's cache, ``run_many`` with the context's workers) and returns a dict:
``figures`` (measured numbers), ``se`` (their seed-to-seed standard errors where
the check is an ensemble), ``rule`` (the pass rule in words), ``passed``.

Pass rules come from first principles or from a tolerance stated beside them
before the run; none is set from the outcome of a run.  Ensemble rules are
one-sided Student-t tests at 2.5 % on paired per-seed values
(:mod:`validation.stats`).
"""
from __future__ import annotations

import time

from cutting.cut import FC_MEAN, FT_MEAN
from slipcast import launcher
from slipcast.results import read_summary
from . import stats

#: the cuts of the trend checks: tiny preset (0.4 x 0.3 mm), 120 m/min, 0.15 ms
#: (0.3 mm of travel), time step at the default 1.0 x the bond law's bound.  Why (measured,
#: tests/test_cutting.py's history): faster cutting is not an option (at 10 m/s the
#: impact stress rho c v ~ 110 MPa alone breaks the 40 MPa bonds); at 0.1 ms the
#: steady window of a 50 um cut (after the 87 um entry taper plus one h) is only
#: 80 um of travel; timestep safety 1.0 gave a mean Fc within 10 % of 0.5 on one
#: tiny cut, well inside the seed scatter.
CUT = dict(speed_m_min=120.0, duration_ms=0.15)
#: packing seeds of the cut ensembles.  One tiny cut is a few chips long; measured
#: per-seed Fc ratios Fc(50 um) / Fc(25 um) over seeds 1-5 were 2.68, 4.83, 1.47, 1.93,
#: 1.28 (faced top, 0.15 ms): five is the fewest that gave a paired SE well below the
#: mean difference in that measurement, and ten cuts is what one validation run affords.
CUT_SEEDS = (1, 2, 3, 4, 5)
FEEDS_MM = (0.025, 0.05)
#: the edge-radius check's uncut chip thickness and edge radius: at h 25 um (1.7 mean
#: grain diameters, faced top) the tiny cut splits a layer off ahead of both tools and
#: moves through air over most of its window, so the edge is compared at 50 um
EDGE_FEED_MM = 0.05
EDGE_RADIUS_UM = 20.0
#: packing seeds of the laboratory checks.  One: a tiny UCS run takes ~6 min here and the
#: tension runs as long, so one validation run (with the cut ensembles, on one core)
#: affords one packing.  With one seed the laboratory rules compare single runs and no
#: seed-to-seed error is reported; with two or more they become the confidence-bound
#: rules written beside them (LAB_SEEDS = (1, 2, 3) turns them on).
LAB_SEEDS = (1,)
PRESET = "tiny"


class Context:
    """Runs specs through the launcher and remembers what ran (kinds, their versions, run dirs)."""

    def __init__(self, workers=2, log=print):
        self.workers = workers
        self.log = log
        self.reset()

    def reset(self):
        self.kinds, self.dirs = {}, []

    def _note(self, spec):
        self.kinds[spec.KIND] = spec.KIND_VERSION
        pk = getattr(spec, "packing", None)
        if pk is not None:
            self.kinds[pk.KIND] = pk.KIND_VERSION

    def run_many(self, specs):
        specs = list(specs)
        for sp in specs:
            self._note(sp)
        dirs = launcher.run_many(specs, workers=self.workers, quiet=True)
        self.dirs += dirs
        return dirs

    def summaries(self, specs):
        return [read_summary(d).summary for d in self.run_many(specs)]


def _bond():
    from calibration import suite
    from slipcast.bond import load_params
    return load_params(suite.DEFAULT_PARAMS)


def _lab(test, seeds, bond=None, **replace):
    from calibration import suite
    bond = bond or _bond()
    return [suite.suite_specs(PRESET, bond, s)[test].replace(**replace) if replace
            else suite.suite_specs(PRESET, bond, s)[test] for s in seeds]


def _cut_specs(seeds, **kw):
    from cutting.spec_build import cut_spec
    return [cut_spec(PRESET, **{**CUT, **kw}, seed=s) for s in seeds]


# --------------------------------------------------------------------------- the checks
def feed_trend(ctx):
    """Doubling the uncut chip thickness raises the cutting force: Fc(2h) > Fc(h).

    Seeds 1-5, h 25 -> 50 um, tiny cuts (see CUT).  The rule is a one-sided paired
    t-test at 2.5 %: the mean over seeds of Fc(50 um) - Fc(25 um) on the same packing
    must exceed t(0.975, n-1) x its standard error (2.78 SE for five seeds; the
    issue's "2 SE" is the normal limit).  Pairing removes the packing's own scatter
    (which is larger than the effect for a single tiny cut).  The ratio of the means
    is printed beside it; first principles (a specific cutting energy) put it near 2,
    but it is not part of the rule: the claim validated is the trend's sign."""
    a = ctx.summaries(_cut_specs(CUT_SEEDS, feed_mm=FEEDS_MM[0]))
    b = ctx.summaries(_cut_specs(CUT_SEEDS, feed_mm=FEEDS_MM[1]))
    fa = [s[FC_MEAN] for s in a]
    fb = [s[FC_MEAN] for s in b]
    p = stats.paired_increase(fa, fb)
    ma, _, sea, _ = stats.mean_se(fa)
    mb, _, seb, _ = stats.mean_se(fb)
    return {"figures": {"Fc_h25um_N_per_mm": ma, "Fc_h50um_N_per_mm": mb, "ratio_of_means": mb / ma,
                        "mean_paired_difference_N_per_mm": p["mean_difference"],
                        "per_seed_Fc_h25um": fa, "per_seed_Fc_h50um": fb},
            "se": {"Fc_h25um_N_per_mm": sea, "Fc_h50um_N_per_mm": seb,
                   "mean_paired_difference_N_per_mm": p["se_difference"]},
            "seeds": list(CUT_SEEDS),
            "rule": (f"mean paired difference Fc(50 um) - Fc(25 um) > t(0.975, {p['n'] - 1}) SE = "
                     f"{p['t_crit']:.2f} x {p['se_difference']:.3g} = {p['threshold']:.3g} N/mm"),
            "passed": p["passed"]}


def edge_radius(ctx):
    """A rounded cutting edge raises the thrust force: Ft(r_e 20 um) > Ft(sharp) at h 50 um.

    Same seeds and cuts as the feed check (its sharp 50 um cuts are reused).  Rule:
    one-sided paired t-test at 2.5 % on Ft(edge) - Ft(sharp), as for the feed trend.
    Measured before this check existed (seeds 1-5, same settings): per-seed differences
    +1.44, -1.74, +0.86, +0.38, +0.21 N/mm (means 1.35 -> 1.58), i.e. higher in 4 of 5
    packings but with a paired SE larger than the mean: at tiny scale this check is
    expected to be short of significance, and the report says so rather than the rule
    being loosened."""
    sharp = ctx.summaries(_cut_specs(CUT_SEEDS, feed_mm=EDGE_FEED_MM))
    edged = ctx.summaries(_cut_specs(CUT_SEEDS, feed_mm=EDGE_FEED_MM, edge_radius_um=EDGE_RADIUS_UM))
    fa = [s[FT_MEAN] for s in sharp]
    fb = [s[FT_MEAN] for s in edged]
    p = stats.paired_increase(fa, fb)
    ma, _, sea, _ = stats.mean_se(fa)
    mb, _, seb, _ = stats.mean_se(fb)
    return {"figures": {"Ft_sharp_N_per_mm": ma, "Ft_edge20um_N_per_mm": mb,
                        "mean_paired_difference_N_per_mm": p["mean_difference"],
                        "seeds_higher": sum(d > 0 for d in p["differences"]),
                        "per_seed_Ft_sharp": fa, "per_seed_Ft_edge20um": fb},
            "se": {"Ft_sharp_N_per_mm": sea, "Ft_edge20um_N_per_mm": seb,
                   "mean_paired_difference_N_per_mm": p["se_difference"]},
            "seeds": list(CUT_SEEDS),
            "rule": (f"mean paired difference Ft(edge 20 um) - Ft(sharp) > t(0.975, {p['n'] - 1}) SE = "
                     f"{p['t_crit']:.2f} x {p['se_difference']:.3g} = {p['threshold']:.3g} N/mm"),
            "passed": p["passed"]}


def _mean(values):
    """(mean, SE or None for one value)."""
    if len(values) == 1:
        return float(values[0]), None
    m, _, se, _ = stats.mean_se(values)
    return m, se


def flat_joint_signature(ctx):
    """The shipped flat-joint-like set reaches UCS/T >= 10; the parallel-bond-like law on
    the same packings (bending breaks bonds, no rolling resistance once broken) falls to
    at most half of it.

    UCS/T >= 10 is the property the flat joint exists for (Potyondy 2012: the
    parallel-bond model cannot reach the UCS/T of hard rock and dense ceramics, ~10 and
    more; the shipped set was chosen for it, calibration/params/flatjoint.json), and 1/2
    is the separation the signature must show to say the ingredient matters.  Rules: one
    seed, UCS/T (shipped) >= 10 and (UCS/T parallel-bond) / (UCS/T shipped) <= 0.5; with
    several seeds (LAB_SEEDS), the one-sided 97.5 % lower confidence bound of the mean
    UCS/T >= 10 and the upper bound of the mean per-seed ratio <= 0.5."""
    from calibration.signature import variants
    vs = {k: b for k, _, b in variants(_bond(), ["shipped", "parallel_bond"])}
    ratio = {}
    for key, bond in vs.items():
        u = ctx.summaries(_lab("ucs", LAB_SEEDS, bond))
        t = ctx.summaries(_lab("tension", LAB_SEEDS, bond))
        ratio[key] = [a["UCS_MPa"] / b["T_MPa"] for a, b in zip(u, t)]
        if key == "shipped":
            ucs, ten = [a["UCS_MPa"] for a in u], [b["T_MPa"] for b in t]
    rel = [p / s for p, s in zip(ratio["parallel_bond"], ratio["shipped"])]
    m, se = _mean(ratio["shipped"])
    mp, sep = _mean(ratio["parallel_bond"])
    mr, ser = _mean(rel)
    if len(LAB_SEEDS) > 1:
        lo, hi = stats.lower_bound(ratio["shipped"])[2], stats.upper_bound(rel)[2]
        rule = (f"mean - t SE of UCS/T (shipped) = {lo:.2f} >= 10 and mean + t SE of (UCS/T PB) / (UCS/T shipped)"
                f" = {hi:.3f} <= 0.5 (t(0.975, {len(LAB_SEEDS) - 1}))")
    else:
        lo, hi = m, mr
        rule = f"UCS/T (shipped) = {lo:.2f} >= 10 and (UCS/T PB) / (UCS/T shipped) = {hi:.3f} <= 0.5 (one seed)"
    return {"figures": {"UCS_over_T_shipped": m, "UCS_over_T_parallel_bond": mp,
                        "parallel_bond_over_shipped": mr, "UCS_MPa_shipped": _mean(ucs)[0],
                        "T_MPa_shipped": _mean(ten)[0],
                        "per_seed_UCS_over_T_shipped": ratio["shipped"],
                        "per_seed_UCS_over_T_parallel_bond": ratio["parallel_bond"]},
            "se": None if se is None else {"UCS_over_T_shipped": se, "UCS_over_T_parallel_bond": sep,
                                           "parallel_bond_over_shipped": ser},
            "seeds": list(LAB_SEEDS), "rule": rule, "passed": lo >= 10 and hi <= 0.5}


#: the band of T(2 sigma_c) / T(sigma_c): +-20 % around linear scaling (stated a priori)
STRENGTH_SCALING_BAND = (1.6, 2.4)


def tensile_strength_scaling(ctx):
    """Doubling the bond tensile strength doubles the direct tensile strength T.

    First principles: the elastic response does not depend on sigma_c, and a specimen
    that fails by tensile bond breakage (>= 90 % tensile cracks in this test) reaches
    its peak when the same bonds reach sigma_c A, so T is proportional to sigma_c and
    the ratio is 2.  The rule allows +-20 % (cohesion is not doubled, so shear-typed
    breakages and a different crack path can lower it): one seed, the ratio inside
    [1.6, 2.4]; several seeds, the two-sided 95 % interval of the mean per-seed ratio."""
    bond = _bond()
    a = ctx.summaries(_lab("tension", LAB_SEEDS, bond))
    b = ctx.summaries(_lab("tension", LAB_SEEDS, bond.replace(sigma_c_Pa=2 * bond.sigma_c_Pa)))
    r = [y["T_MPa"] / x["T_MPa"] for x, y in zip(a, b)]
    m, se = _mean(r)
    lo, hi = (stats.lower_bound(r)[2], stats.upper_bound(r)[2]) if len(r) > 1 else (m, m)
    frac = [x["tensile_crack_fraction"] for x in a]
    return {"figures": {"T_ratio": m, "per_seed_T_ratio": r, "T_MPa": _mean([x["T_MPa"] for x in a])[0],
                        "T_MPa_2sigma_c": _mean([y["T_MPa"] for y in b])[0],
                        "tensile_crack_fraction": _mean(frac)[0]},
            "se": None if se is None else {"T_ratio": se}, "seeds": list(LAB_SEEDS),
            "rule": (f"95 % interval of the mean ratio [{lo:.3f}, {hi:.3f}]" if len(r) > 1 else f"ratio {m:.3f}")
                    + f" inside {list(STRENGTH_SCALING_BAND)}",
            "passed": STRENGTH_SCALING_BAND[0] <= lo and hi <= STRENGTH_SCALING_BAND[1]}


#: admissible E / E_voigt: the affine (Voigt) value is an upper bound (2 % allowed for the
#: slope fit); 0.4 is a stated plausibility floor, not a derived bound
MODULUS_BAND = (0.4, 1.02)


def modulus_bound(ctx):
    """The biaxial modulus lies below the affine (Voigt) bound of the installed bonds.

    The Voigt estimate assumes every bond strains with the mean field; a random
    packing relaxes non-affinely, so E <= E_voigt (first principles; 2 % allowed for
    the fitted initial slope).  E above 0.4 E_voigt is a stated floor: less would mean
    most of the bond network carries no load.  nu must lie in the admissible 2D
    (plane-stress) isotropic range (-1, 1) and be > 0 for a compressed specimen that
    expands sideways.  Rule per run (every seed of LAB_SEEDS): within the band."""
    runs = ctx.summaries(_lab("biaxial", LAB_SEEDS))
    r = [s["E_GPa"] / s["E_voigt_GPa"] for s in runs]
    nu = [s["nu"] for s in runs]
    ok = all(MODULUS_BAND[0] <= x <= MODULUS_BAND[1] for x in r) and all(0 < n < 1 for n in nu)
    m, se = _mean(r)
    return {"figures": {"E_over_E_voigt": m, "per_seed_E_over_E_voigt": r, "per_seed_nu": nu,
                        "E_GPa": _mean([s["E_GPa"] for s in runs])[0],
                        "E_voigt_GPa": _mean([s["E_voigt_GPa"] for s in runs])[0]},
            "se": None if se is None else {"E_over_E_voigt": se}, "seeds": list(LAB_SEEDS),
            "rule": f"every seed: {MODULUS_BAND[0]} <= E / E_voigt <= {MODULUS_BAND[1]} and 0 < nu < 1",
            "passed": ok}


#: the servo's tolerance on the confining stress over the linear range (stated a priori:
#: 5 %, so that the confinement's error on the deviatoric peak is below the 5 % peak-
#: sampling tolerance of the monitor check)
SERVO_TOL = 0.05


def servo_confinement(ctx):
    """The biaxial servo holds the confining stress: consolidated before loading and within
    5 % of its target over the linear range, every seed of LAB_SEEDS."""
    runs = ctx.summaries(_lab("biaxial", LAB_SEEDS))
    err = [s["confinement_max_rel_error_linear_range"] for s in runs]
    ok = all(s["consolidated"] for s in runs) and all(e <= SERVO_TOL for e in err)
    return {"figures": {"max_rel_error": max(err), "per_seed_max_rel_error": err,
                        "consolidated": [bool(s["consolidated"]) for s in runs]},
            "se": None, "seeds": list(LAB_SEEDS),
            "rule": f"every seed consolidated and max |sigma_conf / target - 1| <= {SERVO_TOL}",
            "passed": ok}


#: tolerances of the monitor-period check (stated a priori: the crack type share may move
#: by 5 points, the sampled peak by 5 %)
MONITOR_TOL = {"tensile_fraction_abs": 0.05, "T_rel": 0.05}


def monitor_period(ctx):
    """Checking bonds every monitor period (default) types the cracks as checking every step.

    The period only delays when a breakage is recorded, not the criterion that types it, so
    the tensile share must agree within 5 points; the peak is sampled once per period and may
    be missed by a little, allowed 5 %.  Seed 1, direct tension (the crack-typing test)."""
    base = _lab("tension", (1,))[0]
    a, b = ctx.summaries([base, base.replace(monitor_period=1)])
    dfrac = abs(a["tensile_crack_fraction"] - b["tensile_crack_fraction"])
    drel = abs(a["T_MPa"] - b["T_MPa"]) / b["T_MPa"]
    return {"figures": {"tensile_fraction_default": a["tensile_crack_fraction"],
                        "tensile_fraction_every_step": b["tensile_crack_fraction"],
                        "T_MPa_default": a["T_MPa"], "T_MPa_every_step": b["T_MPa"],
                        "monitor_period_default": base.monitor_period},
            "se": None, "seeds": [1],
            "rule": f"|delta tensile fraction| = {dfrac:.3f} <= {MONITOR_TOL['tensile_fraction_abs']} and "
                    f"|delta T| / T = {drel:.3f} <= {MONITOR_TOL['T_rel']}",
            "passed": dfrac <= MONITOR_TOL["tensile_fraction_abs"] and drel <= MONITOR_TOL["T_rel"]}


#: quasi-static tolerance: halving the loading velocity changes no peak by more than 2 %
#: (calibration/suite.py; below the 5 % peak tolerance of the other checks)
RATE_TOL = 0.02


def quasi_static(ctx):
    """Halving the loading velocity changes each laboratory test's peak by at most 2 %
    (calibration.ratecheck.rate_check, seed 1).  A quasi-static test's peak does not depend
    on the rate; what is left is inertia, which must stay below the stated 2 %."""
    from calibration import ratecheck
    from calibration.suite import suite_specs
    specs = suite_specs(PRESET, _bond())
    pairs = [sp for sp in specs.values()] + [sp.replace(velocity_m_s=sp.velocity_m_s / 2) for sp in specs.values()]
    ctx.run_many(pairs)                       # both velocities, ctx.workers at a time; rate_check reads the cache
    res = ratecheck.rate_check(PRESET, _bond())
    worst = max(abs(v["relative_change"]) for v in res.values())
    return {"figures": {f"{k}_relative_change": v["relative_change"] for k, v in res.items()},
            "se": None, "seeds": [1],
            "rule": f"max |peak(v/2) / peak(v) - 1| = {worst:.4f} <= {RATE_TOL}",
            "passed": worst <= RATE_TOL}


def fit_recovery(ctx):
    """The calibrator recovers a known parameter set from the macro-properties it produced.

    A card is made from BondSpec(sigma_c 30 MPa, c 150 MPa) (tiny, UCS + tension, seed 1)
    and fitted from sigma_c 45 MPa, c 250 MPa (max 10 evaluations, the fit's 3 %
    tolerance).  T is proportional to sigma_c, so 3 % on T pins sigma_c to a few %:
    allowed 15 %; UCS depends on c more weakly (and on sigma_c), allowed 25 %."""
    from calibration import suite
    from calibration.fit import fit
    from slipcast.bond import BondSpec
    known = BondSpec(sigma_c_Pa=30e6, cohesion_Pa=150e6)

    def evaluate(b):
        specs = suite.suite_specs(PRESET, b)
        u, t = ctx.summaries([specs["ucs"], specs["tension"]])
        return suite.macro_from({"ucs": u, "tension": t})
    truth = evaluate(known)
    card = {"T_MPa": truth["T_MPa"], "UCS_MPa": truth["UCS_MPa"]}
    start = known.replace(sigma_c_Pa=45e6, cohesion_Pa=250e6)
    res = fit(card, evaluate, start, max_evals=10, log=ctx.log)
    es = res["params"]["sigma_c_Pa"] / 30e6 - 1
    ec = res["params"]["cohesion_Pa"] / 150e6 - 1
    return {"figures": {"converged": bool(res["converged"]), "n_evaluations": res["n_evaluations"],
                        "sigma_c_rel_error": es, "cohesion_rel_error": ec},
            "se": None, "seeds": [1],
            "rule": f"converged, |sigma_c error| = {abs(es):.3f} <= 0.15, |c error| = {abs(ec):.3f} <= 0.25",
            "passed": bool(res["converged"]) and abs(es) <= 0.15 and abs(ec) <= 0.25}


#: the checks in running order: cheap laboratory checks first, the cut ensembles, the fit last
CHECKS = {
    "servo_confinement": servo_confinement,
    "modulus_bound": modulus_bound,
    "tensile_strength_scaling": tensile_strength_scaling,
    "flat_joint_signature": flat_joint_signature,
    "monitor_period": monitor_period,
    "quasi_static": quasi_static,
    "feed_trend": feed_trend,
    "edge_radius": edge_radius,
    "fit_recovery": fit_recovery,
}


def run_check(name, ctx):
    """Run one check; its result with the kinds (and versions) it ran, its wall time and runs."""
    ctx.reset()
    t0 = time.time()
    res = CHECKS[name](ctx)
    import inspect
    doc = inspect.cleandoc(CHECKS[name].__doc__ or "")
    return {"name": name, "title": " ".join(doc.split("\n\n")[0].split()), "why": doc, **res, "passed": bool(res["passed"]),
            "kind_versions": dict(sorted(ctx.kinds.items())), "wall_s": round(time.time() - t0, 1),
            "runs": sorted({f"{d.parent.name}/{d.name}" for d in ctx.dirs})}
