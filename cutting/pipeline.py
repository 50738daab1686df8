"""The measured-campaign pipeline: load -> compare -> update -> loop -> report.

What ``python3 -m cutting loop``, the demo (cutting.demo) and the detection check
(cutting.loopcheck) do with a measured campaign, written once.  :func:`plan` loads the
campaign and builds (validates) every reference cut's spec before any DEM run, so a bad
input is refused with nothing written; :func:`execute` then

1. cuts the campaign's declared conditions on ``scatter_seeds`` packings (the model's own
   seed-to-seed scatter, :func:`cutting.loop.dem_scatter`; skipped below 2 seeds),
2. compares the measurements with the reference cuts (strength scale 1, no effect),
3. updates the strength and runs the residual loop (:func:`cutting.loop.run_loop`),
4. writes the loop report (:func:`cutting.loop.write_report`).
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from . import loop, measured
from .campaign import select
from .gls import DEFAULT_NULL


@dataclasses.dataclass
class Pipeline:
    """A checked campaign and the DEM simulator of its cuts (from :func:`plan`)."""
    experiments: str
    campaign: dict
    means: dict
    simulate: object
    preset: str
    seed: int
    dem: dict
    scatter_seeds: int
    train_ids: set | None
    log: object
    #: an effect library folder: the noise-aware loop on it (cutting.library_loop) instead
    #: of re-simulating candidates; confirm_seeds: its DEM confirmation cuts
    library: str | None = None
    confirm_seeds: int = 0
    #: how each test's measured covariance is taken (cutting.uncertainty.COVARIANCE_RULES)
    covariance: str = "own"
    #: the scale the library loop's test runs on (cutting.scale.SCALES)
    test_scale: str = "linear"
    #: the scale the decided candidate is valued on (None: the test's own)
    estimate_scale: str | None = None
    #: the library's baseline extension, resolved (cutting.library.resolve_extension; "": none)
    baseline_extension: str | None = None
    #: the library loop's seed-split null (cutting.gls.NULL_DESIGNS)
    null: str = DEFAULT_NULL
    #: the cut ledger of the library loop's DEM confirmation (cutting.ledger; None: none)
    confirm_ledger: str | None = None

    @property
    def tests(self):
        return self.campaign["tests"]


def plan(experiments, preset, *, params=None, seed=1, duration_ms=None, timestep_safety=None, max_steps=None,
         scatter_seeds=loop.SCATTER_SEEDS, train=None, log=print, library=None, confirm_seeds=0,
         covariance="own", test_scale="linear", estimate_scale=None, baseline_extension=None,
         null=DEFAULT_NULL, confirm_ledger=None) -> Pipeline:
    """Load and check the campaign folder *experiments* and every reference cut (and the
    effect *library*, every row against the current code, every test within its feeds);
    run nothing.  *train*: comma-separated test ids used for updating (default all).
    *covariance*: each test's own batch-means covariance, "pooled" over its condition
    (:func:`cutting.uncertainty.pooled_covariances`), or "shrunk" with the library's per-record
    scatter (:func:`cutting.gls.shrink_to_library`; only with *library*, applied by the loop).  *test_scale*: the scale of the library
    loop's test (:mod:`cutting.scale`; only with *library*); *estimate_scale*: the scale the
    candidate it decides on is valued on (:func:`cutting.library_loop.estimate_on`; only with *library*);
    *baseline_extension*: the library's baseline on more seeds (:func:`cutting.library.load_model`;
    only with *library*; None: the one the library names, if any, :func:`cutting.library.resolve_extension`;
    ``""``: none).  *null*: the library loop's seed-split null (:data:`cutting.gls.NULL_DESIGNS`).
    *confirm_ledger*: the cut ledger the library loop's DEM confirmation takes its finished cuts
    from and writes each new one to (:mod:`cutting.ledger`; read here, so a bad one stops the plan)."""
    from .scale import LINEAR, SCALES
    from .uncertainty import COVARIANCE_RULES, LIBRARY_RULES, pooled_covariances
    from slipcast.errors import SpecError
    if covariance not in COVARIANCE_RULES:
        raise SpecError(f"--measured-covariance: '{covariance}' is not one of {', '.join(COVARIANCE_RULES)}")
    if test_scale not in SCALES:
        raise SpecError(f"--scale: '{test_scale}' is not one of {', '.join(SCALES)}")
    if test_scale != LINEAR and not library:
        raise SpecError(f"--scale {test_scale}: the test on a scale runs on an effect library; give --library")
    if estimate_scale is not None and estimate_scale not in SCALES:
        raise SpecError(f"--estimate-scale: '{estimate_scale}' is not one of {', '.join(SCALES)}")
    if estimate_scale is not None and not library:
        raise SpecError(f"--estimate-scale {estimate_scale}: the estimate on a scale runs on an effect library; "
                        "give --library")
    from .gls import NULL_DESIGNS
    if null not in NULL_DESIGNS:
        raise SpecError(f"--null: '{null}' is not one of {', '.join(NULL_DESIGNS)}")
    if null != DEFAULT_NULL and not library:
        raise SpecError(f"--null {null}: the seed-split null is the library loop's; give --library")
    if confirm_ledger is not None:
        if not library:
            raise SpecError(f"confirm ledger {confirm_ledger}: the DEM confirmation is the library loop's; give --library")
        from .ledger import load as load_ledger
        load_ledger(confirm_ledger)                    # a malformed ledger: one line, before any run
    if baseline_extension and not library:
        raise SpecError(f"--baseline-extension {baseline_extension}: it extends an effect library; give --library")
    if library:
        from .library import resolve_extension
        baseline_extension = resolve_extension(library, baseline_extension)
    if covariance in LIBRARY_RULES and not library:
        raise SpecError(f"--measured-covariance {covariance}: the rule pools with an effect library's per-cut "
                        "scatter; give --library")
    camp = measured.load(experiments)
    means = measured.measured_means(camp)
    if covariance == "pooled" and test_scale == LINEAR:    # on another scale the loop pools there
        means = pooled_covariances(camp["tests"], means)
    source = str(Path(experiments) / "tests.csv")
    train_ids = {t["test_id"] for t in select(camp["tests"], train, source, option="--train")} if train else None
    dem = dict(params=params, duration_ms=duration_ms, timestep_safety=timestep_safety, source=source,
               max_steps=max_steps)
    dem["steady_only"] = camp["meta"].get("steady_only", False)     # simulated means averaged as measured ones
    sim = loop.dem_simulator(preset, seed=seed, quiet=True, log=log, contexts=loop.contexts(camp["tests"], means),
                             **dem)
    sim.check(camp["tests"])
    if library:
        from . import gls
        from .library import bond_of, load_model
        from slipcast.bond import load_params
        from slipcast.errors import SpecError
        design, lib_rows, model = load_model(library, baseline_extension)
        if params is not None and load_params(params) != bond_of(design):
            raise SpecError(f"--params {params}: the library {library} was cut with other bond parameters "
                            f"({design.params or 'the default set'}); its model is those")
        try:
            for t in camp["tests"]:
                model.feed_weights(t)
            gls.measured_vector(camp["tests"], means)      # every test's error usable
            if covariance in LIBRARY_RULES:                # the library can scale its scatter to these records
                from .library_loop import library_windows
                gls.shrink_to_library(model, camp["tests"], means, library_windows(lib_rows))
            scales = sorted({test_scale, estimate_scale} - {LINEAR, None})
            if scales:                                     # every test at a library feed, F_ref > 0,
                from .library_loop import library_cut_mm, library_windows
                from .scale import on_scale, record_packings
                for sc in scales:
                    on_scale(sc, model, camp["tests"], means)
                record_packings(camp["tests"], means, library_windows(lib_rows),    # and whole library cuts
                                cut_mm=library_cut_mm(design))
        except SpecError as exc:                           # name the campaign the test is in
            raise SpecError(f"{source}: {exc}") from None
    return Pipeline(str(experiments), camp, means, sim, preset, seed, dem, scatter_seeds, train_ids, log,
                    library, confirm_seeds, covariance, test_scale, estimate_scale, baseline_extension, null,
                    None if confirm_ledger is None else str(confirm_ledger))


def execute(p: Pipeline, out, **loop_options) -> dict:
    """Run the pipeline, write the loop report into *out*; returns {"report": the loop's report
    (dem_cuts, wall_s, settings, history_checks added), "reference": the reference cuts,
    "comparison": (rows, metrics) of measured vs reference, "scatter": the model's scatter}.
    *loop_options* go to :func:`cutting.loop.run_loop` (max_effects, refine_passes, ...)."""
    t0 = time.time()
    if p.library:
        return _execute_on_library(p, out, t0)
    scatter, scatter_cuts = None, 0
    if p.scatter_seeds >= 2:
        p.log(f"the model's own packing scatter: the reference cuts on {p.scatter_seeds} packing seeds")
        scatter, scatter_cuts = loop.dem_scatter(p.tests, p.preset, p.scatter_seeds, seed=p.seed, log=p.log,
                                                 **p.dem)
    reference = p.simulate(p.tests, {}, 1.0)
    comparison = measured.compare(p.means, reference)
    rep = loop.run_loop(p.tests, p.means, p.simulate, train_ids=p.train_ids, log=p.log, scatter=scatter,
                        **loop_options)
    rep["dem_cuts"] = p.simulate.count["runs"] + scatter_cuts
    rep["wall_s"] = time.time() - t0
    rep["settings"] = {"preset": p.preset, "seed": p.seed, "duration_ms": p.dem["duration_ms"],
                       "timestep_safety": p.dem["timestep_safety"], "experiments": p.experiments,
                       "measured_covariance": p.covariance}
    rep["history_checks"] = (loop.history_checks(p.campaign["histories"], p.dem["steady_only"])
                             if p.campaign["histories"] else {})
    loop.write_report(rep, out, p.tests, p.means)
    return {"report": rep, "reference": reference, "comparison": comparison, "scatter": scatter}


def _execute_on_library(p: Pipeline, out, t0) -> dict:
    """The loop on the effect library (cutting.library_loop): no reference cuts of its own."""
    from . import library_loop
    rep = library_loop.run(p.tests, p.means, p.library, train_ids=p.train_ids, confirm_seeds=p.confirm_seeds,
                           log=p.log, test_scale=p.test_scale, covariance=p.covariance,
                           estimate_scale=p.estimate_scale, baseline_extension=p.baseline_extension, null=p.null,
                           confirm_ledger=p.confirm_ledger)
    rep["wall_s"] = time.time() - t0
    rep["settings"] = {"preset": p.preset, "experiments": p.experiments, "library": p.library,
                       **({"baseline_extension": p.baseline_extension} if p.baseline_extension else {}),
                       "null": p.null,
                       "measured_covariance": p.covariance, "test_scale": p.test_scale,
                       "estimate_scale": p.estimate_scale or p.test_scale}
    rep["history_checks"] = (loop.history_checks(p.campaign["histories"], p.dem["steady_only"])
                             if p.campaign["histories"] else {})
    library_loop.write_report(rep, out, p.tests)
    return {"report": rep, "reference": None, "comparison": None, "scatter": None}
