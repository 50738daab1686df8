"""Pure-Python parts of a cut: the steady window, the cut spec's boundary options (no YADE)."""
import math

import numpy as np
import pytest

from cutting import post
from cutting.spec_build import cut_spec
from slipcast.errors import SpecError

UM = 1e-6


def test_steady_window_skips_the_taper_and_one_feed():
    # a long cut: skip = taper + 1 h, longer than 25 % of the path
    assert post.steady_skip(1000 * UM, 100 * UM, taper_length=173 * UM) == pytest.approx(273 * UM)
    # a short taper: 25 % of the path wins
    assert post.steady_skip(1000 * UM, 20 * UM, taper_length=10 * UM) == pytest.approx(250 * UM)


def test_steady_window_never_swallows_the_cut():
    """A cut shorter than its transient is averaged over its last 40 %, not over everything."""
    total = 180 * UM
    skip = post.steady_skip(total, 75 * UM, taper_length=130 * UM)
    assert skip == pytest.approx(post.STEADY_MAX_SKIP_FRACTION * total)
    x_entry = 0.4e-3
    tool_x = x_entry + 20 * UM - np.linspace(0, total + 20 * UM, 200)
    mask = post.steady_mask(tool_x, x_entry, 75 * UM, 130 * UM)
    travel = x_entry - tool_x
    assert mask.any() and not mask[travel < skip].any() and mask[travel >= skip].all()


def test_entry_taper_length_follows_its_angle():
    s = cut_spec("tiny", feed_mm=0.05, speed_m_min=120)
    assert s.entry_ramp_length_m == pytest.approx(50 * UM / np.tan(np.radians(s.entry_ramp_deg)))
    assert s.replace(entry_ramp_deg=90.0).entry_ramp_length_m == 0.0


@pytest.mark.parametrize("field,value", [("entry_ramp_deg", 2.0), ("entry_ramp_deg", 120.0),
                                         ("far_end_free_feeds", -1.0), ("far_end_free_feeds", 50.0),
                                         ("facing_depth_rmax", -1.0), ("facing_depth_rmax", 30.0)])
def test_bad_boundary_options_are_named(field, value):
    s = cut_spec("tiny", feed_mm=0.05, speed_m_min=120)
    with pytest.raises(SpecError, match=field):
        s.replace(**{field: value})


def test_campaign_subset_by_test_id():
    from pathlib import Path
    from cutting.campaign import load_campaign, select
    ref = Path(__file__).resolve().parent.parent / "cutting" / "campaigns" / "reference.csv"
    rows = load_campaign(ref)
    assert [r["test_id"] for r in select(rows, "T2,T1", ref)] == ["T1", "T2"]
    assert select(rows, None, ref) == rows
    with pytest.raises(SpecError, match="unknown test_id 'T9'"):
        select(rows, "T1,T9", ref)


def test_surface_level_is_the_mean_line_not_the_highest_particle():
    r = 5 * UM
    row = [[2 * r * k + r, 100 * UM, r] for k in range(20)]          # a flat row: level = its top
    assert post.surface_level(row, 4 * r) == pytest.approx(100 * UM + r)
    tall = row + [[3 * r, 100 * UM + 2 * r, r]]                       # one particle standing 2 r above
    level = post.surface_level(tall, 4 * r)
    assert 100 * UM + r < level < 100 * UM + 3 * r
    assert level == pytest.approx(100 * UM + r + 2 * r / 10)          # 1 of 10 bins raised by 2 r


def test_a_window_too_short_for_taper_plus_h_is_warned():
    """The quick reference campaign's h 0.15 / 0.2 mm at 0.5 ms: taper + h exceeds 60 % of the
    travel, so the mean includes the entry transient; h 0.05 mm fits, and so does h 0.2 mm at paper scale."""
    q = cut_spec("quick", feed_mm=0.2, speed_m_min=60)
    assert "steady window capped" in q.window_warning()
    assert cut_spec("quick", feed_mm=0.05, speed_m_min=60).window_warning() is None
    assert cut_spec("paper", feed_mm=0.2, speed_m_min=60).window_warning() is None


@pytest.mark.parametrize("edge_um,land_um", [(0, 0), (0, 40), (20, 0), (20, 40)])
def test_every_face_of_the_tool_has_a_name(edge_um, land_um):
    """face_names follows profile's polygon: one name per face, the top last, the flank (wear
    land, clearance face) the faces after the edge, and the land there only when it exists."""
    from cutting.tool import FLANK_FACES, ToolSpec, face_names, profile
    tool = ToolSpec(edge_radius_m=edge_um * 1e-6, wear_land_m=land_um * 1e-6)
    pts = profile(tool, 1e-4, 1e-4)
    names = face_names(tool)
    assert len(names) == len(pts)                    # polyline segments + the closing top
    assert names[0] == "rake" and names[-1] == "top" and names[-2] == "clearance"
    assert ("wear_land" in names) == (land_um > 0) and ("edge" in names) == (edge_um > 0)
    for k, n in enumerate(names[:-1]):               # the faces of the flank run along +x (behind the edge)
        (x1, y1), (x2, y2) = pts[k], pts[k + 1]
        if n in FLANK_FACES:
            # it starts at the edge's lowest point, or where the arc meets the 7 deg clearance face
            lift = edge_um * 1e-6 * (1 - math.cos(math.radians(tool.clearance_deg)))
            assert x2 > x1 and y2 >= y1 - 1e-15 and y1 - min(p[1] for p in pts) <= lift + 1e-12
    if land_um:
        k = names.index("wear_land")
        assert pts[k + 1][0] - pts[k][0] == pytest.approx(land_um * 1e-6) and pts[k + 1][1] == pts[k][1]


@pytest.mark.parametrize("edge_um,land_um,want", [(0, 0, ["clearance"]), (0, 40, ["wear_land", "clearance"]),
                                                   (20, 0, ["clearance"]), (20, 40, ["wear_land", "clearance"])])
def test_the_flank_is_the_land_and_the_clearance_face_only(edge_um, land_um, want):
    """The faces whose force is the flank's: never the rake face, the edge arc or the top (the
    cut's flank force sums exactly these facets; slipcast.yade.cut.flank_ids maps them to ids)."""
    from cutting.tool import ToolSpec, face_names, flank_indices
    tool = ToolSpec(edge_radius_m=edge_um * 1e-6, wear_land_m=land_um * 1e-6)
    names = face_names(tool)
    assert [names[k] for k in flank_indices(tool)] == want
    assert flank_indices(tool) == list(range(len(names) - 1 - len(want), len(names) - 1))   # the last before the top


def test_flank_stats_over_the_steady_window():
    fc = np.array([5.0, 0.0, 0.0, 0.2, 0.0, 0.4])
    ft = np.array([9.0, 0.0, 0.0, 1.0, 0.0, 3.0])
    mask = np.array([False, True, True, True, True, True])
    s = post.flank_stats(fc, ft, mask)
    assert s["flank_contact_fraction"] == pytest.approx(2 / 5)        # two of the window's five touch
    assert s["Fc_flank_mean_N_per_mm"] == pytest.approx(0.6 / 5) and s["Ft_flank_mean_N_per_mm"] == pytest.approx(4 / 5)
    old = post.flank_stats(np.full(6, np.nan), np.full(6, np.nan), mask)      # a history without the flank
    assert all(np.isnan(v) for v in old.values())
