"""The test's calls under each measured-covariance rule (cutting.covariance_check): on the
committed K = 3 loop-check (DEM-made campaigns, the tiny library), no DEM cut."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from cutting import covariance_check
from cutting.library import load as load_library
from cutting.library_check import rows_hash
from slipcast.errors import SpecError

ROOT = Path(__file__).resolve().parents[1]
K3 = ROOT / "cutting" / "loopchecks" / "tiny_k3"
LIB = ROOT / "cutting" / "libraries" / "tiny"
LIB24 = ROOT / "cutting" / "libraries" / "tiny_edge60"


def test_the_own_rule_is_the_loops_test_and_every_rule_is_tabled(tmp_path, capsys):
    """Under the own rule the check's estimate of the hidden effect is the value the committed
    loop-check's own loop found (the same test on the same records; results scored under this
    library's rows only); every rule gets a row per case, and the files are written."""
    current = rows_hash(load_library(LIB)[1])
    assert covariance_check.main(["--library", str(LIB), "--loopcheck", str(K3), "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "covariance.json").read_text())["cases"]
    checked = 0
    for case, by_rule in res.items():
        assert set(by_rule) == {"own", "pooled", "shrunk"} and len({len(v) for v in by_rule.values()}) == 1
        for row in by_rule["own"]:
            stored = json.loads((K3 / "results" / case / f"{row['campaign']}.json").read_text())
            if stored.get("named") and stored["identity"]["library_rows"] == current:
                assert row["named"] and row["estimate"] == stored["value"], (case, row, stored["value"])
                checked += 1
    assert checked >= 4
    md = (tmp_path / "covariance.md").read_text()
    assert all(f"| edge_radius_60 | {r} |" in md for r in ("own", "pooled", "shrunk"))


def test_a_folder_without_campaigns_is_one_line_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "campaigns").mkdir()
    assert covariance_check.main(["--library", str(LIB), "--loopcheck", str(tmp_path), "--out",
                                  str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no campaigns" in err
    assert not (tmp_path / "out").exists()


def test_a_folder_of_effect_campaigns_alone_is_checked_without_a_clean_row(tmp_path):
    """A loop-check run on one effect case (its clean campaigns in another folder) is checked
    as it is: the effect's rows are those of the same campaigns checked beside clean ones."""
    import shutil
    case = "edge_radius_60"
    for sub in ("campaigns", "answers"):
        shutil.copytree(K3 / sub / case, tmp_path / "lc" / sub / case)
    assert covariance_check.main(["--library", str(LIB), "--loopcheck", str(tmp_path / "lc"), "--out",
                                  str(tmp_path / "alone"), "--cases", case]) == 0
    assert covariance_check.main(["--library", str(LIB), "--loopcheck", str(K3), "--out",
                                  str(tmp_path / "beside"), "--cases", case]) == 0
    alone = json.loads((tmp_path / "alone" / "covariance.json").read_text())["cases"]
    beside = json.loads((tmp_path / "beside" / "covariance.json").read_text())["cases"]
    assert set(alone) == {case} and set(beside) == {"clean", case}
    assert alone[case] == beside[case]
    assert "| clean |" not in (tmp_path / "alone" / "covariance.md").read_text()


def test_an_unknown_case_is_named(tmp_path, capsys):
    assert covariance_check.main(["--library", str(LIB), "--loopcheck", str(K3), "--out", str(tmp_path / "o"),
                                  "--cases", "edge_radius_61"]) == 2
    assert "edge_radius_61" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_the_loop_cli_takes_the_pooled_rule_and_says_so(tmp_path, monkeypatch):
    """`cutting loop --library ... --measured-covariance pooled` on the shipped DEM-made example:
    no cut started, the report names the rule, and the tests of one condition carry one noise
    level per unit record length and width (their own errors differ)."""
    from slipcast import launcher
    from cutting.__main__ import main
    from cutting import measured

    def no_simulation(*a, **k):
        raise AssertionError("the library loop started a simulation")
    monkeypatch.setattr(launcher, "run", no_simulation)
    example = ROOT / "examples" / "synthetic_tiny"
    assert main(["loop", "--preset", "tiny", "--experiments", str(example), "--library", str(LIB),
                 "--measured-covariance", "pooled", "--out", str(tmp_path / "loop")]) == 0
    rep = json.loads((tmp_path / "loop" / "loop_report.json").read_text())
    assert rep["settings"]["measured_covariance"] == "pooled"
    camp = measured.load(example)
    own = measured.measured_means(camp)
    per = {t["test_id"]: t for t in camp["tests"]}
    unit, own_unit = {}, {}
    for row in rep["per_test"]:
        t, m = per[row["test_id"]], own[row["test_id"]]
        scale = (m["window_s"][1] - m["window_s"][0]) / float(t["width_mm"]) ** 2
        key = (t["feed_mm"], t["speed_m_min"], t["rake_deg"], t["clearance_deg"])
        unit.setdefault(key, []).append(row["Fc_se_N_measured"] ** 2 * scale)
        own_unit.setdefault(key, []).append(m["Fc_std_N_of_mean"] ** 2 * scale)
    shared = [k for k, v in unit.items() if len(v) > 1]
    assert shared
    for k in shared:
        assert max(unit[k]) - min(unit[k]) <= 1e-9 * max(unit[k])
    assert any(max(own_unit[k]) - min(own_unit[k]) > 0.01 * max(own_unit[k]) for k in shared)


def test_the_asinh_scale_runs_the_same_check_and_says_so(tmp_path):
    """`--scale asinh` (cutting.scale): the check runs on the transformed library and records,
    the JSON and the table's command name the scale, and every row of the edge case still
    carries an estimate in um, inside the scan's range."""
    assert covariance_check.main(["--library", str(LIB), "--loopcheck", str(K3), "--out", str(tmp_path),
                                  "--cases", "edge_radius_60", "--scale", "asinh"]) == 0
    out = json.loads((tmp_path / "covariance.json").read_text())
    assert out["scale"] == "asinh"
    rows = out["cases"]["edge_radius_60"]["own"]
    assert rows and all(0.0 <= r["estimate"] <= 90.0 for r in rows)
    assert "--scale asinh" in (tmp_path / "covariance.md").read_text()


def test_an_unknown_scale_is_one_line_and_writes_nothing(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        covariance_check.main(["--library", str(LIB), "--loopcheck", str(K3), "--out", str(tmp_path / "o"),
                               "--scale", "log"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "scale" in err and not (tmp_path / "o").exists()


@pytest.mark.parametrize("test_scale", ["linear", "asinh"])
def test_the_loop_cli_takes_the_shrunk_rule_and_reports_its_errors(tmp_path, monkeypatch, test_scale):
    """`cutting loop --library ... --measured-covariance shrunk` on the shipped example: no cut
    started, the report names the rule, and every test's measured error in N is its own pooled
    with the library's per-record scatter (cutting.gls.shrink_to_library), not its own."""
    from slipcast import launcher
    from cutting.__main__ import main
    from cutting import gls, measured
    from cutting.library import load as load_library
    from cutting.library_loop import library_windows

    def no_simulation(*a, **k):
        raise AssertionError("the library loop started a simulation")
    monkeypatch.setattr(launcher, "run", no_simulation)
    example = ROOT / "examples" / "synthetic_tiny"
    assert main(["loop", "--preset", "tiny", "--experiments", str(example), "--library", str(LIB),
                 "--measured-covariance", "shrunk", "--scale", test_scale, "--out", str(tmp_path / "loop")]) == 0
    rep = json.loads((tmp_path / "loop" / "loop_report.json").read_text())
    assert rep["settings"]["measured_covariance"] == "shrunk"
    camp = measured.load(example)
    own = measured.measured_means(camp)
    _, rows = load_library(LIB)
    want = gls.shrink_to_library(gls.LibraryModel.from_rows(rows), camp["tests"], own, library_windows(rows))
    for row in rep["per_test"]:
        assert row["Fc_se_N_measured"] == pytest.approx(math.sqrt(want[row["test_id"]]["cov_N2"][0][0]))
        assert row["Fc_se_N_measured"] != pytest.approx(own[row["test_id"]]["Fc_std_N_of_mean"])
    # the test itself ran under the rule (its chi2 is not the own rule's)
    assert main(["loop", "--preset", "tiny", "--experiments", str(example), "--library", str(LIB),
                 "--scale", test_scale, "--out", str(tmp_path / "own")]) == 0
    rep_own = json.loads((tmp_path / "own" / "loop_report.json").read_text())
    assert rep["chi2_per_dof"] != pytest.approx(rep_own["chi2_per_dof"])


def test_the_check_takes_the_null_at_the_campaigns_design_and_says_so(tmp_path):
    """--null records (the 24-seed edge library: 8 groups of 3 beside the 4 tests of a K = 3 campaign):
    only the own rule is judged, the thresholds are not the halves null's, and a campaign whose
    records join another number of cuts than the null draws is refused."""
    assert covariance_check.main(["--library", str(LIB24), "--loopcheck", str(K3), "--out", str(tmp_path),
                                  "--cases", "edge_radius_60", "--null", "records", "--record-packings", "3"]) == 0
    res = json.loads((tmp_path / "covariance.json").read_text())
    assert res["null"] == "records" and set(res["cases"]["clean"]) == {"own"}     # the null is the own rule's
    assert "--null records" in (tmp_path / "covariance.md").read_text()
    with pytest.raises(SpecError, match="join 3 library cuts"):
        covariance_check.check(load_model(LIB24), K3, ["edge_radius_60"], log=lambda *a: None, null="records",
                               window_um=windows(LIB24), record_packings=1)
    halves = covariance_check.check(load_model(LIB24), K3, ["edge_radius_60"], log=lambda *a: None, rules=("own",),
                                    record_packings=3)
    assert ([r["threshold"] for r in halves["clean"]["own"]]
            != [r["threshold"] for r in res["cases"]["clean"]["own"]])


def load_model(lib):
    from cutting import gls
    return gls.LibraryModel.from_rows(load_library(lib)[1])


def windows(lib):
    from cutting.library_loop import library_windows
    return library_windows(load_library(lib)[1])


LIB24_ALL = ROOT / "cutting" / "libraries" / "tiny24"
BASE72 = ROOT / "cutting" / "libraries" / "tiny_baseline72"


def _extension_folder(tmp_path):
    """A baseline extension of tiny24 from the committed tiny_baseline72 rows of its seeds cut at
    every feed (the whole folder once it is complete; a part of it while it is being cut)."""
    import dataclasses
    from cutting import library
    design, rows = load_library(BASE72)
    have = {}
    for r in rows:
        have.setdefault(r["seed"], set()).add(r["feed_mm"])
    seeds = tuple(s for s in design.seeds if have.get(s) == set(design.feeds_mm))
    assert len(seeds) >= 3
    part = dataclasses.replace(design, seeds=seeds)
    library.write(part, [r for r in rows if r["seed"] in seeds], tmp_path / "ext")
    return tmp_path / "ext", seeds


def _toy_clean_folder(root):
    """One clean campaign of four single-cut records at tiny24's feeds (made-up values near its
    baseline; measured seeds far from the model's)."""
    from toy_loopcheck import campaign
    tests = {"T1": 0.03, "T2": 0.03, "T3": 0.06, "T4": 0.06}
    seeds = {t: [10 + k] for k, t in enumerate(tests)}
    campaign(root, "clean", "c0", tests, seeds, lambda feed, s: np.array([2.0 + 40 * feed + 0.1 * s, 0.5 + 10 * feed]), {})
    return root


def test_the_check_takes_a_baseline_extension_and_says_so(tmp_path, capsys):
    """--baseline-extension (docs/preregistered.md, test 17): the model's baseline takes the
    extension's cuts (its threshold and estimates move), the JSON and the command name it; an
    extension that is not one (tiny24 itself: arms beside the baseline) is one line, exit 2,
    nothing written."""
    ext, seeds = _extension_folder(tmp_path)
    lc = _toy_clean_folder(tmp_path / "lc")
    base = ["--library", str(LIB24_ALL), "--loopcheck", str(lc), "--scale", "asinh"]
    assert covariance_check.main(base + ["--out", str(tmp_path / "plain"), "--no-baseline-extension"]) == 0
    assert covariance_check.main(base + ["--out", str(tmp_path / "ext_out"), "--baseline-extension", str(ext)]) == 0
    plain = json.loads((tmp_path / "plain" / "covariance.json").read_text())
    with_ext = json.loads((tmp_path / "ext_out" / "covariance.json").read_text())
    assert with_ext["baseline_extension"] == str(ext) and plain["baseline_extension"] is None
    assert "--no-baseline-extension" in (tmp_path / "plain" / "covariance.md").read_text()   # tiny24 names one
    assert f"--baseline-extension {ext}" in (tmp_path / "ext_out" / "covariance.md").read_text()
    assert f"its baseline on {24 + len(seeds)} seeds" in (tmp_path / "ext_out" / "covariance.md").read_text()
    a, b = plain["cases"]["clean"]["shrunk"][0], with_ext["cases"]["clean"]["shrunk"][0]
    assert a["threshold"] != pytest.approx(b["threshold"]) and a["chi2_per_dof"] != pytest.approx(b["chi2_per_dof"])
    capsys.readouterr()
    assert covariance_check.main(base + ["--out", str(tmp_path / "bad"), "--baseline-extension", str(LIB24_ALL)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "design field 'arms'" in err and "library.json" in err
    assert not (tmp_path / "bad").exists()


def test_the_loop_cli_takes_a_baseline_extension_into_its_report(tmp_path, monkeypatch):
    """`cutting loop --baseline-extension DIR` (with --library): no cut started; the report's
    library entry names the extension and its seeds, and the model mean it reports is the
    extended baseline's (the toy campaign's before-errors differ from the unextended loop's)."""
    from slipcast import launcher
    from cutting.__main__ import main

    def no_simulation(*a, **k):
        raise AssertionError("the library loop started a simulation")
    monkeypatch.setattr(launcher, "run", no_simulation)
    ext, seeds = _extension_folder(tmp_path)
    camp = _toy_clean_folder(tmp_path / "lc") / "campaigns" / "clean" / "c0"
    args = ["loop", "--preset", "tiny", "--experiments", str(camp), "--library", str(LIB24_ALL),
            "--measured-covariance", "shrunk"]
    assert main(args + ["--out", str(tmp_path / "plain"), "--no-baseline-extension"]) == 0
    assert main(args + ["--out", str(tmp_path / "ext_loop"), "--baseline-extension", str(ext)]) == 0
    assert main(args + ["--out", str(tmp_path / "named")]) == 0         # tiny24's own: tiny_baseline72
    rep = json.loads((tmp_path / "ext_loop" / "loop_report.json").read_text())
    plain = json.loads((tmp_path / "plain" / "loop_report.json").read_text())
    named = json.loads((tmp_path / "named" / "loop_report.json").read_text())
    assert rep["library"]["baseline_extension"] == {"dir": str(ext), "seeds": list(seeds)}
    assert rep["settings"]["baseline_extension"] == str(ext) and "baseline_extension" not in plain["library"]
    assert rep["per_test"][0]["Fc_N_before"] != pytest.approx(plain["per_test"][0]["Fc_N_before"])
    assert named["library"]["baseline_extension"]["dir"].endswith("tiny_baseline72")
    assert named["library"]["baseline_extension"]["seeds"] == list(range(1025, 1073))
    with pytest.raises(SpecError, match="--baseline-extension .* give --library"):
        from cutting import pipeline
        pipeline.plan(camp, "tiny", baseline_extension=str(ext))


def test_the_loop_cli_takes_the_random_halves_null_and_reports_it(tmp_path, monkeypatch):
    """`cutting loop` (--null random_halves, the default since test 18): no cut started; the report
    names the design and its threshold is that null's (not the lexicographic halves', --null halves)."""
    from slipcast import launcher
    from cutting.__main__ import main
    monkeypatch.setattr(launcher, "run", lambda *a, **k: (_ for _ in ()).throw(AssertionError("a simulation")))
    camp = _toy_clean_folder(tmp_path / "lc") / "campaigns" / "clean" / "c0"
    args = ["loop", "--preset", "tiny", "--experiments", str(camp), "--library", str(LIB24_ALL),
            "--no-baseline-extension"]       # with tiny24's extension the Gaussian null sets both thresholds here
    assert main(args + ["--out", str(tmp_path / "lex"), "--null", "halves"]) == 0
    assert main(args + ["--out", str(tmp_path / "rnd")]) == 0              # the default since test 18
    lex, rnd = (json.loads((tmp_path / d / "loop_report.json").read_text()) for d in ("lex", "rnd"))
    assert rnd["null"]["design"] == "random_halves" and lex["null"]["design"] == "halves"
    assert rnd["settings"]["null"] == "random_halves"
    assert rnd["threshold"] != pytest.approx(lex["threshold"])
