"""Measured-data import, validation, steady averaging, comparison (pure Python)."""
import json

import numpy as np
import pytest

from cutting import measured
from slipcast.errors import SpecError

TESTS = "test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg\nT1,0.05,60,2.5,5,7\nT2,0.1,60,2.5,5,7\n"


def history(mean=100.0, rate=10000.0, n=2000, drift=0.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    f = np.zeros(n)
    a, b = n // 5, 4 * n // 5
    f[a:b] = mean * (1 + drift * (t[a:b] - t[a]) / (t[b] - t[a])) + rng.normal(0, 0.05 * mean, b - a)
    return t, f, 0.4 * f


def write(tmp_path, rate=10000.0, time_scale=1.0, hist_cols="time_s,Fc_N,Ft_N", tests=TESTS, extra=None):
    (tmp_path / "campaign.json").write_text(json.dumps({"material": "SCFS", "units": {"force": "N", "time": "s"},
                                                        "sample_rate_Hz": rate, "notes": "synthetic"}))
    (tmp_path / "tests.csv").write_text(tests)
    (tmp_path / "forces").mkdir(exist_ok=True)
    for tid, m in (("T1", 50.0), ("T2", 100.0)):
        t, fc, ft = history(m, rate)
        lines = [hist_cols] + [f"{a * time_scale},{b},{c}" for a, b, c in zip(t, fc, ft)]
        (tmp_path / "forces" / f"{tid}.csv").write_text("\n".join(lines) + "\n")
    if extra:
        extra(tmp_path)
    return tmp_path


def test_load_and_average(tmp_path):
    c = measured.load(write(tmp_path))
    means = measured.measured_means(c)
    assert means["T1"]["Fc_N"] == pytest.approx(50.0, rel=0.02)
    assert means["T2"]["Ft_N"] == pytest.approx(40.0, rel=0.02)
    assert not means["T1"]["drift_flag"]
    rows, metrics = measured.compare(means, {"T1": {"Fc_N": 55.0, "Ft_N": 20.0}, "T2": {"Fc_N": 100.0, "Ft_N": 40.0}})
    assert rows[0]["Fc_N_error_pct"] == pytest.approx(10.0, rel=0.05)
    assert metrics["Fc_mape"] == pytest.approx(5.0, abs=0.5)


def test_a_steady_only_record_is_averaged_whole():
    """A record declared steady_only (joined steady windows) is averaged over all its samples:
    with a force that rises through it, the threshold-and-trim rule (made for a record with its
    entry and exit) drops the low start and the high end unequally and so moves the mean."""
    t = np.arange(400) / 1e4
    fc = np.where(np.arange(400) < 100, 2.0, 10.0)            # a low first quarter, then steady
    hist = {"time_s": t, "Fc_N": fc, "Ft_N": 0.5 * fc}
    whole = measured.steady_average(hist, steady_only=True)
    assert whole["Fc_N"] == pytest.approx(fc.mean()) and whole["window_s"] == [0.0, t[-1]]
    assert measured.steady_average(hist)["Fc_N"] > fc.mean() + 1.0
    with pytest.raises(SpecError, match="fewer than"):
        measured.steady_average({k: v[:10] for k, v in hist.items()}, steady_only=True)


def test_a_steady_only_field_that_is_not_a_boolean_is_refused_naming_it(tmp_path):
    folder = write(tmp_path)
    meta = json.loads((folder / "campaign.json").read_text())
    (folder / "campaign.json").write_text(json.dumps(dict(meta, steady_only="yes")))
    with pytest.raises(SpecError, match=r"campaign.json: field 'steady_only' must be true or false"):
        measured.load(folder)
    (folder / "campaign.json").write_text(json.dumps(dict(meta, steady_only=True)))
    means = measured.measured_means(measured.load(folder))     # the whole record, zeros included
    assert means["T1"]["Fc_N"] == pytest.approx(50.0 * 0.6, rel=0.03)


def test_drift_is_flagged():
    t, fc, ft = history(100.0, drift=0.3)
    r = measured.steady_average({"time_s": t, "Fc_N": fc, "Ft_N": ft})
    assert r["drift_flag"] and r["drift_fraction"] > 0.15


@pytest.mark.parametrize("mutate,needle", [
    (dict(hist_cols="time_s,Fc_N,Ft_kN"), "Ft_kN"),
    (dict(time_scale=1000.0), "time in ms"),
    (dict(tests=TESTS + "T2,0.2,60,2.5,5,7\n"), "duplicate test_id 'T2'"),
    (dict(tests=TESTS.replace("T2,0.1,60,2.5", "T2,0.1,60,-2.5")), "width_mm"),
    (dict(extra=lambda p: (p / "forces" / "T9.csv").write_text("time_s,Fc_N,Ft_N\n0,1,1\n")), "unknown test id 'T9'"),
    (dict(extra=lambda p: (p / "forces" / "T1.csv").write_text("time_s,Fc_N,Ft_N\n0,1,1\n1e-4,nan,1\n")), "NaN"),
    (dict(extra=lambda p: (p / "forces" / "T1.csv").write_text(
        "time_s,Fc_N,Ft_N\n" + "".join(f"{1e-4 * (k if k != 30 else 3)},1,1\n" for k in range(60)))), "not increasing"),
    (dict(extra=lambda p: (p / "forces" / "T1.csv").write_text(
        "time_s,Fc_N,Ft_N\n" + "".join(f"{1e-4 * k},1,1\n" for k in range(10)))), "too short"),
])
def test_validation_errors(tmp_path, mutate, needle):
    with pytest.raises(SpecError) as e:
        measured.load(write(tmp_path, **mutate))
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_demo_refuses_a_bad_campaign_before_running_anything(tmp_path):
    import subprocess
    import sys
    from tests.conftest import REPO
    out = tmp_path / "demo"
    r = subprocess.run([sys.executable, "-m", "cutting.demo", "--campaign", str(tmp_path / "missing"), "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and "campaign.json" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()
