"""The library's baseline beside clean single-cut records (cutting.baseline_check): on the
committed DEM-made loop-check folders and the tiny24 library, no DEM cut; the comparison itself
on samples drawn here."""
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from cutting import baseline_check
from slipcast.errors import SpecError

ROOT = Path(__file__).resolve().parents[1]
LIB24 = ROOT / "cutting" / "libraries" / "tiny24"
FRESH = ROOT / "cutting" / "loopchecks" / "tiny_k1_fresh_asinh"          # seeds 601-648
FRESH_COPY = ROOT / "cutting" / "loopchecks" / "tiny_k1_fresh_hybrid"    # the same campaigns, copied
K3 = ROOT / "cutting" / "loopchecks" / "tiny_k3"
WHOLE = ROOT / "cutting" / "loopchecks" / "tiny"      # an early loop-check: records of whole cuts


def test_the_comparison_separates_a_shifted_sample_and_not_a_draw_of_the_same_one():
    """A lognormal (heavy-tailed, as the cuts' forces are) sample against a second draw of the
    same distribution and against one shifted by a factor 2: the p values order them."""
    rng = np.random.default_rng(7)
    ref = rng.lognormal(0.0, 0.6, 40)
    same = rng.lognormal(0.0, 0.6, 40)
    shifted = 2.0 * rng.lognormal(0.0, 0.6, 40)
    groups = {baseline_check.LIBRARY_GROUP: {0.06: {"Fc": ref, "Ft": ref}},
              "same": {0.06: {"Fc": same, "Ft": same}}, "shifted": {0.06: {"Fc": shifted, "Ft": shifted}}}
    rows = {(r["group"], r["force"]): r for r in baseline_check.compare(groups)}
    assert rows[(baseline_check.LIBRARY_GROUP, "Fc")]["p_vs_reference"] is None
    assert rows[("shifted", "Fc")]["p_vs_reference"] < 1e-3 < rows[("same", "Fc")]["p_vs_reference"]
    assert rows[("shifted", "Ft")]["n"] == 40 and rows[("shifted", "Fc")]["mean_N_per_mm"] > 1.5 * ref.mean()


def test_clean_records_are_the_campaigns_forces_per_width_and_a_copied_campaign_counts_once():
    seen = set()
    g = baseline_check.clean_records(FRESH, seen)
    assert sorted(g) == [0.03, 0.06] and all(len(g[f]["Fc"]) == 24 for f in g)      # 12 campaigns x 2 tests a feed
    assert len(seen) == 48
    again = baseline_check.clean_records(FRESH_COPY, seen)
    assert again == {}
    # a K = 1 record is its campaign's history averaged over the steady part, per mm of width
    from cutting import measured
    camp = FRESH / "campaigns" / "clean" / "c0"
    m = measured.measured_means(measured.load(camp))
    with open(camp / "tests.csv", newline="") as fh:
        widths = {t["test_id"]: float(t["width_mm"]) for t in csv.DictReader(fh)}
    assert min(abs(v - m["D1"]["Fc_N"] / widths["D1"]) for v in g[0.03]["Fc"]) < 1e-9 * abs(m["D1"]["Fc_N"])


def test_a_record_of_several_packings_counts_as_its_parts():
    """tiny_k3's clean records join 3 packings each: every packing is one cut of the group, as
    cutting.force_sets reads them."""
    from cutting import force_sets
    g = baseline_check.clean_records(K3, set())
    camp = K3 / "campaigns" / "clean" / "c0"
    parts = force_sets.campaign_parts(camp, "Ft", 0.06)
    assert len(parts) == 6 and all(v in g[0.06]["Ft"] for _, _, v in parts)       # 2 tests x 3 packings


def test_records_of_whole_cuts_are_refused_in_one_line_naming_the_field():
    with pytest.raises(SpecError, match="steady_only"):
        baseline_check.clean_records(WHOLE, set())


def test_the_cli_tables_every_group_and_writes_both_files(tmp_path, capsys):
    out = tmp_path / "b"
    assert baseline_check.main(["--library", str(LIB24), "--loopcheck", str(FRESH), str(FRESH_COPY),
                                "--out", str(out)]) == 0
    res = json.loads((out / "baseline.json").read_text())["rows"]
    groups = {r["group"] for r in res}
    assert groups == {baseline_check.LIBRARY_GROUP, f"clean records, {FRESH}"}     # the copy added nothing
    lib = [r for r in res if r["group"] == baseline_check.LIBRARY_GROUP]
    assert {r["n"] for r in lib} == {24}
    assert "Mann-Whitney" in (out / "baseline.md").read_text()


@pytest.mark.parametrize("seeds, field", [("1020-1030", "overlaps the library"), ("12-x", "FIRST-LAST"),
                                          ("30-20", "must run")])
def test_bad_new_seeds_are_one_line_and_nothing_is_written_or_cut(tmp_path, capsys, seeds, field):
    out = tmp_path / "b"
    assert baseline_check.main(["--library", str(LIB24), "--loopcheck", str(FRESH), "--new-seeds", seeds,
                                "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--new-seeds" in err and field in err
    assert not out.exists()


def test_new_seeds_are_taken_in_turn_from_each_range():
    assert baseline_check.interleaved([(1, 3), (10, 11)]) == [1, 10, 2, 11, 3]
