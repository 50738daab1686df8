"""The noise-aware residual test (cutting.gls) on a toy cutting model.

The toy is deliberately NOT the loop's picture of the effects: its edge effect
decays with the feed (exp(-h/h0)), its wear effect grows as VB^1.4, its strength
response is F ~ s^0.8, its packing scatter is lognormal with correlated Fc/Ft, and
every simulated cut draws fresh noise.  The library and the campaigns never share a
seed.  The pass marks are first-principles ones: the false-alarm rate the test is
built for (ALPHA, with three binomial standard errors of slack for the number of
campaigns tried) and the power the detection limit is defined at (POWER).
"""
import math

import numpy as np
import pytest

from cutting import gls

FEEDS = (0.03, 0.06)
TEST_FEEDS = (0.03, 0.045, 0.06, 0.03, 0.06)
CUT_ORDER = (3, 1, 5, 2, 4)
WIDTH_MM = 2.5
LIB_SEEDS = 8
EDGE_LEVELS = (30.0, 60.0)
WEAR_LEVEL = 40.0
STRENGTH_LEVEL = 1.2


class Toy:
    """Mean forces per unit width (N/mm) of one cut: baseline power laws, seed scatter
    (lognormal, Fc/Ft correlated 0.5), per-cut noise, edge and wear effects of their own shapes."""
    SEED_CV, CUT_CV, RHO = 0.15, 0.05, 0.5

    def __init__(self, rng):
        self.rng = rng
        self.seed_dev = {}

    def _seed(self, seed, h):
        key = (seed, h)
        if key not in self.seed_dev:
            z = self.rng.multivariate_normal([0, 0], [[1, self.RHO], [self.RHO, 1]])
            self.seed_dev[key] = np.exp(self.SEED_CV * z - self.SEED_CV ** 2 / 2)
        return self.seed_dev[key]

    def cut(self, seed, h, edge=0.0, vb=0.0, s=1.0):
        fc, ft = 40.0 * h ** 0.7 * s ** 0.8, 9.0 * h ** 0.3 * s ** 0.8
        edge_ft = 0.06 * edge * math.exp(-h / 0.04)          # ploughing fades as the feed grows
        wear_ft = 0.004 * vb ** 1.4
        base = np.array([fc, ft]) * self._seed(seed, h)
        noise = np.exp(self.CUT_CV * self.rng.standard_normal(2))
        return base * noise + np.array([0.3 * edge_ft + 0.2 * wear_ft, edge_ft + wear_ft])


def toy_library(toy, first_seed=5001):
    rows = []
    arms = [("baseline", "baseline", 0.0)] + [(f"edge_radius={l:g}", "edge_radius", l) for l in EDGE_LEVELS] + \
        [(f"wear_land={WEAR_LEVEL:g}", "wear_land", WEAR_LEVEL), (f"strength_scale={STRENGTH_LEVEL:g}",
                                                                  "strength_scale", STRENGTH_LEVEL)]
    for s in range(first_seed, first_seed + LIB_SEEDS):
        for name, eff, lv in arms:
            for h in FEEDS:
                kw = {"edge": lv} if eff == "edge_radius" else {"vb": lv} if eff == "wear_land" else \
                    {"s": lv} if eff == "strength_scale" else {}
                fc, ft = toy.cut(s, h, **kw)
                rows.append({"arm": name, "effect": eff, "level": lv, "feed_mm": h, "seed": s,
                             "Fc_N_per_mm": fc, "Ft_N_per_mm": ft})
    return gls.LibraryModel.from_rows(rows)


def toy_tests():
    return [{"test_id": f"T{k}", "feed_mm": h, "width_mm": WIDTH_MM, "cut_order": n}
            for k, (h, n) in enumerate(zip(TEST_FEEDS, CUT_ORDER))]


def toy_campaign(toy, tests, k_packings, edge=0.0, wear_per_cut=0.0, first_seed=1):
    """Measured means and covariances: each test the mean of K cuts on its own packings."""
    out, seed = {}, first_seed
    for t in tests:
        cuts = np.array([toy.cut(seed + j, t["feed_mm"], edge=edge, vb=wear_per_cut * t["cut_order"])
                         for j in range(k_packings)]) * t["width_mm"]
        seed += k_packings
        out[t["test_id"]] = {"Fc_N": cuts[:, 0].mean(), "Ft_N": cuts[:, 1].mean(),
                             "cov_N2": np.cov(cuts, rowvar=False) / k_packings}
    return out


#: campaign r draws its packings from seeds 1 + CAMPAIGN_SEED_STRIDE r ...: never a library seed
CAMPAIGN_SEED_STRIDE = 100


@pytest.fixture(scope="module")
def lib():
    """One toy library and its measured null (the seed splits), as a user has one library."""
    toy = Toy(np.random.default_rng(11))
    model = toy_library(toy)
    tests = toy_tests()
    return toy, model, tests, gls.calibrate(model, tests)


def run(lib, rep, k=6, edge=0.0, wear=0.0, draws=1000):
    toy, model, tests, cal = lib
    toy.rng = np.random.default_rng(10_000 + rep)          # every simulated cut draws fresh noise
    meas = toy_campaign(toy, tests, k, edge=edge, wear_per_cut=wear, first_seed=1 + CAMPAIGN_SEED_STRIDE * rep)
    return gls.test_campaign(model, tests, meas, calibration=cal, null_draws=draws,
                             rng=np.random.default_rng(rep))


def binomial_slack(p, n):
    return 3 * math.sqrt(p * (1 - p) / n)


def _limit(lib, effect):
    return next(c["detection_limit"] for c in run(lib, 0)["candidates"] if c["name"] == effect)


def test_the_seed_splits_measure_a_null_near_its_noise(lib):
    cal = lib[3]
    assert len(cal.max_evidence) >= 35
    assert 0.5 < np.mean(cal.chi2_per_dof) < 2.0, cal.chi2_per_dof


def test_clean_campaigns_alarm_at_most_at_the_design_rate(lib):
    n = 40
    reps = [run(lib, 1 + k) for k in range(n)]
    alarms = sum(r["effect_found"] is not None for r in reps)
    assert alarms / n <= gls.ALPHA + binomial_slack(gls.ALPHA, n), alarms
    assert all(r["false_alarm_rate"] <= gls.ALPHA + 1e-9 for r in reps)


def test_an_edge_twice_its_detection_limit_is_found_named_and_measured(lib):
    lim = _limit(lib, "edge_radius")
    assert math.isfinite(lim) and lim > 0
    n = 20
    reps = [run(lib, 41 + k, edge=2 * lim) for k in range(n)]
    named = [r["effect_found"] for r in reps if r["effect_found"] and r["effect_found"]["name"] == "edge_radius"]
    assert len(named) / n >= gls.POWER - binomial_slack(gls.POWER, n), len(named)
    rel = np.median([abs(e["value"] - 2 * lim) / (2 * lim) for e in named])
    assert rel <= 0.25, rel


def test_a_second_candidate_over_the_threshold_is_not_called_found_beside_the_first(lib):
    """A strong edge lifts Ft so far that the wear land's signature, fitted alone, passes the
    threshold too (on this toy at 4 x the edge's limit, every time): only the strongest is found,
    the other is said to be over the threshold alone, not tested beside it.  Its own library:
    the module's toy draws packing deviations lazily, so what it gives depends on test order."""
    toy = Toy(np.random.default_rng(11))
    model, tests = toy_library(toy), toy_tests()
    own = (toy, model, tests, gls.calibrate(model, tests))
    lim = _limit(own, "edge_radius")
    for k in range(4):
        r = run(own, 41 + k, edge=4 * lim)
        assert r["effect_found"]["name"] == "edge_radius"
        wear = next(c for c in r["candidates"] if c["name"] == "wear_land")
        assert wear["evidence"] > r["threshold"], wear      # the situation this test is about
        assert wear["call"] == gls.OVERLAP_CALL.format(best="edge_radius")


def test_a_wear_land_well_above_its_limit_is_named_wear_not_edge(lib):
    lim = _limit(lib, "wear_land")
    assert math.isfinite(lim)
    n = 15
    reps = [run(lib, 61 + k, wear=2 * lim) for k in range(n)]
    found = [r["effect_found"]["name"] for r in reps if r["effect_found"]]
    assert len(found) / n >= gls.POWER - binomial_slack(gls.POWER, n), found
    assert found.count("wear_land") / len(found) >= gls.POWER - binomial_slack(gls.POWER, len(found)), found


def test_an_effect_well_below_its_limit_is_called_below_the_limit(lib):
    lim = _limit(lib, "edge_radius")
    n = 15
    reps = [run(lib, 76 + k, edge=0.3 * lim) for k in range(n)]
    calls = [next(c["call"] for c in r["candidates"] if c["name"] == "edge_radius") for r in reps]
    # at 0.3 x the limit the power is far below POWER: findings stay rare
    overlap = gls.OVERLAP_CALL.format(best="wear_land")           # the only other candidate
    over = [c for c in calls if c in ("found", overlap)]
    assert len(over) / n <= 1 - gls.POWER + binomial_slack(1 - gls.POWER, n), calls
    assert calls.count("below the detection limit") > n / 2, calls


def _edge_evidence(lib, meas):
    toy, model, tests, cal = lib
    r = gls.test_campaign(model, tests, meas, calibration=cal, null_draws=200, rng=np.random.default_rng(0))
    return next(c["evidence"] for c in r["candidates"] if c["name"] == "edge_radius")


def test_evidence_grows_with_the_signal_and_falls_when_the_noise_grows(lib):
    """On common random numbers (the same packings and noise draws): a larger edge gives more
    evidence; the same data with a larger declared measurement covariance gives less."""
    toy, model, tests, cal = lib
    lim = _limit(lib, "edge_radius")
    signal = []
    for f in (1.0, 2.0, 3.0):
        toy.rng = np.random.default_rng(123)
        signal.append(_edge_evidence(lib, toy_campaign(toy, tests, 6, edge=f * lim, first_seed=4001)))
    assert signal[0] < signal[1] < signal[2], signal
    toy.rng = np.random.default_rng(123)
    meas = toy_campaign(toy, tests, 6, edge=2 * lim, first_seed=4001)
    noisy = [_edge_evidence(lib, {k: dict(v, cov_N2=v["cov_N2"] * c) for k, v in meas.items()})
             for c in (1.0, 4.0, 16.0)]
    assert noisy[0] > noisy[1] > noisy[2], noisy


def test_a_feed_outside_the_library_is_refused_naming_the_test(lib):
    model = lib[1]
    with pytest.raises(gls.SpecError, match="test 'X'.*outside"):
        model.feed_weights({"test_id": "X", "feed_mm": 0.1})


def test_over_fresh_libraries_the_false_alarm_rate_holds_too():
    """The rate a user meets who builds one library: each campaign judged with its own library
    and its own seed-split null (20 libraries, 35 splits each); the thresholds' spread is what
    the cutting.gls docstring quotes."""
    n, alarms, thresholds = 20, 0, []
    for k in range(n):
        toy = Toy(np.random.default_rng(500 + k))
        model, tests = toy_library(toy), toy_tests()
        cal = gls.calibrate(model, tests, max_splits=35)
        r = gls.test_campaign(model, tests, toy_campaign(toy, tests, 6, first_seed=1), calibration=cal,
                              null_draws=800, rng=np.random.default_rng(k))
        alarms += r["effect_found"] is not None
        thresholds.append(r["threshold"])
    print(f"thresholds {min(thresholds):.1f}-{max(thresholds):.1f}, {alarms} false alarms in {n}")
    assert alarms / n <= gls.ALPHA + binomial_slack(gls.ALPHA, n), alarms


def test_the_detection_limit_is_where_the_power_stays_up_to_the_largest_level():
    """A limit promises every larger value: a power curve that passes at a small value, dips and
    passes again (an interpolated stretch below the first level; an edge that ploughs) gives the
    start of the band that reaches the largest level; when that level falls short, the first
    passing value of the extrapolated stretch beyond it; inf when there is none."""
    z = gls.Z_POWER
    dip = [(3, z - 1), (6, z + 1), (9, z - 0.2), (12, z + 0.1), (15, z + 2), (20, z + 0.5), (25, z - 3)]
    assert gls.band_limit(dip, top=20) == 12
    assert gls.band_limit(dip, top=25) == math.inf                   # the largest level falls short
    assert gls.band_limit(dip[:3], top=9) == math.inf
    beyond = [(5, z - 1), (10, z - 0.5), (12, z - 0.1), (14, z + 0.3), (16, z - 0.2)]
    assert gls.band_limit(beyond, top=10) == 14                     # extrapolated: the first that passes
    signed = [(-x, m) for x, m in dip] + [(30, z + 1)]
    assert gls.band_limit(signed, top=20) == 12                      # each sign on its own
    assert gls.band_limit([(5, z + 1)], top=5, power_z=z + 2) == math.inf


def test_a_record_between_two_levels_scatters_as_they_do_not_as_their_average():
    """Two arms whose cuts scatter independently (SD 1 N/mm each, uncorrelated across seeds):
    a record half-way between them must be given their variance, not the quarter-plus-quarter
    of the per-seed average (the artefact that once made a power spike between levels)."""
    from cutting import library
    rng = np.random.default_rng(21)
    S = 40
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"), library.Arm("edge_radius", 10.0),
                                   library.Arm("edge_radius", 20.0)), seeds=tuple(range(1001, 1001 + S)))
    rows = []
    for a, f, s, sp in library.cells(design):
        rows.append({"arm": a.name, "effect": a.effect, "level": a.level, "feed_mm": f, "seed": s,
                     "spec_hash": sp.hash, "Fc_N_per_mm": 2.0 + a.level / 10 + rng.standard_normal(),
                     "Ft_N_per_mm": 1.0 + a.level / 10 + rng.standard_normal()})
    model = gls.LibraryModel.from_rows(rows)
    assert model.bracket("edge_radius", 15.0) == [(0.5, 10.0), (0.5, 20.0)]
    assert model.bracket("edge_radius", 30.0) == [(0.0, 10.0), (1.0, 20.0)]        # past the last level: its own
    tests = [{"test_id": "A", "feed_mm": 0.03, "width_mm": 1.0, "cut_order": 1}]
    var = [gls.record_covariance(model, tests, 1, "edge_radius", x)[0, 0] for x in (10.0, 15.0, 20.0)]
    assert var[1] == pytest.approx(0.5 * (var[0] + var[2]))
    mixed = np.var(model.values_at("edge_radius", 15.0)[:, 0, 0], ddof=1)        # the per-seed average's
    assert mixed < 0.7 * var[1]                                                     # about half of it


def _rows_with_se(n_seeds=10):
    """Baseline and one edge arm on *n_seeds* seeds, each row with its own standard errors."""
    rng = np.random.default_rng(31)
    rows = []
    for s in range(9001, 9001 + n_seeds):
        for name, eff, lv in (("baseline", "baseline", 0.0), ("edge_radius=30", "edge_radius", 30.0)):
            for h in FEEDS:
                fc, ft = 40.0 * h ** 0.7 * (1 + 0.01 * lv), 9.0 * h ** 0.3 * (1 + 0.02 * lv)
                rows.append({"arm": name, "effect": eff, "level": lv, "feed_mm": h, "seed": s,
                             "Fc_N_per_mm": fc * rng.lognormal(0, 0.2), "Ft_N_per_mm": ft * rng.lognormal(0, 0.2),
                             "Fc_se_N_per_mm": 0.1 * (s - 9000), "Ft_se_N_per_mm": 0.05 * (s - 9000)})
    return rows


def test_the_model_keeps_each_baseline_cuts_own_error_through_subsets_and_groups():
    model = gls.LibraryModel.from_rows(_rows_with_se())
    assert model.base_se.shape == model.base.shape and model.base_se[2, 1, 0] == pytest.approx(0.3)
    sub = model.subset([9004, 9002])
    assert sub.base_se[:, 0, 1] == pytest.approx([0.2, 0.1])
    g = model.grouped(2)                                  # the mean of two cuts: sqrt(se1^2 + se2^2) / 2
    assert g.base_se[1, 0, 0] == pytest.approx(math.hypot(0.3, 0.4) / 2)
    bare = [{k: v for k, v in r.items() if "_se_" not in k} for r in _rows_with_se()]
    assert gls.LibraryModel.from_rows(bare).base_se is None


def test_the_null_at_the_design_gives_each_test_one_seeds_cut_and_its_own_error():
    model = gls.LibraryModel.from_rows(_rows_with_se())
    tests = [{"test_id": f"R{k}", "feed_mm": h, "width_mm": WIDTH_MM, "cut_order": k + 1}
             for k, h in enumerate((0.03, 0.06, 0.03, 0.06))]
    meas = gls._pseudo_records(model, tests, [9003, 9005, 9007, 9010])
    j = model.seeds.index(9005)
    assert meas["R1"]["Fc_N"] == pytest.approx(WIDTH_MM * model.base[j, 1, 0])
    assert np.allclose(meas["R1"]["cov_N2"], np.diag((WIDTH_MM * np.array([0.5, 0.25])) ** 2))
    splits = gls._record_splits(model.seeds, 4, 30)
    assert len({tuple(s) for s in splits}) == 30 and not all(model.seeds[0] in s for s in splits)
    chi, T = gls.split_null(model, tests, max_splits=12, points=9, design=gls.NULL_RECORDS)
    assert len(chi) == len(T) == 12 and np.all(T >= 0)
    with pytest.raises(gls.SpecError, match="leave 2 for the model"):
        gls.split_null(model.subset(list(model.seeds[:6])), tests, design=gls.NULL_RECORDS)
    bare = gls.LibraryModel.from_rows([{k: v for k, v in r.items() if "_se_" not in k} for r in _rows_with_se()])
    with pytest.raises(gls.SpecError, match="no per-cut standard errors"):
        gls.split_null(bare, tests, design=gls.NULL_RECORDS)
