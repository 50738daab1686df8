"""What an effect library says before any campaign: effect sizes, their paired and unpaired
scatter, the record length a test needs, and the detection limit of a campaign design.

    python3 -m cutting.library_report LIBRARY_DIR [--packings 1,4,16] [--width-mm 2.5] [--tests-per-feed N]
        [--power-at edge_radius=10,20,39,60 ...] [--no-projection] [--confirm-seeds N]
        [--estimate-at edge_radius=20,54 ...] [--per-seed] [--gate-record arm|own]

Every figure comes from the library's rows (``library.csv``): nothing is assumed.
"""
from __future__ import annotations

import math
import sys

import numpy as np

from slipcast.errors import SpecError

from . import gls, library
from .scores import ERROR_RATIO, mean_mape, spread, tol_text

#: what the resampled gate takes as a record's variance: one cut's seed-to-seed scatter of the
#: arm it is made of, over K (RECORD_ARM, the stand-in the keep rate used first), or the drawn
#: cuts' own batch-means variances over K (RECORD_OWN), what the loop's gate takes from a record
#: under the own rule -- small where a cut happened to run steadily, as a real record's is
#: (docs/preregistered.md, test 15)
RECORD_ARM, RECORD_OWN = "arm", "own"
RECORD_RULES = (RECORD_ARM, RECORD_OWN)

#: the relative standard error a test mean should reach (the brief's 10 % error target)
TARGET_RSE = 0.10
MIN_SEEDS_FOR_CORRELATION = gls.MIN_SEEDS_FOR_CORRELATION


def k_for_rse(rows, target=TARGET_RSE):
    """Per feed: the baseline's seed-to-seed relative SD of Fc and Ft, and the number K of
    packings a test's record must join for a mean within *target* relative standard error."""
    out = []
    for feed in sorted({r["feed_mm"] for r in rows if r["arm"] == library.BASELINE}):
        sel = [r for r in rows if r["arm"] == library.BASELINE and r["feed_mm"] == feed]
        d = {"feed_mm": feed, "n_seeds": len(sel)}
        for k in ("Fc", "Ft"):
            v = np.array([r[f"{k}_N_per_mm"] for r in sel])
            cv = float(v.std(ddof=1) / abs(v.mean())) if len(v) > 1 and v.mean() else math.nan
            d[f"{k}_cv"] = cv
            d[f"{k}_K_for_{target:.0%}"] = math.ceil((cv / target) ** 2) if math.isfinite(cv) else None
            # the same from within each cut: its batch-means error relative to its mean
            rse = float(np.sqrt(np.mean([(r[f"{k}_se_N_per_mm"] / r[f"{k}_N_per_mm"]) ** 2 for r in sel
                                         if r[f"{k}_N_per_mm"]])))
            d[f"{k}_within_rse"] = rse
            d[f"{k}_K_within_for_{target:.0%}"] = math.ceil((rse / target) ** 2) if math.isfinite(rse) else None
        out.append(d)
    return out


#: the tests of a design campaign, spread evenly over the library's feeds (two feeds: 2 tests
#: at each, the design every loop-check of the tiny libraries has used; one feed: 4 at it, so a
#: one-feed library's campaign holds as many cut orders as a two-feed one's)
CAMPAIGN_TESTS = 4


def design_tests(model, tests_per_feed=None, width_mm=2.5):
    """A campaign design on the library's feeds: *tests_per_feed* tests at each (default
    CAMPAIGN_TESTS over the feeds, at least 1), in a cut order that is a fixed permutation (so a
    wear land's growth is not a feed trend)."""
    if tests_per_feed is None:
        tests_per_feed = max(1, CAMPAIGN_TESTS // len(model.feeds))
    n = len(model.feeds) * tests_per_feed
    orders = np.random.default_rng(0).permutation(n) + 1
    feeds = [float(f) for _ in range(tests_per_feed) for f in model.feeds]
    return [{"test_id": f"D{k + 1}", "feed_mm": f, "width_mm": width_mm, "cut_order": int(o)}
            for k, (f, o) in enumerate(zip(feeds, orders))]


def detection_limits(model, tests, packings, null_draws=gls.NULL_DRAWS, model_seeds=None, calibration=None,
                     null=gls.DEFAULT_NULL):
    """{K: {candidate: limit}} for a campaign of *tests* whose records each join K packings,
    the campaign made with the candidate at the limit (gls.design_detection_limit: its records
    scatter as the library's cuts at that value; Fc-Ft correlation dropped below
    MIN_SEEDS_FOR_CORRELATION seeds)."""
    # a 2 x 2 covariance from fewer than MIN_SEEDS_FOR_CORRELATION seeds is singular: then
    # the variances alone (Fc and Ft errors taken as uncorrelated)
    diagonal = len(model.seeds) < MIN_SEEDS_FOR_CORRELATION
    # measured rows: the threshold the loop would set (seed-split null); a projection to other
    # seeds has no measured splits of its own: the Gaussian null
    cal = (calibration or gls.calibrate(model, tests, design=null)) if model_seeds is None else None
    return {K: {e: lim for e, (lim, _) in d.items()}
            for K, d in design_curves(model, tests, packings, null_draws, model_seeds, cal, diagonal).items()}


def design_curves(model, tests, packings, null_draws=gls.NULL_DRAWS, model_seeds=None, calibration=None, diagonal=None):
    """{K: {candidate: (limit, power curve)}} (:func:`cutting.gls.design_power_curve` and the
    band rule's limit of it), each curve scanned once."""
    if diagonal is None:
        diagonal = len(model.seeds) < MIN_SEEDS_FOR_CORRELATION
    out = {}
    for K in packings:
        out[K] = {}
        for e in model.candidates:
            out[K][e] = gls.design_limit_and_curve(model, tests, e, K, diagonal, null_draws, model_seeds, calibration)
    return out


def power_table(model, tests, packings, power_at, calibration, null_draws=gls.NULL_DRAWS, curves=None):
    """Markdown lines: per K, each candidate's design limit, its highest power on the scan and
    where, and its power at the values *power_at* {candidate: [value, ...]} names (exactly there:
    :func:`cutting.gls.design_margin`)."""
    diagonal = len(model.seeds) < MIN_SEEDS_FOR_CORRELATION
    curves = curves or design_curves(model, tests, packings, null_draws, None, calibration, diagonal)
    head, rule = ["K"], ["---"]
    for e in model.candidates:
        vals = power_at.get(e, [])
        head += [f"{e} limit ({library.ARM_UNIT.get(e, '')}{'/cut' if e == 'wear_land' else ''})",
                 "highest power (at)"] + ([f"power at {' / '.join(f'{v:g}' for v in vals)}"] if vals else [])
        rule += ["---"] * (2 + bool(vals))
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(rule) + "|"]
    for K, d in curves.items():
        cells = [str(K)]
        for e in model.candidates:
            lim, curve = d[e]
            best = max(curve, key=lambda c: c[1]) if curve else None
            cells += [fmt_limit(model, tests, e, lim),
                      f"{gls.design_power(best[1]):.2f} ({abs(best[0]):.3g})" if best else "-"]
            vals = power_at.get(e, [])
            if vals:
                cells.append(" / ".join(f"{gls.design_power(gls.design_margin(model, tests, e, v, K, diagonal, null_draws, None, calibration)[1]):.2f}"
                                        for v in vals))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def per_seed_table(rows):
    """Markdown lines: every cut's Fc and Ft (N/mm) per arm, feed and seed, with each arm's
    median paired difference from the baseline and how many seeds it raised the force on.  The
    means and SDs above hide what a heavy tail or two kinds of cut look like; this shows them
    (tiny library: the 120 um wear land raises Ft at h 0.06 mm to 1.5-3 N/mm on most seeds,
    leaves four at the baseline's 0.02-0.55 and sends one to 22)."""
    cut = library.by_cell(rows)
    seeds = sorted({k[2] for k in cut})
    arms = list(dict.fromkeys([library.BASELINE] + [r["arm"] for r in rows]))      # the rows' order
    feeds = sorted({k[1] for k in cut})
    lines = ["", "Every cut (N/mm) by seed; median paired d and the seeds it is > 0 on: the arm minus the baseline "
             "on the same seed:", "",
             "| arm | h mm | force | " + " | ".join(str(s) for s in seeds) + " | median paired d | d > 0 |",
             "|---|---|---|" + "---|" * len(seeds) + "---|---|"]
    for arm in arms:
        for f in feeds:
            for force in ("Fc", "Ft"):
                key = f"{force}_N_per_mm"
                vals = [cut[(arm, f, s)][key] if (arm, f, s) in cut else None for s in seeds]
                if all(v is None for v in vals):
                    continue
                d = [v - cut[(library.BASELINE, f, s)][key] for v, s in zip(vals, seeds)
                     if v is not None and (library.BASELINE, f, s) in cut]
                tail = ("| | |" if arm == library.BASELINE or not d else
                        f"| {float(np.median(d)):+.2f} | {sum(x > 0 for x in d)} / {len(d)} |")
                lines.append(f"| {arm} | {f:g} | {force} | " + " | ".join("" if v is None else f"{v:.2f}" for v in vals)
                             + " " + tail)
    return lines


def markdown(folder, packings=(1, 4, 16), width_mm=2.5, projected_seeds=None, power_at=None, projection=True,
             confirm_seeds=None, tests_per_feed=None, estimate_at=None, per_seed=False, gate_record=RECORD_ARM,
             baseline_extension=None, null=gls.DEFAULT_NULL):
    design, rows = library.load(folder)
    resumed = library.resumed_note(rows)
    ext_rows = library.load_extension(design, baseline_extension) if baseline_extension else None
    if ext_rows and confirm_seeds:
        raise SpecError(f"--baseline-extension {baseline_extension}: the resampled DEM gate (--confirm-seeds) "
                        "draws the paired seeds' cuts alone; not defined with an extension (--no-baseline-extension)")
    candidates = sorted({a.effect for a in design.arms} - {library.BASELINE, gls.STRENGTH_EFFECT})
    for opt, named in (("--power-at", power_at), ("--estimate-at", estimate_at)):
        bad = sorted(set(named or {}) - set(candidates))
        if bad:
            raise SpecError(f"{opt}: '{bad[0]}' is not a candidate of {folder} ({', '.join(candidates)})")
    lines = [f"# Effect library {folder}", "",
             f"{len(rows)} cuts: preset {design.preset}, feeds {list(design.feeds_mm)} mm, "
             f"{design.speed_m_min:g} m/min, {design.duration_ms:g} ms, seeds {list(design.seeds)}."
             + (f" The detection limits below take the baseline extension {baseline_extension} "
                f"({len({r['seed'] for r in ext_rows})} more baseline seeds: its level and scatter; "
                "docs/loop.md section 3); the tables above are the library's own." if ext_rows else "")
             + (" " + resumed if resumed else ""), "",
             "| arm | h mm | n | Fc N/mm | Ft N/mm | seed SD Fc / Ft | paired dFc | paired dFt | paired SD dFc / dFt | "
             "r with baseline Fc / Ft | paired / unpaired variance Fc / Ft |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in library.summarise(rows):
        def pm(k):
            return (f"{r[k + '_N_per_mm']:+.2f} +- {r[k + '_se_N_per_mm']:.2f}" if k + "_N_per_mm" in r else "")
        paired = (f"{r.get('dFc_paired_sd_N_per_mm', math.nan):.2f} / {r.get('dFt_paired_sd_N_per_mm', math.nan):.2f}"
                  if "dFc_N_per_mm" in r else "")
        gain = (f"{r['Fc_r_with_baseline']:+.2f} / {r['Ft_r_with_baseline']:+.2f} | "
                f"{r['dFc_paired_over_unpaired_var']:.2f} / {r['dFt_paired_over_unpaired_var']:.2f}"
                if "Fc_r_with_baseline" in r else " | ")
        lines.append(f"| {r['arm']} | {r['feed_mm']:g} | {r['n']} | {r['Fc_mean_N_per_mm']:.2f} | "
                     f"{r['Ft_mean_N_per_mm']:.2f} | {r['Fc_sd_N_per_mm']:.2f} / {r['Ft_sd_N_per_mm']:.2f} | "
                     f"{pm('dFc')} | {pm('dFt')} | {paired} | {gain} |")
    if per_seed:
        lines += per_seed_table(rows)
    lines += ["", f"Packings a test's record must join for a mean within {TARGET_RSE:.0%} relative standard error "
              "(baseline seed-to-seed scatter of one cut):", "",
              "| h mm | seeds | Fc seed CV | K (Fc) | Ft seed CV | K (Ft) | Fc within-cut RSE | K | "
              "Ft within-cut RSE | K |", "|---|---|---|---|---|---|---|---|---|---|"]
    t = f"{TARGET_RSE:.0%}"
    for d in k_for_rse(rows):
        lines.append(f"| {d['feed_mm']:g} | {d['n_seeds']} | {d['Fc_cv']:.2f} | {d[f'Fc_K_for_{t}']} | "
                     f"{d['Ft_cv']:.2f} | {d[f'Ft_K_for_{t}']} | {d['Fc_within_rse']:.2f} | "
                     f"{d[f'Fc_K_within_for_{t}']} | {d['Ft_within_rse']:.2f} | {d[f'Ft_K_within_for_{t}']} |")
    try:
        model = gls.LibraryModel.from_library(rows, ext_rows)
    except SpecError as exc:
        lines += ["", f"No detection limits yet: {exc}."]
        return "\n".join(lines) + "\n"
    tests = design_tests(model, tests_per_feed=tests_per_feed, width_mm=width_mm)
    cal = gls.calibrate(model, tests, design=null)
    curves = design_curves(model, tests, packings, calibration=cal)
    lim = {K: {e: v[0] for e, v in d.items()} for K, d in curves.items()}
    if projected_seeds is None:
        projected_seeds = [f * len(model.seeds) for f in PROJECTED_SEED_FACTORS]
    null_text = (f"the threshold the loop sets: the larger of the Gaussian null x the inflation {cal.inflation:.2f} and "
                 f"the quantile of {len(cal.max_evidence)} seed splits ({null})" if cal.max_evidence else
                 "Gaussian null from the library's covariance (too few seeds to split)")
    lines += ["", f"Detection limits (80 % power, alpha {gls.ALPHA:g} per campaign over all candidates; {null_text}; "
              f"the campaign's records made with the effect, so "
              f"they scatter as the library's cuts at that value do"
              + ("; Fc and Ft errors uncorrelated, too few seeds for their correlation" if len(model.seeds)
                 < MIN_SEEDS_FOR_CORRELATION else "") + f") of a campaign of {len(tests)} tests, "
              f"{len(tests) // len(model.feeds)} per library feed, each record joining K packings, "
              f"model on {len(model.seeds)} paired seeds:", "",
              "| K | " + " | ".join(f"{e} ({library.ARM_UNIT.get(e, '')}{'/cut' if e == 'wear_land' else ''})"
                                   for e in model.candidates) + " |",
              "|---|" + "---|" * len(model.candidates)]
    for K, d in lim.items():
        lines.append(f"| {K} | " + " | ".join(fmt_limit(model, tests, e, d[e]) for e in model.candidates) + " |")
    if power_at:
        lines += ["", "Design power (the same campaigns; the limit is where the power stays >= 80 % up to the "
                  "library's largest level, cutting.gls.band_limit):", ""]
        lines += power_table(model, tests, packings, power_at, cal, curves=curves)
    if confirm_seeds:
        lines += keep_table(model, tests, packings, confirm_seeds, record=gate_record)
    if estimate_at:
        lines += estimate_table(model, tests, packings, estimate_at)
    if projection and not ext_rows:
        lines += design_projection(model, tests, packings, projected_seeds)
    else:
        if ext_rows:
            lines += ["", "No projection to more paired seeds: with a baseline extension the model's covariance "
                      "is not one seed set's scatter over its number."]
        lines += ["", BELOW_LEVEL_NOTE]
    return "\n".join(lines) + "\n"


#: resampled campaigns per keep-rate figure (binomial SE <= 0.011 at 2000)
KEEP_DRAWS = 2000


def _own_variances(model, tests, effect, level):
    """[seeds, 2n] each library cut's own batch-means variance (N^2) of every test's Fc and Ft,
    of the arm at *level* of *effect* (None: the baseline), at the test's feed."""
    se = model.base_se if effect is None else model.se_at(effect, level)
    if se is None:
        raise SpecError("effect library: its rows carry no per-cut standard errors (Fc_se_N_per_mm, "
                        "Ft_se_N_per_mm); --gate-record own needs them")
    return gls.variance_at_tests(model, tests, se ** 2)


def _confirmation_draws(model, tests, effect, level, packings, confirm_seeds, clean, draws, rng_seed,
                        own=None):
    """(note, iterator of (after [2n], before [2n], record y [2n], record variance [2n] or None)
    in N and N^2): the DEM confirmation of *effect* at library *level* on every test, resampled
    from the library's own cuts (see :func:`keep_rate`); *own* [seeds, 2n]: the record cuts'
    own variances (:func:`_own_variances`), a record's the mean of its K cuts' over K."""
    P0 = gls.contributions(model, tests).sum(axis=0)                   # [seeds, 2n] N
    P1 = gls.contributions(model, tests, effect, level=level).sum(axis=0)
    meas = P0 if clean else P1
    S, n = P0.shape[0], len(tests)
    if confirm_seeds < 1 or confirm_seeds + packings > S:
        raise SpecError(f"--confirm-seeds: {confirm_seeds} model seeds + {packings} packings per record must fit "
                        f"the library's {S} seeds (and confirm_seeds >= 1)")
    by_feed = {}
    for i, t in enumerate(tests):
        by_feed.setdefault(float(t["feed_mm"]), []).append(i)
    shared = any(len(ix) * packings > S - confirm_seeds for ix in by_feed.values())
    note = "tests of one feed share packings (too few library seeds for disjoint records)" if shared else ""

    def gen():
        rng = np.random.default_rng(rng_seed)
        for _ in range(draws):
            perm = rng.permutation(S)
            ms, rest = perm[:confirm_seeds], perm[confirm_seeds:]
            y = np.empty(2 * n)
            var = None if own is None else np.empty(2 * n)
            for ix in by_feed.values():
                pool = rng.permutation(rest)
                for j, i in enumerate(ix):
                    pick = (rng.choice(rest, packings, replace=False) if shared
                            else pool[j * packings:(j + 1) * packings])
                    y[2 * i:2 * i + 2] = meas[pick, 2 * i:2 * i + 2].mean(axis=0)
                    if own is not None:
                        var[2 * i:2 * i + 2] = own[pick, 2 * i:2 * i + 2].mean(axis=0) / packings
            yield P1[ms].mean(axis=0), P0[ms].mean(axis=0), y, var
    return note, gen()


def _gate_draws(model, tests, effect, level, packings, confirm_seeds, clean, draws, rng_seed, record=RECORD_ARM):
    """(keep rate, halving rate, note) over one set of :func:`_confirmation_draws`: the gate's
    verdict (:func:`keep_rate`) and the error halving (:func:`halving_rate`) of every draw."""
    from .library_loop import confirms, gate_variance, mape, weighted_sse
    if record not in RECORD_RULES:
        raise SpecError(f"--gate-record: {record!r} is not one of {', '.join(RECORD_RULES)}")
    own = _own_variances(model, tests, None if clean else effect, level) if record == RECORD_OWN else None
    note, it = _confirmation_draws(model, tests, effect, level, packings, confirm_seeds, clean, draws, rng_seed, own)
    idx = range(len(tests))
    record_arm = None if clean else model.values_at(effect, level)
    cut_var = gls.per_cut_variance(model, tests)
    arm_var = gate_variance(gls.per_cut_variance(model, tests, record_arm) / packings, cut_var, confirm_seeds)

    def err(p, y, var):
        return {"weighted_sse": weighted_sse(p, y, var, idx)}
    kept = halved = 0
    for after, before, y, rec_var in it:
        var = arm_var if rec_var is None else gate_variance(rec_var, cut_var, confirm_seeds)
        kept += confirms(err(after, y, var), err(before, y, var))
        halved += mean_mape(mape(after, y, idx)) <= ERROR_RATIO * mean_mape(mape(before, y, idx))
    return kept / draws, halved / draws, note


def _binomial(rate, draws):
    return rate, math.sqrt(rate * (1 - rate) / draws)


def gate_rates(model, tests, effect, level, packings, confirm_seeds, draws=KEEP_DRAWS, rng_seed=0, record=RECORD_ARM):
    """((keep rate, SE), (halving rate, SE), note) of a true effect at library *level*, from one
    set of draws: :func:`keep_rate` and :func:`halving_rate` at once."""
    kept, halved, note = _gate_draws(model, tests, effect, level, packings, confirm_seeds, False, draws, rng_seed,
                                     record)
    return _binomial(kept, draws), _binomial(halved, draws), note


def keep_rate(model, tests, effect, level, packings, confirm_seeds, clean=False, draws=KEEP_DRAWS, rng_seed=0,
              record=RECORD_ARM):
    """(rate, binomial SE, note): how often the loop's DEM-confirmation gate
    (:func:`cutting.library_loop.confirms`: the noise-weighted squared error, all tests
    training, each force weighted by its record's variance -- one cut's of the arm the record
    is made of, over K, the library's stand-in for the batch-means variance the loop takes from
    a real record -- plus one baseline cut's over the confirmation's seeds) keeps an effect confirmed exactly at library *level* of *effect* on every test,
    resampled from the library's own cuts: per draw, *confirm_seeds* seeds are the model's
    (baseline and effect arm, paired, as the confirmation cuts them); every test's measured
    record is the mean of *packings* other seeds of the effect arm (*clean*: of the baseline,
    the rate at which a wrong effect at that level passes the gate).  Tests at one feed take
    disjoint seeds while the library has enough, otherwise they share some (the note says so).
    Not modelled: the strength update (s = 1 in both arms) and the estimate's own error (the
    gate sees the effect at its true level), so for a true effect this is the gate's rate at
    best; a wear land is put on every test at the level, not grown with the cut order.  *record*
    (RECORD_RULES): the record's variance the gate is given -- RECORD_ARM the arm's per-cut
    scatter over K as above, RECORD_OWN the drawn cuts' own batch-means variances over K."""
    kept, _, note = _gate_draws(model, tests, effect, level, packings, confirm_seeds, clean, draws, rng_seed, record)
    return (*_binomial(kept, draws), note)


def halving_rate(model, tests, effect, level, packings, confirm_seeds, draws=KEEP_DRAWS, rng_seed=0):
    """(rate, binomial SE): how often the confirmation cuts of a true effect at library *level*
    bring the mean of the Fc and Ft MAPEs over all tests to at most ERROR_RATIO of the
    baseline's (the loop-check's "error after <= half"), on the draws of :func:`keep_rate`:
    the record's own scatter and the model seeds' set a floor under the error after, so this
    is about the best that column can do (the effect at its true value; the real loop fits its
    estimate and strength to the same record, which may do a little better)."""
    return _binomial(_gate_draws(model, tests, effect, level, packings, confirm_seeds, False, draws, rng_seed)[1],
                     draws)


def keep_table(model, tests, packings, confirm_seeds, draws=KEEP_DRAWS, record=RECORD_ARM):
    """Markdown lines: the confirmation gate's keep rate (:func:`keep_rate`) at every library
    level of every candidate, per K: the effect true, and a clean record (a wrong effect);
    *record*: the record variance the resampled gate is given (RECORD_RULES)."""
    lines = ["", f"DEM confirmation gate (an effect over the threshold is kept only if its cuts on "
             f"{confirm_seeds} model seed(s) lower the noise-weighted squared error of the training forces): keep rate "
             f"resampled from the library's cuts, the effect confirmed at its true level on every test, "
             f"{draws} draws (SE <= {0.5 / math.sqrt(draws):.3f}); not modelled: the strength update and the "
             "estimate's error, so for a true effect the rate at best. Over the threshold x this rate is "
             "about the share of campaigns that name the effect. Last column: how often the true effect's "
             "cuts bring the mean of the Fc and Ft MAPEs to half the baseline's or less (halving_rate), the "
             "best the loop-check's \"error after <= half\" can about do. A record's variance in the gate: "
             + ("the drawn cuts' own batch-means variances over K, as the loop's gate under the own rule takes "
                "a record's (--gate-record own):" if record == RECORD_OWN else
                "one cut's seed-to-seed scatter of the arm it is made of, over K (--gate-record arm):"), "",
             "| K | effect level | kept, effect true | kept, clean record | error halved, effect true |",
             "|---|---|---|---|---|"]
    notes = set()
    for K in packings:
        for e in model.candidates:
            for lv in model.levels[e]:
                (t, _), (h, _), n1 = gate_rates(model, tests, e, lv, K, confirm_seeds, draws=draws, record=record)
                c, _, n2 = keep_rate(model, tests, e, lv, K, confirm_seeds, clean=True, draws=draws, record=record)
                notes |= {f"K = {K}: {n}" for n in (n1, n2) if n}
                lines.append(f"| {K} | {e}={lv:g} {library.ARM_UNIT.get(e, '')} | {t:.2f} | {c:.2f} | {h:.2f} |")
    return lines + [f"({n})" for n in sorted(notes)]


def estimate_table(model, tests, packings, estimate_at, draws=gls.ESTIMATE_DRAWS):
    """Markdown lines: per K and named value, the loop's estimates on campaigns drawn from the
    model's own Gaussian (:func:`cutting.gls.estimate_draws`): median, interquartile range and
    the share within the loop-check's tolerance of the truth (cutting.scores.PARAM_TOL),
    about the best its "value within" can do (the real loop fits the same record)."""
    lines = ["", f"The estimate where the model's own assumptions hold (Gaussian campaigns from the library's "
             f"covariance, the effect at the value, {draws} draws; cutting.gls.estimate_draws): its bias and "
             f"spread, and the share within {tol_text()} of the truth, about the best the loop-check's score "
             "can be:", "",
             f"| K | effect = value | median estimate | interquartile range | within {tol_text()} |",
             "|---|---|---|---|---|"]
    for K in packings:
        for e, values in estimate_at.items():
            for v in values:
                lo, med, hi, within = spread(gls.estimate_draws(model, tests, e, v, K, draws), v)
                lines.append(f"| {K} | {e}={v:g} | {med:.3g} | {lo:.3g}-{hi:.3g} | {within:.2f} |")
    return lines


def parse_power_at(items, option="--power-at"):
    """['edge_radius=10,20,39'] -> {'edge_radius': [10.0, 20.0, 39.0]} (one line naming the bad
    item and its *option*; the names are checked against the library in :func:`markdown`)."""
    out = {}
    for it in items or []:
        name, sep, vals = it.partition("=")
        name = name.strip()
        try:
            values = [float(v) for v in vals.split(",") if v.strip()]
        except ValueError:
            values = []
        if not sep or not values:
            raise SpecError(f"{option}: '{it}' must be NAME=V1,V2,...")
        out[name] = values
    return out


def fmt_limit(model, tests, effect, value):
    """A limit for the tables: marked * when it lies below the library's smallest level of the
    effect (per cut of the largest cut order for a wear land): there the signature is a straight
    line from zero, not a measured level."""
    if not math.isfinite(value):
        return "inf"
    return f"{value:.3g}" + ("*" if value < min(model.levels[effect]) / model.per_cut(effect, tests) else "")


BELOW_LEVEL_NOTE = ("* below the library's smallest level of that effect: the signature there is interpolated "
                    "linearly from zero, not measured; a level that small must be cut before such a limit is claimed.")
#: model seed counts of the design projection (x the library's own)
PROJECTED_SEED_FACTORS = (2, 4)


def design_projection(model, tests, packings, seeds):
    """Markdown lines: the detection limits a library of S' seeds would give (the model's
    covariance scaled by S / S', the per-seed scatter as measured), with the cuts each design
    costs: S' x arms x feeds for the library, tests x K per campaign."""
    n_arms = 1 + sum(len(v) for v in model.levels.values())          # baseline + every arm
    lines = ["", f"Projection (not measured: the model's covariance scaled from {len(model.seeds)} seeds to S', "
             "per-seed scatter as measured here; Gaussian null, no seed splits of its own, so these limits are "
             "optimistic beside the measured rows; library cuts = S' x arms x feeds, campaign cuts = tests x K):", "",
             "| model seeds S' | library cuts | K | campaign cuts | " + " | ".join(model.candidates) + " |",
             "|---|---|---|---|" + "---|" * len(model.candidates)]
    for S in seeds:
        lim = detection_limits(model, tests, packings, model_seeds=S)
        for K, d in lim.items():
            lines.append(f"| {S} | {S * n_arms * len(model.feeds)} | {K} | {len(tests) * K} | "
                         + " | ".join(fmt_limit(model, tests, e, d[e]) for e in model.candidates) + " |")
    return lines + ["", BELOW_LEVEL_NOTE]


def _main(argv=None):
    from slipcast.cli_util import OneLineParser
    ap = OneLineParser(prog="cutting.library_report")
    ap.add_argument("library")
    ap.add_argument("--packings", default="1,4,16", help="comma-separated K values for the detection limits")
    ap.add_argument("--width-mm", type=float, default=2.5)
    ap.add_argument("--tests-per-feed", type=int, default=None,
                    help="tests per library feed of the campaign design (cut orders 1 ... tests, a fixed permutation; "
                         f"default {CAMPAIGN_TESTS} tests over the feeds)")
    ap.add_argument("--power-at", action="append", metavar="NAME=V1,V2,...",
                    help="the design power at these values of a candidate (may be given more than once)")
    ap.add_argument("--no-projection", dest="projection", action="store_false",
                    help="leave out the projection to more model seeds (its curves are most of the run time)")
    ap.add_argument("--confirm-seeds", type=int, default=None, metavar="N",
                    help="the keep rate of the loop's DEM-confirmation gate with N model seeds (resampled)")
    ap.add_argument("--gate-record", choices=RECORD_RULES, default=RECORD_ARM,
                    help="the record variance the resampled DEM gate is given (--confirm-seeds): the arm's "
                         "per-cut scatter over K, or the drawn cuts' own batch-means variances, as the loop's gate "
                         "takes under the own rule")
    ap.add_argument("--estimate-at", action="append", metavar="NAME=V1,V2,...",
                    help="the loop's estimate (median, spread, share within the loop-check's tolerance) at these values, "
                         "from the model's own noise")
    library.add_extension_options(ap, "the detection limits")
    ap.add_argument("--null", choices=gls.NULL_DESIGNS, default=gls.DEFAULT_NULL,
                    help="the seed-split null that sets the loop's threshold (default random_halves, "
                         "docs/preregistered.md, test 18; halves: the lexicographic null of the tables made before)")
    ap.add_argument("--per-seed", action="store_true",
                    help="every cut's forces by seed, with each arm's median paired difference (tails, two kinds of cut)")
    args = ap.parse_args(argv)
    args.baseline_extension = library.resolve_extension(args.library, args.baseline_extension)
    try:
        ks = [int(k) for k in args.packings.split(",") if k.strip()]
    except ValueError:
        raise SpecError(f"--packings: not a comma-separated list of integers ({args.packings!r})") from None
    if not ks or min(ks) < 1:
        raise SpecError(f"--packings: every K must be >= 1 (got {args.packings!r})")
    if args.tests_per_feed is not None and args.tests_per_feed < 1:
        raise SpecError(f"--tests-per-feed must be an integer >= 1 (got {args.tests_per_feed})")
    if args.confirm_seeds is not None and args.confirm_seeds < 1:
        raise SpecError(f"--confirm-seeds must be an integer >= 1 (got {args.confirm_seeds})")
    power_at = parse_power_at(args.power_at)
    estimate_at = parse_power_at(args.estimate_at, option="--estimate-at")
    sys.stdout.write(markdown(args.library, ks, args.width_mm, power_at=power_at, projection=args.projection,
                              confirm_seeds=args.confirm_seeds, tests_per_feed=args.tests_per_feed,
                              estimate_at=estimate_at, per_seed=args.per_seed, gate_record=args.gate_record,
                              baseline_extension=args.baseline_extension, null=args.null))
    return 0


if __name__ == "__main__":
    from slipcast.cli_util import main_guard
    sys.exit(main_guard(_main, "cutting.library_report")())
