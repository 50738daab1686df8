"""The README's loop-check tables are the committed results, not a copy that went stale:
each short-table row the committed ``loopcheck.json`` gives (cutting.library_check.short_table)
stands in the README, and the README's campaign counts for those checks are the json's."""
import json
import re
from pathlib import Path

import pytest

from cutting.library_check import short_table

ROOT = Path(__file__).resolve().parents[1]
#: the loop-checks the README tabulates (folder -> the README's heading phrase before the table)
CHECKS = {"tiny_k3": "K = 3 on the 12-seed library", "tiny_k1_split": "K = 1 from the same records",
          "tiny_k1_asinh_split": "the test on the asinh scale, no DEM confirmation",
          "tiny_k1_hybrid_split": "deciding on the linear scale, valuing on the asinh scale",
          "tiny_k1_fresh_hybrid": "deciding on the linear scale, valuing on the asinh scale",
          "tiny_k1_hybrid3_split": "the same hybrid with a three-seed DEM gate",
          "tiny_k1_fresh_hybrid3": "the same hybrid with a three-seed DEM gate",
          "tiny24_k1_fresh_shrunk": "the test on the asinh scale under the shrunk rule, 24 model seeds",
          "tiny24_k1_edge60_shrunk": "the test on the asinh scale under the shrunk rule, 24 model seeds",
          "tiny24_k1_fresh_b72": "the shrunk rule on the asinh scale, the baseline from 72 seeds",
          "tiny24_k1_fresh_b72_gated": "the same model with the three-seed DEM gate",
          "tiny24_k1_edge60_b72_gated": "the same model with the three-seed DEM gate",
          "tiny24_k1_edge19_defaults": "an edge below its limit under these defaults",
          "tiny24_k1_defaults": "The loop-check under the defaults, with the DEM gate"}


@pytest.mark.parametrize("folder", sorted(CHECKS))
def test_readme_shows_the_committed_table(folder):
    readme = (ROOT / "README.md").read_text()
    rows = json.loads((ROOT / "cutting" / "loopchecks" / folder / "loopcheck.json").read_text())["cases"]
    start = readme.index(CHECKS[folder])
    section = readme[start:]
    for line in short_table(rows)[2:]:
        assert line in section, f"README ({CHECKS[folder]}...) lacks the committed row: {line}"


def test_short_table_marks_what_does_not_apply():
    rate = lambda k, n: {"k": k, "n": n, "rate": k / n, "se": 0.0}      # noqa: E731
    clean = {"case": "clean", "hidden": {}, "campaigns": 3, "over_threshold": rate(1, 3),
             "false_alarm": rate(0, 3), "before_mape": 12.345, "after_mape": 12.345}
    edge = {"case": "edge_radius=9", "hidden": {"edge_radius": 9.0}, "campaigns": 2,
            "over_threshold": rate(2, 2), "named": rate(1, 2), "within_tol": rate(0, 2),
            "error_halved": rate(1, 2), "below_call": rate(0, 2), "before_mape": 50.0, "after_mape": 20.04}
    head, rule, c, e = short_table([clean, edge])
    assert c == "| clean | 3 | 1 / 3 | - | - | - | 0 / 3 | - | 12.3 -> 12.3 % |"
    assert e == "| edge_radius=9 | 2 | 2 / 2 | 1 / 2 | 0 / 2 | 1 / 2 | - | 0 / 2 | 50.0 -> 20.0 % |"
    assert len(re.findall(r"\|", head)) == len(re.findall(r"\|", c))


def test_readme_states_test_17s_edge_reading_as_committed():
    """The README's sentence on tests 17/18's edge reading is the committed covariance check's."""
    import numpy as np
    res = json.loads((ROOT / "cutting" / "loopchecks" / "tiny24_k1_edge60_shrunk" / "check-asinh-b72"
                      / "covariance.json").read_text())
    rows = res["cases"]["edge_radius_60"]["shrunk"]
    assert res["baseline_extension"] == "cutting/libraries/tiny_baseline72" and res["scale"] == "asinh"
    n = len(rows)
    over, within = sum(r["over"] for r in rows), sum(r["within"] for r in rows)
    med = float(np.median([r["estimate"] for r in rows]))
    readme = (ROOT / "README.md").read_text()
    assert (f"over the threshold {over} / {n}, the 60 um edge within 25 % in {within} / {n} "
            f"(median {med:.1f} um") in readme
