"""Orthogonal cutting on the tiny preset (0.4 x 0.3 mm, ~580 particles) with real YADE.

The runs use 120 m/min and 0.15 ms (0.3 mm of tool travel) with the time step
at 1.0 x the bond law's bound (timestep_safety 1.0; measured on one tiny cut:
mean Fc within 10 % of safety 0.5, well inside its own scatter).  Faster
cutting is not an option: at 10 m/s the impact stress rho c v (~110 MPa) alone
breaks the 40 MPa bonds.  0.15 ms, not 0.1: at 0.1 ms the steady window of a
50 um cut (after the 87 um entry taper plus one h) is only 80 um of travel,
about five grain diameters, against 132 um at 25 um, so the two feeds were
averaged over different and very short stretches of cutting.

The two trend checks of the issue are measured on seed ensembles: a single
tiny cut is a few chips long, so one packing's answer scatters by more than
the effect.  Measured with the faced top (packing generated 4 Rmax taller),
h 25 -> 50 um, Fc per seed (N/mm):
  0.1 ms,  seeds 1-3: 2.49 -> 3.15, 0.75 -> 0.96, 0.98 -> 0.86 (means 1.41 -> 1.66, ratio 1.18);
  0.15 ms, seeds 1-5: 1.51 -> 4.05, 0.56 -> 2.69, 1.27 -> 1.86, 2.24 -> 4.33, 2.56 -> 3.26
  (per-seed ratios 2.68, 4.83, 1.47, 1.93, 1.28; means 1.63 -> 3.24, ratio 1.99; seeds
  1-3 alone 2.58, at the edge of the range).
The feed check therefore uses the mean of TREND_SEEDS = 5 packings.  The
edge-radius check compares the means of Ft at h 50 um over the same five
packings (the sharp cuts are the feed check's): measured, sharp -> 20 um edge,
seeds 1-5: 3.32 -> 4.76, 1.77 -> 0.03, 0.22 -> 1.08, 1.35 -> 1.73, 0.10 -> 0.31
N/mm (means 1.35 -> 1.58; higher in 4 of 5 packings; seeds 1-2 alone, the
check's earlier ensemble, 2.54 -> 2.40: in seed 2 the edged tool lifted a
slab early and cut air, Fc 0.64 N/mm).  It was run at h 25 um before the top
was faced.  Faced, h 25 um (1.7 mean grain diameters)
is too shallow for a tiny cut to say anything about the edge: for both tools
the layer of one or two grains ahead splits off along the cut line and the
tool moves through air over most of the window (Fc per 20 um of travel ~0
for 100-150 um, seeds 1-3), and the 3-seed means of Ft were 0.66 (sharp) and
0.33 N/mm (20 um edge), each set by a few contact events.
"""
import json
import subprocess
import sys

import pandas as pd
import pytest

from cutting.campaign import load_campaign
from cutting.spec_build import cut_spec
from slipcast import launcher
from slipcast.errors import SpecError
from tests.conftest import REPO

pytestmark = [pytest.mark.yade, pytest.mark.slow]
FAST = dict(speed_m_min=120.0, duration_ms=0.15)
TEST_TIMESTEP_SAFETY = 1.0


def tiny_spec(**kw):
    return cut_spec("tiny", **{**FAST, **kw}).replace(timestep_safety=TEST_TIMESTEP_SAFETY)


def cut(**kw):
    d = launcher.run(tiny_spec(**kw), quiet=True)
    return json.loads((d / "summary.json").read_text()), d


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
    assert s["facing_removed_particles"] > 0 and s["facing_depth_um"] > 0
    assert s["Fc_mean_N"] == pytest.approx(s["Fc_mean_N_per_mm"] * 2.5)
    for f in ("forces.png", "snapshot_000.png", "snapshot_100.png", "cracks.csv"):
        assert (d / f).is_file()


#: packing seeds averaged by the trend checks (see the module docstring)
TREND_SEEDS = (1, 2, 3, 4, 5)
EDGE_SEEDS = TREND_SEEDS


def mean_of(key, seeds, **kw):
    """Mean of a summary number over packing seeds; the cuts run two at a time (launcher.run_many)."""
    dirs = launcher.run_many([tiny_spec(**kw, seed=s) for s in seeds])
    return sum(json.loads((d / "summary.json").read_text())[key] for d in dirs) / len(seeds)


def test_doubling_feed_raises_cutting_force():
    f1 = mean_of("Fc_mean_N_per_mm", TREND_SEEDS, feed_mm=0.025)
    f2 = mean_of("Fc_mean_N_per_mm", TREND_SEEDS, feed_mm=0.05)
    assert 1.4 <= f2 / f1 <= 2.6, (f1, f2)


#: uncut chip thickness of the edge-radius check (see the module docstring: at 25 um the
#: tiny cut is not engaged over its whole window)
EDGE_FEED_MM = 0.05


def test_edge_radius_raises_thrust():
    sharp = mean_of("Ft_mean_N_per_mm", EDGE_SEEDS, feed_mm=EDGE_FEED_MM)
    round_ = mean_of("Ft_mean_N_per_mm", EDGE_SEEDS, feed_mm=EDGE_FEED_MM, edge_radius_um=20.0)
    assert round_ > sharp, (sharp, round_)


@pytest.mark.parametrize("args,needle", [
    (["--feed-mm", "-0.1"], "feed_mm"),
    (["--feed-mm", "0.1", "--rake-deg", "95"], "rake_deg"),
    (["--feed-mm", "5"], "feed_m"),
    (["--feed-mm", "0.05", "--facing-rmax", "-1"], "facing_depth_rmax"),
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


def test_rounded_tool_starts_outside_the_specimen():
    """The first recorded force of a cut is zero whatever the edge radius (the tool starts
    START_GAP x Rmax from the specimen, measured from its leading point)."""
    s, d = cut(feed_mm=0.025, seed=1, edge_radius_um=40.0, duration_ms=0.03)
    hist = pd.read_csv(d / "history.csv")
    assert (hist.Fc_N_per_mm.iloc[:2].abs() < 1e-9).all() and (hist.Ft_N_per_mm.iloc[:2].abs() < 1e-9).all()


def test_seed_ensemble_of_a_cut(tmp_path):
    """--seeds 2: one cut per packing seed, ensemble.json with their mean and standard deviation."""
    out = tmp_path / "ens"
    r = subprocess.run([sys.executable, "-m", "cutting", "run", "--preset", "tiny", "--feed-mm", "0.025",
                        "--speed-m-min", str(FAST["speed_m_min"]), "--duration-ms", str(FAST["duration_ms"]),
                        "--timestep-safety", str(TEST_TIMESTEP_SAFETY), "--seeds", "2", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ens = json.loads((out / "ensemble.json").read_text())
    assert ens["seeds"] == [1, 2]
    fc = [cut(feed_mm=0.025, seed=s)[0]["Fc_mean_N_per_mm"] for s in (1, 2)]   # the same cached runs
    assert ens["mean"]["Fc_mean_N_per_mm"] == pytest.approx(sum(fc) / 2)
    assert ens["std"]["Fc_mean_N_per_mm"] == pytest.approx(abs(fc[0] - fc[1]) / 2 ** 0.5)
    assert ens["std"]["Fc_mean_N_per_mm"] > 0          # two packings, two answers


def test_seed_ensemble_refuses_zero_seeds(tmp_path):
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "cutting", "run", "--preset", "tiny", "--feed-mm", "0.025",
                        "--speed-m-min", "60", "--seeds", "0", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and "--seeds" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
