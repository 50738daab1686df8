"""The flat-joint-like bond on a real YADE pair: strengths, stiffness, rolling after breakage."""
import pytest

from slipcast import launcher
from slipcast.results import read_summary
from slipcast.bond import BondSpec
from slipcast.pair import PairSpec

pytestmark = pytest.mark.smoke


def run_pair(**kw):
    bond = BondSpec(**kw.pop("bond", {}))
    d = launcher.run(PairSpec(bond=bond, **kw), quiet=True)
    return read_summary(d).summary


def test_tensile_break_at_predicted_force():
    s = run_pair(mode="tension", bond={"sigma_c_Pa": 30e6})
    # predicted: sigma_c * 2 rmin t, t = rmin + rmax
    assert s["tensile_strength_pred_N"] == pytest.approx(30e6 * 2 * 5e-6 * 15e-6)
    assert s["peak_force_N"] == pytest.approx(s["tensile_strength_pred_N"], rel=0.02)
    assert (s["cracks_tensile"], s["cracks_shear"]) == (1, 0)


def test_shear_break_at_predicted_force():
    s = run_pair(mode="shear", bond={"cohesion_Pa": 200e6, "phi_deg": 20.0})
    assert s["peak_force_N"] == pytest.approx(s["shear_strength_at_Fn_pred_N"], rel=0.02)
    # the sideways motion only stretches the pair slightly: close to c*A itself
    assert s["peak_force_N"] == pytest.approx(s["shear_strength_pred_N"], rel=0.1)
    assert (s["cracks_tensile"], s["cracks_shear"]) == (0, 1)


def test_normal_stiffness_matches_mapping():
    s = run_pair(mode="stiffness", r1_m=6e-6, r2_m=9e-6, bond={"Ec_Pa": 20e9})
    t = 6e-6 + 9e-6
    assert s["kn_pred_N_per_m"] == pytest.approx(20e9 * 2 * 6e-6 * t / (15e-6))
    assert s["kn_measured_N_per_m"] == pytest.approx(s["kn_pred_N_per_m"], rel=0.02)
    assert s["ks_N_per_m"] == pytest.approx(s["kn_pred_N_per_m"] / 3.0, rel=1e-6)


def test_rolling_resistance_after_breakage_on_and_off():
    on = run_pair(mode="rolling", bond={"rolling_after_break": True})
    off = run_pair(mode="rolling", bond={"rolling_after_break": False})
    for s in (on, off):
        assert s["cracks_shear"] == 1 and s["in_contact_after_break"]
    assert on["moment_after_break_Nm"] > 0
    assert on["moment_after_break_Nm"] <= on["rolling_limit_Nm"] * 1.001
    assert off["moment_after_break_Nm"] == 0.0


def test_bending_criterion_breaks_only_the_parallel_bond_variant():
    """Spinning one particle loads the bond in bending: with ``bending_breaks`` it breaks
    in tension when -Fn + 3|M|/r reaches sigma_c A; the flat-joint set does not break then."""
    pb = run_pair(mode="bending", bond={"bending_breaks": True})
    fj = run_pair(mode="bending", bond={"bending_breaks": False})
    assert pb["broke"] and (pb["cracks_tensile"], pb["cracks_shear"]) == (1, 0)
    assert pb["peak_edge_load_N"] == pytest.approx(pb["tensile_strength_pred_N"], rel=0.02)
    # the flat-joint set carries the same spin past that load (it ends in shear or not at all)
    assert fj["cracks_tensile"] == 0
    assert fj["peak_edge_load_N"] > 1.2 * fj["tensile_strength_pred_N"]


def test_the_rotational_cap_leaves_the_validated_set_alone_and_shortens_a_stiffer_shear():
    """The shipped set (kn/ks 3, alpha_kr 1) keeps exactly the step the time-step study chose;
    kn/ks = 1 makes the spin mode sqrt(3) x faster relative to the translational one, so its
    step is sqrt(1/3) of the bound; a softer rolling spring or shear never lengthens a step."""
    import math
    from slipcast.bond import BondSpec, estimated_timestep, rotational_cap
    from slipcast.packing import PackingSpec
    shipped = BondSpec()
    assert rotational_cap(shipped, 2.0) == 1.0
    assert rotational_cap(shipped.replace(kn_over_ks=1.0), 2.0) == pytest.approx(math.sqrt(1 / 3))
    assert rotational_cap(shipped.replace(kn_over_ks=5.0), 2.0) == 1.0
    assert rotational_cap(shipped.replace(alpha_kr=3.0), 2.0) == pytest.approx(math.sqrt(3 / 7))
    pk = PackingSpec()
    assert estimated_timestep(pk, shipped.replace(kn_over_ks=1.0), 1.0) == pytest.approx(
        math.sqrt(1 / 3) * estimated_timestep(pk, shipped, 1.0))
