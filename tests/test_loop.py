"""The residual loop on analytic stand-in simulators (pure logic; the DEM simulator is in cutting.loop)."""
import numpy as np
import pytest

from cutting import loop

K = 900.0          # N per mm^2 of uncut area, a made-up specific cutting force
PLOUGH = 0.5       # N per mm width per um of edge radius (30 um: ~25 % of Fc at the smallest feed)
WEAR = 0.5         # N per mm width per um of wear land (thrust)


def campaign(n=5):
    return [{"test_id": f"T{k}", "feed_mm": 0.05 * (k + 1), "speed_m_min": 60.0, "width_mm": 2.5,
             "rake_deg": 5.0, "clearance_deg": 7.0, "cut_order": k + 1} for k in range(n)]


def toy(truth_strength=1.0):
    def simulate(tests, effects, s):
        out = {}
        for t in tests:
            b, h = t["width_mm"], t["feed_mm"]
            fc = K * s * h * b + PLOUGH * effects.get("edge_radius", 0.0) * b
            ft = 0.4 * K * s * h * b + 2 * PLOUGH * effects.get("edge_radius", 0.0) * b
            vb = effects.get("wear_land", 0.0) * t["cut_order"]
            ft += WEAR * vb * b
            fc += 0.2 * WEAR * vb * b
            out[t["test_id"]] = {"Fc_N": fc, "Ft_N": ft}
        return out
    return simulate


def measure(tests, truth_effects, strength=1.3, noise=0.01, seed=0, quadratic=0.0):
    rng = np.random.default_rng(seed)
    m = toy()(tests, truth_effects, strength)
    for t in tests:
        q = 1 + quadratic * (t["feed_mm"] / 0.15 - 1) ** 2
        for k in ("Fc_N", "Ft_N"):
            m[t["test_id"]][k] *= q * (1 + rng.normal(0, noise))
    return m


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hidden_edge_radius_is_named_and_recovered(seed):
    tests = campaign()
    meas = measure(tests, {"edge_radius": 30.0}, seed=seed)
    rep = loop.run_loop(tests, meas, toy(), log=lambda *_: None)
    names = [e["name"] for e in rep["effects_found"]]
    assert names and names[0] == "edge_radius"
    assert rep["effects_found"][0]["value"] == pytest.approx(30.0, rel=0.25)
    assert rep["after"]["Ft_mape"] <= 0.5 * rep["baseline"]["Ft_mape"]


def test_hidden_wear_land_is_named():
    tests = campaign()
    meas = measure(tests, {"wear_land": 4.0}, seed=3)
    rep = loop.run_loop(tests, meas, toy(), log=lambda *_: None)
    assert rep["effects_found"] and rep["effects_found"][0]["name"] == "wear_land"
    assert rep["effects_found"][0]["value"] == pytest.approx(4.0, rel=0.25)


def test_clean_campaign_gives_no_effect():
    tests = campaign()
    rep = loop.run_loop(tests, measure(tests, {}, seed=4), toy(), log=lambda *_: None)
    assert rep["effects_found"] == [] and rep["verdict"] == "no significant missing effect"


def test_unexplained_structure_is_reported():
    tests = campaign(6)
    rep = loop.run_loop(tests, measure(tests, {}, seed=5, quadratic=0.4), toy(), log=lambda *_: None)
    assert rep["effects_found"] == []
    assert "no candidate explains" in rep["verdict"]


def noisy_model(scatter, seed):
    """The toy with a packing-like scatter: every (test, seed) gets its own fixed factor."""
    base = toy()

    def simulate(tests, effects, s):
        out = base(tests, effects, s)
        for k, t in enumerate(tests):
            rng = np.random.default_rng(1000 * seed + k)
            for f in ("Fc_N", "Ft_N"):
                out[t["test_id"]][f] *= 1 + rng.normal(0, scatter)
        return out
    return simulate


def test_scatter_estimate_from_seeds():
    tests = campaign(6)
    sims = [noisy_model(0.3, sd)(tests, {}, 1.0) for sd in (1, 2, 3)]
    sc = loop.estimate_scatter(tests, sims)
    assert 0.1 < sc["Fc"] < 0.6 and 0.1 < sc["Ft"] < 0.6
    assert loop.estimate_scatter(tests, [toy()(tests, {}, 1.0)] * 2) == {"Fc": 0.0, "Ft": 0.0}
    with pytest.raises(ValueError):
        loop.estimate_scatter(tests, sims[:1])


def test_a_model_noisier_than_the_data_is_not_read_as_an_effect():
    """Measured: the toy plus 1 % noise.  Model: the toy with 30 % seed scatter.  Without the
    model's scatter the residual looks structured; with it the verdict says the scale cannot
    resolve an effect, and nothing is invented."""
    tests = campaign(6)
    meas = measure(tests, {}, strength=1.3, seed=6)
    model = noisy_model(0.3, 1)
    blind = loop.run_loop(tests, meas, model, log=lambda *_: None)
    assert blind["verdict"] != "no significant missing effect"       # the noise looks like structure
    sc = loop.estimate_scatter(tests, [noisy_model(0.3, sd)(tests, {}, 1.0) for sd in (1, 2)])
    rep = loop.run_loop(tests, meas, model, scatter=sc, log=lambda *_: None)
    assert rep["effects_found"] == []
    assert rep["verdict"].startswith("not resolvable at this scale")
    assert rep["not_resolvable"] and not blind["not_resolvable"]
    assert rep["model_scatter"] == sc


def test_a_strong_effect_is_still_found_through_a_small_scatter():
    tests = campaign()
    meas = measure(tests, {"edge_radius": 30.0}, seed=0)
    rep = loop.run_loop(tests, meas, toy(), scatter={"Fc": 0.02, "Ft": 0.02}, log=lambda *_: None)
    assert rep["effects_found"] and rep["effects_found"][0]["name"] == "edge_radius"
    assert rep["effects_found"][0]["value"] == pytest.approx(30.0, rel=0.25)


def small_campaign():
    """The shape of the shipped example: four feeds 30-75 um, cut order 3, 1, 4, 2."""
    return [{"test_id": f"S{k + 1}", "feed_mm": f, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
             "clearance_deg": 7.0, "cut_order": o} for k, (f, o) in enumerate(zip((0.03, 0.045, 0.06, 0.075),
                                                                              (3, 1, 4, 2)))]


#: noise draws of the small-campaign ensemble tests (each draw: measurement noise and the model's scatter)
DRAWS = 20
SMALL_SCATTER = {"Fc": 0.1, "Ft": 0.2}


def small_loop(seed, truth, **kw):
    tests = small_campaign()
    meas = measure(tests, truth, strength=1.2, noise=0.05, seed=seed)
    return loop.run_loop(tests, meas, noisy_model(0.1, seed + 50), scatter=SMALL_SCATTER, log=lambda *_: None, **kw)


def test_an_edge_absorbed_by_updating_is_still_named():
    """The updating trap: at small feeds the edge's ploughing force is a large part of Fc and the
    strength update takes it (scale ~1.5 for a true 1.2).  Ranked on the residual alone the edge
    then has no evidence (the Fc residual is zero-mean after updating); ranked beside a strength
    change it is named, its radius recovered and the strength brought back.  Judged over DRAWS
    noise draws (5 % measurement noise, 10 / 20 % model scatter on four tests: single draws do
    miss; measured when this was written: named in 19 of 20, 17 of those within 25 %)."""
    reps = [small_loop(sd, {"edge_radius": 30.0}) for sd in range(DRAWS)]
    blind = [small_loop(sd, {"edge_radius": 30.0}, strength_nuisance=False) for sd in range(DRAWS)]
    named = [r for r in reps if [e["name"] for e in r["effects_found"]] == ["edge_radius"]]
    assert sum(bool(r["effects_found"]) for r in blind) <= 0.1 * DRAWS
    assert np.median([r["strength_scale"] for r in blind]) > 1.35
    assert len(named) >= 0.9 * DRAWS
    values = np.array([r["effects_found"][0]["value"] for r in named])
    assert np.median(values) == pytest.approx(30.0, rel=0.25)
    assert np.mean(np.abs(values / 30.0 - 1) <= 0.25) >= 0.8
    assert np.median([r["strength_scale"] for r in named]) == pytest.approx(1.2, rel=0.1)
    assert all(r["after"]["Ft_mape"] <= 0.5 * r["baseline"]["Ft_mape"] for r in named)


def test_the_strength_nuisance_invents_nothing_on_a_clean_small_campaign():
    reps = [small_loop(sd, {}) for sd in range(DRAWS)]
    assert sum(bool(r["effects_found"]) for r in reps) <= 0.05 * DRAWS


def test_held_out_scale_is_not_blown_up_by_a_test_that_ignores_the_strength():
    """Held-out prediction: ln s from the others by least squares on m = beta ln s, so a test
    with beta near zero (its force does not follow the strength) has little weight."""
    tests = [{"test_id": t} for t in ("A", "B", "C")]
    sim = {t["test_id"]: {"Fc_N": 1.0, "Ft_N": 1.0} for t in tests}
    meas = {"A": {"Fc_N": 2.0, "Ft_N": 2.0}, "B": {"Fc_N": 2.0, "Ft_N": 2.0}, "C": {"Fc_N": 3.0, "Ft_N": 3.0}}
    betas = {"A": 1.0, "B": 1.0, "C": loop.MIN_BETA}
    rows, _ = loop.loo_errors(tests, meas, sim, 1.0, betas)
    by = {r["test_id"]: r for r in rows}
    # A predicted from B (beta 1, misfit ln 2) and C (beta 0.05): scale ~2, not e^(ln3/0.05)
    b = loop.MIN_BETA
    scale = np.exp((np.log(2.0) + b * np.log(3.0)) / (1.0 + b * b))
    assert by["A"]["Fc_error_pct"] == pytest.approx(100 * (scale - 2.0) / 2.0)
    assert abs(by["A"]["Fc_error_pct"]) < 10 and abs(by["B"]["Fc_error_pct"]) < 10


@pytest.mark.smoke
def test_smoke_loop_on_dem_cuts_of_a_cached_example(tmp_path, smoke_cut):
    """The loop CLI end to end on DEM cuts, all from the session's cache: a one-test campaign
    whose measured averages are the smoke cut's own (seed 1), the model's scatter from seeds
    1 and 2.  Measured = simulated, so updating leaves the strength at 1 (no new cut), the
    residual is zero and the verdict names nothing; the report's numbers agree with the cuts."""
    import json
    import subprocess
    import sys
    from slipcast import launcher
    from tests.conftest import REPO, SMOKE_CUT, SMOKE_FEED_MM, SMOKE_TIMESTEP_SAFETY, smoke_cut_spec
    launcher.run(smoke_cut_spec(seed=2), quiet=True)               # the scatter's second packing (smoke_runs)
    test = {"test_id": "A", "feed_mm": SMOKE_FEED_MM, "speed_m_min": SMOKE_CUT["speed_m_min"], "width_mm": 2.5,
            "rake_deg": 5.0, "clearance_deg": 7.0}
    sim = loop.dem_simulator("tiny", duration_ms=SMOKE_CUT["duration_ms"], timestep_safety=SMOKE_TIMESTEP_SAFETY)
    f = sim([test], {}, 1.0)["A"]
    assert sim.count["runs"] == 0 and f["run_dir"] == str(smoke_cut[1])      # the smoke cut itself
    # a campaign of steady sections (steady_only): the cut's own steady window averaged whole,
    # which is its summary's steady mean
    from slipcast.results import read_summary
    steady = loop.dem_simulator("tiny", duration_ms=SMOKE_CUT["duration_ms"], timestep_safety=SMOKE_TIMESTEP_SAFETY,
                                steady_only=True)([test], {}, 1.0)["A"]
    summ = read_summary(smoke_cut[1]).summary
    assert steady["Fc_N"] == pytest.approx(summ["Fc_mean_N_per_mm"] * 2.5, rel=1e-3)
    assert steady["Ft_N"] == pytest.approx(summ["Ft_mean_N_per_mm"] * 2.5, rel=1e-3)
    camp = tmp_path / "campaign"
    (camp).mkdir()
    (camp / "campaign.json").write_text(json.dumps({"material": "smoke test: the DEM's own forces",
                                                    "units": {"force": "N", "time": "s"},
                                                    "sample_rate_Hz": 2e6, "notes": "synthetic"}))
    (camp / "tests.csv").write_text(",".join(test) + "\n" + ",".join(str(v) for v in test.values()) + "\n")
    (camp / "averages.csv").write_text(f"test_id,Fc_N,Ft_N\nA,{f['Fc_N']!r},{f['Ft_N']!r}\n")
    out = tmp_path / "loop"
    r = subprocess.run([sys.executable, "-m", "cutting", "loop", "--experiments", str(camp), "--preset", "tiny",
                        "--duration-ms", str(SMOKE_CUT["duration_ms"]), "--timestep-safety",
                        str(SMOKE_TIMESTEP_SAFETY), "--scatter-seeds", "2", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rep = json.loads((out / "loop_report.json").read_text())
    for name in ("loop_report.md", "residual_vs_feed.png"):
        assert (out / name).is_file()
    assert rep["dem_cuts"] == 0                                   # every cut came from the cache
    assert rep["strength_scale"] == 1.0 and rep["effects_found"] == []
    assert rep["verdict"] == "no significant missing effect"
    assert rep["baseline"]["Fc_mape"] == pytest.approx(0.0, abs=1e-9)
    assert rep["model_scatter"]["Fc"] > 0                         # two packings, two forces
    assert rep["verdict"] in (out / "loop_report.md").read_text()


def test_a_training_subset_gives_held_out_errors_for_every_test():
    """cutting loop --train: the tests outside the training set have no exponent of their own
    (they were not simulated at two strengths); they are still predicted and scored."""
    tests = campaign()
    rep = loop.run_loop(tests, measure(tests, {}, seed=6), toy(), train_ids={"T0", "T2", "T4"},
                        log=lambda *_: None)
    assert [r["test_id"] for r in rep["baseline"]["held_out_per_test"]] == [t["test_id"] for t in tests]
