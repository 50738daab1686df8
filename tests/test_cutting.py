"""Orthogonal cutting on the tiny preset with real YADE.

The tiny runs use 600 m/min and 20 us (0.2 mm of tool travel) to stay within
seconds; feeds are kept at <= 1/4 of the specimen height so that the held
base does not dominate.  Two packing seeds are averaged: a single tiny cut
has seed-to-seed scatter of tens of % in its mean forces.
"""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from cutting.campaign import load_campaign
from cutting.spec_build import cut_spec
from slipcast import launcher
from slipcast.errors import SpecError
from tests.conftest import REPO

pytestmark = [pytest.mark.yade, pytest.mark.slow]
FAST = dict(speed_m_min=600.0, duration_ms=0.02)
SEEDS = (1, 2)


def cut(**kw):
    d = launcher.run(cut_spec("tiny", **{**FAST, **kw}), quiet=True)
    return json.loads((d / "summary.json").read_text()), d


def mean_over_seeds(key, **kw):
    return float(np.mean([cut(seed=s, **kw)[0][key] for s in SEEDS]))


def test_cut_outputs_and_physics():
    s, d = cut(feed_mm=0.025, seed=1)
    hist = pd.read_csv(d / "history.csv")
    assert list(hist.columns) == ["time_s", "Fc_N_per_mm", "Ft_N_per_mm", "cracks_tensile", "cracks_shear", "tool_x_m"]
    assert hist.time_s.is_monotonic_increasing and hist.tool_x_m.is_monotonic_decreasing
    for k in ("Fc_mean_N_per_mm", "Ft_mean_N_per_mm", "Fc_std_N_per_mm", "Ft_std_N_per_mm", "cracks_tensile",
              "cracks_shear", "tensile_fraction", "n_chips", "subsurface_damage_um", "Ra_um"):
        assert k in s
    assert s["Fc_mean_N_per_mm"] > 0 and s["Ft_mean_N_per_mm"] > 0
    assert s["cracks_tensile"] > s["cracks_shear"]
    assert s["n_chips"] >= 1
    assert s["Fc_mean_N"] == pytest.approx(s["Fc_mean_N_per_mm"] * 2.5)
    for f in ("forces.png", "snapshot_000.png", "snapshot_100.png", "cracks.csv"):
        assert (d / f).is_file()


def test_doubling_feed_raises_cutting_force():
    f1 = mean_over_seeds("Fc_mean_N_per_mm", feed_mm=0.025)
    f2 = mean_over_seeds("Fc_mean_N_per_mm", feed_mm=0.05)
    assert 1.4 <= f2 / f1 <= 2.6


def test_edge_radius_raises_thrust():
    sharp = mean_over_seeds("Ft_mean_N_per_mm", feed_mm=0.025)
    round_ = mean_over_seeds("Ft_mean_N_per_mm", feed_mm=0.025, edge_radius_um=20.0)
    assert round_ > sharp


@pytest.mark.parametrize("args,needle", [
    (["--feed-mm", "-0.1"], "feed_mm"),
    (["--feed-mm", "0.1", "--rake-deg", "95"], "rake_deg"),
    (["--feed-mm", "5"], "feed_m"),
])
def test_bad_options_one_line(tmp_path, args, needle):
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "cutting", "run", "--preset", "tiny", "--speed-m-min", "60",
                        "--out", str(out)] + args, cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists()


def test_campaign_validation(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg\nA,0.1,60,2.5,5,7\nA,0.2,60,2.5,5,7\n")
    with pytest.raises(SpecError, match="duplicate test_id 'A'"):
        load_campaign(p)
    p.write_text("test_id,feed_mm,speed_m_min,width_mm,rake_deg\nA,0.1,60,2.5,5\n")
    with pytest.raises(SpecError, match="clearance_deg"):
        load_campaign(p)
    rows = load_campaign(REPO / "cutting" / "campaigns" / "reference.csv")
    assert [r["feed_mm"] for r in rows] == [0.05, 0.10, 0.15, 0.20]
