"""cutting.signature_check without YADE: a made-up loop-check folder whose measured packings
carry a known paired signature (not the library's), read back through the campaign files;
and the committed K = 3 loop-check, which YADE cut, read against its library."""
import json
from pathlib import Path

import numpy as np
import pytest

from cutting import gls, library, signature_check
from slipcast.errors import SpecError

from toy_loopcheck import campaign as _campaign

ROOT = Path(__file__).resolve().parents[1]
DESIGN = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"), library.Arm("edge_radius", 60.0)),
                               seeds=tuple(range(1001, 1007)))


def _rows():
    """Library rows: the 60 um edge adds 3 N/mm of Ft and 1 of Fc on every model seed, with scatter."""
    rng = np.random.default_rng(11)
    rows = []
    for a, f, s, sp in library.cells(DESIGN):
        bump = 1.0 if a.effect == "edge_radius" else 0.0
        rows.append({"arm": a.name, "effect": a.effect, "level": a.level, "feed_mm": f, "seed": s, "spec_hash": sp.hash,
                     "Fc_N_per_mm": 30 * f + bump + 0.05 * rng.standard_normal(),
                     "Ft_N_per_mm": 0.5 + 3 * bump + 0.05 * rng.standard_normal()})
    return rows


def _loopcheck(root, ratio):
    """Two campaign indices; on the measured packings the edge adds *ratio* x the library's
    signature, seed by seed differently (the packing's own share)."""
    tests = {"D1": 0.03, "D2": 0.06}

    def base(feed, s):
        return np.array([30 * feed + 0.3 * np.sin(s), 0.5 + 0.2 * np.cos(s)])

    def edge(feed, s):                        # the library's +1 / +3 N/mm, scaled, +-20 % by packing
        return base(feed, s) + ratio * (1 + 0.2 * np.sin(3 * s)) * np.array([1.0, 3.0])
    for i, c in enumerate(("c0", "c1")):
        seeds = {"D1": [6 * i + 1, 6 * i + 2, 6 * i + 3], "D2": [6 * i + 4, 6 * i + 5, 6 * i + 6]}
        _campaign(root, "clean", c, tests, seeds, base, {}, rng_seed=2 * i)
        _campaign(root, "edge_radius_60", c, tests, seeds, edge, {"edge_radius": 60.0}, rng_seed=2 * i + 1)
    return root


@pytest.mark.parametrize("ratio", [0.5, 1.0])
def test_the_measured_packings_signature_is_read_back_against_the_librarys(tmp_path, ratio):
    model = gls.LibraryModel.from_rows(_rows())
    rows = signature_check.compare(model, signature_check.load_cases(_loopcheck(tmp_path, ratio)))
    assert {(r["feed_mm"], r["force"]) for r in rows} == {(0.03, "Fc"), (0.03, "Ft"), (0.06, "Fc"), (0.06, "Ft")}
    for r in rows:
        assert r["campaign"]["n"] == 6                      # 2 campaigns x 3 packings, each paired with its clean twin
        scale = 1.0 if r["force"] == "Fc" else 3.0
        expect = ratio * scale * np.mean([1 + 0.2 * np.sin(3 * s) for s in range(1, 13)
                                          if (s - 1) % 6 // 3 == (0 if r["feed_mm"] == 0.03 else 1)])
        assert r["campaign"]["mean"] == pytest.approx(expect, abs=0.01)
        assert r["library"]["mean"] == pytest.approx(scale, abs=0.1)
        assert r["ratio_of_means"] == pytest.approx(expect / scale, rel=0.05)      # the library holds 1 x
    lines = signature_check.markdown(rows, model)
    assert len([ln for ln in lines if ln.startswith("| edge_radius=60 |")]) == 4


def test_the_cuts_themselves_say_which_side_of_the_signature_moved(tmp_path):
    """The toy's measured packings are the library's but for their own share (0.3 sin s in Fc):
    the absolute view pairs the clean cuts with the baseline arm and the edge cuts with the
    edge arm, feed by feed, every clean campaign counted."""
    model = gls.LibraryModel.from_rows(_rows())
    cases = signature_check.load_cases(_loopcheck(tmp_path, 0.5), absolute=True)
    assert set(cases) == {"clean", "edge_radius=60"}
    rows = signature_check.compare(model, cases, absolute=True)
    for r in rows:
        assert r["campaign"]["n"] == 6
        f, packings = r["feed_mm"], [s for s in range(1, 13) if (s - 1) % 6 // 3 == (0 if r["feed_mm"] == 0.03 else 1)]
        bump = 0.0 if r["case"] == "clean" else 0.5 * np.mean([1 + 0.2 * np.sin(3 * s) for s in packings])
        if r["force"] == "Fc":
            expect, lib = 30 * f + 0.3 * np.mean(np.sin(packings)) + bump, 30 * f + (r["case"] != "clean")
        else:
            expect, lib = 0.5 + 0.2 * np.mean(np.cos(packings)) + 3 * bump, 0.5 + 3 * (r["case"] != "clean")
        assert r["campaign"]["mean"] == pytest.approx(expect, abs=0.01)
        assert r["library"]["mean"] == pytest.approx(lib, abs=0.1)
    lines = signature_check.markdown([], model, rows)
    assert len([ln for ln in lines if ln.startswith("| clean |")]) == 4


def test_a_record_splits_into_its_packings_in_order():
    fc = np.r_[np.full(10, 1.0), np.full(10, 2.0), np.full(10, 4.0)]
    parts = signature_check.split_record(fc, -fc, 3)
    assert parts[:, 0].tolist() == [1.0, 2.0, 4.0] and parts[:, 1].tolist() == [-1.0, -2.0, -4.0]
    with pytest.raises(SpecError, match="cannot hold 3"):
        signature_check.split_record(fc[:2], fc[:2], 3)


def test_an_answer_without_its_packings_is_named(tmp_path):
    root = _loopcheck(tmp_path, 1.0)
    p = root / "answers" / "edge_radius_60" / "c1.json"
    p.write_text(json.dumps({"hidden_effects": {"edge_radius": 60.0}}))
    with pytest.raises(SpecError, match="packing_seeds"):
        signature_check.load_cases(root)
    p.write_text("{")
    with pytest.raises(SpecError, match="c1.json: not valid JSON"):
        signature_check.load_cases(root)


def test_the_cli_writes_nothing_for_a_folder_without_clean_campaigns(tmp_path, capsys):
    (tmp_path / "lc" / "campaigns" / "edge_radius_60").mkdir(parents=True)
    rc = signature_check.main(["--library", str(ROOT / "cutting" / "libraries" / "tiny"), "--loopcheck",
                               str(tmp_path / "lc")])
    assert rc == 2 and "no clean campaigns" in capsys.readouterr().err
    assert not list((tmp_path / "lc").glob("signatures.*"))


def test_the_committed_k3_loop_check_against_its_library(tmp_path):
    """The K = 3 loop-check's campaigns were cut by YADE: every record splits into its 3
    packings and every effect campaign has its clean twin (18 packings per feed from 3 indices)."""
    lc = ROOT / "cutting" / "loopchecks" / "tiny_k3"
    _, rows = library.load(ROOT / "cutting" / "libraries" / "tiny")
    model = gls.LibraryModel.from_rows(rows)
    out = signature_check.compare(model, signature_check.load_cases(lc))
    edge60 = [r for r in out if r["case"] == "edge_radius=60"]
    assert len(edge60) == 4 and all(r["campaign"]["n"] % 6 == 0 and r["campaign"]["n"] >= 18 for r in edge60)
    assert all(r["library"]["n"] == len(model.seeds) for r in out)


def test_cuts_only_against_a_baseline_library_and_a_seed_range(tmp_path, capsys):
    """A baseline-only library (as cutting/libraries/tiny_baseline): only the clean case has an
    arm to meet, and --model-seeds takes a range of the library's seeds."""
    design = library.LibraryDesign(feeds_mm=DESIGN.feeds_mm, arms=(library.Arm("baseline"),), seeds=DESIGN.seeds)
    rows = [r for r in _rows() if r["arm"] == "baseline"]
    for r in rows:
        r.update({"unit": "", "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.1, "window_um": 100.0,
                  "cracks_tensile": 0, "cracks_shear": 0, "n_chips": 1})
    library.write(design, rows, tmp_path / "lib")
    lc = _loopcheck(tmp_path / "lc", 1.0)
    args = ["--library", str(tmp_path / "lib"), "--loopcheck", str(lc), "--cuts-only", "--out", str(tmp_path / "lib")]
    assert signature_check.main(args + ["--model-seeds", "1001-1004"]) == 0
    text = (tmp_path / "lib" / "cuts.md").read_text()
    assert "model seeds 1001-1004 (4)" in text
    assert len([ln for ln in text.splitlines() if ln.startswith("| clean |")]) == 4
    assert "edge_radius" not in text and not (tmp_path / "lib" / "signatures.md").exists()
    capsys.readouterr()
    assert signature_check.main(args + ["--model-seeds", "1001-x"]) == 2
    assert "--model-seeds" in capsys.readouterr().err


def test_one_read_of_the_folder_serves_both_views(tmp_path):
    """The CLI reads the campaigns once and builds the paired and the absolute cases from that
    read; each equals what a read of its own would give."""
    root = _loopcheck(tmp_path, 0.5)
    read = signature_check.read_loopcheck(root)
    assert list(read)[0] == "clean" and set(read) == {"clean", "edge_radius_60"}
    for absolute in (False, True):
        shared, own = signature_check.load_cases(read, absolute), signature_check.load_cases(root, absolute)
        assert shared.keys() == own.keys()
        for label in own:
            assert shared[label][:2] == own[label][:2]
            assert shared[label][2].keys() == own[label][2].keys()
            for k in own[label][2]:
                np.testing.assert_array_equal(shared[label][2][k], own[label][2][k])
