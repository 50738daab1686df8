"""The baseline extension (docs/preregistered.md, test 17): the baseline arm cut on more seeds than
the paired ones sets the baseline's level and scatter, the arms' signatures stay paired.

The toy here is its own: a baseline whose Fc and Ft are gamma-distributed over packings (skewed,
as a tiny cut's mean force is), one arm that adds a seed-dependent Ft bump (correlated with the
packing's own baseline draw, so the paired difference and the baseline co-vary and the cross term
matters), one feed and one test.  It is not the loop's template of any effect; the pass marks are
the Monte Carlo error of a variance (first principles: sqrt(2 / R) relative for R draws).
"""
import dataclasses
import json

import numpy as np
import pytest

from cutting import gls, library, scale
from slipcast.errors import SpecError

FEED = 0.05
WIDTH_MM = 2.0
TEST = [{"test_id": "T0", "feed_mm": FEED, "width_mm": WIDTH_MM, "cut_order": 1}]
#: gamma shape of the toy baseline over packings (shape 3: skewness 2/sqrt(3) ~ 1.2)
GAMMA_SHAPE = 3.0
ARM_LEVEL = 25.0


def _toy_rows(rng, seeds, with_arm=True):
    rows = []
    for s in seeds:
        fc, ft = rng.gamma(GAMMA_SHAPE, 1.0), rng.gamma(GAMMA_SHAPE, 0.4)
        rows.append({"arm": "baseline", "effect": "baseline", "level": 0.0, "feed_mm": FEED, "seed": s,
                     "Fc_N_per_mm": fc, "Ft_N_per_mm": ft, "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.05})
        if with_arm:
            bump = 0.3 + 0.5 * ft + 0.2 * rng.standard_normal()     # rides on the packing's own thrust
            rows.append({"arm": f"edge_radius={ARM_LEVEL:g}", "effect": "edge_radius", "level": ARM_LEVEL,
                         "feed_mm": FEED, "seed": s, "Fc_N_per_mm": fc * 1.1, "Ft_N_per_mm": ft + bump,
                         "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.05})
    return rows


PAIRED = tuple(range(7001, 7007))          # 6 paired seeds
EXTRA = tuple(range(7101, 7113))           # 12 baseline-only seeds


def _model(rng):
    return gls.LibraryModel.from_library(_toy_rows(rng, PAIRED), _toy_rows(rng, EXTRA, with_arm=False))


def test_an_arms_mean_is_its_paired_difference_plus_the_baseline_over_every_seed():
    rng = np.random.default_rng(3)
    rows, ext = _toy_rows(rng, PAIRED), _toy_rows(rng, EXTRA, with_arm=False)
    model = gls.LibraryModel.from_library(rows, ext)
    base = {r["seed"]: (r["Fc_N_per_mm"], r["Ft_N_per_mm"]) for r in rows + ext if r["arm"] == "baseline"}
    arm = {r["seed"]: (r["Fc_N_per_mm"], r["Ft_N_per_mm"]) for r in rows if r["arm"] != "baseline"}
    diff = np.mean([np.subtract(arm[s], base[s]) for s in PAIRED], axis=0)
    level = np.mean(list(base.values()), axis=0)
    mu0, _ = gls.predict(model, TEST)
    mu1, _ = gls.predict(model, TEST, "edge_radius", ARM_LEVEL)
    assert mu0 == pytest.approx(WIDTH_MM * level)
    assert mu1 == pytest.approx(WIDTH_MM * (diff + level))
    assert model.baseline_seeds == PAIRED + EXTRA
    # one cut's scatter is the baseline's over all 18 seeds
    assert gls.per_cut_variance(model, TEST) == pytest.approx(
        WIDTH_MM ** 2 * np.var(np.array(list(base.values())), axis=0, ddof=1))
    assert gls.record_covariance(model, TEST, 1)[0, 0] == pytest.approx(
        WIDTH_MM ** 2 * np.var([b[0] for b in base.values()], ddof=1))


def test_the_model_covariance_is_the_spread_of_its_mean_over_fresh_libraries():
    """Over R fresh toy libraries the spread of the predicted mean is what predict's covariance
    says it is, arm and baseline alike (the cross term included); without the extension the
    baseline mean scatters as 18 / 6 times as much."""
    R = 3000
    rng = np.random.default_rng(17)
    mus, covs, mus6 = [], [], []
    for _ in range(R):
        m = _model(rng)
        pair = [gls.predict(m, TEST, e, v) for e, v in ((None, 0.0), ("edge_radius", ARM_LEVEL))]
        mus.append(np.concatenate([p[0] for p in pair]))
        covs.append(np.concatenate([np.diag(p[1]) for p in pair]))
        mus6.append(gls.predict(dataclasses.replace(m, extension=None), TEST)[0])
    spread, said = np.var(mus, axis=0, ddof=1), np.mean(covs, axis=0)
    # four Monte Carlo SEs, relative: of a sample variance over R draws (sqrt(2 / R)) and of the
    # mean of R covariance estimates (their own spread / sqrt(R))
    tol = 4 * np.sqrt(2.0 / R + (np.std(covs, axis=0) / said) ** 2 / R)
    assert np.all(np.abs(spread / said - 1) < tol)
    ratio = np.var(mus6, axis=0, ddof=1) / spread[:2]
    assert np.all(np.abs(ratio / (len(PAIRED + EXTRA) / len(PAIRED)) - 1) < 4 * np.sqrt(2 * 2.0 / R))


def test_the_halves_null_splits_the_extension_too_and_keeps_the_halves_apart(monkeypatch):
    model = _model(np.random.default_rng(5))
    tests = [dict(TEST[0], test_id=f"T{k}") for k in range(2)]
    seen = []
    real_pm, real_build = gls._pseudo_measured, gls.Fixed.build

    def pm(m, t, seeds):
        seen.append({"measured": set(seeds)})
        return real_pm(m, t, seeds)

    def build(m, *a, **kw):
        seen[-1]["model"] = set(m.baseline_seeds)
        seen[-1]["paired"] = set(m.seeds)
        return real_build(m, *a, **kw)
    monkeypatch.setattr(gls, "_pseudo_measured", pm)
    monkeypatch.setattr(gls.Fixed, "build", classmethod(lambda cls, m, *a, **kw: build(m, *a, **kw)))
    chi, T = gls.split_null(model, tests, max_splits=8, points=9)
    assert len(chi) == 8 and np.all(np.isfinite(chi))
    everyone = set(PAIRED + EXTRA)
    for s in seen:
        assert not s["measured"] & s["model"] and s["measured"] | s["model"] == everyone
        assert len(s["model"] & set(EXTRA)) == len(EXTRA) // 2 and len(s["paired"]) == len(PAIRED) // 2
    assert len({frozenset(s["model"] & set(EXTRA)) for s in seen}) == 8        # distinct extension halves


def test_the_asinh_scale_takes_its_reference_from_every_baseline_seed_and_transforms_the_extension():
    rng = np.random.default_rng(9)
    rows, ext = _toy_rows(rng, PAIRED), _toy_rows(rng, EXTRA, with_arm=False)
    model = gls.LibraryModel.from_library(rows, ext)
    raw = np.array([[r["Fc_N_per_mm"], r["Ft_N_per_mm"]] for r in rows + ext if r["arm"] == "baseline"])
    ref = scale.reference(model)
    assert ref[0] == pytest.approx(np.median(raw, axis=0))
    z = scale.transform_model(model)
    assert z.extension.base[:, 0, :] == pytest.approx(np.arcsinh(raw[len(PAIRED):] / ref[0]))
    assert z.all_strength_slope.shape == (len(PAIRED + EXTRA), 1, 2)
    # grouped in pairs: the extension too
    g = model.grouped(2)
    assert g.extension.seeds == EXTRA[::2] and len(g.seeds) == len(PAIRED) // 2


def test_an_extension_that_does_not_fit_is_one_line():
    rng = np.random.default_rng(1)
    rows = _toy_rows(rng, PAIRED)
    model = gls.LibraryModel.from_rows(rows)
    with pytest.raises(SpecError, match=r"seed\(s\) \[7001"):
        model.extended(gls.LibraryModel.from_rows(_toy_rows(rng, PAIRED[:3] + EXTRA, with_arm=False)))
    with pytest.raises(SpecError, match="holds arms beside the baseline"):
        model.extended(gls.LibraryModel.from_rows(_toy_rows(rng, EXTRA)))
    other = [dict(r, feed_mm=0.08) for r in _toy_rows(rng, EXTRA, with_arm=False)]
    with pytest.raises(SpecError, match="feeds"):
        model.extended(gls.LibraryModel.from_rows(other))
    ext = model.extended(gls.LibraryModel.from_rows(_toy_rows(rng, EXTRA, with_arm=False)))
    with pytest.raises(SpecError, match="--null halves"):
        gls.split_null(ext, TEST * 1, design=gls.NULL_RECORDS)


def _fake_rows(design, fc=1.0):
    return [{"arm": a.name, "effect": a.effect, "level": a.level, "unit": library.ARM_UNIT.get(a.effect, ""),
             "feed_mm": f, "seed": s, "spec_hash": sp.hash, "Fc_N_per_mm": fc, "Ft_N_per_mm": 0.5,
             "Fc_se_N_per_mm": 0.1, "Ft_se_N_per_mm": 0.1, "window_um": 50.0, "cracks_tensile": 1,
             "cracks_shear": 0, "n_chips": 1} for a, f, s, sp in library.cells(design)]


MAIN = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"), library.Arm("edge_radius", 20.0)),
                             seeds=(1001, 1002, 1003), duration_ms=0.06)
EXT = library.LibraryDesign(feeds_mm=(0.03,), arms=(library.Arm("baseline"),), seeds=(1004, 1005, 1006),
                            duration_ms=0.06)


def test_a_baseline_extension_folder_is_checked_against_the_library_it_extends(tmp_path):
    library.write(EXT, _fake_rows(EXT), tmp_path / "ext")
    rows = library.load_extension(MAIN, tmp_path / "ext")
    assert {r["seed"] for r in rows} == set(EXT.seeds)
    for bad, field in ((dataclasses.replace(EXT, duration_ms=0.08), "duration_ms"),
                       (dataclasses.replace(EXT, arms=MAIN.arms), "arms"),
                       (dataclasses.replace(EXT, seeds=(1003, 1004, 1005)), "seeds")):
        library.write(bad, _fake_rows(bad), tmp_path / field)
        with pytest.raises(SpecError, match=f"library.json: design field '{field}'"):
            library.load_extension(MAIN, tmp_path / field)
    library.write(EXT, _fake_rows(EXT)[:-1], tmp_path / "part")          # one cell not cut yet
    with pytest.raises(SpecError, match=r"library.csv: 1 of its design's 3 cells are not cut .*seed 1006"):
        library.load_extension(MAIN, tmp_path / "part")
    meta = json.loads((tmp_path / "ext" / "library.json").read_text())
    assert meta["design"]["seeds"] == list(EXT.seeds)


def test_on_few_seeds_the_model_covariance_stays_positive_semi_definite(monkeypatch):
    """Its three terms come from different seed sets: on 3 paired seeds their sum can have a
    negative eigenvalue; predict returns the nearest PSD matrix then, and a PSD sum unchanged."""
    rng = np.random.default_rng(2)
    tests = [dict(TEST[0], test_id=f"T{k}", width_mm=1.0 + k) for k in range(2)]
    raw = []
    monkeypatch.setattr(gls, "_nearest_psd", lambda C: raw.append(C) or C)
    for _ in range(400):
        m = gls.LibraryModel.from_library(_toy_rows(rng, PAIRED[:3]), _toy_rows(rng, EXTRA[:3], with_arm=False))
        gls.predict(m, tests, "edge_radius", ARM_LEVEL)
        if np.linalg.eigvalsh(raw[-1]).min() < -1e-9:
            break
    else:
        pytest.fail("no toy library of 3 paired seeds gave a non-PSD sum in 400 draws")
    monkeypatch.undo()
    _, C = gls.predict(m, tests, "edge_radius", ARM_LEVEL)
    assert np.linalg.eigvalsh(C).min() > -1e-12
    good = np.array([[2.0, 0.5], [0.5, 1.0]])
    assert gls._nearest_psd(good) == pytest.approx(good)


def test_the_random_halves_null_draws_halves_that_do_not_all_share_the_first_seeds(monkeypatch):
    """NULL_RANDOM_HALVES (docs/preregistered.md, test 18): distinct model halves drawn at random;
    the lexicographic halves' first ones all hold the same first seeds."""
    rng = np.random.default_rng(4)
    seeds = tuple(range(7001, 7013))                                  # 12 paired seeds
    model = gls.LibraryModel.from_library(_toy_rows(rng, seeds), _toy_rows(rng, EXTRA, with_arm=False))
    tests = [dict(TEST[0], test_id=f"T{k}") for k in range(2)]
    halves = {}
    real_build = gls.Fixed.build
    for design in (gls.NULL_HALVES, gls.NULL_RANDOM_HALVES):
        got = halves.setdefault(design, [])
        monkeypatch.setattr(gls.Fixed, "build", classmethod(
            lambda cls, m, *a, got=got, **kw: got.append(m.seeds) or real_build(m, *a, **kw)))
        chi, T = gls.split_null(model, tests, max_splits=20, points=9, design=design)
        assert len(chi) == 20 and np.all(np.isfinite(T))
    first = set.intersection(*map(set, halves[gls.NULL_HALVES]))
    drawn = set.intersection(*map(set, halves[gls.NULL_RANDOM_HALVES]))
    assert len(first) >= 3 and not drawn                               # lexicographic: 7001-7003 in all 20
    assert len(set(halves[gls.NULL_RANDOM_HALVES])) == 20


def test_every_pseudo_measured_test_of_a_split_mixes_the_two_seed_sets_alike(monkeypatch):
    """The halves null's pseudo-measured tests each take a disjoint share of the split's seeds;
    with an extension every share holds paired and extension seeds in the same ratio (taken one
    set after the other, one test drew the paired seeds alone, and a level difference between the
    sets read as a difference between tests in every split)."""
    model = _model(np.random.default_rng(6))
    tests = [dict(TEST[0], test_id=f"T{k}") for k in range(3)]
    shares = []
    real = gls.contributions

    def spy(m, t, *a, **kw):
        if len(t) == 1 and len(m.seeds) < len(PAIRED + EXTRA) // 2:      # one test's share
            shares.append(set(m.seeds))
        return real(m, t, *a, **kw)
    monkeypatch.setattr(gls, "contributions", spy)
    gls.split_null(model, tests, max_splits=4, points=5)
    assert shares
    for s in shares:                                   # 3 paired + 6 extension seeds, 3 tests: 1 + 2 each
        assert len(s & set(PAIRED)) == 1 and len(s & set(EXTRA)) == 2
    assert gls._interleaved([1, 2], [10, 11, 12, 13]) == [10, 1, 11, 12, 2, 13]


def test_a_library_names_its_extension_and_a_run_uses_it_unless_told_otherwise(tmp_path):
    """cutting.library.EXTENSION_FILE: the folder a library names (relative to it) is the default;
    --no-baseline-extension (NO_EXTENSION) and an explicit folder override it; resolving twice
    gives the same; the reproducing option names what was used."""
    library.write(MAIN, _fake_rows(MAIN), tmp_path / "main")
    library.write(EXT, _fake_rows(EXT), tmp_path / "ext")
    main = tmp_path / "main"
    assert library.resolve_extension(main) == library.NO_EXTENSION        # names none yet
    assert library.extension_option(main, library.NO_EXTENSION) == ""
    (main / library.EXTENSION_FILE).write_text(json.dumps({"folder": "../ext"}))
    named = library.resolve_extension(main)
    assert named == str(tmp_path / "ext")
    assert library.resolve_extension(main, named) == named
    assert library.resolve_extension(main, library.NO_EXTENSION) == library.NO_EXTENSION
    assert library.resolve_extension(main, "elsewhere") == "elsewhere"
    assert library.extension_option(main, library.NO_EXTENSION) == " --no-baseline-extension"
    assert library.extension_option(main, named) == f" --baseline-extension {named}"
    _, _, model = library.load_model(main, named)
    assert model.baseline_seeds == MAIN.seeds + EXT.seeds


@pytest.mark.parametrize("text, what", [('{"folder": 3}', "field 'folder'"),
                                        ('{"dir": "../ext"}', "field 'folder'"),
                                        ('{"folder": "/abs/ext"}', "field 'folder'"),
                                        ('{"folder": "../nowhere"}', "holds no library.json"),
                                        ('{"folder": "../ext"', "not valid JSON")])
def test_a_bad_extension_file_is_one_line_naming_it(tmp_path, text, what):
    library.write(MAIN, _fake_rows(MAIN), tmp_path / "main")
    library.write(EXT, _fake_rows(EXT), tmp_path / "ext")
    (tmp_path / "main" / library.EXTENSION_FILE).write_text(text)
    with pytest.raises(SpecError, match=library.EXTENSION_FILE) as exc:
        library.resolve_extension(tmp_path / "main")
    assert what in str(exc.value) and "\n" not in str(exc.value)


def test_the_shipped_24_seed_library_names_its_72_seed_baseline():
    """docs/preregistered.md, tests 17 and 18: the extension is tiny24's default (complete, and an
    extension of it: load_extension checks both)."""
    folder = library.REPO / "cutting" / "libraries" / "tiny24"
    ext = library.named_extension(folder)
    assert ext is not None and ext.endswith("tiny_baseline72")
    design, _ = library.load(folder)
    assert len({r["seed"] for r in library.load_extension(design, ext)}) == 48


def test_the_extension_options_exclude_each_other(capsys):
    from slipcast.cli_util import OneLineParser
    ap = OneLineParser(prog="t")
    library.add_extension_options(ap)
    assert ap.parse_args([]).baseline_extension is None
    assert ap.parse_args(["--no-baseline-extension"]).baseline_extension == library.NO_EXTENSION
    with pytest.raises(SystemExit) as exc:
        ap.parse_args(["--no-baseline-extension", "--baseline-extension", "x"])
    assert exc.value.code == 2


def test_the_loops_default_null_is_the_random_halves():
    """docs/preregistered.md, test 18 passed: the random halves are the default everywhere a null is drawn."""
    import inspect
    from cutting import covariance_check, library_loop, pipeline
    assert gls.DEFAULT_NULL == gls.NULL_RANDOM_HALVES
    for fn, name in ((gls.split_null, "design"), (gls.calibrate, "design"), (library_loop.run, "null"),
                     (pipeline.plan, "null"), (covariance_check.check, "null")):
        assert inspect.signature(fn).parameters[name].default == gls.DEFAULT_NULL, fn.__qualname__
