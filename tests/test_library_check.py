"""The loop-check on the effect library (cutting.library_check) without YADE: the cases it
derives from the detection limits, its seeds, its scores, and that a re-run keeps the
campaigns already scored (the campaigns themselves are replaced by a stub here; `make
loop-check` runs them in DEM)."""
import argparse
import dataclasses
import json

import numpy as np
import pytest

from cutting import gls, library, library_check
from slipcast.errors import SpecError

DESIGN = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"), library.Arm("edge_radius", 60.0)),
                               seeds=tuple(range(1001, 1007)))


def _library(tmp_path, design=None):
    """Made-up rows whose spec hashes the current code builds: a 60 um edge adds ~2 N/mm of Ft."""
    rng = np.random.default_rng(3)
    rows = []
    for a, f, s, sp in library.cells(design or DESIGN):
        bump = 2.0 if a.effect == "edge_radius" else 0.0
        rows.append({"arm": a.name, "effect": a.effect, "level": a.level, "unit": library.ARM_UNIT.get(a.effect, ""),
                     "feed_mm": f, "seed": s, "spec_hash": sp.hash,
                     "Fc_N_per_mm": 40 * f * (1 + 0.15 * rng.standard_normal()) + 0.4 * bump,
                     "Ft_N_per_mm": 0.6 * (1 + 0.3 * rng.standard_normal()) + bump,
                     "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.1, "window_um": 50.0, "cracks_tensile": 1,
                     "cracks_shear": 0, "n_chips": 1})
    library.write(design or DESIGN, rows, tmp_path / "lib")
    return tmp_path / "lib"


def _report(found=None, before=(40.0, 60.0), after=(15.0, 20.0), call="not significant"):
    return {"effects_found": [found] if found else [], "baseline": {"Fc_mape": before[0], "Ft_mape": before[1]},
            "after": {"Fc_mape": after[0], "Ft_mape": after[1]}, "verdict": "v", "chi2_per_dof": 1.0,
            "dem_cuts": 4, "candidates": [{"name": "edge_radius", "call": call}],
            "detection_limit": {"edge_radius": 10.0}}


def test_scores_name_value_error_and_calls():
    edge = {"name": "edge_radius", "value": 27.0}
    s = library_check.score({"edge_radius": 30.0}, _report(edge))
    assert s["named"] and s["within_tol"] and s["error_halved"] and not s["wrong_name"]
    s = library_check.score({"edge_radius": 30.0}, _report({"name": "edge_radius", "value": 40.0}, after=(30, 40)))
    assert s["named"] and not s["within_tol"] and not s["error_halved"]       # 33 % off; 35 > 0.5 x 50
    s = library_check.score({"edge_radius": 30.0}, _report({"name": "wear_land", "value": 5.0}))
    assert s["wrong_name"] and not s["named"]
    assert library_check.score({}, _report(edge))["false_alarm"]
    assert not library_check.score({}, _report())["false_alarm"]
    s = library_check.score({"edge_radius": 3.0}, _report(call="below the detection limit"))
    assert s["below_call"] and not s["named"]


def test_over_the_threshold_counts_an_effect_refuted_in_dem_apart_from_what_was_kept():
    from cutting.library_loop import NOT_CONFIRMED
    hid = {"edge_radius": 39.0}
    refuted = {"calls": {"edge_radius": NOT_CONFIRMED, "wear_land": gls.OVERLAP_CALL.format(best="edge_radius")}}
    assert library_check.over_threshold(refuted, hid)            # detected, then not kept
    assert library_check.over_threshold(refuted, {})             # on clean: a detection the DEM refuted
    assert not library_check.over_threshold({"calls": {"edge_radius": "below the detection limit"}}, hid)
    wrong = {"calls": {"wear_land": "found", "edge_radius": "not significant"}}
    assert not library_check.over_threshold(wrong, hid) and library_check.over_threshold(wrong, {})
    rs = [dict(refuted, named=False, before_mape=50.0, after_mape=50.0), dict(wrong, named=False, before_mape=50.0,
                                                                            after_mape=50.0)]
    lines, rows = library_check.table([("edge_radius=39", hid, "given", 0.99)], {"edge_radius=39": rs}, [], 3, {})
    assert rows[0]["over_threshold"]["k"] == 1 and rows[0]["named"]["k"] == 0
    assert "| edge_radius=39 | given | 0.99 | 2 | 1/2 (0.35) | 0/2 (0.00) |" in "\n".join(lines)


def test_given_cases_carry_the_design_power_at_their_value_and_the_limit(tmp_path):
    model = gls.LibraryModel.from_rows(library.load(_library(tmp_path))[1])
    rows = library_check.design_rows(DESIGN, model)
    cases, _, limits = library_check.given_cases(model, rows, 1, ["clean", "edge_radius=50", "edge_radius=2",
                                                                  "friction=0.1"])
    got = {c[0]: c for c in cases}
    assert got["clean"][3] is None and got["friction=0.1"][3] is None   # nothing to predict
    cal = gls.calibrate(model, rows)
    curve = gls.design_power_curve(model, rows, "edge_radius", 1, calibration=cal)
    near = min(curve, key=lambda c: abs(c[0] - 50.0))                   # a scanned value next to 50 um
    assert got["edge_radius=50"][3] == pytest.approx(gls.design_power(near[1]), abs=0.1)
    assert got["edge_radius=2"][3] < got["edge_radius=50"][3]            # a 2 um edge: less power
    assert limits["edge_radius"] == gls.design_limit_of(curve, model.scan_range("edge_radius", rows)[1]
                                                          / gls.EXTRAPOLATE)[0]
    assert ("below" in got["edge_radius=2"][2]) and ("limit" in got["edge_radius=50"][2])


def test_measured_seeds_never_reach_the_model_seeds():
    library_check.check_seeds(1, 10, 4, 2)                         # seeds 1 ... 80
    with pytest.raises(SpecError, match="--first-seed 990"):
        library_check.check_seeds(990, 10, 4, 1)                  # would reach 1029


def _args(lib, out, **kw):
    return argparse.Namespace(**{"library": str(lib), "campaigns": 2, "packings": 1, "first_seed": 1, "cases": None,
                                 "confirm_seeds": 2, "out": str(out), **kw})


def test_auto_cases_campaign_seeds_and_a_rerun_that_keeps_the_scored(tmp_path, monkeypatch):
    lib = _library(tmp_path)
    calls = []

    def fake_campaign(lib_dir, design, rows, label, hidden, c, args, ident, out, log):
        calls.append((label, c, ident["first_seed"]))
        found = ({"name": "edge_radius", "value": 0.9 * hidden["edge_radius"]}
                 if hidden.get("edge_radius", 0) > 5 else None)          # the above case only
        return {"identity": ident, **library_check.score(hidden, _report(found)), "wall_s": 0.0}
    monkeypatch.setattr(library_check, "run_campaign", fake_campaign)
    assert library_check.main(_args(lib, tmp_path / "chk"), log=lambda m: None) == 0
    labels = [c[0] for c in calls]
    assert labels[0] == "clean" and len(set(labels)) == 3          # clean, above, below
    model = gls.LibraryModel.from_rows(library.load(lib)[1])
    rows = library_check.design_rows(DESIGN, model)
    cal = gls.calibrate(model, rows)
    limit = gls.design_detection_limit(model, rows, "edge_radius", 1, calibration=cal)[0]
    curve = gls.design_power_curve(model, rows, "edge_radius", 1, calibration=cal)
    peak = max((c for c in curve if limit <= c[0] <= 60.0), key=lambda c: c[1])   # within the library's levels
    above, below = (float(lab.split("=")[1]) for lab in labels[1:3])
    assert above == pytest.approx(peak[0], rel=1e-2) and above >= limit    # the most powerful value
    assert below == pytest.approx(library_check.BELOW * limit, rel=1e-2)
    js = json.loads((tmp_path / "chk" / "loopcheck.json").read_text())
    powers = {c["case"]: c["design_power"] for c in js["cases"]}
    assert powers["clean"] is None and powers[labels[1]] >= gls.POWER  # stated beside the rates
    seeds = {c: s for _, c, s in calls}
    assert seeds == {0: 1, 1: 1 + len(rows)}                       # disjoint campaigns, paired cases
    text = (tmp_path / "chk" / "loopcheck.md").read_text()
    assert "| clean |" in text and "2/2" in text
    assert f"{labels[1]}: where the model's own Gaussian assumptions hold" in text    # the ceiling of "within 25 %"
    calls.clear()
    library_check.main(_args(lib, tmp_path / "chk"), log=lambda m: None)
    assert calls == []                                             # every campaign kept
    library_check.main(_args(lib, tmp_path / "chk", packings=2), log=lambda m: None)
    assert len(calls) == 6                                         # another K: all scored again


class _Stop(Exception):
    """Raised by a stand-in that has seen what it was handed."""


def _stop_recording(seen):
    """A stand-in for a call: it records its keyword arguments in *seen*, then stops the caller."""
    def fake(*a, **kw):
        seen.update(kw)
        raise _Stop
    return fake


def test_the_campaigns_are_cut_with_the_librarys_own_bond_set(tmp_path, monkeypatch):
    """A campaign cut with another material than the model's is not clean: run_campaign hands
    synthetic.generate the library design's parameter file (it once cut the default set)."""
    from cutting import synthetic
    seen = {}
    monkeypatch.setattr(synthetic, "generate", _stop_recording(seen))
    design = library.LibraryDesign(params="calibration/params/scfs_tiny_fit.json")
    args = argparse.Namespace(packings=1, confirm_seeds=1)
    with pytest.raises(_Stop):
        library_check.run_campaign(tmp_path, design, [], "clean", {}, 0, args, {"first_seed": 1}, tmp_path, print)
    assert seen["params"] == library.REPO / "calibration/params/scfs_tiny_fit.json"
    assert seen["params"].is_file()
    ident = library_check.identity("h", "clean", {}, 1, 1, 1, design)
    assert ident["params"] == design.params            # results cut with another set are not kept
    from cutting.library_loop import GATE_RULE
    assert ident["gate"] == GATE_RULE                  # nor results scored under another gate


def test_a_campaign_folder_its_cuts_would_make_again_is_re_used_not_re_cut(tmp_path, monkeypatch):
    """Re-scoring under a new library re-runs the loops only: run_campaign skips
    synthetic.generate when the answer names the cuts (spec hashes), hidden effects and noise
    draw and record rule the current code would use and the folder holds every file; anything else regenerates."""
    from cutting import pipeline, synthetic
    from slipcast.results import run_dir_for
    lib = _library(tmp_path)
    model = gls.LibraryModel.from_rows(library.load(lib)[1])
    rows = library_check.design_rows(DESIGN, model)
    hidden, c = {"edge_radius": 30.0}, 3
    made = {"seed": 1, "packings": 2, "duration_ms": DESIGN.duration_ms, "timestep_safety": DESIGN.timestep_safety,
            "rng_seed": c, "params": library.params_path(DESIGN)}
    camp, answer = tmp_path / "chk" / "campaigns" / "edge_radius_30" / f"c{c}", tmp_path / "chk" / "answers" / \
        "edge_radius_30" / f"c{c}.json"
    planned, specs = synthetic.plan(rows, DESIGN.preset, hidden, **made)
    (camp / "forces").mkdir(parents=True)
    for f in ["campaign.json", "tests.csv"] + [f"forces/{r['test_id']}.csv" for r in planned]:
        (camp / f).write_text("x\n")
    answer.parent.mkdir(parents=True)
    ans = {"hidden_effects": hidden, "rng_seed": c, "noise": synthetic.DEFAULT_NOISE, "record": synthetic.RECORD_RULE,
           "run_dirs": {r["test_id"]: [run_dir_for(sp).name for sp in cuts] for r, cuts in zip(planned, specs)}}
    answer.write_text(json.dumps(ans))
    assert library_check.campaign_is_current(rows, DESIGN.preset, hidden, camp, answer, made)
    assert not library_check.campaign_is_current(rows, DESIGN.preset, {"edge_radius": 31.0}, camp, answer, made)
    assert not library_check.campaign_is_current(rows, DESIGN.preset, hidden, camp, answer, dict(made, seed=2))
    assert not library_check.campaign_is_current(rows, DESIGN.preset, hidden, camp, answer, dict(made, rng_seed=4))
    answer.write_text(json.dumps(dict(ans, record="an earlier rule")))       # records joined otherwise
    assert not library_check.campaign_is_current(rows, DESIGN.preset, hidden, camp, answer, made)
    answer.write_text(json.dumps(ans))
    generated = []
    monkeypatch.setattr(synthetic, "generate", lambda *a, **kw: generated.append(kw))
    monkeypatch.setattr(pipeline, "plan", lambda *a, **kw: None)
    monkeypatch.setattr(pipeline, "execute", lambda *a, **kw: {"report": {
        "effects_found": [], "baseline": {"Fc_mape": 1.0, "Ft_mape": 1.0}, "after": {"Fc_mape": 1.0, "Ft_mape": 1.0},
        "verdict": "v", "chi2_per_dof": 1.0, "dem_cuts": 0, "candidates": [], "detection_limit": {}, "wall_s": 0.0}})
    args = argparse.Namespace(packings=2, confirm_seeds=1)
    ident = {"first_seed": 1}
    library_check.run_campaign(lib, DESIGN, rows, "edge_radius=30", hidden, c, args, ident, tmp_path / "chk",
                               lambda m: None)
    assert generated == []                                         # re-used
    (camp / "forces" / f"{planned[0]['test_id']}.csv").unlink()
    library_check.run_campaign(lib, DESIGN, rows, "edge_radius=30", hidden, c, args, ident, tmp_path / "chk",
                               lambda m: None)
    assert len(generated) == 1 and generated[0]["rng_seed"] == c   # a file missing: made again


def _plan_options(lib, tmp_path, monkeypatch, **options):
    """The keyword arguments run_campaign hands pipeline.plan for a clean campaign under the
    loop-check options *options* (no campaign cut, no loop run)."""
    from cutting import pipeline, synthetic
    seen = {}
    monkeypatch.setattr(synthetic, "generate", lambda *a, **kw: None)
    monkeypatch.setattr(pipeline, "plan", _stop_recording(seen))
    args = argparse.Namespace(packings=1, **options)
    with pytest.raises(_Stop):
        library_check.run_campaign(lib, DESIGN, [], "clean", {}, 0, args, {"first_seed": 1}, tmp_path, print)
    return seen


def test_the_measured_covariance_rule_reaches_the_loop_and_is_part_of_a_results_identity(tmp_path, monkeypatch):
    """`cutting.loopcheck --measured-covariance R` runs the loop under rule R (pipeline.plan's
    covariance) and scores every campaign again; the default (the records' own) keeps the
    identity results had before the option existed, so they are kept."""
    lib = _library(tmp_path)
    seen = _plan_options(lib, tmp_path, monkeypatch, confirm_seeds=1, measured_covariance="shrunk")
    assert seen["covariance"] == "shrunk"
    own = library_check.identity("h", "clean", {}, 1, 1, 1, DESIGN)
    assert "measured_covariance" not in own                             # results from before the option hold
    assert library_check.identity("h", "clean", {}, 1, 1, 1, DESIGN, covariance="own") == own
    assert library_check.identity("h", "clean", {}, 1, 1, 1, DESIGN, covariance="shrunk") != own
    calls = []

    def fake_campaign(lib_dir, design, rows, label, hidden, c, a, ident, out, log):
        calls.append(label)
        return {"identity": ident, **library_check.score(hidden, _report()), "wall_s": 0.0}
    monkeypatch.setattr(library_check, "run_campaign", fake_campaign)
    library_check.main(_args(lib, tmp_path / "chk"), log=lambda m: None)
    n = len(calls)
    library_check.main(_args(lib, tmp_path / "chk", measured_covariance="shrunk"), log=lambda m: None)
    assert len(calls) == 2 * n                                          # every campaign scored again
    assert "'shrunk' rule" in (tmp_path / "chk" / "loopcheck.md").read_text()
    calls.clear()
    library_check.main(_args(lib, tmp_path / "chk", measured_covariance="shrunk"), log=lambda m: None)
    assert calls == []                                                  # and kept under the same rule


def test_a_baseline_extension_reaches_the_loop_and_is_part_of_a_results_identity(tmp_path, monkeypatch):
    """`cutting.loopcheck --library L --baseline-extension E` runs the loop on L extended by E
    (pipeline.plan's baseline_extension) and scores every campaign again; without it the
    identity is the one results had before the option (so they are kept)."""
    import dataclasses
    lib = _library(tmp_path)
    ext_design = dataclasses.replace(DESIGN, arms=(library.Arm("baseline"),),
                                     seeds=tuple(s + 100 for s in DESIGN.seeds))
    rng = np.random.default_rng(8)
    library.write(ext_design, [{"arm": "baseline", "effect": "baseline", "level": 0.0, "unit": "", "feed_mm": f,
                                "seed": s, "spec_hash": sp.hash, "Fc_N_per_mm": 40 * f * (1 + 0.15 * rng.standard_normal()),
                                "Ft_N_per_mm": 0.6, "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.1, "window_um": 50.0,
                                "cracks_tensile": 1, "cracks_shear": 0, "n_chips": 1}
                               for a, f, s, sp in library.cells(ext_design)], tmp_path / "ext")
    seen = _plan_options(lib, tmp_path, monkeypatch, confirm_seeds=0, baseline_extension=str(tmp_path / "ext"))
    assert seen["baseline_extension"] == str(tmp_path / "ext")
    plain = library_check.identity("h", "clean", {}, 1, 1, 0, DESIGN)
    assert "baseline_extension" not in plain
    h = library.extension_identity(tmp_path / "ext")
    assert library_check.identity("h", "clean", {}, 1, 1, 0, DESIGN, extension=h)["baseline_extension"] == h
    calls = []

    def fake_campaign(lib_dir, design, rows, label, hidden, c, a, ident, out, log):
        calls.append(ident.get("baseline_extension"))
        return {"identity": ident, **library_check.score(hidden, _report()), "wall_s": 0.0}
    monkeypatch.setattr(library_check, "run_campaign", fake_campaign)
    library_check.main(_args(lib, tmp_path / "chk", confirm_seeds=0), log=lambda m: None)
    n = len(calls)
    library_check.main(_args(lib, tmp_path / "chk", confirm_seeds=0, baseline_extension=str(tmp_path / "ext")),
                       log=lambda m: None)
    assert len(calls) == 2 * n and calls[n:] == [h] * n                 # every campaign scored again
    meta = json.loads((tmp_path / "chk" / "loopcheck.json").read_text())
    assert meta["baseline_extension"] == str(tmp_path / "ext")


def test_the_loops_null_design_reaches_the_loop_and_is_part_of_a_results_identity(tmp_path, monkeypatch):
    """`cutting.loopcheck --null random_halves` (docs/preregistered.md, test 18) hands the loop its
    null (pipeline.plan's null); the default (lexicographic halves) keeps the identity results had
    before the option."""
    lib = _library(tmp_path)
    seen = _plan_options(lib, tmp_path, monkeypatch, confirm_seeds=0, null="random_halves")
    assert seen["null"] == "random_halves"
    plain = library_check.identity("h", "clean", {}, 1, 1, 0, DESIGN)
    assert "null" not in plain and library_check.identity("h", "clean", {}, 1, 1, 0, DESIGN, null="halves") == plain
    assert library_check.identity("h", "clean", {}, 1, 1, 0, DESIGN, null="random_halves")["null"] == "random_halves"


def test_a_table_only_run_that_finds_nothing_that_holds_says_so(tmp_path, capsys):
    """--table-only with settings no stored result was made under: a line saying so, no table written."""
    res = tmp_path / "results" / "clean"
    res.mkdir(parents=True)
    (res / "c0.json").write_text(json.dumps({"identity": {"null": "random_halves"}}))
    jobs = [("clean", 0, {"null": "halves"}, lambda: pytest.fail("a table-only run ran a campaign"))]
    library_check.score_campaigns(iter(jobs), [], [], 1, {}, tmp_path, {}, table_only=True)
    assert "no stored result in" in capsys.readouterr().err
    assert not (tmp_path / "loopcheck.json").exists() and not (tmp_path / "loopcheck.md").exists()


def test_a_case_may_take_its_own_first_seed(tmp_path, monkeypatch):
    """--cases LABEL@SEED: that case's campaigns start at SEED (campaign c at SEED + c x tests x K),
    the others at --first-seed; the seed is part of each result's identity, so one check can
    tabulate cases cut on different seed ranges (the committed K = 1 sets: clean 757, edges 697
    and 805) and a stored result is kept only under the seed it was made with."""
    lib = _library(tmp_path)
    calls = []

    def fake_campaign(lib_dir, design, rows, label, hidden, c, a, ident, out, log):
        calls.append((label, c, ident["first_seed"]))
        return {"identity": ident, **library_check.score(hidden, _report()), "wall_s": 0.0}
    monkeypatch.setattr(library_check, "run_campaign", fake_campaign)
    cases = ["clean@300", "edge_radius=20"]
    library_check.main(_args(lib, tmp_path / "chk", cases=cases, first_seed=7), log=lambda m: None)
    n_tests = len(library_check.design_rows(DESIGN, gls.LibraryModel.from_rows(library.load(lib)[1])))
    assert sorted(calls) == sorted([("clean", 0, 300), ("clean", 1, 300 + n_tests),
                                    ("edge_radius=20", 0, 7), ("edge_radius=20", 1, 7 + n_tests)])
    text = (tmp_path / "chk" / "loopcheck.md").read_text()
    assert "measured seeds from 300" in text and "measured seeds from 7" in text
    calls.clear()
    library_check.main(_args(lib, tmp_path / "chk", cases=cases, first_seed=7), log=lambda m: None)
    assert calls == []                                                  # kept under the same seeds
    library_check.main(_args(lib, tmp_path / "chk", cases=["clean@301", "edge_radius=20"], first_seed=7),
                       log=lambda m: None)
    assert [c[0] for c in calls] == ["clean", "clean"]                  # another seed: that case again


@pytest.mark.parametrize("case,msg", [("clean@x", "the seed after @ must be an integer >= 0"),
                                      ("clean@-3", "the seed after @ must be an integer >= 0"),
                                      ("clean@995", r"--cases clean@995: .* into the model's seeds")])
def test_a_bad_case_seed_is_named(tmp_path, case, msg):
    lib = _library(tmp_path)
    with pytest.raises(SpecError, match=msg):
        library_check.main(_args(lib, tmp_path / "chk", cases=[case]), log=lambda m: None)
    assert not (tmp_path / "chk").exists()


def test_given_cases_say_when_a_candidate_cannot_have_a_case(tmp_path):
    """A candidate no case is given for, whose limit is infinite (here a wear land that moves
    nothing), gets the auto cases' note; one that has a case, or a finite limit, gets none."""
    design = dataclasses.replace(DESIGN, arms=DESIGN.arms + (library.Arm("wear_land", 40.0),))
    model = gls.LibraryModel.from_rows(library.load(_library(tmp_path, design))[1])
    rows = library_check.design_rows(design, model)
    _, notes, _ = library_check.given_cases(model, rows, 1, ["clean", "edge_radius=50"])
    assert len(notes) == 1 and notes[0].startswith("wear_land: no 'above' case (detection limit inf at K = 1")
    _, notes, _ = library_check.given_cases(model, rows, 1, ["clean", "wear_land=10"])
    assert notes == []                          # the edge's limit is finite, the wear land has its case
