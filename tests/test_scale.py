"""The test on the asinh scale (cutting.scale): transform, delta method, refusals, and the
test itself on a heavy-tailed toy.

The toy is neither the loop's picture of an effect nor tests/test_gls.py's toy: its packing
scatter is lognormal with a rare jam (a Pareto-sized excursion on one cut in five), its edge
adds thrust as (r / 60 um)^1.3, fading as h^-0.5 and ploughing more on some packings than on
others (a lognormal factor per cut), and a record's own error grows with its mean (a constant
coefficient of variation, as a skewed record's batch means do).  Campaigns are one cut per
test (K = 1, the case the scale matches exactly) on seeds the library never uses.  Pass marks
are the issue's and the test's own: the estimate within PARAM_TOL of the truth, false alarms
at most ALPHA plus three binomial standard errors.
"""
import math

import numpy as np
import pytest

from cutting import gls, scale
from cutting.scores import PARAM_TOL
from slipcast.errors import SpecError

FEEDS = (0.03, 0.06)
WIDTH_MM = 2.5
LIB_SEEDS = 24
EDGE_LEVELS = (30.0, 60.0)
#: the toy's record error: one coefficient of variation of a record's mean, from its own history
RECORD_CV = 0.35
#: campaigns per case in the statistical test (enough to read a median and a 5 % rate roughly)
CAMPAIGNS = 20


class HeavyToy:
    """One cut's steady mean forces (N/mm) on packing *seed*: heavy-tailed, fresh per cut."""
    SEED_SIGMA, JAM_P, JAM_ALPHA = 0.3, 0.2, 1.5

    def __init__(self, rng):
        self.rng = rng

    def cut(self, h, edge=0.0):
        lvl = math.exp(self.SEED_SIGMA * self.rng.standard_normal() - self.SEED_SIGMA ** 2 / 2)
        jam = 1.0 + (self.rng.pareto(self.JAM_ALPHA) if self.rng.random() < self.JAM_P else 0.0)
        fc = 30.0 * h ** 0.8 * lvl * jam
        ft = 0.25 * fc * math.exp(0.2 * self.rng.standard_normal())
        plough = 2.0 * (edge / 60.0) ** 1.3 * (0.03 / h) ** 0.5 * math.exp(0.5 * self.rng.standard_normal())
        return fc + 0.3 * plough, ft + plough


def toy_library(toy):
    rows = []
    for s in range(7001, 7001 + LIB_SEEDS):
        for name, lv in [("baseline", 0.0)] + [(f"edge_radius={l:g}", l) for l in EDGE_LEVELS]:
            for h in FEEDS:
                fc, ft = toy.cut(h, edge=lv)
                rows.append({"arm": name, "effect": "baseline" if lv == 0 else "edge_radius", "level": lv,
                             "feed_mm": h, "seed": s, "Fc_N_per_mm": fc, "Ft_N_per_mm": ft})
    return gls.LibraryModel.from_rows(rows)


def toy_tests():
    return [{"test_id": f"H{k}", "feed_mm": h, "width_mm": WIDTH_MM, "cut_order": k + 1}
            for k, h in enumerate((0.03, 0.06, 0.03, 0.06))]


def toy_campaign(toy, tests, edge=0.0):
    out = {}
    for t in tests:
        F = np.array(toy.cut(t["feed_mm"], edge=edge)) * t["width_mm"]
        out[t["test_id"]] = {"Fc_N": F[0], "Ft_N": F[1], "cov_N2": np.diag((RECORD_CV * np.abs(F)) ** 2)}
    return out


def test_the_scale_is_asinh_of_the_baseline_median_and_takes_negative_thrust():
    model = toy_library(HeavyToy(np.random.default_rng(3)))
    ref = scale.reference(model)
    assert np.allclose(ref, np.median(model.base, axis=0))
    z = scale.to_scale(np.array([[-0.09, 0.0, 1.0]]).T * np.ones((1, 2)), ref[0])
    assert np.all(np.isfinite(z)) and np.all(np.diff(z, axis=0) > 0) and np.allclose(z[1], 0.0)
    zm = scale.transform_model(model)
    assert np.allclose(np.sinh(zm.base) * ref, model.base)
    assert np.allclose(np.sinh(zm.arms["edge_radius"]) * ref, model.arms["edge_radius"])


def test_the_strength_direction_on_the_scale_is_dz_dlns():
    model = toy_library(HeavyToy(np.random.default_rng(4)))
    ref = scale.reference(model)
    tests = [{**t, "width_mm": 1.0} for t in toy_tests()]
    g = gls.strength_direction(scale.transform_model(model, ref), tests)
    d = 1e-6                                                    # a finite difference along ln s
    fd = ((scale.to_scale(model.base * math.exp(d), ref) - scale.to_scale(model.base, ref)) / d).mean(axis=0)
    want = np.concatenate([fd[FEEDS.index(t["feed_mm"])] for t in tests])
    assert np.allclose(g, want, rtol=1e-4)
    lin = gls.strength_direction(model, toy_tests())            # linear default: F itself
    assert np.allclose(lin, gls.predict(model, toy_tests())[0])


def test_the_delta_method_carries_a_records_covariance():
    model = toy_library(HeavyToy(np.random.default_rng(5)))
    t = toy_tests()[1]
    mean = np.array([2.0, 0.5]) * WIDTH_MM
    cov = np.array([[0.04 ** 2, 0.5 * 0.04 * 0.01], [0.5 * 0.04 * 0.01, 0.01 ** 2]]) * WIDTH_MM ** 2
    _, meas = scale.transform_campaign(model, [t], {t["test_id"]: {"Fc_N": mean[0], "Ft_N": mean[1], "cov_N2": cov}})
    ref = scale.reference(model)[1]
    draws = np.random.default_rng(6).multivariate_normal(mean, cov, size=40_000) / WIDTH_MM
    emp = np.cov(scale.to_scale(draws, ref), rowvar=False)
    got = np.asarray(meas[t["test_id"]]["cov_N2"])
    # 40 000 draws: a variance to ~1 % (sqrt(2 / n) = 0.7 %); the delta method's own error ~ CV^2 < 1 %
    assert np.allclose(got, emp, rtol=0.05)


def test_a_test_off_the_library_feeds_is_refused_naming_it():
    model = toy_library(HeavyToy(np.random.default_rng(7)))
    t = {"test_id": "MID", "feed_mm": 0.045, "width_mm": WIDTH_MM}
    with pytest.raises(SpecError, match="test 'MID'.*not a library feed"):
        scale.transform_campaign(model, [t], {"MID": {"Fc_N": 1.0, "Ft_N": 1.0, "cov_N2": np.eye(2)}})
    with pytest.raises(SpecError, match="scale 'log'"):
        scale.on_scale("log", model, [t], {})


def test_a_baseline_median_not_positive_is_refused():
    model = toy_library(HeavyToy(np.random.default_rng(8)))
    model.base[:, 0, 1] = -np.abs(model.base[:, 0, 1])
    with pytest.raises(SpecError, match="median Ft at feed 0.03 mm"):
        scale.reference(model)


@pytest.fixture(scope="module")
def heavy():
    toy = HeavyToy(np.random.default_rng(21))
    model = scale.transform_model(linear := toy_library(toy))
    tests = scale.transform_campaign(linear, toy_tests(), toy_campaign(toy, toy_tests()))[0]
    return toy, linear, model, tests, gls.calibrate(model, tests)


def _campaign(heavy, rep, edge):
    toy, linear, model, _, cal = heavy
    toy.rng = np.random.default_rng(40_000 + rep)                # fresh cuts on fresh packings
    tests, meas = scale.transform_campaign(linear, toy_tests(), toy_campaign(toy, toy_tests(), edge=edge))
    return gls.test_campaign(model, tests, meas, calibration=cal, null_draws=1000, rng=np.random.default_rng(rep))


def test_on_heavy_tailed_one_cut_records_clean_campaigns_alarm_at_most_at_the_design_rate(heavy):
    alarms = sum(_campaign(heavy, r, 0.0)["effect_found"] is not None for r in range(CAMPAIGNS))
    assert alarms / CAMPAIGNS <= gls.ALPHA + 3 * math.sqrt(gls.ALPHA * (1 - gls.ALPHA) / CAMPAIGNS)


def test_on_heavy_tailed_one_cut_records_the_scale_reads_a_strong_edge_within_tolerance(heavy):
    truth = 50.0
    est = [next(c["value"] for c in _campaign(heavy, 100 + r, truth)["candidates"] if c["name"] == "edge_radius")
           for r in range(CAMPAIGNS)]
    assert abs(np.median(est) - truth) <= PARAM_TOL * truth, est


def test_the_library_loop_runs_its_test_on_the_scale_and_its_errors_in_newtons(tmp_path, monkeypatch):
    """`cutting loop --library ... --scale asinh` on the shipped DEM-made example, no cut: the
    report's candidates are the scale's test (the same evidence as the test run by hand on the
    transformed library and records), its errors and per-test forces stay in N (the linear
    run's measured forces), and the report says which scale."""
    import json
    from pathlib import Path
    from slipcast import launcher
    from cutting.__main__ import main
    from cutting import measured
    from cutting.library import load as load_library

    def no_simulation(*a, **k):
        raise AssertionError("the library loop started a simulation")
    monkeypatch.setattr(launcher, "run", no_simulation)
    root = Path(__file__).resolve().parents[1]
    example, lib = root / "examples" / "synthetic_tiny", root / "cutting" / "libraries" / "tiny"
    for s in scale.SCALES:
        assert main(["loop", "--preset", "tiny", "--experiments", str(example), "--library", str(lib),
                     "--scale", s, "--out", str(tmp_path / s)]) == 0
    lin, z = (json.loads((tmp_path / s / "loop_report.json").read_text()) for s in scale.SCALES)
    assert z["settings"]["test_scale"] == z["test_scale"] == scale.ASINH and lin["test_scale"] == scale.LINEAR
    from cutting.library_loop import library_windows
    camp = measured.load(example)
    rows = load_library(lib)[1]
    own = measured.measured_means(camp)
    k = scale.record_packings(camp["tests"], own, library_windows(rows))
    model = gls.LibraryModel.from_rows(rows)
    model = model.grouped(k) if k > 1 else model
    zm, zt, zmeans = scale.on_scale(scale.ASINH, model, camp["tests"], own)
    by_hand = gls.test_campaign(zm, zt, zmeans, calibration=gls.calibrate(zm, zt))
    assert {c["name"]: round(c["evidence"], 9) for c in z["candidates"]} == \
        {c["name"]: round(c["evidence"], 9) for c in by_hand["candidates"]}
    assert [r["Fc_N_measured"] for r in z["per_test"]] == [r["Fc_N_measured"] for r in lin["per_test"]]
    assert "asinh scale" in (tmp_path / scale.ASINH / "loop_report.md").read_text()


@pytest.mark.parametrize("option", [["--scale", "asinh"], ["--measured-covariance", "shrunk"]])
def test_what_needs_a_library_without_one_is_one_line(tmp_path, capsys, option):
    """The test on a scale, and the rule that pools with the library's scatter, need --library."""
    from pathlib import Path
    from cutting.__main__ import main
    example = Path(__file__).resolve().parents[1] / "examples" / "synthetic_tiny"
    assert main(["loop", "--preset", "tiny", "--experiments", str(example), *option,
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and " ".join(option) in err and not (tmp_path / "o").exists()


def test_a_prediction_on_the_scale_maps_back_to_the_force_it_transforms():
    model = toy_library(HeavyToy(np.random.default_rng(9)))
    tests = toy_tests()
    meas = toy_campaign(HeavyToy(np.random.default_rng(10)), tests)
    zt, zmeans = scale.transform_campaign(model, tests, meas)
    y_n = gls.measured_vector(tests, meas)[0]
    assert np.allclose(scale.back_to_newtons(model, tests)(gls.measured_vector(zt, zmeans)[0]), y_n)
    loc = scale.seed_location(model, tests)
    assert np.allclose(loc(1, [[2.0, 0.5]] * 3), [2.0, 0.5])
    V = np.exp(np.random.default_rng(11).normal(0.0, 1.0, size=(4000, 2)))   # lognormal, median 1, mean 1.65
    got = loc(0, V)
    assert np.all(got > np.median(V, axis=0)) and np.all(got < V.mean(axis=0))


def test_the_pooled_rule_pools_on_the_scale_the_test_runs_on():
    """Two records of one condition, one high (a large chip) and one low, each with its own error
    growing with its mean: pooled on z they share one z-variance per unit record length; pooled
    in N first and then carried by each record's own slope, the low record would get the larger
    z-error -- the weighting pooling is meant to remove."""
    from cutting.uncertainty import pooled_covariances
    model = toy_library(HeavyToy(np.random.default_rng(12)))
    tests = [{"test_id": k, "feed_mm": 0.06, "width_mm": WIDTH_MM, "speed_m_min": 120.0, "rake_deg": 5.0,
              "clearance_deg": 7.0, "cut_order": n} for n, k in enumerate(("HI", "LO"), 1)]
    means = {}
    for t, F in zip(tests, (8.0, 1.0)):
        F_N = np.array([F, 0.3 * F]) * WIDTH_MM
        means[t["test_id"]] = {"Fc_N": F_N[0], "Ft_N": F_N[1], "cov_N2": np.diag((RECORD_CV * F_N) ** 2).tolist(),
                               "window_s": [0.0, 1e-4], "error_batches": 8}
    _, zt, pooled_z = scale.on_scale(scale.ASINH, model, tests, means, rule="pooled")
    var = {k: np.diag(np.asarray(m["cov_N2"])) for k, m in pooled_z.items()}
    assert np.allclose(var["HI"], var["LO"])
    _, via_n = scale.transform_campaign(model, tests, pooled_covariances(tests, means))
    v_n = {k: np.diag(np.asarray(m["cov_N2"])) for k, m in via_n.items()}
    assert np.all(v_n["LO"] > 2 * v_n["HI"])
    _, _, own = scale.on_scale(scale.ASINH, model, tests, means)
    assert not np.allclose(np.diag(np.asarray(own["HI"]["cov_N2"])), var["HI"])


def test_a_model_of_k_packing_records_groups_the_seeds_in_their_order():
    model = toy_library(HeavyToy(np.random.default_rng(13)))
    g = model.grouped(3)
    assert g.seeds == model.seeds[0:24:3] and g.base.shape == (8,) + model.base.shape[1:]
    assert np.allclose(g.base[1], model.base[3:6].mean(axis=0))
    assert np.allclose(g.arms["edge_radius"][:, 2], model.arms["edge_radius"][:, 6:9].mean(axis=1))
    assert np.allclose(gls.predict(g, toy_tests())[0], gls.predict(model, toy_tests())[0])   # linear mean kept
    # on the scale the group's z is a record's: above the mean of its single cuts' z (concave above F_ref)
    ref = scale.reference(model)
    assert scale.to_scale(g.base, ref).mean() > scale.to_scale(model.base, ref).mean()
    with pytest.raises(SpecError, match="8 paired seeds make 2 group"):
        model.grouped(3).grouped(3)


def test_a_records_packings_are_counted_from_its_length_and_refused_when_not_whole():
    tests = [{"test_id": "A", "feed_mm": 0.03, "speed_m_min": 120.0}, {"test_id": "B", "feed_mm": 0.06,
                                                                      "speed_m_min": 120.0}]
    windows = {0.03: 200.0, 0.06: 116.0}                        # um of travel per library cut
    at = lambda um: {"window_s": [0.0, um * 1e-6 / 2.0]}        # noqa: E731  (120 m/min = 2 m/s)
    assert scale.record_packings(tests, {"A": at(600.0), "B": at(348.0)}, windows) == 3
    assert scale.record_packings(tests, {"A": at(190.0), "B": at(116.0)}, windows) == 1
    with pytest.raises(SpecError, match="test 'A'.*2.50 library cut windows"):
        scale.record_packings(tests, {"A": at(500.0), "B": at(348.0)}, windows)
    with pytest.raises(SpecError, match="different numbers"):
        scale.record_packings(tests, {"A": at(600.0), "B": at(116.0)}, windows)
    with pytest.raises(SpecError, match="test 'B' has no force history"):
        scale.record_packings(tests, {"A": at(600.0), "B": {}}, windows)


def test_a_stated_cut_length_counts_the_packings_where_an_effect_moved_the_window():
    """A blunt edge lengthens a cut's entry, so its steady window is no whole number of library
    windows; the record's stated cut length (tests.csv cut_length_mm) still counts its cuts."""
    windows = {0.03: 200.0, 0.06: 116.0}
    at = lambda um: {"window_s": [0.0, um * 1e-6 / 2.0]}        # noqa: E731  (120 m/min = 2 m/s)
    edge = {"A": at(430.0), "B": at(263.0)}                     # 2.15 and 2.27 windows of 3 cuts
    bare = [{"test_id": "A", "feed_mm": 0.03, "speed_m_min": 120.0},
            {"test_id": "B", "feed_mm": 0.06, "speed_m_min": 120.0}]
    with pytest.raises(SpecError, match="test 'B'.*2.27 library cut windows"):
        scale.record_packings(bare, edge, windows, cut_mm=0.3)
    stated = [dict(t, cut_length_mm=0.9) for t in bare]
    assert scale.record_packings(stated, edge, windows, cut_mm=0.3) == 3
    assert scale.record_packings(stated, {"A": {}, "B": {}}, {}, cut_mm=0.3) == 3   # no history needed
    with pytest.raises(SpecError, match="test 'A': its record's cut length \\(0.75 mm\\) is 2.50 library cuts"):
        scale.record_packings([dict(stated[0], cut_length_mm=0.75), stated[1]], edge, windows, cut_mm=0.3)
    # without the library's cut length the stated length cannot be read: the window counts
    with pytest.raises(SpecError, match="library cut windows"):
        scale.record_packings(stated, edge, windows)


def test_the_loop_on_the_scale_models_a_three_packing_record_by_three_seed_groups(tmp_path, monkeypatch):
    """The shipped example's records, counted by their steady windows (it states no cut length),
    are three library-length cuts: on the asinh scale the loop says so and tests them against
    3-seed groups (the tiny library's 12 seeds: 4 groups).  That count is the window route's
    miscount -- the records join 4 packings, and the hidden edge shortens each cut's window
    (docs/loop.md section 3); an example regenerated with its cut length is counted 4."""
    import json
    from pathlib import Path
    from slipcast import launcher
    from cutting.__main__ import main
    monkeypatch.setattr(launcher, "run", lambda *a, **k: (_ for _ in ()).throw(AssertionError("a cut started")))
    root = Path(__file__).resolve().parents[1]
    assert main(["loop", "--preset", "tiny", "--experiments", str(root / "examples" / "synthetic_tiny"),
                 "--library", str(root / "cutting" / "libraries" / "tiny"), "--scale", "asinh",
                 "--out", str(tmp_path / "z")]) == 0
    rep = json.loads((tmp_path / "z" / "loop_report.json").read_text())
    assert rep["record_packings"] == 3 and rep["null"]["splits"] == 6          # C(4, 2) splits of 4 groups


def _records(tests, forces, batches, window_um):
    """Means of records at *forces* (N/mm) with their own errors growing with the force."""
    out = {}
    for t, F, nb in zip(tests, forces, batches):
        F_N = np.array([F, 0.3 * F]) * WIDTH_MM
        out[t["test_id"]] = {"Fc_N": F_N[0], "Ft_N": F_N[1], "cov_N2": np.diag((RECORD_CV * F_N) ** 2).tolist(),
                             "window_s": [0.0, window_um * 1e-6 / 2.0], "error_batches": nb}
    return out


def _two_tests():
    return [{"test_id": k, "feed_mm": 0.06, "width_mm": WIDTH_MM, "speed_m_min": 120.0, "rake_deg": 5.0,
             "clearance_deg": 7.0, "cut_order": n} for n, k in enumerate(("HI", "LO"), 1)]


def test_the_shrunk_rule_pools_a_records_own_covariance_with_the_librarys_by_degrees_of_freedom():
    """(nu0 C_lib + nu C_own) / (nu0 + nu): nu0 = seeds - 1, nu = batches - 1; the library's per-cut
    covariance over the record's length in cut windows; a record of many batches keeps its own."""
    model = toy_library(HeavyToy(np.random.default_rng(21)))
    tests = _two_tests()
    windows = {0.03: 200.0, 0.06: 116.0}
    means = _records(tests, (8.0, 1.0), (5, 5), 2 * 116.0)              # two cut windows long
    lib = gls.record_covariance(model, [tests[0]], 2)                     # the library's record of 2 cuts
    got = gls.shrink_to_library(model, tests, means, windows)
    nu0, nu = LIB_SEEDS - 1, 4
    for k in ("HI", "LO"):
        own = np.asarray(means[k]["cov_N2"])
        assert np.allclose(got[k]["cov_N2"], (nu0 * lib + nu * own) / (nu0 + nu))
        assert np.allclose(got[k]["cov_N2_own"], own)
    long = gls.shrink_to_library(model, tests, _records(tests, (8.0, 1.0), (5000, 5000), 2 * 116.0), windows)
    assert np.allclose(long["HI"]["cov_N2"], means["HI"]["cov_N2"], rtol=0.01, atol=0.01 * means["HI"]["cov_N2"][0][0])
    declared = {"HI": {"Fc_N": 1.0, "Ft_N": 0.3, "cov_N2": [[0.01, 0.0], [0.0, 0.01]]}, "LO": means["LO"]}
    assert gls.shrink_to_library(model, tests, declared, windows)["HI"]["cov_N2"] == [[0.01, 0.0], [0.0, 0.01]]


def test_the_shrunk_rule_on_the_scale_pools_there_and_does_not_hand_a_low_record_the_tail():
    """On z the pool is with the transformed library's per-cut scatter (the same for a high and a
    low record of one condition, up to their own shares); pooled in N and carried by each record's
    own slope (docs/preregistered.md, test 9), a low record would take the right tail's variance."""
    model = toy_library(HeavyToy(np.random.default_rng(22)))
    tests = _two_tests()
    windows = {0.03: 200.0, 0.06: 116.0}
    means = _records(tests, (8.0, 1.0), (2, 2), 116.0)                   # nu = 1: mostly the library's
    _, zt, z = scale.on_scale(scale.ASINH, model, tests, means, rule="shrunk", window_um=windows)
    zlib = gls.record_covariance(scale.transform_model(model), [zt[0]], 1)
    nu0 = LIB_SEEDS - 1
    _, z_own = scale.transform_campaign(model, tests, means)
    for k in ("HI", "LO"):
        assert np.allclose(z[k]["cov_N2"], (nu0 * zlib + np.asarray(z_own[k]["cov_N2"])) / (nu0 + 1))
    _, via_n = scale.transform_campaign(model, tests, gls.shrink_to_library(model, tests, means, windows))
    lo_n, hi_n = (np.diag(np.asarray(via_n[k]["cov_N2"])) for k in ("LO", "HI"))
    assert np.all(lo_n > 2 * hi_n)                                      # the trap the rule on z avoids
    with pytest.raises(SpecError, match="cut windows"):
        scale.on_scale(scale.ASINH, model, tests, means, rule="shrunk")


def test_the_scale_carries_each_cuts_own_error_by_the_delta_method():
    model = toy_library(HeavyToy(np.random.default_rng(23)))
    import dataclasses
    model = dataclasses.replace(model, base_se=0.2 * np.abs(model.base))
    ref = scale.reference(model)
    z = scale.transform_model(model, ref)
    assert np.allclose(z.base_se, 0.2 * np.abs(model.base) / np.sqrt(model.base ** 2 + ref ** 2))


def test_a_loop_that_decides_on_the_linear_scale_values_its_decision_on_the_asinh_scale(tmp_path, monkeypatch):
    """--scale linear --estimate-scale asinh (docs/preregistered.md, test 14): the decision --
    threshold, evidence, every candidate's call -- is the linear loop's; the decided candidate's
    value and interval are the asinh loop's for that candidate (the same records, K-seed groups
    there), and the errors after are taken at that value.  On the shipped example (a hidden
    edge, committed tiny library, no cut; its records counted by their windows, as in the test
    above)."""
    import json
    from pathlib import Path
    from slipcast import launcher
    from cutting.__main__ import main
    monkeypatch.setattr(launcher, "run", lambda *a, **k: (_ for _ in ()).throw(AssertionError("a cut started")))
    root = Path(__file__).resolve().parents[1]

    def loop(name, *opts):
        assert main(["loop", "--preset", "tiny", "--experiments", str(root / "examples" / "synthetic_tiny"),
                     "--library", str(root / "cutting" / "libraries" / "tiny"), *opts,
                     "--out", str(tmp_path / name)]) == 0
        return json.loads((tmp_path / name / "loop_report.json").read_text())
    lin, z, hyb = loop("lin"), loop("z", "--scale", "asinh"), loop("hyb", "--estimate-scale", "asinh")
    assert hyb["candidates"] == lin["candidates"] and hyb["threshold"] == lin["threshold"]
    name = lin["effects_found"][0]["name"]
    zc = next(c for c in z["candidates"] if c["name"] == name)
    found = hyb["effects_found"][0]
    assert found["name"] == name and found["evidence"] == lin["effects_found"][0]["evidence"]
    assert (found["value"], found["ci_low"], found["ci_high"]) == (zc["value"], zc["ci_low"], zc["ci_high"])
    assert hyb["estimate"]["value_on_test_scale"] == lin["effects_found"][0]["value"] != found["value"]
    assert hyb["estimate"]["record_packings"] == z["record_packings"]
    assert hyb["after"] != lin["after"]                       # the errors after at the other value
    assert hyb["settings"]["estimate_scale"] == "asinh" and lin["estimate"] is None
    assert f"valued on the asinh scale: {found['value']:.3g}" in (tmp_path / "hyb" / "loop_report.md").read_text()


def test_a_decision_valued_at_no_effect_on_the_estimate_scale_is_not_kept(monkeypatch):
    """Where the estimate scale values the decided candidate at 0 (its no-effect level) there is
    nothing to confirm: no DEM cut, nothing found, the candidate called VALUED_AT_NONE (test 14
    met it on two clean campaigns, where a confirmation at 0 re-cut the baseline and the gate's
    tie kept a '0 um/cut' wear land)."""
    from pathlib import Path
    from cutting import library_loop, measured
    root = Path(__file__).resolve().parents[1]
    camp = measured.load(root / "examples" / "synthetic_tiny")
    means = measured.measured_means(camp)
    lib = root / "cutting" / "libraries" / "tiny"
    rep = library_loop.run(camp["tests"], means, lib, log=lambda m: None, estimate_scale="asinh")
    name = rep["effects_found"][0]["name"]                              # decided and valued > 0
    monkeypatch.setattr(library_loop, "estimate_on", lambda *a, **k: {
        "scale": "asinh", "value": 0.0, "ci_low": 0.0, "ci_high": 1.0, "evidence": 0.0,
        "call": "below the detection limit", "record_packings": 1})
    monkeypatch.setattr(library_loop, "confirm", lambda *a, **k: (_ for _ in ()).throw(AssertionError("a cut")))
    rep = library_loop.run(camp["tests"], means, lib, confirm_seeds=1, log=lambda m: None, estimate_scale="asinh")
    assert rep["effects_found"] == [] and rep["dem_cuts"] == 0 and rep["gate"] is None
    assert rep["verdict"].startswith("no missing effect kept") and "valued at 0" in rep["verdict"]
    assert {c["name"]: c["call"] for c in rep["candidates"]}[name] == library_loop.VALUED_AT_NONE
    assert rep["after"] == rep["baseline"]
