"""How candidate effects change a cut (cutting.effects.apply): typed context, no hidden row keys."""
import math

import pytest

from cutting.effects import Context, all_effects, apply
from slipcast.bond import BondSpec

ROW = {"test_id": "T1", "feed_mm": 0.05, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
       "clearance_deg": 7.0, "cut_order": 3}


def test_compliance_cuts_the_feed_the_measured_thrust_deflects_the_tool_to():
    row, bond = apply(ROW, BondSpec(), {"compliance": 1e-3}, Context(measured_Ft_N=10.0))
    assert row["feed_mm"] == pytest.approx(0.04) and bond == BondSpec()
    assert apply(ROW, BondSpec(), {"compliance": 1e-3})[0]["feed_mm"] == ROW["feed_mm"]   # no thrust known


def test_rate_scales_the_strengths_against_the_campaigns_reference_speed():
    _, bond = apply(ROW, BondSpec(), {"rate": 0.5}, Context(reference_speed_m_min=60.0))
    assert bond.sigma_c_Pa == pytest.approx(BondSpec().sigma_c_Pa * (1 + 0.5 * math.log(2.0)))
    assert apply(ROW, BondSpec(), {"rate": 0.5})[1] == BondSpec()         # its own speed: factor 1


def test_geometric_effects_set_their_cut_keywords_and_the_row_is_not_changed():
    row, _ = apply(ROW, BondSpec(), {"edge_radius": 30.0, "wear_land": 10.0, "friction": 0.1})
    assert (row["edge_radius_um"], row["wear_land_um"], row["friction"]) == (30.0, 30.0, pytest.approx(0.3))
    assert "edge_radius_um" not in ROW and not any(k.startswith("_") for k in row)


def test_measurement_side_effects_leave_the_cut_alone():
    side = [e.name for e in all_effects() if e.cut_change is None]
    assert side and apply(ROW, BondSpec(), {n: 1.0 for n in side}) == (ROW, BondSpec())
