"""The four laboratory tests on the tiny preset with real YADE (shipped parameter set)."""
import json
import subprocess
import sys

import pytest

from calibration import suite
from slipcast import launcher
from slipcast.bond import load_params
from tests.conftest import REPO

pytestmark = [pytest.mark.yade, pytest.mark.slow]


@pytest.fixture(scope="module")
def results():
    bond = load_params(suite.DEFAULT_PARAMS)
    out = {}
    for name, spec in suite.suite_specs("tiny", bond).items():
        d = launcher.run(spec, quiet=True)
        out[name] = json.loads((d / "summary.json").read_text())
        out[name]["_dir"] = d
    return out


@pytest.mark.parametrize("name,key", [("biaxial", "peak_deviatoric_MPa"), ("ucs", "UCS_MPa"),
                                      ("tension", "T_MPa"), ("bending", "MOR_MPa")])
def test_peak_and_post_peak_drop(results, name, key):
    r = results[name]
    assert r[key] > 0
    assert r["post_peak_min_fraction"] < 0.8          # the curve falls after its peak
    for f in ("history.csv", "summary.json", "curve.png", "specimen.png", "cracks.csv"):
        assert (r["_dir"] / f).is_file()


def test_biaxial_modulus_against_bond_prediction(results):
    r = results["biaxial"]
    assert r["initial_slope_Pa"] > 0
    # E from Ec for the packing: the affine (Voigt) bound of the installed bonds;
    # random 2D packings relax below it, to 40-100 % of it
    assert 0.4 * r["E_voigt_GPa"] <= r["E_GPa"] <= 1.02 * r["E_voigt_GPa"]
    # admissible 2D (plane-stress) isotropic range is (-1, 1); a compressed specimen expands
    assert 0.0 < r["nu"] < 1.0


def test_servo_holds_confinement(results):
    r = results["biaxial"]
    assert r["consolidated"]
    assert r["confinement_max_rel_error_linear_range"] <= 0.05


def test_direct_tension_fails_by_tensile_cracks(results):
    assert results["tension"]["tensile_crack_fraction"] >= 0.9


def test_doubling_tensile_strength_scales_T(results):
    bond = load_params(suite.DEFAULT_PARAMS)
    spec = suite.suite_specs("tiny", bond.replace(sigma_c_Pa=2 * bond.sigma_c_Pa))["tension"]
    T2 = json.loads((launcher.run(spec, quiet=True) / "summary.json").read_text())["T_MPa"]
    assert 1.6 <= T2 / results["tension"]["T_MPa"] <= 2.4


def test_monitor_period_does_not_change_the_crack_types():
    """The tensile share with the default period equals the exact one (period 1)."""
    bond = load_params(suite.DEFAULT_PARAMS)
    base = suite.suite_specs("tiny", bond)["tension"]
    a = json.loads((launcher.run(base, quiet=True) / "summary.json").read_text())
    b = json.loads((launcher.run(base.replace(monitor_period=1), quiet=True) / "summary.json").read_text())
    assert abs(a["tensile_crack_fraction"] - b["tensile_crack_fraction"]) <= 0.05
    # the peak is sampled once per period: a coarser sampling may miss up to a few % of it
    assert a["T_MPa"] == pytest.approx(b["T_MPa"], rel=0.05)


def test_flat_joint_signature_against_the_parallel_bond_like_law(results):
    """The shipped set reaches UCS/T >= 10; the parallel-bond-like law on the same
    packing (bending breaks bonds, nothing resists rotation once broken) falls to
    at most half of it."""
    from calibration.signature import signature_table
    rows = {r["key"]: r for r in signature_table("tiny", load_params(suite.DEFAULT_PARAMS),
                                                 keys=["shipped", "parallel_bond"])}
    assert rows["shipped"]["UCS_MPa"] == pytest.approx(results["ucs"]["UCS_MPa"])   # the same cached run
    assert rows["shipped"]["UCS_over_T"] >= 10
    assert rows["parallel_bond"]["UCS_over_T"] <= 0.5 * rows["shipped"]["UCS_over_T"]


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
