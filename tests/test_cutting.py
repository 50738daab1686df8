"""Orthogonal cutting: the smoke cut (tiny, 0.04 ms, real YADE) and the CLI's input checks.

The smoke cut checks that a cut runs and that its outputs agree with each other
(columns and units, monotone time, the tool moving one way, the summary's counts
against cracks.csv and the history, N against N/mm x width).  What the forces
are (the feed trend, the edge radius) is make validate's: seed ensembles of
0.15 ms cuts (validation/checks.py)."""
import json
import subprocess
import sys

import pandas as pd
import pytest

from cutting.campaign import load_campaign
from slipcast import launcher
from slipcast.results import read_summary
from slipcast.errors import SpecError
from tests.conftest import REPO, ROUNDED_CUT, SMOKE_CUT, SMOKE_FEED_MM, SMOKE_TIMESTEP_SAFETY, smoke_cut_spec

HISTORY_COLUMNS = ["time_s", "Fc_N_per_mm", "Ft_N_per_mm", "cracks_tensile", "cracks_shear", "tool_x_m",
                   "Fc_flank_N_per_mm", "Ft_flank_N_per_mm"]
SUMMARY_KEYS = ("Fc_mean_N_per_mm", "Ft_mean_N_per_mm", "Fc_std_N_per_mm", "Ft_std_N_per_mm", "Fc_mean_N",
                "Ft_mean_N", "cracks_tensile", "cracks_shear", "tensile_fraction", "n_chips", "chip_sizes_particles",
                "subsurface_damage_um", "Ra_um", "Rz_um", "steady_window_s", "facing_removed_particles",
                "n_particles", "steps", "dt_s", "Fc_flank_mean_N_per_mm", "Ft_flank_mean_N_per_mm",
                "flank_contact_fraction")


@pytest.mark.smoke
def test_smoke_cut_outputs_are_consistent(smoke_cut):
    s, d = smoke_cut
    spec = smoke_cut_spec()
    for f in ("spec.json", "log.txt", "history.csv", "summary.json", "cracks.csv", "provenance.json",
              "forces.png", "snapshot_000.png", "snapshot_100.png"):
        assert (d / f).is_file(), f
    prov = json.loads((d / "provenance.json").read_text())
    assert prov["status"] == "complete" and prov["hash"] == spec.hash and prov["steps"] == s["steps"]
    for k in SUMMARY_KEYS:
        assert k in s, k
    hist = pd.read_csv(d / "history.csv")
    assert list(hist.columns) == HISTORY_COLUMNS
    assert hist.time_s.is_monotonic_increasing and hist.time_s.iloc[-1] == pytest.approx(spec.duration_s, rel=0.02)
    assert hist.tool_x_m.is_monotonic_decreasing
    travel = hist.tool_x_m.iloc[0] - hist.tool_x_m.iloc[-1]
    assert travel == pytest.approx(spec.speed_m_s * (hist.time_s.iloc[-1] - hist.time_s.iloc[0]), rel=0.02)
    # the first records are before contact (the tool starts outside the specimen)
    assert (hist.Fc_N_per_mm.iloc[:2].abs() < 1e-9).all()
    # counts: the history's last row, the summary and cracks.csv say the same
    cracks = pd.read_csv(d / "cracks.csv")
    assert list(cracks.columns) == ["step", "time_s", "x_m", "y_m", "id1", "id2", "type"]
    assert len(cracks) == s["cracks_tensile"] + s["cracks_shear"]
    assert (cracks.type == "tensile").sum() == s["cracks_tensile"]
    assert (hist.cracks_tensile.iloc[-1], hist.cracks_shear.iloc[-1]) == (s["cracks_tensile"], s["cracks_shear"])
    assert hist.cracks_tensile.is_monotonic_increasing and hist.cracks_shear.is_monotonic_increasing
    assert cracks.time_s.is_monotonic_increasing and (cracks.time_s <= hist.time_s.iloc[-1] * (1 + 1e-9)).all()
    # units: N for the width of cut = N/mm x mm; the mean is the mean over the steady window
    assert s["Fc_mean_N"] == pytest.approx(s["Fc_mean_N_per_mm"] * spec.width_of_cut_m * 1e3)
    lo, hi = s["steady_window_s"]
    win = hist[(hist.time_s >= lo) & (hist.time_s <= hi)]
    assert len(win) > 0 and s["Fc_mean_N_per_mm"] == pytest.approx(win.Fc_N_per_mm.mean(), rel=1e-6)
    assert s["n_chips"] == len(s["chip_sizes_particles"]) and s["facing_removed_particles"] > 0
    assert s["cracks_tensile"] + s["cracks_shear"] > 0        # the tool engaged and broke bonds


@pytest.mark.smoke
@pytest.mark.parametrize("which", ["sharp", "rounded"])
def test_the_flank_force_is_the_faces_behind_the_edge(smoke_runs, which):
    """The flank's force (wear land, clearance face) is part of the tool's, and the surface
    can only push the flank up: a face below and behind the edge takes compression from
    below, friction tilts it by at most mu x sin(clearance).  The rake face's force need not
    point up (static friction under mu N, rake 5 deg): counted in, it made this test fail on
    the sharp smoke cut (checked 2026-12-25); which faces are the flank is
    tests/test_cut_post.py's."""
    spec = smoke_cut_spec(**(ROUNDED_CUT if which == "rounded" else {}))
    d = smoke_runs[spec.hash]
    hist, s = pd.read_csv(d / "history.csv"), read_summary(d).summary
    assert hist.Fc_flank_N_per_mm.notna().all() and hist.Ft_flank_N_per_mm.notna().all()
    assert (hist.Ft_flank_N_per_mm >= -1e-12).all()
    assert 0.0 <= s["flank_contact_fraction"] <= 1.0
    lo, hi = s["steady_window_s"]
    win = hist[(hist.time_s >= lo) & (hist.time_s <= hi)]
    assert s["Ft_flank_mean_N_per_mm"] == pytest.approx(win.Ft_flank_N_per_mm.mean(), rel=1e-6, abs=1e-12)
    # the rest of the tool carries the chip: the flank is not the whole tool
    assert (hist.Fc_N_per_mm - hist.Fc_flank_N_per_mm).abs().max() > 0


@pytest.mark.smoke
def test_rounded_tool_starts_outside_the_specimen(smoke_runs):
    """The first recorded force of a cut is zero whatever the edge radius (the tool starts
    START_GAP x Rmax from the specimen, measured from its leading point; a 40 um edge started
    inside it by up to r_e - START_GAP x Rmax before KIND_VERSION 2)."""
    d = smoke_runs[smoke_cut_spec(**ROUNDED_CUT).hash]
    hist = pd.read_csv(d / "history.csv")
    assert (hist.Fc_N_per_mm.iloc[:2].abs() < 1e-9).all() and (hist.Ft_N_per_mm.iloc[:2].abs() < 1e-9).all()
    assert (hist.Fc_N_per_mm.abs() > 0).any()                 # and it does reach the specimen


@pytest.mark.smoke
def test_seed_ensemble_of_a_cut(tmp_path, smoke_cut):
    """--seeds 2: one cut per packing seed, ensemble.json with their mean and standard deviation."""
    out = tmp_path / "ens"
    r = subprocess.run([sys.executable, "-m", "cutting", "run", "--preset", "tiny", "--feed-mm", str(SMOKE_FEED_MM),
                        "--speed-m-min", str(SMOKE_CUT["speed_m_min"]), "--duration-ms", str(SMOKE_CUT["duration_ms"]),
                        "--timestep-safety", str(SMOKE_TIMESTEP_SAFETY), "--seeds", "2", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ens = json.loads((out / "ensemble.json").read_text())
    assert ens["seeds"] == [1, 2]
    assert ens["runs"]["1"] == str(smoke_cut[1])              # seed 1 is the smoke cut, reused from the cache
    fc = [read_summary(launcher.run(smoke_cut_spec(seed=s), quiet=True)).summary
          ["Fc_mean_N_per_mm"] for s in (1, 2)]
    assert ens["mean"]["Fc_mean_N_per_mm"] == pytest.approx(sum(fc) / 2)
    assert ens["std"]["Fc_mean_N_per_mm"] == pytest.approx(abs(fc[0] - fc[1]) / 2 ** 0.5)


@pytest.mark.parametrize("args,needle", [
    (["--feed-mm", "-0.1"], "--feed-mm"),
    (["--feed-mm", "0.1", "--rake-deg", "95"], "--rake-deg"),
    (["--feed-mm", "5"], "--feed-mm"),
    (["--feed-mm", "0.05", "--facing-rmax", "-1"], "--facing-rmax"),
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


def test_seed_ensemble_refuses_zero_seeds(tmp_path):
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "cutting", "run", "--preset", "tiny", "--feed-mm", "0.025",
                        "--speed-m-min", "60", "--seeds", "0", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and "--seeds" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
