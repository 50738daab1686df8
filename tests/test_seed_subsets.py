"""The estimate on subsets of a library's model seeds (cutting.seed_subsets): the committed
tiny library and K = 3 loop-check (DEM-made), no DEM cut."""
import json
from pathlib import Path

import numpy as np
import pytest

from cutting import covariance_check, gls, seed_subsets
from cutting.library import load as load_library

ROOT = Path(__file__).resolve().parents[1]
K3 = ROOT / "cutting" / "loopchecks" / "tiny_k3"
LIB = ROOT / "cutting" / "libraries" / "tiny"


@pytest.fixture(scope="module")
def model():
    return gls.LibraryModel.from_rows(load_library(LIB)[1])


def test_the_full_library_gives_the_tests_own_estimates_and_a_full_subset_is_the_library(model, tmp_path):
    """The library's own row is the covariance check's estimates (the test's value on each
    campaign, the same records); subsets of all N seeds are the library, so every percentile
    is its figure; smaller subsets move."""
    campaigns, effect = seed_subsets.case_campaigns(K3, "edge_radius_60", "own")
    assert effect == "edge_radius" and len(campaigns) >= 4
    mine = seed_subsets.estimates(model, campaigns, effect)
    cov = covariance_check.check(model, K3, ["edge_radius_60"], log=lambda *a: None, rules=("own",))
    theirs = {r["campaign"]: r["estimate"] for r in cov["edge_radius_60"]["own"]}
    assert mine == [theirs[c[0]] for c in campaigns]
    n = len(model.seeds)
    res = seed_subsets.check(model, campaigns, effect, [n, n - 4], draws=6)
    full = res["full"]
    assert full["median_estimate"] == pytest.approx(np.median(mine))
    assert res["sizes"][str(n)]["median_estimate"] == pytest.approx([full["median_estimate"]] * 3)
    assert res["sizes"][str(n)]["within_share"] == pytest.approx([full["within_share"]] * 3)
    lo, _, hi = res["sizes"][str(n - 4)]["median_estimate"]
    assert hi > lo


def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys):
    base = ["--library", str(LIB), "--loopcheck", str(K3), "--out", str(tmp_path / "o")]
    for extra, word in ((["--case", "edge_radius_61"], "edge_radius_61"),
                        (["--case", "clean"], "hidden_effects"),
                        (["--case", "edge_radius_60", "--sizes", "99", "--draws", "2"], "--sizes 99")):
        assert seed_subsets.main(base + extra) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and word in err, err
    assert not (tmp_path / "o").exists()


def test_the_cli_writes_its_table(tmp_path):
    assert seed_subsets.main(["--library", str(LIB), "--loopcheck", str(K3), "--case", "edge_radius_60",
                              "--sizes", "8", "--draws", "3", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "seed_subsets.json").read_text())
    assert res["effect"] == "edge_radius" and set(res["sizes"]) == {"8"}
    assert "| 8 | 3 |" in (tmp_path / "seed_subsets.md").read_text()
