"""cutting.split_check without YADE: a made-up K = 3 loop-check split into K = 1 campaigns
(each part one packing's cut, in order, its answer sliced to match), scored by a stubbed loop;
a changed source is re-scored, an unchanged one kept; bad sources are named."""
import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from cutting import measured, pipeline, signature_check, split_check
from slipcast.errors import SpecError

from toy_loopcheck import campaign

TESTS = {"D1": 0.03, "D2": 0.06}


def _cut(feed, s):
    return np.array([30 * feed + 0.1 * s, 0.5 + 0.01 * s])


def _source(root, n=2, k=3):
    for c in range(n):
        seeds = {"D1": [c * 2 * k + j + 1 for j in range(k)], "D2": [c * 2 * k + k + j + 1 for j in range(k)]}
        campaign(root, "clean", f"c{c}", TESTS, seeds, _cut, {}, rng_seed=2 * c)
        campaign(root, "edge_radius_60", f"c{c}", TESTS, seeds, lambda f, s: _cut(f, s) + 1.0,
                 {"edge_radius": 60.0}, rng_seed=2 * c + 1)
    return root


def test_a_part_is_one_packings_record_with_its_answer(tmp_path):
    src = _source(tmp_path / "k3")
    out = tmp_path / "k1" / "campaigns" / "clean" / "c4"
    ans = split_check.split_campaign(src / "campaigns" / "clean" / "c1", src / "answers" / "clean" / "c1.json", 1, 1,
                                     out, tmp_path / "k1" / "answers" / "clean" / "c4.json")
    assert ans["packing_seeds"] == {"D1": [8], "D2": [11]} and ans["run_dirs"] == {"D1": ["clean-8"], "D2": ["clean-11"]}
    assert ans["split_from"]["part"] == 1 and ans["split_from"]["parts"] == 3
    camp = measured.load(out)
    for tid, feed in TESTS.items():
        h = camp["histories"][tid]
        seed = ans["packing_seeds"][tid][0]
        assert h["time_s"][0] == 0.0 and len(h["time_s"]) == 120                  # one cut, re-based
        assert np.mean(h["Fc_N"]) == pytest.approx(2.5 * _cut(feed, seed)[0], abs=0.01)
    assert json.loads((out / "campaign.json").read_text())["record_length_s"]["D1"] == pytest.approx(120 / 2.0e6)
    # the parts of a record are its packings, as signature_check reads them
    full = measured.load(src / "campaigns" / "clean" / "c1")["histories"]["D1"]
    parts = signature_check.split_record(full["Fc_N"], full["Ft_N"], 3)
    assert np.mean(camp["histories"]["D1"]["Fc_N"]) == pytest.approx(parts[1, 0])
    with pytest.raises(SpecError, match="does not divide"):
        split_check.split_campaign(src / "campaigns" / "clean" / "c1", src / "answers" / "clean" / "c1.json", 0, 2,
                                   tmp_path / "x", tmp_path / "x.json")


def test_a_part_states_its_records_cut_length(tmp_path):
    """A part's tests.csv states the workpiece length its record cut (cut_length_mm), which the
    asinh loop counts its cuts by: the source's stated length over its parts, or, for a source
    made before the column, the answer's cut duration x speed per packing; none where the answer
    names no duration."""
    src = _source(tmp_path / "k3")
    camp, ans = src / "campaigns" / "clean" / "c1", src / "answers" / "clean" / "c1.json"

    def part_lengths(name):
        split_check.split_campaign(camp, ans, 0, 1, tmp_path / name, tmp_path / f"{name}.json")
        return [t.get("cut_length_mm") for t in measured.load(tmp_path / name)["tests"]]
    assert part_lengths("none") == [None, None]                         # the toy's answer: no duration
    ans.write_text(json.dumps(dict(json.loads(ans.read_text()), duration_ms=0.15)))
    assert part_lengths("from-answer") == pytest.approx([0.3, 0.3])     # 0.15 ms x 2 m/s
    rows = (camp / "tests.csv").read_text().splitlines()
    (camp / "tests.csv").write_text("\n".join([rows[0] + ",cut_length_mm"] + [r + ",1.2" for r in rows[1:]]) + "\n")
    assert part_lengths("stated") == pytest.approx([0.4, 0.4])          # 1.2 mm over 3 packings
    (camp / "tests.csv").write_text("\n".join([rows[0] + ",edge_radius_um"] + [r + ",10" for r in rows[1:]]) + "\n")
    with pytest.raises(SpecError, match="column 'edge_radius_um' is not a synthetic campaign's"):
        part_lengths("declared-edge")
    assert not (tmp_path / "declared-edge").exists() and not (tmp_path / "declared-edge.json").exists()


def _args(lib, src, out, **kw):
    return argparse.Namespace(**{"library": str(lib), "campaigns": 10, "packings": 1, "cases": None,
                                 "confirm_seeds": 0, "out": str(out), "split_from": str(src), "table_only": False,
                                 **kw})


def test_the_split_check_scores_every_part_and_keeps_what_is_unchanged(tmp_path, monkeypatch):
    from test_library_check import _library, _report
    lib = _library(tmp_path)
    src = _source(tmp_path / "k3")
    seen = []
    monkeypatch.setattr(pipeline, "plan", lambda camp, *a, **kw: camp)

    def fake_execute(camp, out):
        ans = json.loads((tmp_path / "k1" / "answers" / camp.parent.name / f"{camp.name}.json").read_text())
        seen.append((camp.parent.name, camp.name, ans["packing_seeds"]["D1"][0]))
        found = {"name": "edge_radius", "value": 50.0} if camp.parent.name != "clean" else None
        return {"report": _report(found)}
    monkeypatch.setattr(pipeline, "execute", fake_execute)
    assert split_check.main(_args(lib, src, tmp_path / "k1"), log=lambda m: None) == 0
    assert sorted(seen) == sorted([(case, f"c{3 * c + j}", c * 6 + j + 1) for case in ("clean", "edge_radius_60")
                                   for c in range(2) for j in range(3)])     # part j of c: its j-th packing
    js = json.loads((tmp_path / "k1" / "loopcheck.json").read_text())
    cases = {c["case"]: c for c in js["cases"]}
    assert cases["clean"]["campaigns"] == 6 and cases["edge_radius=60"]["named"]["k"] == 6
    seen.clear()
    split_check.main(_args(lib, src, tmp_path / "k1"), log=lambda m: None)
    assert seen == []                                                          # every result kept
    a = src / "answers" / "clean" / "c1.json"
    d = json.loads(a.read_text())
    d["run_dirs"]["D1"][0] = "recut"
    a.write_text(json.dumps(d))                                                # a source campaign made again
    split_check.main(_args(lib, src, tmp_path / "k1", table_only=True), log=lambda m: None)
    assert seen == []                                                          # --table-only runs nothing
    js = json.loads((tmp_path / "k1" / "loopcheck.json").read_text())
    assert {c["case"]: c["campaigns"] for c in js["cases"]} == {"clean": 3, "edge_radius=60": 6}   # what holds
    split_check.main(_args(lib, src, tmp_path / "k1"), log=lambda m: None)
    assert sorted(x[1] for x in seen) == ["c3", "c4", "c5"]


def test_bad_sources_are_named(tmp_path):
    from test_library_check import _library
    lib = _library(tmp_path)
    with pytest.raises(SpecError, match="not a library loop-check folder"):
        split_check.main(_args(lib, tmp_path / "nothing", tmp_path / "k1"), log=lambda m: None)
    src = _source(tmp_path / "k3", n=1)
    with pytest.raises(SpecError, match="must divide"):
        split_check.main(_args(lib, src, tmp_path / "k1", packings=3), log=lambda m: None)
    with pytest.raises(SpecError, match="no campaign of case 'edge_radius=30'"):
        split_check.main(_args(lib, src, tmp_path / "k1", cases=["clean", "edge_radius=30"]), log=lambda m: None)
    with pytest.raises(SpecError, match="--cases clean@5: with --split-from .* no seed of its own"):
        split_check.main(_args(lib, src, tmp_path / "k1", cases=["clean@5"]), log=lambda m: None)
    assert not (tmp_path / "k1").exists()                                      # nothing written


def test_a_library_naming_an_extension_is_split_only_without_it(tmp_path):
    """The split loop-check models the paired seeds alone: a named extension is refused in one
    line unless --no-baseline-extension says so."""
    from cutting import library
    from test_library_check import _library
    lib = Path(_library(tmp_path))
    src = _source(tmp_path / "k3", n=1)
    (lib / library.EXTENSION_FILE).write_text(json.dumps({"folder": f"../{lib.name}"}))
    with pytest.raises(SpecError, match="names the baseline extension .*--no-baseline-extension"):
        split_check.main(_args(lib, src, tmp_path / "k1"), log=lambda m: None)
    assert not (tmp_path / "k1").exists()
    with pytest.raises(SpecError, match="must divide"):               # past the extension check
        split_check.main(_args(lib, src, tmp_path / "k1", packings=3, baseline_extension=library.NO_EXTENSION),
                         log=lambda m: None)


def test_campaigns_only_writes_every_part_and_runs_no_loop(tmp_path, monkeypatch):
    """--campaigns-only: the derived campaign folders and answers of every case, each the part
    split_campaign writes, and no loop run, no result, no table."""
    from test_library_check import _library
    lib = _library(tmp_path)
    src = _source(tmp_path / "k3")

    def no_loop(*a, **k):
        raise AssertionError("--campaigns-only ran the loop")
    monkeypatch.setattr(pipeline, "execute", no_loop)
    out = tmp_path / "k1"
    assert split_check.main(_args(lib, src, out, campaigns_only=True), log=lambda m: None) == 0
    for case in ("clean", "edge_radius_60"):
        got = sorted(p.name for p in (out / "campaigns" / case).iterdir())
        assert got == sorted(f"c{i}" for i in range(6))
        for c in range(2):
            for j in range(3):
                ans = json.loads((out / "answers" / case / f"c{3 * c + j}.json").read_text())
                assert ans["packing_seeds"]["D1"] == [c * 6 + j + 1] and ans["split_from"]["part"] == j
    assert not (out / "results").exists() and not (out / "loopcheck.json").exists()


def test_campaigns_only_without_a_source_is_one_line(tmp_path, capsys):
    from cutting import loopcheck
    assert loopcheck.main(["--library", "x", "--campaigns-only", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--split-from" in err and not (tmp_path / "o").exists()
