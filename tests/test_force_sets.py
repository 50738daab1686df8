"""Two sets of same-spec cuts on one force (cutting.force_sets): run directories, library rows,
loop-check record parts; the committed DEM-made library and K = 3 loop-check, a toy run folder
and the smoke cuts."""
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import mannwhitneyu

from cutting import force_sets, measured

ROOT = Path(__file__).resolve().parents[1]
K3 = ROOT / "cutting" / "loopchecks" / "tiny_k3"
LIB = ROOT / "cutting" / "libraries" / "tiny_baseline"


def toy_run(folder, seed, feed_m, ft):
    """A folder shaped like a cut's run directory (spec.json, summary.json) with made-up numbers."""
    folder.mkdir(parents=True)
    (folder / "spec.json").write_text(json.dumps({"kind": "cut", "spec": {"feed_m": feed_m, "packing": {"seed": seed}}}))
    (folder / "summary.json").write_text(json.dumps({"Ft_mean_N_per_mm": ft, "Fc_mean_N_per_mm": 10 * ft}))


def test_run_folders_are_read_and_the_sets_compared(tmp_path, capsys):
    a = [0.3, 1.7, 0.9]
    b = [2.5, 4.0, 3.1, 2.2]
    for i, v in enumerate(a):
        toy_run(tmp_path / "a" / f"r{i}", 10 + i, 4e-5, v)
    for i, v in enumerate(b):
        toy_run(tmp_path / "b" / f"r{i}", 20 + i, 4e-5, v)
    out = tmp_path / "res.json"
    assert force_sets.main(["--force", "Ft", "--feed-mm", "0.04", "--first", f"runs:{tmp_path / 'a'}",
                            "--second", f"runs:{tmp_path / 'b' / 'r0'}", f"runs:{tmp_path / 'b' / 'r1'}",
                            f"runs:{tmp_path / 'b' / 'r2'}", f"runs:{tmp_path / 'b' / 'r3'}", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["first"]["n"] == 3 and res["second"]["n"] == 4
    assert res["first"]["median"] == pytest.approx(0.9) and res["second"]["mean"] == pytest.approx(np.mean(b))
    assert res["first"]["se"] == pytest.approx(np.std(a, ddof=1) / np.sqrt(3))
    assert res["p_mann_whitney"] == pytest.approx(mannwhitneyu(a, b, alternative="two-sided").pvalue)
    assert sorted(c["seed"] for c in res["cuts"]["first"]) == [10, 11, 12]
    assert "p = " in capsys.readouterr().out


def test_a_run_at_another_feed_and_a_bad_source_are_one_line_and_write_nothing(tmp_path, capsys):
    toy_run(tmp_path / "r", 1, 6e-5, 0.5)
    out = tmp_path / "res.json"
    assert force_sets.main(["--force", "Ft", "--feed-mm", "0.03", "--first", f"runs:{tmp_path / 'r'}",
                            "--second", f"library:{LIB}", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "feed_m" in err and "spec.json" in err
    assert force_sets.main(["--force", "Ft", "--feed-mm", "0.06", "--first", f"folder:{tmp_path}",
                            "--second", f"library:{LIB}", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "folder:" in err
    assert force_sets.main(["--force", "Ft", "--feed-mm", "0.06", "--first", f"library:{LIB}:edge_radius=60",
                            "--second", f"library:{LIB}", "--out", str(out)]) == 2
    assert "edge_radius=60" in capsys.readouterr().err
    assert not out.exists()


def test_campaign_parts_are_the_records_packings_and_the_library_its_rows():
    """A committed K = 3 clean campaign at h 0.06 mm: two tests x three packings, the answer's
    seeds, and each test's parts average to its record's mean per mm (equal parts); the
    library source gives the baseline arm's 24 rows at that feed."""
    folder = K3 / "campaigns" / "clean" / "c3"
    parts = force_sets.campaign_parts(folder, "Ft", 0.06)
    answer = json.loads((K3 / "answers" / "clean" / "c3.json").read_text())
    camp = measured.load(folder)
    at_feed = [t for t in camp["tests"] if abs(float(t["feed_mm"]) - 0.06) < 1e-9]
    assert len(parts) == 3 * len(at_feed) >= 3
    assert sorted(s for _, s, _ in parts) == sorted(s for t in at_feed for s in answer["packing_seeds"][t["test_id"]])
    for t in at_feed:
        mine = [v for lab, _, v in parts if lab.endswith(" " + t["test_id"])]
        record = np.mean(camp["histories"][t["test_id"]]["Ft_N"]) / float(t["width_mm"])
        assert np.mean(mine) == pytest.approx(record, rel=0.02)
    lib = force_sets.library_cuts(str(LIB), "Ft", 0.06)
    assert len(lib) == 24 and len({s for _, s, _ in lib}) == 24


@pytest.mark.smoke
def test_the_smoke_cuts_run_folders_give_their_summaries(smoke_runs, tmp_path):
    """End to end with YADE: the two smoke cuts (seeds 1, 2) read from their run directories."""
    from slipcast.results import read_summary
    from tests.conftest import SMOKE_FEED_MM, smoke_cut_spec
    dirs = [smoke_runs[smoke_cut_spec(seed=s).hash] for s in (1, 2)]
    out = tmp_path / "res.json"
    assert force_sets.main(["--force", "Fc", "--feed-mm", str(SMOKE_FEED_MM), "--first", f"runs:{dirs[0]}",
                            "--second", f"runs:{dirs[1]}", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    for key, d, seed in (("first", dirs[0], 1), ("second", dirs[1], 2)):
        assert res["cuts"][key][0]["seed"] == seed
        assert res["cuts"][key][0]["value_N_per_mm"] == read_summary(d)["Fc_mean_N_per_mm"]
