"""The committed validation report (make validate) against the code, and its statistics (no YADE)."""
import json

import pytest

from validation import checks, report, stats


def test_committed_report_is_not_older_than_the_code():
    """Fails when validation/report.json is missing or a check in it ran a run kind at a
    KIND_VERSION older than the code's: re-run `make validate` and commit the report."""
    assert report.REPORT_JSON.is_file(), "validation/report.json missing: run `make validate` and commit it"
    rep = json.loads(report.REPORT_JSON.read_text())
    assert rep["checks"], "the committed report holds no check"
    stale = report.stale_kinds(rep, report.code_kind_versions())
    assert not stale, f"validation report older than the code (check, kind, report, code): {stale}"
    for key in ("git_commit", "yade_version", "kind_versions", "status"):
        assert key in rep


def test_stale_kinds_names_an_old_or_unknown_kind():
    code = {"cut": 6, "packing": 1}
    rep = {"checks": [{"name": "feed_trend", "kind_versions": {"cut": 5, "packing": 1}},
                      {"name": "x", "kind_versions": {"gone": 1}},
                      {"name": "ok", "kind_versions": {"cut": 6}}]}
    assert report.stale_kinds(rep, code) == [("feed_trend", "cut", 5, 6), ("x", "gone", 1, None)]


def test_code_kind_versions_cover_every_task():
    v = report.code_kind_versions()
    assert set(v) == {"packing", "ucs", "biaxial", "tension", "bending", "cut", "pair", "bench", "selftest", "rest"}
    assert all(isinstance(x, int) and x >= 1 for x in v.values())
    from cutting.cut import CutSpec
    assert v["cut"] == CutSpec.KIND_VERSION


def test_t_quantile_and_paired_rule():
    assert stats.t_crit(5) == pytest.approx(2.776, abs=1e-3)        # t(0.975, 4)
    assert stats.t_crit(1000) == pytest.approx(1.962, abs=1e-2)     # the normal "2 SE" limit
    # differences 1, 2, 3: mean 2, sd 1, SE 1/sqrt(3); t(0.975, 2) = 4.303 -> threshold 2.48 > 2
    p = stats.paired_increase([0, 0, 0], [1, 2, 3])
    assert p["mean_difference"] == 2 and p["se_difference"] == pytest.approx(3 ** -0.5)
    assert not p["passed"]
    assert stats.paired_increase([0, 0, 0], [2.0, 2.1, 2.2])["passed"]
    with pytest.raises(ValueError):
        stats.paired_increase([1.0], [2.0])


def test_bounds():
    m, se, lo = stats.lower_bound([10.0, 12.0, 14.0])
    assert (m, se) == (12.0, pytest.approx(2 / 3 ** 0.5)) and lo == pytest.approx(12 - 4.303 * se, abs=1e-3)
    assert stats.upper_bound([10.0, 12.0, 14.0])[2] == pytest.approx(12 + 4.303 * se, abs=1e-3)


def test_every_check_states_its_rule():
    for name, fn in checks.CHECKS.items():
        assert fn.__doc__ and len(fn.__doc__.split()) > 15, name


def test_report_renders_partial_and_complete(tmp_path):
    c = {"name": "feed_trend", "title": "t", "why": "why", "figures": {"a": 1.0, "per_seed_a": [1.0, 2.0]},
         "se": {"a": 0.1}, "rule": "a > 0", "passed": True, "seeds": [1, 2], "wall_s": 3.0,
         "git_commit": "abc", "kind_versions": {"cut": 6}, "runs": []}
    rep = {"status": "partial", "not_run": ["edge_radius"], "git_commit": "abc", "yade_version": "2023.02a",
           "kind_versions": {"cut": 6}, "started_utc": "s", "ended_utc": "e", "workers": 1, "checks": [c]}
    report.write(rep, tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "partial" in md and "edge_radius" in md and "| feed_trend | PASS |" in md and "0.1" in md
    assert json.loads((tmp_path / "report.json").read_text())["checks"][0]["name"] == "feed_trend"


def test_runner_writes_the_report_after_each_check_and_merges_only(tmp_path, monkeypatch):
    """python3 -m validation on stand-in checks: partial then complete, --only merges, exit 1 on a failure."""
    from validation import __main__ as cli

    def good(ctx):
        """A stand-in check that passes, with a docstring long enough to be a rule."""
        return {"figures": {"x": 1.0}, "se": None, "seeds": [1], "rule": "x > 0", "passed": True}

    def bad(ctx):
        """A stand-in check that fails, with a docstring long enough to be a rule."""
        return {"figures": {"y": -1.0}, "se": {"y": 0.5}, "seeds": [1, 2], "rule": "y > 0", "passed": False}
    monkeypatch.setattr(checks, "CHECKS", {"good": good, "bad": bad})
    assert cli.main(["--workers", "1", "--out", str(tmp_path)]) == 1
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["status"] == "complete" and [c["name"] for c in rep["checks"]] == ["good", "bad"]
    assert not rep["all_passed"] and rep["checks"][0]["git_commit"] and rep["yade_version"]
    assert "| bad | FAIL |" in (tmp_path / "report.md").read_text()
    monkeypatch.setattr(checks, "CHECKS", {"good": good, "bad": good})
    assert cli.main(["--only", "bad", "--out", str(tmp_path)]) == 0
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["all_passed"] and [c["name"] for c in rep["checks"]] == ["good", "bad"]
