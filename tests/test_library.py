"""The effect library (cutting.library): design, rows, staleness check; and, with YADE, a tiny
library cut for real, loaded and tested by the noise-aware loop (cutting.gls)."""
import contextlib
import json
import math

import numpy as np
import pytest

from cutting import gls, library
from slipcast.errors import SpecError

#: a design small enough for the smoke layer: two arms x one feed x three model seeds (the
#: fewest the paired test takes, gls.MIN_MODEL_SEEDS), short cuts
SMOKE_DESIGN = library.LibraryDesign(feeds_mm=(0.025,), arms=(library.Arm("baseline"), library.Arm("edge_radius", 40.0)),
                                     seeds=tuple(library.MODEL_SEED_BASE + k for k in range(gls.MIN_MODEL_SEEDS)),
                                     duration_ms=0.06)


def _fake_rows(design):
    rows = []
    for a, f, s, sp in library.cells(design):
        rows.append({"arm": a.name, "effect": a.effect, "level": a.level, "unit": library.ARM_UNIT.get(a.effect, ""),
                     "feed_mm": f, "seed": s, "spec_hash": sp.hash, "Fc_N_per_mm": 1.0, "Ft_N_per_mm": 0.5,
                     "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.1, "window_um": 50.0, "cracks_tensile": 1,
                     "cracks_shear": 0, "n_chips": 1})
    return rows


def test_model_seeds_are_outside_every_campaign_default():
    assert min(SMOKE_DESIGN.seeds) >= library.MODEL_SEED_BASE > 1


def test_a_design_needs_two_seeds_and_a_baseline():
    with pytest.raises(SpecError, match=f"at least {gls.MIN_MODEL_SEEDS}"):
        library.LibraryDesign(seeds=(1001, 1002))
    with pytest.raises(SpecError, match="baseline"):
        library.LibraryDesign(arms=(library.Arm("edge_radius", 30.0),))
    with pytest.raises(SpecError, match="--arms: 'edge=x'"):
        library.parse_arms("baseline,edge=x")


def test_a_library_row_from_other_code_is_refused_naming_its_line(tmp_path):
    rows = _fake_rows(SMOKE_DESIGN)
    library.write(SMOKE_DESIGN, rows, tmp_path)
    design, back = library.load(tmp_path)
    assert design == SMOKE_DESIGN and len(back) == len(rows)
    rows[2]["spec_hash"] = "0123456789ab"
    library.write(SMOKE_DESIGN, rows, tmp_path)
    with pytest.raises(SpecError, match=r"library.csv: line 4: .*0123456789ab.*rebuild"):
        library.load(tmp_path)


def test_a_library_written_before_resumes_were_recorded_loads_with_them_unknown(tmp_path):
    """library.csv without the resumed_from_step column (the committed libraries before it):
    every row loads, its resume not known; the note says so, and names a resumed row."""
    design = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"),), seeds=(1001, 1002, 1003))
    rows = _fake_rows(design)
    library.write(design, rows, tmp_path)
    text = (tmp_path / "library.csv").read_text().splitlines()
    assert text[0].endswith("," + library.RESUMED) and all(line.endswith(",") for line in text[1:])
    (tmp_path / "library.csv").write_text("\n".join(line.rsplit(",", 1)[0] for line in text) + "\n")
    back = library.load(tmp_path)[1]
    assert [r[library.RESUMED] for r in back] == [None] * 3
    assert "not recorded" in library.resumed_note(back)
    back[1][library.RESUMED], back[0][library.RESUMED], back[2][library.RESUMED] = 35744, 0, 0
    library.write(design, back, tmp_path)
    again = library.load(tmp_path)[1]
    assert [r[library.RESUMED] for r in again] == [0, 35744, 0]
    assert library.resumed_note(again).startswith("1 of the 3 cuts") and "seed 1002" in library.resumed_note(again)
    again[2][library.RESUMED] = None
    assert library.resumed_note(again).startswith("1 of the 2 cuts") and "1 row, built before" in library.resumed_note(again)
    assert library.resumed_note([{**r, library.RESUMED: 0} for r in again]) == ""
    assert library.resumed_from_step(None) is None and library.resumed_from_step({"status": "complete"}) == 0


@pytest.mark.parametrize("prov, want", [({"status": "complete"}, 0), ({"status": "complete", "resumed_from_step": 812},
                                                                            812), (None, None)])
def test_a_row_is_read_from_a_run_directory_with_its_resume(tmp_path, prov, want):
    """row_of on a run directory as the launcher leaves it (summary, history, provenance): the
    steady-window means, and whether the cut was resumed (not known without a provenance)."""
    from cutting.cut import FC_MEAN, FT_MEAN, STEADY_WINDOW
    t = np.arange(40) * 1e-6
    (tmp_path / "history.csv").write_text("time_s,Fc_N_per_mm,Ft_N_per_mm\n" + "".join(
        f"{ti!r},{1.0 + (k % 3)},{0.5 + (k % 2)}\n" for k, ti in enumerate(t)))
    (tmp_path / "summary.json").write_text(json.dumps({FC_MEAN: 2.0, FT_MEAN: 1.0, STEADY_WINDOW: [1e-5, 3e-5],
                                                       "cracks_tensile": 7, "cracks_shear": 1, "n_chips": 2}))
    if prov is not None:
        (tmp_path / "provenance.json").write_text(json.dumps(prov))
    design = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"),), seeds=(1001, 1002, 1003))
    sp = library.cut_of(design, design.arms[0], 0.03, 1001)
    row = library.row_of(design.arms[0], 0.03, 1001, sp, tmp_path)
    assert row[library.RESUMED] == want and row["spec_hash"] == sp.hash and row["Fc_N_per_mm"] == 2.0
    assert row["window_um"] == pytest.approx(2e-5 * sp.speed_m_s * 1e6) and row["Fc_se_N_per_mm"] > 0
    assert set(row) == set(library.COLUMNS) | {library.RESUMED}


def test_the_paired_test_refuses_a_library_of_fewer_seeds_than_it_needs():
    rows = [r for r in _fake_rows(SMOKE_DESIGN) if r["seed"] < library.MODEL_SEED_BASE + gls.MIN_MODEL_SEEDS - 1]
    with pytest.raises(SpecError, match=f"needs at least {gls.MIN_MODEL_SEEDS}"):
        gls.LibraryModel.from_rows(rows)


def test_a_missing_library_is_one_line(tmp_path):
    with pytest.raises(SpecError, match="library.json: no such library file"):
        library.load(tmp_path)


@pytest.mark.smoke
def test_a_tiny_library_is_cut_paired_loaded_and_tested(tmp_path, runs_root):
    """Real YADE: the design's four cuts, the rows' hashes match the current code on load, the
    paired differences are per seed, and the noise-aware test returns every candidate with a
    detection limit (a campaign made of the library's own baseline: nothing may be found)."""
    rows = library.build(SMOKE_DESIGN, tmp_path / "lib", log=lambda *a, **k: None)
    assert len(rows) == 2 * gls.MIN_MODEL_SEEDS and all(np.isfinite(r["Fc_N_per_mm"]) for r in rows)
    design, back = library.load(tmp_path / "lib")
    assert [r["spec_hash"] for r in back] == [r["spec_hash"] for r in rows]
    assert [r[library.RESUMED] for r in back] == [0] * len(rows)      # each cut ran in one process
    dc, dt = library.paired_differences(back, "edge_radius=40")[0.025]
    assert len(dc) == gls.MIN_MODEL_SEEDS
    model = gls.LibraryModel.from_rows(back)
    tests = [{"test_id": "A", "feed_mm": 0.025, "width_mm": 2.5, "cut_order": 1}]
    base = [r for r in back if r["arm"] == "baseline"]
    fc = np.mean([r["Fc_N_per_mm"] for r in base]) * 2.5
    ft = np.mean([r["Ft_N_per_mm"] for r in base]) * 2.5
    sd = max(abs(fc), abs(ft), 1e-3)
    res = gls.test_campaign(model, tests, {"A": {"Fc_N": fc, "Ft_N": ft, "cov_N2": [[sd ** 2, 0], [0, sd ** 2]]}},
                            null_draws=200)
    assert [c["name"] for c in res["candidates"]] == ["edge_radius"]
    assert res["effect_found"] is None
    assert res["candidates"][0]["detection_limit"] > 0
    json.dumps({k: v for k, v in res.items() if k != "fixed"})      # the report is JSON
    _loop_cli_on(tmp_path, back)
    _confirmation_with_a_ledger(tmp_path, back)


def _confirmation_with_a_ledger(tmp_path, rows):
    """Real YADE: a DEM confirmation at an edge the library does not hold is one new cut, kept
    in the cut ledger with the means of its summary; with its run directory gone, the same
    confirmation takes it from the ledger and cuts nothing."""
    import shutil
    from cutting import ledger, library_loop
    from cutting.cut import FC_MEAN, FT_MEAN
    from slipcast.results import read_summary
    tests = [{"test_id": "A", "feed_mm": 0.025, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
              "clearance_deg": 7.0, "cut_order": 1}]
    means = {"A": {"Fc_N": 1.0, "Ft_N": 1.0, "cov_N2": [[0.1, 0.0], [0.0, 0.1]]}}
    found, var, book = {"name": "edge_radius", "value": 20.0}, np.array([0.1, 0.1]), tmp_path / "ledger.csv"

    def confirm():
        return library_loop.confirm(tests, means, found, 0.0, 0.0, SMOKE_DESIGN, 1, [0], lambda m: None,
                                    rows=rows, var=var, ledger=book)
    before, after, n, runs = confirm()
    assert n == 1 and len(runs["after"]) == 1 and runs["before"] == []          # the baseline is a library row
    cut = read_summary(runs["after"][0])
    (kept,) = ledger.load(book).values()
    assert (kept["Fc_N_per_mm"], kept["Ft_N_per_mm"]) == (cut[FC_MEAN], cut[FT_MEAN]) and kept["arm"] == "after"
    shutil.rmtree(runs["after"][0])
    again = confirm()
    assert again[2] == 0 and again[3] == {"before": [], "after": []}                # nothing cut again
    assert again[1] == after and again[0] == before


def _loop_cli_on(tmp_path, rows):
    """`cutting loop --library`: a campaign folder of averages at the library's feed (the
    library's own baseline means: plumbing, not physics) gives the report's every key."""
    from cutting.__main__ import main
    camp = tmp_path / "camp"
    camp.mkdir()
    (camp / "campaign.json").write_text(json.dumps({"material": "test", "units": {"force": "N", "time": "s"},
                                                    "sample_rate_Hz": 2e6, "notes": "smoke"}))
    (camp / "tests.csv").write_text("test_id,feed_mm,speed_m_min,width_mm,rake_deg,clearance_deg,cut_order\n"
                                    "A,0.025,120,2.5,5,7,1\nB,0.025,120,2.5,5,7,2\n")
    base = [r for r in rows if r["arm"] == "baseline"]
    fc = np.mean([r["Fc_N_per_mm"] for r in base]) * 2.5
    ft = np.mean([r["Ft_N_per_mm"] for r in base]) * 2.5
    sd = max(abs(fc), abs(ft), 1e-3)
    (camp / "averages.csv").write_text(f"test_id,Fc_N,Ft_N,Fc_std_N,Ft_std_N\nA,{fc},{ft},{sd},{sd}\n"
                                       f"B,{fc},{ft},{sd},{sd}\n")
    out = tmp_path / "loop"
    code = main(["loop", "--preset", "tiny", "--duration-ms", "0.06", "--scatter-seeds", "0", "--experiments",
                 str(camp), "--library", str(tmp_path / "lib"), "--out", str(out)])
    assert code == 0
    rep = json.loads((out / "loop_report.json").read_text())
    for key in ("baseline", "after", "effects_found", "verdict", "detection_limit", "chi2_per_dof",
                "false_alarm_rate", "dem_cuts"):
        assert key in rep, key
    assert set(rep["detection_limit"]) == {"edge_radius"} and rep["dem_cuts"] == 0
    assert (out / "loop_report.md").is_file() and (out / "evidence.png").is_file()
    assert [r["test_id"] for r in rep["per_test"]] == ["A", "B"] and (out / "residual_vs_feed.png").is_file()
    assert rep["per_test"][0]["Fc_se_N_measured"] == pytest.approx(sd / np.sqrt(1), rel=0.5)


def test_confirmation_takes_the_cuts_the_library_holds_and_cuts_each_other_once(monkeypatch):
    """The confirmation's cuts at s = 1 with no effect, or at a library level, are library
    rows (same spec hash): not cut again; two tests at the same conditions share one cut."""
    from cutting import library_loop
    from slipcast import launcher
    rows = _fake_rows(SMOKE_DESIGN)
    for k, r in enumerate(rows):
        r["Fc_N_per_mm"], r["Ft_N_per_mm"] = 1.0 + k, 0.5 + k
    tests = [{"test_id": i, "feed_mm": 0.025, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
              "clearance_deg": 7.0, "cut_order": n} for n, i in enumerate(("A", "B"), 1)]
    means = {t["test_id"]: {"Fc_N": 5.0, "Ft_N": 3.0, "cov_N2": [[0.1, 0.0], [0.0, 0.1]]} for t in tests}
    asked = []

    @contextlib.contextmanager
    def completed(specs, **kw):
        asked.append([sp.hash for sp in specs])
        if specs:
            pytest.fail("a cut the library holds was asked for")
        yield iter(())
    monkeypatch.setattr(launcher, "completed", completed)
    found = {"name": "edge_radius", "value": 40.0}
    var = np.array([0.5, 0.2, 0.5, 0.2])
    before, after, n, runs = library_loop.confirm(tests, means, found, 0.0, 0.0, SMOKE_DESIGN, 2, [0, 1], lambda m: None,
                                                  rows=rows, var=var)
    assert n == 0 and asked == [[], []] and runs == {"before": [], "after": []}
    held = {(r["arm"], r["seed"]): r for r in rows}
    want = np.mean([held[("baseline", s)]["Fc_N_per_mm"] for s in SMOKE_DESIGN.seeds[:2]]) * 2.5
    assert before["Fc_mape"] == pytest.approx(abs(want - 5.0) / 5.0 * 100)
    want_t = np.mean([held[("baseline", s)]["Ft_N_per_mm"] for s in SMOKE_DESIGN.seeds[:2]]) * 2.5
    assert before["train"]["weighted_sse"] == pytest.approx(2 * ((want - 5.0) ** 2 / 0.5 + (want_t - 3.0) ** 2 / 0.2))

    asked.clear()

    @contextlib.contextmanager
    def stop_at_a_cut(specs, **kw):
        asked.append(specs)
        if specs:
            raise KeyboardInterrupt          # stands for the cut: nothing is run here
        yield iter(())
    monkeypatch.setattr(launcher, "completed", stop_at_a_cut)
    with pytest.raises(KeyboardInterrupt):
        library_loop.confirm(tests, means, {"name": "edge_radius", "value": 25.0}, 0.0, 0.0, SMOKE_DESIGN, 2,
                             [0, 1], lambda m: None, rows=rows, var=var)
    assert len(asked[-1]) == 2             # 'after' at 25 um: two seeds, tests A and B sharing each cut


def _finished_cut(where, fc, ft):
    """A run directory as a finished cut leaves it (summary and provenance), made up here."""
    from cutting.cut import FC_MEAN, FT_MEAN
    from slipcast.results import PROVENANCE_FILE, SUMMARY_FILE
    where.mkdir(parents=True)
    (where / SUMMARY_FILE).write_text(json.dumps({FC_MEAN: fc, FT_MEAN: ft}))
    (where / PROVENANCE_FILE).write_text(json.dumps({"git_commit": "c0ffee", "resumed_from_step": 0}))
    return where


def test_a_confirmation_keeps_each_finished_cut_in_its_ledger_and_takes_it_from_there(tmp_path, monkeypatch):
    """With a cut ledger, each new confirmation cut's means go into it the moment that cut
    finishes (a stop at the second cut leaves the first there), and a confirmation run again
    takes a cut the ledger holds from it, with no run directory left, cutting only the rest."""
    from cutting import ledger, library_loop
    from slipcast import launcher
    rows = _fake_rows(SMOKE_DESIGN)
    tests = [{"test_id": i, "feed_mm": 0.025, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
              "clearance_deg": 7.0, "cut_order": n} for n, i in enumerate(("A", "B"), 1)]
    means = {t["test_id"]: {"Fc_N": 5.0, "Ft_N": 3.0, "cov_N2": [[0.1, 0.0], [0.0, 0.1]]} for t in tests}
    found, var = {"name": "edge_radius", "value": 25.0}, np.array([0.5, 0.2, 0.5, 0.2])   # 25 um: no library level
    book = tmp_path / "confirmations" / "c0.csv"
    forces = iter([(7.0, 1.0), (9.0, 3.0)])
    asked = []

    @contextlib.contextmanager
    def completed(specs, stop_after=None, **kw):
        asked.append([sp.hash for sp in specs])

        def finished():
            for j, sp in enumerate(specs):
                if stop_after is not None and j == stop_after:
                    raise KeyboardInterrupt          # the session ends while this cut runs
                yield j, _finished_cut(tmp_path / "runs" / sp.hash, *next(forces))
        yield finished()
    monkeypatch.setattr(launcher, "completed", lambda specs, **kw: completed(specs, stop_after=1, **kw))
    with pytest.raises(KeyboardInterrupt):
        library_loop.confirm(tests, means, found, 0.0, 0.0, SMOKE_DESIGN, 2, [0, 1], lambda m: None,
                             rows=rows, var=var, ledger=book)
    assert asked == [[], asked[1]] and len(asked[1]) == 2           # before: library rows; after: two seeds
    held = ledger.load(book)
    assert list(held) == [asked[1][0]]                              # the first cut, kept as it finished
    first = held[asked[1][0]]
    assert (first["Fc_N_per_mm"], first["Ft_N_per_mm"], first["arm"], first["tests"]) == (7.0, 1.0, "after", "A B")
    assert first["seed"] == str(SMOKE_DESIGN.seeds[0]) and first["git_commit"] == "c0ffee"

    import shutil
    shutil.rmtree(tmp_path / "runs")                                # the run cache is gone
    asked.clear()
    monkeypatch.setattr(launcher, "completed", completed)
    before, after, n, runs = library_loop.confirm(tests, means, found, 0.0, 0.0, SMOKE_DESIGN, 2, [0, 1],
                                                  lambda m: None, rows=rows, var=var, ledger=book)
    assert asked[0] == [] and len(asked[1]) == 1 and asked[1][0] not in held     # only the missing cut
    assert n == 1 and len(runs["after"]) == 1
    assert after["Fc_mape"] == pytest.approx(abs((7.0 + 9.0) / 2 * 2.5 - 5.0) / 5.0 * 100)   # both seeds' means
    assert after["Ft_mape"] == pytest.approx(abs((1.0 + 3.0) / 2 * 2.5 - 3.0) / 3.0 * 100)
    assert len(ledger.load(book)) == 2


def test_the_library_report_gives_effects_record_lengths_and_detection_limits(tmp_path):
    """From rows alone (made up here, hashes those the current code builds): the paired table,
    the K for a 10 % error, and a detection limit per candidate that shrinks as K grows."""
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 60.0)), seeds=(1001, 1002, 1003, 1004))
    rng = np.random.default_rng(5)
    rows = _fake_rows(design)
    for r in rows:
        bump = 2.0 if r["effect"] == "edge_radius" else 0.0
        r["Fc_N_per_mm"] = 10 * r["feed_mm"] * 30 * (1 + 0.2 * rng.standard_normal()) + bump
        r["Ft_N_per_mm"] = 3.0 * (1 + 0.2 * rng.standard_normal()) + 2 * bump
    library.write(design, rows, tmp_path)
    text = library_report.markdown(tmp_path, packings=(1, 16))
    assert "| edge_radius=60 | 0.03 | 4 |" in text and "K (Fc)" in text
    model = gls.LibraryModel.from_rows(library.load(tmp_path)[1])
    lim = library_report.detection_limits(model, library_report.design_tests(model), (1, 16), null_draws=300)
    assert 0 < lim[16]["edge_radius"] < lim[1]["edge_radius"]


def test_a_design_limit_counts_the_scatter_the_effect_itself_brings(tmp_path):
    """A campaign made WITH an edge whose push varies from packing to packing scatters more
    than a sharp one: its detection limit (records at the effect's own scatter) must be larger
    than the one a baseline-scatter campaign would give.  Rows made up here: the same mean
    effect, once with a packing-to-packing spread of the push and once without."""
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 60.0)), seeds=tuple(range(1001, 1009)))

    def model_of(spread):
        rng = np.random.default_rng(11)
        rows = _fake_rows(design)
        push = {s: 1.0 + spread * rng.standard_normal() for s in design.seeds}
        for r in rows:
            bump = 2.0 * push[r["seed"]] if r["effect"] == "edge_radius" else 0.0
            r["Fc_N_per_mm"] = 3.0 + 0.3 * rng.standard_normal() + 0.5 * bump
            r["Ft_N_per_mm"] = 1.0 + 0.2 * rng.standard_normal() + bump
        return gls.LibraryModel.from_rows(rows)
    steady, ploughing = model_of(0.0), model_of(1.5)
    tests = library_report.design_tests(steady)
    lim_steady = gls.design_detection_limit(steady, tests, "edge_radius", 4, null_draws=300)[0]
    lim_plough = gls.design_detection_limit(ploughing, tests, "edge_radius", 4, null_draws=300)[0]
    assert 0 < lim_steady < lim_plough


def test_the_loop_cli_runs_on_a_library_without_any_cut(tmp_path, monkeypatch):
    """`cutting loop --library` on made-up rows (hashes the current code builds): the whole
    report, and no simulation started (the launcher is replaced by a failing stub)."""
    from slipcast import launcher

    def no_simulation(*a, **k):
        pytest.fail("the library loop started a simulation")
    monkeypatch.setattr(launcher, "run", no_simulation)
    rng = np.random.default_rng(9)
    rows = _fake_rows(SMOKE_DESIGN)
    for r in rows:
        r["Fc_N_per_mm"] = 2.0 * (1 + 0.2 * rng.standard_normal()) + (1.0 if r["effect"] == "edge_radius" else 0)
        r["Ft_N_per_mm"] = 1.0 * (1 + 0.2 * rng.standard_normal()) + (2.0 if r["effect"] == "edge_radius" else 0)
    library.write(SMOKE_DESIGN, rows, tmp_path / "lib")
    _loop_cli_on(tmp_path, rows)
    # the demo's section of the same report: every figure it names copied, the threshold's source said
    from cutting import demo
    rep = json.loads((tmp_path / "loop" / "loop_report.json").read_text())
    lines = demo._loop_lines(rep, tmp_path / "figures", tmp_path)
    assert (tmp_path / "figures" / "residual_vs_feed.png").is_file() and (tmp_path / "figures" / "evidence.png").is_file()
    assert any("too few to split" in line for line in lines)          # 3 seeds: the Gaussian null, said so


def test_a_library_cut_with_other_parameters_keeps_them(tmp_path):
    """--params goes into the design (relative to the repository when inside it): every cell is
    cut with that bond, load() checks the rows against it, and the default set's hashes differ."""
    import argparse
    from cutting.library import design_from_options, params_field
    from slipcast.bond import load_params
    shipped = library.REPO / "calibration" / "params" / "flatjoint.json"
    other = tmp_path / "stronger.json"
    b = load_params(shipped).with_strength_scale(1.5)
    other.write_text(json.dumps({f: getattr(b, f) for f in b.to_dict()}))
    assert params_field(str(shipped)) == "calibration/params/flatjoint.json"
    opts = dict(preset="tiny", seeds=3, arms="baseline", feeds_mm="0.03", speed_m_min=None, duration_ms=None,
                timestep_safety=None, mass_scaling=1.0, seed=1)
    design = design_from_options(argparse.Namespace(params=str(other), **opts))
    assert design.params == str(other.resolve())
    cell = library.cells(design)[0]
    assert cell[3].bond == b
    default = library.cells(library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"),),
                                                  seeds=design.seeds))[0]
    assert cell[3].hash != default[3].hash
    rows = _fake_rows(design)
    library.write(design, rows, tmp_path / "lib")
    assert library.load(tmp_path / "lib")[0].params == design.params       # checked against its own bond
    for bad, match in ((dict(mass_scaling=4.0), "--mass-scaling"), (dict(seed=5), "--seed")):
        with pytest.raises(SpecError, match=match):
            design_from_options(argparse.Namespace(params=None, **{**opts, **bad}))
    with pytest.raises(SpecError, match="--params"):
        design_from_options(argparse.Namespace(params=str(tmp_path / "none.json"), **opts))


def test_a_library_can_start_at_a_later_model_seed_and_never_below_the_model_range():
    """--first-model-seed S: the design's seeds are S ... S+N-1, the cells' packings those seeds;
    a first seed below 1001 (the campaigns' range) is one line naming the option."""
    import argparse
    from cutting.library import MODEL_SEED_BASE, design_from_options
    opts = dict(preset="tiny", seeds=3, arms="baseline", feeds_mm="0.06", speed_m_min=None, duration_ms=None,
                timestep_safety=None, mass_scaling=1.0, seed=1, params=None)
    assert design_from_options(argparse.Namespace(**opts)).seeds == (MODEL_SEED_BASE, MODEL_SEED_BASE + 1,
                                                                     MODEL_SEED_BASE + 2)
    d = design_from_options(argparse.Namespace(first_model_seed=1025, **opts))
    assert d.seeds == (1025, 1026, 1027)
    assert [c[3].packing.seed for c in library.cells(d)] == [1025, 1026, 1027]
    with pytest.raises(SpecError, match="--first-model-seed"):
        design_from_options(argparse.Namespace(first_model_seed=MODEL_SEED_BASE - 1, **opts))


def _extension_case(tmp_path):
    """A 3-seed baseline library in *tmp_path* and the design that adds an edge arm to it; the
    new arm's rows (keyed by seed) as a fake row_of makes them."""
    old = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"),), seeds=(1001, 1002, 1003))
    library.write(old, _fake_rows(old), tmp_path)
    new = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"), library.Arm("edge_radius", 20.0)),
                                seeds=old.seeds)
    by_hash = {r["spec_hash"]: r for r in _fake_rows(new)}
    return new, by_hash


def test_an_interrupted_extension_keeps_every_earlier_row(tmp_path, monkeypatch):
    """A new arm added to a library: the build is stopped (Ctrl-C in a cut) after its first new
    cut is stored; library.csv must still hold every row it had, the later seeds' included."""
    import threading
    from slipcast import launcher
    new, by_hash = _extension_case(tmp_path)
    stored, started = threading.Event(), []

    def fake_run(sp, **kw):
        if sp.hash not in by_hash:                   # a packing the cuts require
            return tmp_path
        seed = by_hash[sp.hash]["seed"]
        started.append(seed)
        if seed == 1001:
            return tmp_path
        stored.wait(10)                              # the others are stopped once the first is stored
        raise KeyboardInterrupt
    monkeypatch.setattr(launcher, "run", fake_run)
    monkeypatch.setattr(library, "row_of", lambda a, f, s, sp, d: stored.set() or dict(by_hash[sp.hash]))
    with pytest.raises(KeyboardInterrupt):
        library.build(new, tmp_path, log=lambda *a, **k: None, workers=2)
    rows = library.load(tmp_path, check=False)[1]
    assert sorted(started[:2]) == [1001, 1002]       # the new cells in seed order, two side by side
    assert len(rows) == 4 and {r["seed"] for r in rows if r["arm"] == "baseline"} == {1001, 1002, 1003}
    assert [r["seed"] for r in rows if r["arm"] != "baseline"] == [1001]


def test_a_build_stores_each_cut_as_it_finishes_and_a_free_core_goes_on(tmp_path, monkeypatch):
    """Two cuts side by side, the first slow: the second is stored, and the third cut, started
    on the core it freed, is stored too, before the first finishes; the library ends in cell
    order (no batch waits for its slowest cut)."""
    import threading
    from slipcast import launcher
    new, by_hash = _extension_case(tmp_path)
    others_stored, order, seen_in_csv = threading.Event(), [], []

    def fake_run(sp, **kw):
        if sp.hash not in by_hash:
            return tmp_path
        if by_hash[sp.hash]["seed"] == 1001:
            assert others_stored.wait(10), "the first cut waited for nothing: the others were not stored"
        return tmp_path

    def fake_row(a, f, s, sp, d):
        order.append(s)
        if s == 1001:
            seen_in_csv.extend(r["seed"] for r in library.load(tmp_path, check=False)[1] if r["arm"] != "baseline")
        return dict(by_hash[sp.hash])

    real_write = library.write

    def write(design, rows, out):
        real_write(design, rows, out)
        if sum(r["arm"] != "baseline" for r in rows) == 2 and 1001 not in order:
            others_stored.set()
    monkeypatch.setattr(launcher, "run", fake_run)
    monkeypatch.setattr(library, "row_of", fake_row)
    monkeypatch.setattr(library, "write", write)
    rows = library.build(new, tmp_path, log=lambda *a, **k: None, workers=2)
    assert order == [1002, 1003, 1001]
    assert sorted(seen_in_csv) == [1002, 1003]       # on disk before the slow cut ended
    assert [r["spec_hash"] for r in rows] == [sp.hash for *_, sp in library.cells(new)]
    assert [r["spec_hash"] for r in library.load(tmp_path, check=False)[1]] == [r["spec_hash"] for r in rows]


def _four_seed_model(rng_seed, sd, edge):
    """A made-up 4-seed library model at h 0.03 / 0.06 mm: Fc 2, Ft 1 N/mm with seed scatter *sd*,
    an edge_radius=40 arm adding *edge* (Fc, Ft)."""
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"), library.Arm("edge_radius", 40.0)),
                                   seeds=tuple(library.MODEL_SEED_BASE + k for k in range(4)), duration_ms=0.06)
    rng = np.random.default_rng(rng_seed)
    rows = _fake_rows(design)
    for r in rows:
        on = r["effect"] == "edge_radius"
        r["Fc_N_per_mm"] = 2.0 + sd[0] * rng.standard_normal() + (edge[0] if on else 0.0)
        r["Ft_N_per_mm"] = 1.0 + sd[1] * rng.standard_normal() + (edge[1] if on else 0.0)
    return gls.LibraryModel.from_rows(rows)


def test_the_seed_split_null_of_a_four_seed_library_has_splits_of_two(tmp_path):
    """4 model seeds split 2 + 2: the pseudo-measured half's (Fc, Ft) covariance from 2 seeds
    is rank 1, so its correlation is dropped (it was refused as 'not positive definite')."""
    from cutting import library_report
    model = _four_seed_model(4, sd=(0.4, 0.3), edge=(1.0, 2.0))
    cal = gls.calibrate(model, library_report.design_tests(model))
    assert len(cal.max_evidence) == 6 and all(np.isfinite(cal.chi2_per_dof))


def test_the_design_limit_is_the_loops_own_with_the_seed_split_threshold(tmp_path):
    """A library of 4 seeds: the design table's limit uses the threshold the loop sets on a
    campaign (seed-split quantile, inflation), never a laxer one than the Gaussian null alone."""
    from cutting import library_check, library_report
    model = _four_seed_model(11, sd=(0.5, 0.4), edge=(1.5, 3.0))
    tests = library_report.design_tests(model)
    cal = gls.calibrate(model, tests)
    plain, thr_plain = gls.design_detection_limit(model, tests, "edge_radius", 4, null_draws=300)
    loops, thr_loop = gls.design_detection_limit(model, tests, "edge_radius", 4, null_draws=300, calibration=cal)
    assert thr_loop >= thr_plain and loops >= plain
    assert library_report.detection_limits(model, tests, (4,), null_draws=300)[4]["edge_radius"] == loops
    _, _, limits = library_check.auto_cases(model, [dict(t, speed_m_min=120.0, rake_deg=5.0, clearance_deg=7.0)
                                                    for t in tests], 4, log=lambda *a: None)
    assert limits["edge_radius"] == gls.design_detection_limit(model, tests, "edge_radius", 4, calibration=cal)[0]


def test_an_effect_its_dem_cuts_do_not_confirm_is_not_kept(tmp_path, monkeypatch):
    """A found effect is kept only if its DEM confirmation lowers the noise-weighted squared
    error of the training forces (library_loop.GATE_RULE); otherwise the call is NOT_CONFIRMED,
    nothing is found, and the errors after are those before.  The MAPEs do not decide it: a
    lower MAPE sum with a higher weighted error is refused, the reverse kept.  The weights the
    loop hands the confirmation are the record's variance plus one model seed's over the
    confirmation's seeds."""
    from cutting import library_loop
    rng = np.random.default_rng(4)
    rows = _fake_rows(SMOKE_DESIGN)
    for r in rows:
        edge = r["effect"] == "edge_radius"
        r["Fc_N_per_mm"] = 2.0 * (1 + 0.05 * rng.standard_normal()) + (1.0 if edge else 0.0)
        r["Ft_N_per_mm"] = 1.0 * (1 + 0.05 * rng.standard_normal()) + (2.0 if edge else 0.0)
    library.write(SMOKE_DESIGN, rows, tmp_path / "lib")
    tests = [{"test_id": i, "feed_mm": 0.025, "speed_m_min": 120.0, "width_mm": 2.5, "rake_deg": 5.0,
              "clearance_deg": 7.0, "cut_order": n} for n, i in enumerate(("A", "B", "C"), 1)]
    means = {t["test_id"]: {"Fc_N": 3.0 * 2.5, "Ft_N": 3.0 * 2.5, "cov_N2": [[0.01, 0.0], [0.0, 0.01]]}
             for t in tests}                                       # an edge's forces, measured closely
    before = {"Fc_mape": 40.0, "Ft_mape": 60.0, "weighted_sse": 10.0}
    seen = {}

    def dem(after):
        def confirm(*a, var=None, **k):
            seen["var"] = var
            return ({**before, "held_out": None, "train": before}, {**after, "held_out": None, "train": after}, 4, {})
        return confirm
    monkeypatch.setattr(library_loop, "confirm", dem({"Fc_mape": 20.0, "Ft_mape": 10.0, "weighted_sse": 12.0}))
    rep = library_loop.run(tests, means, tmp_path / "lib", confirm_seeds=2, log=lambda m: None)
    assert rep["effects_found"] == [] and rep["verdict"].startswith("no missing effect kept")
    assert {c["name"]: c["call"] for c in rep["candidates"]}["edge_radius"] == library_loop.NOT_CONFIRMED
    assert rep["after"]["Fc_mape"] == before["Fc_mape"] and rep["not_confirmed"]["errors_after"]["Fc_mape"] == 20.0
    assert all(r["Fc_N_after"] == r["Fc_N_before"] for r in rep["per_test"])
    assert {k: v for k, v in rep["gate"].items() if k != "variance_N2"} == {
        "rule": library_loop.GATE_RULE, "weighted_sse_before": 10.0, "weighted_sse_after": 12.0, "kept": False}
    base = [r for r in rows if r["effect"] == "baseline" and r["feed_mm"] == 0.025]
    for j, f in enumerate(("Fc", "Ft")):
        seed_var = np.var([r[f"{f}_N_per_mm"] * 2.5 for r in base], ddof=1)
        assert seen["var"][j] == pytest.approx(0.01 + seed_var / 2, rel=1e-6)     # two seeds confirm
    assert rep["gate"]["variance_N2"] == pytest.approx(list(seen["var"]))
    for after in ({"Fc_mape": 80.0, "Ft_mape": 30.0, "weighted_sse": 9.0},     # MAPE sum up, weighted down
                  {"Fc_mape": 20.0, "Ft_mape": 10.0, "weighted_sse": 1.0}):
        monkeypatch.setattr(library_loop, "confirm", dem(after))
        rep = library_loop.run(tests, means, tmp_path / "lib", confirm_seeds=1, log=lambda m: None)
        assert [f["name"] for f in rep["effects_found"]] == ["edge_radius"] and rep["not_confirmed"] is None
        assert rep["gate"]["kept"] and rep["gate"]["weighted_sse_after"] == after["weighted_sse"]
    library_loop.write_report(rep, tmp_path / "out", tests)
    md = (tmp_path / "out" / "loop_report.md").read_text()
    assert f"DEM confirmation gate ({library_loop.GATE_RULE}): 10 before, 1 with the effect: kept." in md


def test_the_gate_weighs_each_force_by_its_variance():
    """weighted_sse: a miss of 2 N on a force of variance 4 counts as a miss of 1 N on one of
    variance 1; gate_variance adds the record's variance and a model seed's over n seeds."""
    from cutting import library_loop
    y = np.array([10.0, 5.0, 8.0, 4.0])
    var = library_loop.gate_variance([3.0, 0.5, 1.0, 1.0], [2.0, 1.0, 0.0, 0.0], 2)
    assert list(var) == [4.0, 1.0, 1.0, 1.0]
    noisy_miss = library_loop.weighted_sse(y + [2.0, 0, 0, 0], y, var, range(2))
    quiet_miss = library_loop.weighted_sse(y + [0, 1.0, 0, 0], y, var, range(2))
    assert noisy_miss == pytest.approx(1.0) and quiet_miss == pytest.approx(1.0)
    assert library_loop.weighted_sse(y + [0, 0, 3.0, 0], y, var, [0]) == 0.0        # test 1 is not training
    assert library_loop.confirms({"weighted_sse": 1.0}, {"weighted_sse": 1.5})
    assert not library_loop.confirms({"weighted_sse": 1.6}, {"weighted_sse": 1.5})
    assert library_loop.confirms({"weighted_sse": 1.5}, {"weighted_sse": 1.5})             # a tie keeps it
    assert library_loop.confirms({"weighted_sse": 1.5 * (1 + 1e-13)}, {"weighted_sse": 1.5})
    assert not library_loop.confirms({"weighted_sse": 1.5 * (1 + 1e-9)}, {"weighted_sse": 1.5})


def test_a_cut_between_library_feeds_scatters_as_its_neighbours_do():
    """gls.per_cut_variance: at a feed halfway between two library feeds one cut's variance is
    the mean of the two feeds' variances, not the quarter-weighted sum of an average of two
    independent cuts; on a library feed it is that feed's seed variance (x width^2)."""
    model = _four_seed_model(5, sd=(0.4, 0.3), edge=(1.0, 2.0))
    var_f = np.var(model.base, axis=0, ddof=1)                          # [f, k]
    on = {"test_id": "A", "feed_mm": 0.03, "width_mm": 2.0}
    mid = {"test_id": "B", "feed_mm": 0.045, "width_mm": 2.0}
    v = gls.per_cut_variance(model, [on, mid])
    assert v[:2] == pytest.approx(4.0 * var_f[0])
    assert v[2:] == pytest.approx(4.0 * 0.5 * (var_f[0] + var_f[1]))
    assert v[2] > 4.0 * 0.25 * (var_f[0, 0] + var_f[1, 0])             # the averaged-cuts variance


def test_a_record_between_library_feeds_scatters_as_its_neighbours_cuts_do():
    """gls.record_covariance (the design's measured covariance): the same rule as
    per_cut_variance, for the baseline and an effect, each test's 2 x 2 block over K."""
    model = _four_seed_model(5, sd=(0.4, 0.3), edge=(1.0, 2.0))
    on = {"test_id": "A", "feed_mm": 0.03, "width_mm": 2.0}
    mid = {"test_id": "B", "feed_mm": 0.045, "width_mm": 2.0}
    for effect, V in ((None, model.base), ("edge_radius", model.arms["edge_radius"][-1])):
        value = model.levels["edge_radius"][-1] if effect else 0.0
        C = gls.record_covariance(model, [on, mid], 3, effect, value)
        cov_f = [np.cov(V[:, f, :], rowvar=False, ddof=1) for f in range(2)]
        assert C[:2, :2] == pytest.approx(4.0 * cov_f[0] / 3)
        assert C[2:, 2:] == pytest.approx(4.0 * 0.5 * (cov_f[0] + cov_f[1]) / 3)
        assert np.all(C[:2, 2:] == 0.0)                                    # tests never share a cut
        assert np.diag(C)[:2] == pytest.approx(gls.per_cut_variance(model, [on], V) / 3)


def test_the_library_report_states_the_design_power_at_named_values(tmp_path):
    """--power-at: per K, the candidate's limit, its highest power and where, and its power at
    the named values; the power grows with K at a fixed value (made-up rows: a 60 um edge adds
    Fc 1, Ft 2 N/mm over a scatter of 0.3)."""
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 60.0)), seeds=tuple(range(1001, 1007)))
    rng = np.random.default_rng(8)
    rows = _fake_rows(design)
    for r in rows:
        bump = 1.0 if r["effect"] == "edge_radius" else 0.0
        r["Fc_N_per_mm"] = 2.0 + 0.3 * rng.standard_normal() + bump
        r["Ft_N_per_mm"] = 1.0 + 0.3 * rng.standard_normal() + 2 * bump
    library.write(design, rows, tmp_path)
    text = library_report.markdown(tmp_path, packings=(1, 8), power_at={"edge_radius": [30.0, 60.0]},
                                   projection=False)
    table = [ln for ln in text.splitlines() if ln.startswith("| 1 |") or ln.startswith("| 8 |")][-2:]
    powers = [[float(x) for x in ln.split("|")[-2].split("/")] for ln in table]
    assert "power at 30 / 60" in text and "Projection" not in text
    assert powers[1][0] >= powers[0][0] and powers[1][1] >= powers[0][1]       # more packings: more power
    assert all(0.0 <= p <= 1.0 for row in powers for p in row)
    with pytest.raises(SpecError, match="--power-at: 'wear_land'"):
        library_report.markdown(tmp_path, packings=(1,), power_at={"wear_land": [5.0]}, projection=False)
    with pytest.raises(SpecError, match="--power-at: 'edge_radius=x'"):
        library_report.parse_power_at(["edge_radius=x"])


def test_the_confirmation_gate_keep_rate_grows_with_the_effect_over_its_scatter():
    """library_report.keep_rate resamples the library's own cuts: an edge that adds a lot over
    a small scatter is kept by the loop's gate in nearly every draw and a clean record almost
    never lets it through; an edge whose step is a tenth of that over a scatter five times larger
    (its Ft step a third of one cut's scatter; forces stay positive) is kept less often, and its
    cuts halve the error less often too.
    The seeds must hold the model's and one record's packings (one line naming the option)."""
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 40.0)), seeds=tuple(range(1001, 1009)))

    def model_of(sd, step, rng_seed):
        rng = np.random.default_rng(rng_seed)
        rows = _fake_rows(design)
        for r in rows:
            on = r["effect"] == "edge_radius"
            r["Fc_N_per_mm"] = 2.0 * (1 + sd * rng.standard_normal()) + (0.3 * step if on else 0.0)
            r["Ft_N_per_mm"] = 1.0 * (1 + sd * rng.standard_normal()) + (0.45 * step if on else 0.0)
        return gls.LibraryModel.from_rows(rows)
    steady = model_of(0.03, 1.0, 1)
    tests = library_report.design_tests(steady)
    rate, se, note = library_report.keep_rate(steady, tests, "edge_radius", 40.0, 3, 2, draws=400)
    clean, _, _ = library_report.keep_rate(steady, tests, "edge_radius", 40.0, 3, 2, clean=True, draws=400)
    assert rate > 0.9 and clean < 0.1 and se < 0.05 and note == ""
    # the gate sees the library's own realised step, which for the weak edge is mostly scatter
    # (8 seeds): so the weak edge is judged over five libraries, not one
    weak_models = [model_of(0.15, 0.1, k) for k in range(1, 6)]
    weak = np.mean([library_report.keep_rate(m, tests, "edge_radius", 40.0, 3, 2, draws=400)[0] for m in weak_models])
    assert weak < rate - 0.2
    # the error after is floored by the scatter: over 3 % the edge's cuts halve a 15 / 45 % error
    # nearly always; the weak edge's far less often
    halved, _ = library_report.halving_rate(steady, tests, "edge_radius", 40.0, 3, 2, draws=400)
    halved_weak = np.mean([library_report.halving_rate(m, tests, "edge_radius", 40.0, 3, 2, draws=400)[0]
                           for m in weak_models])
    assert halved > 0.9 and halved_weak < halved - 0.2
    assert "share packings" in library_report.keep_rate(steady, tests, "edge_radius", 40.0, 4, 2, draws=20)[2]
    # the rule is the noise-weighted one: an edge with a clean step in Fc (scatter 3 %) and a
    # small one in a skewed, scattered Ft is kept on every draw, where the MAPE sum, which the
    # noisy Ft can swing, keeps it less often on the same draws
    from cutting.library_loop import mape
    rng = np.random.default_rng(3)
    rows = _fake_rows(design)
    for r in rows:
        on = r["effect"] == "edge_radius"
        r["Fc_N_per_mm"] = 2.0 * (1 + 0.03 * rng.standard_normal()) + (0.3 if on else 0.0)
        r["Ft_N_per_mm"] = 1.0 * (1 + 0.6 * abs(rng.standard_normal())) + (0.1 if on else 0.0)
    split = gls.LibraryModel.from_rows(rows)
    weighted = library_report.keep_rate(split, tests, "edge_radius", 40.0, 3, 2, draws=400)[0]
    _, draws = library_report._confirmation_draws(split, tests, "edge_radius", 40.0, 3, 2, False, 400, 0)
    idx = range(len(tests))
    by_sum = np.mean([sum(mape(a, y, idx).values()) <= sum(mape(b, y, idx).values()) for a, b, y, _ in draws])
    assert weighted > 0.97 and weighted > by_sum + 0.1
    with pytest.raises(SpecError, match="--confirm-seeds"):
        library_report.keep_rate(steady, tests, "edge_radius", 40.0, 7, 2, draws=10)


def test_the_resampled_gate_can_take_a_records_own_variance_as_the_loops_gate_does():
    """keep_rate(record=RECORD_OWN) gives each drawn record the mean of its cuts' own
    batch-means variances over K (the rows' Fc_se / Ft_se), as the loop's gate under the own
    rule takes a real record's.  Where every cut's own variance is its arm's seed-to-seed
    variance, the two rules are the same gate on the same draws.  Where a cut that ran low
    also ran steadily (own SE proportional to its force, the arm's scatter far larger: what
    test 15 met in DEM), a low record outweighs the rest and vetoes the true effect's
    confirmation more often than the arm rule says.  A library without SEs: one line."""
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 40.0)), seeds=tuple(range(1001, 1013)))
    rng = np.random.default_rng(7)
    rows = _fake_rows(design)
    for r in rows:
        on = r["effect"] == "edge_radius"
        sd = 0.6 if on else 0.1                          # the edge's cuts scatter six times more
        r["Fc_N_per_mm"] = (2.0 + (1.5 if on else 0.0)) * float(np.exp(sd * rng.standard_normal()))
        r["Ft_N_per_mm"] = (1.0 + (2.0 if on else 0.0)) * float(np.exp(sd * rng.standard_normal()))
    model = gls.LibraryModel.from_rows(rows)
    tests = library_report.design_tests(model)
    # each cut's own SE set to its arm's per-cut SD at its feed: the two rules agree draw by draw
    same = [dict(r) for r in rows]
    for r in same:
        arm = [x for x in rows if x["arm"] == r["arm"] and x["feed_mm"] == r["feed_mm"]]
        for k in ("Fc", "Ft"):
            r[f"{k}_se_N_per_mm"] = float(np.std([x[f"{k}_N_per_mm"] for x in arm], ddof=1))
    equal = gls.LibraryModel.from_rows(same)
    for clean in (False, True):
        args = (equal, tests, "edge_radius", 40.0, 1, 3)
        arm = library_report.keep_rate(*args, clean=clean, draws=300, record=library_report.RECORD_ARM)[0]
        own = library_report.keep_rate(*args, clean=clean, draws=300, record=library_report.RECORD_OWN)[0]
        assert own == pytest.approx(arm, abs=1e-12)
    # own SE a tenth of each cut's force: steady low cuts, the arm's scatter 60 %
    steady = [dict(r) for r in rows]
    for r in steady:
        for k in ("Fc", "Ft"):
            r[f"{k}_se_N_per_mm"] = 0.1 * r[f"{k}_N_per_mm"]
    low = gls.LibraryModel.from_rows(steady)
    arm, se = library_report.keep_rate(low, tests, "edge_radius", 40.0, 1, 3, draws=600)[:2]
    own, se_own = library_report.keep_rate(low, tests, "edge_radius", 40.0, 1, 3, draws=600,
                                           record=library_report.RECORD_OWN)[:2]
    assert own < arm - 3 * math.hypot(se, se_own)
    bare = [{k: v for k, v in r.items() if not k.endswith("_se_N_per_mm")} for r in rows]
    with pytest.raises(SpecError, match="--gate-record own"):
        library_report.keep_rate(gls.LibraryModel.from_rows(bare), tests, "edge_radius", 40.0, 1, 3, draws=10,
                                 record=library_report.RECORD_OWN)


def test_the_estimate_spread_is_centred_on_the_truth_and_widens_with_the_scatter(tmp_path):
    """gls.estimate_draws fits campaigns drawn from the model's own Gaussian: for an effect
    whose made-up forces rise linearly with the edge (Fc +1, Ft +2 N/mm per 40 um: the
    library's piecewise-linear interpolation is then exact) the median estimate at a value
    between levels lies within the scan's step of the truth, and a scatter ten times larger
    leaves the median unbiased within a quarter of the truth but widens the spread; the
    report's option names the bad candidate in one line."""
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 20.0), library.Arm("edge_radius", 40.0)),
                                   seeds=tuple(range(1001, 1009)))

    def model_of(sd):
        rng = np.random.default_rng(3)
        rows = _fake_rows(design)
        for r in rows:
            x = r["level"] if r["effect"] == "edge_radius" else 0.0
            r["Fc_N_per_mm"] = 2.0 * (1 + sd * rng.standard_normal()) + x / 40.0
            r["Ft_N_per_mm"] = 1.0 * (1 + sd * rng.standard_normal()) + 2.0 * x / 40.0
        return gls.LibraryModel.from_rows(rows)
    steady, noisy = model_of(0.02), model_of(0.2)
    tests = library_report.design_tests(steady)
    lo, hi = steady.scan_range("edge_radius", tests)
    step = (hi - lo) / (gls.SCAN_POINTS - 1)
    tight = gls.estimate_draws(steady, tests, "edge_radius", 30.0, 3, draws=300)
    wide = gls.estimate_draws(noisy, tests, "edge_radius", 30.0, 3, draws=300)
    assert abs(np.median(tight) - 30.0) <= step
    assert abs(np.median(wide) - 30.0) <= 0.25 * 30.0
    assert np.subtract(*np.percentile(wide, [75, 25])) > 2 * np.subtract(*np.percentile(tight, [75, 25]))
    library.write(design, _fake_rows(design), tmp_path / "lib")
    with pytest.raises(SpecError, match="--estimate-at: 'friction'"):
        library_report.markdown(tmp_path / "lib", estimate_at={"friction": [0.1]})


def test_the_per_seed_table_shows_each_cut_and_the_median_paired_difference(tmp_path, capsys):
    """--per-seed: every cut's force by seed; for an arm, the median of its paired differences
    from the baseline and on how many seeds it is positive -- a tail seed moves the mean, not
    the median (made-up rows: the edge adds 1 N/mm to Fc on every seed but one, which it
    raises by 20)."""
    from cutting import library_report
    rows = _fake_rows(SMOKE_DESIGN)
    seeds = sorted({r["seed"] for r in rows})
    for r in rows:
        if r["arm"] != "baseline":
            r["Fc_N_per_mm"] += 20.0 if r["seed"] == seeds[-1] else 1.0
            r["Ft_N_per_mm"] -= 0.25 if r["seed"] == seeds[0] else 0.0
    lines = library_report.per_seed_table(rows)
    fc = next(ln for ln in lines if ln.startswith("| edge_radius=40 | 0.025 | Fc |"))
    ft = next(ln for ln in lines if ln.startswith("| edge_radius=40 | 0.025 | Ft |"))
    n = len(seeds)
    assert fc.endswith(f"| +1.00 | {n} / {n} |") and "21.00" in fc
    assert ft.endswith(f"| +0.00 | 0 / {n} |")
    base = next(ln for ln in lines if ln.startswith("| baseline | 0.025 | Fc |"))
    assert base.split("|")[4].strip() == "1.00" and base.endswith("| | |")
    library.write(SMOKE_DESIGN, rows, tmp_path / "lib")
    assert library_report._main([str(tmp_path / "lib"), "--packings", "1", "--no-projection", "--per-seed"]) == 0
    assert "median paired d" in capsys.readouterr().out


def test_pairing_gain_says_what_the_common_seeds_buy():
    rng = np.random.default_rng(5)
    base = rng.gamma(2.0, 1.0, 400)
    r, ratio = library.pairing_gain(base * 1.5 + 0.2, base)         # the arm moves with its packing
    assert r == pytest.approx(1.0) and ratio < 0.1
    r, ratio = library.pairing_gain(rng.gamma(2.0, 1.0, 400), base)  # each cut its own draw
    assert abs(r) < 0.15 and ratio == pytest.approx(1.0, abs=0.15)
    assert all(np.isnan(library.pairing_gain([1.0, 2.0], [1.0, 3.0])))


def test_a_seed_range_picks_the_librarys_seeds_in_it_or_is_named():
    rows = [{"seed": s} for s in (1001, 1002, 1003, 1013, 1014)]
    assert library.seeds_in_range(rows, "1002-1013") == (1002, 1003, 1013)
    with pytest.raises(SpecError, match="--model-seeds: expected FIRST-LAST"):
        library.seeds_in_range(rows, "1001-x")
    with pytest.raises(SpecError, match="1 of the library's seeds"):
        library.seeds_in_range(rows, "1014-1020")


def test_the_library_report_takes_a_baseline_extension_into_its_limits(tmp_path):
    """--baseline-extension: the detection limits take the extension's baseline scatter (a scatter
    three times the library's makes the edge harder to detect), the report says so, and the
    tables that draw paired seeds alone are refused in one line."""
    import dataclasses
    from cutting import library_report
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 60.0)), seeds=(1001, 1002, 1003, 1004, 1005, 1006))
    ext = dataclasses.replace(design, arms=(library.Arm("baseline"),), seeds=tuple(range(1101, 1113)))
    rng = np.random.default_rng(12)
    for d, cv, out in ((design, 0.1, tmp_path / "lib"), (ext, 0.3, tmp_path / "ext")):
        rows = _fake_rows(d)
        for r in rows:
            bump = 1.0 if r["effect"] == "edge_radius" else 0.0
            r["Fc_N_per_mm"] = 300 * r["feed_mm"] * (1 + cv * rng.standard_normal()) + bump
            r["Ft_N_per_mm"] = 3.0 * (1 + cv * rng.standard_normal()) + 2 * bump
        library.write(d, rows, out)
    plain = library_report.markdown(tmp_path / "lib", packings=(1,), projection=False)
    wide = library_report.markdown(tmp_path / "lib", packings=(1,), projection=False,
                                   baseline_extension=tmp_path / "ext")
    assert "12 more baseline seeds" in wide and "baseline extension" not in plain

    def limit(text):
        row = next(line for line in text.splitlines() if line.startswith("| 1 |"))
        cell = row.split("|")[2].strip()
        import re
        number = re.match(r"[0-9.]+", cell)                    # "39*": a limit below the first level
        return float(number.group()) if number else math.inf
    assert limit(wide) > limit(plain)
    with pytest.raises(SpecError, match="resampled DEM gate .--confirm-seeds."):
        library_report.markdown(tmp_path / "lib", packings=(1,), confirm_seeds=1, baseline_extension=tmp_path / "ext")


def test_the_design_limits_take_the_loops_null(tmp_path, monkeypatch):
    """The limits the loop-check tabulates (auto and given cases) and the library report's are set
    by the threshold of the null the loop is told to use (--null), not always the default's."""
    from cutting import library_check, library_report
    model = _four_seed_model(11, sd=(0.5, 0.4), edge=(1.5, 3.0))
    tests = library_report.design_tests(model)
    rows = [dict(t, speed_m_min=120.0, rake_deg=5.0, clearance_deg=7.0) for t in tests]
    seen, real = [], gls.calibrate
    monkeypatch.setattr(gls, "calibrate", lambda *a, design=gls.DEFAULT_NULL, **k: seen.append(design) or
                        real(*a, design=design, **k))
    for null in (gls.NULL_HALVES, gls.NULL_RANDOM_HALVES):
        seen.clear()
        library_check.auto_cases(model, rows, 4, log=lambda *a: None, null=null)
        library_check.given_cases(model, rows, 4, ["edge_radius=40"], null=null)
        library_report.detection_limits(model, tests, (4,), null_draws=300, null=null)
        assert seen == [null] * 3
    design = library.LibraryDesign(feeds_mm=(0.03, 0.06), arms=(library.Arm("baseline"),
                                   library.Arm("edge_radius", 40.0)), seeds=tuple(range(1001, 1005)), duration_ms=0.06)
    rng, lib_rows = np.random.default_rng(4), _fake_rows(design)
    for r in lib_rows:                                   # seed scatter: a model with a covariance
        r["Fc_N_per_mm"] = 2.0 + 0.3 * rng.standard_normal()
        r["Ft_N_per_mm"] = 1.0 + 0.3 * rng.standard_normal()
    library.write(design, lib_rows, tmp_path / "lib")
    seen.clear()
    text = library_report.markdown(tmp_path / "lib", packings=(1,), projection=False, null=gls.NULL_HALVES)
    assert seen == [gls.NULL_HALVES] and "seed splits (halves)" in text
