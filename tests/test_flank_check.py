"""The flank split of an arm's force (cutting.flank_check): the pure parts, no YADE.  The
re-cuts themselves are `make flank-check`'s; the flank force they read is recorded by every
cut (tests/test_cutting.py checks it on the smoke cuts)."""
import math

import numpy as np

import pytest

from cutting import flank_check, library
from slipcast.errors import SpecError
from tests.conftest import REPO

pytestmark = pytest.mark.unit
TINY = REPO / "cutting" / "libraries" / "tiny"


def test_the_cells_are_the_librarys_own_specs():
    design, rows = library.load(TINY)
    arm = library.Arm("wear_land", 120.0)
    cells = flank_check.cells_of(design, rows, arm, 0.06, [1001, 1007])
    got = {(r["arm"], int(r["seed"])): r["spec_hash"] for r in rows if float(r["feed_mm"]) == 0.06}
    for seed, a, b in cells:
        assert a.hash == got[("wear_land=120", seed)] and b.hash == got[("baseline", seed)]


def test_a_stale_or_missing_row_is_named():
    design, rows = library.load(TINY)
    arm = library.Arm("wear_land", 120.0)
    stale = [dict(r, spec_hash="000000000000") if (r["arm"], int(r["seed"]), float(r["feed_mm"])) ==
             ("baseline", 1007, 0.06) else r for r in rows]
    with pytest.raises(SpecError, match=r"library.csv: the row of arm baseline, feed 0.06 mm, seed 1007 has spec_hash"):
        flank_check.cells_of(design, stale, arm, 0.06, [1007])
    gone = [r for r in rows if not (r["arm"] == "wear_land=120" and int(r["seed"]) == 1001)]
    with pytest.raises(SpecError, match=r"library.csv: no row for arm wear_land=120, feed 0.06 mm, seed 1001"):
        flank_check.cells_of(design, gone, arm, 0.06, [1001])


def _summary(fc, ft, fc_fl, ft_fl, touch):
    return {"Fc_mean_N_per_mm": fc, "Ft_mean_N_per_mm": ft, "Fc_flank_mean_N_per_mm": fc_fl,
            "Ft_flank_mean_N_per_mm": ft_fl, "flank_contact_fraction": touch}


def test_the_split_adds_up_and_checks_the_library_rows():
    arm, base = _summary(3.0, 2.5, 0.7, 1.9, 0.8), _summary(1.5, 0.4, 0.0, 0.1, 0.1)
    lib_arm, lib_base = {"Fc_N_per_mm": 3.0, "Ft_N_per_mm": 2.5}, {"Fc_N_per_mm": 1.5, "Ft_N_per_mm": 0.4}
    r = flank_check.split_row(1, lib_arm, lib_base, arm, base)
    for f in ("Fc", "Ft"):
        assert r[f"d{f}_N_per_mm"] == pytest.approx(r[f"d{f}_flank_N_per_mm"] + r[f"d{f}_rest_N_per_mm"])
    assert r["dFt_flank_N_per_mm"] == pytest.approx(1.8) and r["dFt_rest_N_per_mm"] == pytest.approx(0.3)
    assert r["reproduced"] and r["flank_contact_arm"] == 0.8
    off = flank_check.split_row(1, dict(lib_arm, Ft_N_per_mm=2.6), lib_base, arm, base)
    assert not off["reproduced"]


def test_the_summary_counts_and_correlates():
    rows = [flank_check.split_row(s, {"Fc_N_per_mm": 1 + d, "Ft_N_per_mm": 1 + d}, {"Fc_N_per_mm": 1, "Ft_N_per_mm": 1},
                                  _summary(1 + d, 1 + d, fl, fl, t), _summary(1, 1, 0, 0, 0))
            for s, (d, fl, t) in enumerate([(0.0, 0.0, 0.0), (1.0, 0.9, 0.5), (2.0, 1.5, 0.9), (-0.5, 0.0, 0.0)])]
    s = flank_check.summarise(rows)
    assert s["seeds"] == 4 and s["reproduced"] == 4 and s["Ft_raised_on"] == 2
    assert s["median_dFt_N_per_mm"] == pytest.approx(0.5) and s["median_flank_contact_arm"] == pytest.approx(0.25)
    assert 0.8 < s["pearson_dFt_vs_flank"] <= 1.0
    assert math.isnan(flank_check.summarise(rows[:2])["pearson_dFt_vs_flank"])


@pytest.mark.parametrize("args,field", [(["--arm", "wear_land=99", "--feed-mm", "0.06"], "--arm wear_land=99"),
                                        (["--arm", "baseline", "--feed-mm", "0.06"], "--arm baseline"),
                                        (["--arm", "wear_land=120", "--feed-mm", "0.05"], "--feed-mm 0.05"),
                                        (["--arm", "wear_land=120", "--feed-mm", "0.06", "--seeds", "1-3"], "--seeds 1-3"),
                                        (["--arm", "wear_land=120", "--feed-mm", "0.06", "--length-mm", "0.8"],
                                         "--length-mm and --duration-ms"),
                                        (["--arm", "wear_land=120", "--feed-mm", "0.06", "--length-mm", "0",
                                          "--duration-ms", "0.3"], "--length-mm must be > 0")])
def test_bad_options_are_refused_in_one_line(tmp_path, capsys, args, field):
    out = tmp_path / "out"
    assert flank_check.main(["--library", str(TINY), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and field in err and not out.exists()


def test_a_longer_specimen_keeps_everything_but_its_length_and_duration():
    design, rows = library.load(TINY)
    arm = library.Arm("wear_land", 120.0)
    (seed, a, b), = flank_check.cells_of(design, rows, arm, 0.06, [1007], length_mm=0.8, duration_ms=0.3)
    (_, a0, b0), = flank_check.cells_of(design, rows, arm, 0.06, [1007])
    for new, old in ((a, a0), (b, b0)):
        assert new.packing.width_m == pytest.approx(0.8e-3) and new.duration_s == pytest.approx(0.3e-3)
        assert new.packing.seed == old.packing.seed == 1007 and new.packing.height_m == old.packing.height_m
        assert new.tool == old.tool and new.bond == old.bond and new.feed_m == old.feed_m
        assert new.hash != old.hash
    r = flank_check.split_row(seed, None, None, _summary(2, 2, 1, 1, 0.5), _summary(1, 1, 0, 0, 0))
    assert r["reproduced"] is None and "| - |" in flank_check.table([r], "wear_land=120")[2]


def _one_feed_rows(shift_ft, seeds=8):
    """Baseline and a wear_land=120 arm at one feed: the arm is the baseline's own packing draw
    plus *shift_ft* in Ft and a small per-cut scatter of its own (a toy, not a DEM signature)."""
    rng = np.random.default_rng(7)
    rows = []
    for s in range(1001, 1001 + seeds):
        fc, ft = rng.normal(2.0, 0.3), rng.normal(0.5, 0.1)
        for arm, level, dfc, dft in (("baseline", 0.0, 0.0, 0.0), ("wear_land=120", 120.0, 0.0, shift_ft)):
            rows.append({"arm": arm, "effect": arm.split("=")[0], "level": level, "unit": "um", "feed_mm": 0.06,
                         "seed": s, "spec_hash": f"{s}{arm}", "Fc_N_per_mm": fc + dfc + rng.normal(0, 0.05),
                         "Ft_N_per_mm": ft + dft + rng.normal(0, 0.05), "Fc_se_N_per_mm": 0.1,
                         "Ft_se_N_per_mm": 0.05, "window_um": 100.0, "cracks_tensile": 1.0,
                         "cracks_shear": 0.0, "n_chips": 1.0})
    return rows


def test_the_one_feed_limit_is_finite_for_a_clear_signature_and_infinite_without_one():
    """A wear arm that lifts Ft by 20 x the per-cut scatter at every seed is detected at some
    value within the scan (a finite limit, no larger with records of more packings); an arm that
    is the baseline plus scatter has no value the design detects (inf)."""
    clear = flank_check.one_feed_limits(_one_feed_rows(1.0))
    assert all(np.isfinite(v) and v > 0 for v in clear.values()) and clear[3] <= clear[1]
    assert all(v == float("inf") for v in flank_check.one_feed_limits(_one_feed_rows(0.0)).values())
    with pytest.raises(ValueError, match="one arm"):           # two feeds
        flank_check.one_feed_limits([r for r in _one_feed_rows(1.0)] + [{**r, "feed_mm": 0.03}
                                                                          for r in _one_feed_rows(1.0)])
    edge = [{**r, "arm": "edge_radius=60", "effect": "edge_radius", "level": 60.0}
            for r in _one_feed_rows(1.0) if r["arm"] != "baseline"]
    with pytest.raises(ValueError, match="one arm"):           # two candidates
        flank_check.one_feed_limits(_one_feed_rows(1.0) + edge)


def test_the_long_tiny_presets_cells_are_the_longer_flank_cuts():
    """A tiny_long library cell is the tiny library's cell cut by flank_check on a specimen
    0.8 mm long for 0.3 ms: the same spec hash, so test 20's cuts are the wear library's."""
    import dataclasses
    design = library.load(TINY)[0]
    arms = {a.name: a for a in design.arms}
    long_design = dataclasses.replace(design, preset="tiny_long", feeds_mm=(0.06,), duration_ms=0.3)
    for arm in ("baseline", "wear_land=120"):
        short = library.cut_of(design, arms[arm], 0.06, 1007)
        assert library.cut_of(long_design, arms[arm], 0.06, 1007).hash == flank_check.longer(short, 0.8, 0.3).hash
        assert library.cut_of(long_design, arms[arm], 0.06, 1007).hash != short.hash
