"""The four laboratory tests as smoke runs (tiny, seed 1, shipped set, real YADE), and the CLI's input checks.

The smoke runs load at SMOKE_LOADING (faster than the quasi-static suite): they
check that each test runs and that its outputs agree with each other.  The
physics (UCS/T, the Voigt bound, the servo, strength scaling, the rate check)
is make validate's (validation/checks.py)."""
import json
import subprocess
import sys

import pandas as pd
import pytest

from calibration import bending, biaxial, tension, ucs
from tests.conftest import REPO, SMOKE_LOADING

PEAK = {"biaxial": ("peak_deviatoric_MPa", "deviatoric_stress_Pa", biaxial.COLUMNS),
        "ucs": ("UCS_MPa", "axial_stress_Pa", ucs.COLUMNS),
        "tension": ("T_MPa", "axial_stress_Pa", tension.COLUMNS),
        "bending": ("MOR_MPa", "flexural_stress_Pa", bending.COLUMNS)}


@pytest.mark.smoke
@pytest.mark.parametrize("name", list(PEAK))
def test_smoke_lab_test_outputs_are_consistent(smoke_suite, name):
    s, d, spec = smoke_suite[name]
    key, col, columns = PEAK[name]
    for f in ("spec.json", "log.txt", "history.csv", "summary.json", "curve.png", "specimen.png", "cracks.csv",
              "provenance.json"):
        assert (d / f).is_file(), f
    prov = json.loads((d / "provenance.json").read_text())
    assert prov["status"] == "complete" and prov["hash"] == spec.hash and prov["steps"] == s["steps"]
    assert prov["particles"] == s["n_particles"] and s["velocity_m_s"] == SMOKE_LOADING["velocity_m_s"]
    hist = pd.read_csv(d / "history.csv")
    assert list(hist.columns) == columns
    assert hist.time_s.is_monotonic_increasing and hist.step.is_monotonic_increasing
    assert hist.step.iloc[-1] <= s["steps"]
    # the summary's peak is the history's (MPa against Pa) and the run stopped after it
    peak = hist[col].max()
    assert peak > 0 and s[key] == pytest.approx(peak / 1e6, rel=1e-9)
    assert hist[col].iloc[-1] < spec.stop_fraction * peak
    assert s["post_peak_min_fraction"] == pytest.approx(hist[col].iloc[hist[col].idxmax():].min() / peak, rel=1e-9)
    # crack counts: summary, cracks.csv and (where recorded) the history's last row
    cracks = pd.read_csv(d / "cracks.csv")
    assert list(cracks.columns) == ["step", "time_s", "x_m", "y_m", "id1", "id2", "type"]
    assert len(cracks) == s["cracks_tensile"] + s["cracks_shear"] > 0
    assert (cracks.type == "tensile").sum() == s["cracks_tensile"]
    assert s["tensile_crack_fraction"] == pytest.approx(s["cracks_tensile"] / len(cracks))
    assert cracks.step.is_monotonic_increasing and cracks.step.max() <= s["steps"]
    if "cracks_tensile" in hist:
        assert hist.cracks_tensile.is_monotonic_increasing
        assert hist.cracks_tensile.iloc[-1] + hist.cracks_shear.iloc[-1] <= len(cracks)


@pytest.mark.smoke
def test_smoke_biaxial_reports_its_confinement(smoke_suite):
    s, d, spec = smoke_suite["biaxial"]
    assert s["confining_stress_MPa"] == pytest.approx(spec.confining_stress_Pa / 1e6)
    hist = pd.read_csv(d / "history.csv")
    assert (hist.deviatoric_stress_Pa - (hist.axial_stress_Pa - hist.lateral_stress_Pa)).abs().max() <= 1e-6 * hist.axial_stress_Pa.abs().max()
    assert (hist.volumetric_strain - (hist.axial_strain - hist.lateral_strain)).abs().max() <= 1e-12
    for k in ("E_GPa", "nu", "E_voigt_GPa", "consolidated", "confinement_max_rel_error_linear_range"):
        assert k in s


def test_signature_refuses_an_unknown_variant(tmp_path):
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "calibration", "signature", "--variants", "shipped,plain",
                        "--out", str(out)], cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and "'plain'" in r.stderr and "--variants" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


@pytest.mark.parametrize("args,needle", [
    (["--velocity-m-s", "-1"], "velocity"),
    (["--params", "/nonexistent/p.json"], "not found"),
])
def test_bad_input_one_line(tmp_path, args, needle):
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "calibration", "run", "--preset", "tiny", "--out", str(out)] + args,
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


def test_params_file_with_unknown_key(tmp_path):
    p = tmp_path / "p.json"
    p.write_text(json.dumps({"sigma_c_Pa": 30e6, "tensile_strenght": 1}))
    out = tmp_path / "o"
    r = subprocess.run([sys.executable, "-m", "calibration", "run", "--params", str(p), "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0 and "tensile_strenght" in r.stderr and str(p) in r.stderr
    assert not out.exists()
