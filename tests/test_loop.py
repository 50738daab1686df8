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
