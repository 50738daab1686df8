"""The synthetic-campaign generator: its measurement side (pure numpy/scipy, no YADE) and one
campaign end to end on the session's smoke cuts (real YADE)."""
import json

import numpy as np
import pytest

from cutting import synthetic
from cutting.loop import history_checks
from slipcast.errors import SpecError


def step_history(n=400, dt=1e-7, level=10.0):
    t = np.arange(n) * dt
    f = np.where(t > 0.2 * t[-1], level, 0.0)
    return t, f, 0.3 * f


def test_sensor_has_unit_gain_and_rings_at_its_frequency():
    dt, fn = 1e-7, 2e5
    x = np.ones(2000)
    x[:100] = 0.0
    y = synthetic.sensor(x, dt, fn, 0.05)
    assert y[-200:].mean() == pytest.approx(1.0, rel=0.01)       # means unchanged
    assert y.max() > 1.5                                          # overshoot of a lightly damped sensor
    zero = np.flatnonzero(np.diff(np.sign(y[100:] - 1.0)) != 0)   # crossings of the final value
    period = 2 * np.median(np.diff(zero)) * dt
    assert 1 / period == pytest.approx(fn * np.sqrt(1 - 0.05 ** 2), rel=0.05)


def test_dynamometer_history_resamples_and_adds_noise_and_drift():
    t, fc, ft = step_history()
    rng = np.random.default_rng(1)
    ts, c, e = synthetic.dynamometer_history(t, fc, ft, 5e6, 0.02, rng, drift_fraction=0.4)
    assert np.allclose(np.diff(ts), 2e-7)
    late = ts > 0.5 * ts[-1]
    slope = np.polyfit(ts[late], c[late], 1)[0]
    assert slope > 0                                  # the drift is a rising trend
    checks = history_checks({"A": {"time_s": ts, "Fc_N": c, "Ft_N": e}})
    assert checks["A"]["drift"]


def test_ringing_is_flagged_by_the_history_checks():
    t, fc, ft = step_history(n=4000, dt=2.5e-8)
    rng = np.random.default_rng(2)
    clean = synthetic.dynamometer_history(t, fc, ft, 4e7, 0.01, rng)
    ring = synthetic.dynamometer_history(t, fc, ft, 4e7, 0.01, rng, ringing_hz=3e5, ringing_damping=0.01)
    c = history_checks({"clean": dict(zip(("time_s", "Fc_N", "Ft_N"), clean)),
                        "ring": dict(zip(("time_s", "Fc_N", "Ft_N"), ring))})
    assert c["ring"]["ringing"] and not c["clean"]["ringing"]
    assert c["ring"]["peak_frequency_Hz"] == pytest.approx(3e5, rel=0.1)


@pytest.mark.parametrize("item,needle", [("edge_radius", "NAME=VALUE"), ("magic=3", "NAME=VALUE"),
                                         ("edge_radius=abc", "not a number"), ("edge_radius=500", "outside"),
                                         ("dynamometer=1e5", "measurement side")])
def test_hidden_effect_parsing_errors(item, needle):
    with pytest.raises(SpecError, match=needle):
        synthetic.parse_hidden([item])


def test_answer_file_must_be_outside_the_campaign(tmp_path):
    rows = [{"test_id": "A", "feed_mm": 0.03, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
             "clearance_deg": 7.0}]
    with pytest.raises(SpecError, match="outside the campaign folder"):
        synthetic.generate(rows, "tiny", {}, tmp_path / "c", tmp_path / "c" / "answer.json")
    assert not (tmp_path / "c").exists()


def test_loopcheck_scoring():
    from cutting.loopcheck import score
    found = lambda name, v: {"effects_found": [{"name": name, "value": v}]}
    none = {"effects_found": [], "verdict": "no significant missing effect"}
    blurred = {"effects_found": [], "verdict": "not resolvable at this scale: ...", "not_resolvable": True}
    assert score({"edge_radius": 30.0}, found("edge_radius", 27.0))["outcome"] == "correct"
    assert score({"edge_radius": 30.0}, found("edge_radius", 40.0))["outcome"] == "wrong"     # 33 % off
    assert score({"edge_radius": 30.0}, found("wear_land", 3.0))["outcome"] == "wrong"
    assert score({"edge_radius": 30.0}, none)["outcome"] == "missed"
    assert score({"edge_radius": 30.0}, blurred) == {"outcome": "missed", "named": [],
                                                      "reason": "not resolvable at this scale"}
    assert score({}, none)["outcome"] == "correct"
    assert score({}, found("friction", 0.3))["outcome"] == "false alarm"


def test_join_segments_keeps_only_the_steady_windows_end_to_end():
    """No entry transient: a joined record of tiny cuts is its cuts' steady windows, so its
    mean is theirs (length-weighted), the quantity the library holds per cut."""
    import numpy as np
    t = np.arange(0.0, 10.0, 1.0)
    from cutting.cut import steady_mask
    a = (t, t * 1.0, t * 2.0, steady_mask(t, {"steady_window_s": [3.0, 7.0]}))
    b = (t, 100 + t, 200 + t, steady_mask(t, {"steady_window_s": [2.0, 5.0]}))
    T, C, H = synthetic.join_segments([a, b])
    assert list(C) == [3, 4, 5, 6, 7, 102, 103, 104, 105]
    assert list(H) == [6, 8, 10, 12, 14, 202, 203, 204, 205]
    assert T[0] == 0.0 and np.allclose(np.diff(T), 1.0)         # one time base, end to end


def test_packings_below_one_are_refused_before_any_cut():
    from slipcast.errors import SpecError
    with pytest.raises(SpecError, match="--packings must be an integer >= 1"):
        synthetic.plan([{"test_id": "S1", "feed_mm": 0.03, "speed_m_min": 120, "width_mm": 2.5, "rake_deg": 5,
                         "clearance_deg": 7}], "tiny", {}, packings=0)


def test_every_test_cuts_packings_of_its_own():
    """Two tests at the same conditions are two records on different packings (never the same
    cuts twice), and no seed is shared between tests: seeds first + i K ... first + i K + K - 1."""
    row = {"feed_mm": 0.03, "speed_m_min": 120, "width_mm": 2.5, "rake_deg": 5, "clearance_deg": 7}
    rows = [dict(row, test_id=f"S{i}") for i in range(3)]
    planned, specs = synthetic.plan(rows, "tiny", {}, seed=7, packings=2, duration_ms=0.1)
    seeds = [[sp.packing.seed for sp in cuts] for cuts in specs]
    assert seeds == [[7, 8], [9, 10], [11, 12]]
    assert len({sp.hash for cuts in specs for sp in cuts}) == 6
    # each record states the workpiece length its two cuts cut: 2 x 0.1 ms x 2 m/s = 0.4 mm
    assert [r["cut_length_mm"] for r in planned] == pytest.approx([0.4] * 3)


@pytest.mark.smoke
def test_a_synthetic_record_states_the_workpiece_its_cuts_cut_and_the_loop_counts_them(tmp_path, smoke_runs):
    """End to end on the session's two smoke cuts (seeds 1 and 2, real YADE, from the cache): a
    record of two packings states ``cut_length_mm`` = 2 x duration x speed in tests.csv, the
    loader reads it back, and the asinh scale counts the record as two library cuts of one
    smoke cut's travel -- from the stated length, whatever its steady window."""
    from cutting import measured, scale
    from tests.conftest import SMOKE_CUT, SMOKE_FEED_MM, SMOKE_TIMESTEP_SAFETY, smoke_cut_spec
    row = {"test_id": "A", "feed_mm": SMOKE_FEED_MM, "speed_m_min": SMOKE_CUT["speed_m_min"], "width_mm": 2.5,
           "rake_deg": 5.0, "clearance_deg": 7.0}
    out = synthetic.generate([row], "tiny", {}, tmp_path / "c", tmp_path / "c.answer.json", seed=1, packings=2,
                             duration_ms=SMOKE_CUT["duration_ms"], timestep_safety=SMOKE_TIMESTEP_SAFETY,
                             sample_rate_hz=5e6, log=lambda m: None)
    answer = json.loads((tmp_path / "c.answer.json").read_text())
    from slipcast.results import run_dir_for
    assert answer["run_dirs"]["A"] == [run_dir_for(smoke_cut_spec(seed=s)).name for s in (1, 2)]   # the cached cuts
    camp = measured.load(out)
    one_cut_mm = SMOKE_CUT["speed_m_min"] / 60.0 * SMOKE_CUT["duration_ms"]
    assert camp["tests"][0]["cut_length_mm"] == pytest.approx(2 * one_cut_mm)
    means = measured.measured_means(camp)
    assert scale.record_packings(camp["tests"], means, {}, cut_mm=one_cut_mm) == 2
