"""cutting CLI.

    python3 -m cutting run --preset {tiny,tiny_long,quick,paper} --feed-mm H --speed-m-min V
        [--rake-deg A --clearance-deg G --edge-radius-um R --wear-land-um VB --friction MU
         --width-mm B --params FILE --seed N --seeds N --duration-ms T --mass-scaling F --timestep-safety S
         --facing-rmax R --vtk --force] --out DIR
    python3 -m cutting campaign --campaign FILE.csv --preset P [--tests T1,T2 --params FILE --seed N] --out DIR
    python3 -m cutting loop --experiments DIR --preset P [--train T1,T2 --scatter-seeds N --timestep-safety S] --out DIR
    python3 -m cutting synth --campaign FILE.csv --preset P --hidden NAME=VALUE [...] --answer FILE
        [--strength-scale S --noise F --sample-rate-hz R --ringing-hz F --drift-fraction D --rng-seed N] --out DIR
"""
import json
import sys
from pathlib import Path

from slipcast.cli_util import (OneLineParser, count_at_least_one, count_at_least_zero, finite_float, main_guard,
                               publish)
from slipcast.cli_util import check_outputs
from slipcast.io import check_output_file
from slipcast.packing import PRESETS
from slipcast.results import read_summary
from . import campaign as camp
from . import loop as loop_defaults
from .bounds import DEFAULT_MAX_STEPS
from .cut import FC_MEAN, FT_MEAN
from .spec_build import cut_spec, RESULT_FILES
from .tool import DEFAULT_FRICTION
from .uncertainty import COVARIANCE_RULES
from .scale import SCALES
from .gls import DEFAULT_NULL, NULL_DESIGNS
from .library import add_extension_options


def _add_common(p):
    p.add_argument("--preset", choices=PRESETS, default="tiny")
    p.add_argument("--params", default=None, help="bond parameter file (default: fitted, else shipped)")
    p.add_argument("--seed", type=count_at_least_zero, default=1)
    p.add_argument("--duration-ms", type=finite_float, default=None)
    p.add_argument("--mass-scaling", type=finite_float, default=1.0)
    p.add_argument("--timestep-safety", type=finite_float, default=None,
                   help="explicit step as a fraction of the bond law's bound (default: the cut's 1.0, the time-step study's choice)")
    p.add_argument("--max-steps", type=count_at_least_one, default=DEFAULT_MAX_STEPS,
                   help=f"refuse a cut estimated to need more explicit steps (default {DEFAULT_MAX_STEPS:.0e})")
    p.add_argument("--force", action="store_true")
    p.add_argument("--backend", choices=["local", "dask"], default="local",
                   help="where the cuts run: YADE processes here, or a dask cluster (one task per cut)")
    p.add_argument("--scheduler", default=None,
                   help="dask scheduler address (default with --backend dask: a LocalCluster on 127.0.0.1)")
    p.add_argument("--out", required=True)


def _parser():
    ap = OneLineParser(prog="cutting")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="one orthogonal cut")
    _add_common(r)
    r.add_argument("--feed-mm", type=finite_float, required=True, help="uncut chip thickness h")
    r.add_argument("--speed-m-min", type=finite_float, required=True)
    r.add_argument("--rake-deg", type=finite_float, default=5.0)
    r.add_argument("--clearance-deg", type=finite_float, default=7.0)
    r.add_argument("--edge-radius-um", type=finite_float, default=0.0)
    r.add_argument("--wear-land-um", type=finite_float, default=0.0)
    r.add_argument("--friction", type=finite_float, default=DEFAULT_FRICTION)
    r.add_argument("--width-mm", type=finite_float, default=2.5)
    r.add_argument("--vtk", action="store_true")
    r.add_argument("--facing-rmax", type=finite_float, default=None,
                   help="facing cut before bonding, in Rmax (default: the cut's 4; 0: the top as generated)")
    r.add_argument("--checkpoint-every-steps", type=count_at_least_zero, default=0,
                   help="checkpoint on a fixed step grid (a resumed run ends bit-identical to one never "
                        "stopped); 0: every SLIPCAST_CHECKPOINT_S of wall time")
    r.add_argument("--threads", type=count_at_least_one, default=1,
                   help="OpenMP threads of the YADE process (1: bit-reproducible; 2 gains ~1.2-1.3 x on one "
                        "paper-scale cut alone, see make bench)")
    r.add_argument("--seeds", type=count_at_least_one, default=1,
                   help="run packing seeds 1..N (two at a time): mean +- std of the summary in ensemble.json")
    c = sub.add_parser("campaign", help="a campaign CSV of cuts")
    _add_common(c)
    c.add_argument("--campaign", required=True)
    c.add_argument("--tests", default=None, help="comma-separated test ids to run (default all)")
    lp = sub.add_parser("loop", help="update, find the missing effect, report before/after")
    _add_common(lp)
    lp.add_argument("--experiments", required=True, help="measured campaign folder")
    lp.add_argument("--train", default=None, help="comma-separated test ids used for updating (default all)")
    lp.add_argument("--scatter-seeds", type=count_at_least_zero, default=loop_defaults.SCATTER_SEEDS,
                    help="packing seeds whose reference cuts measure the model's own scatter (< 2: not measured)")
    lp.add_argument("--library", default=None,
                    help="effect library folder (cutting library): the noise-aware test on paired library cuts")
    lp.add_argument("--confirm-seeds", type=count_at_least_zero, default=0,
                    help="with --library: re-cut the found effect in DEM on this many model seeds (0: no)")
    lp.add_argument("--measured-covariance", choices=COVARIANCE_RULES, default=COVARIANCE_RULES[0],
                    help="each test's measured covariance: its own record's batch means (default), one noise "
                         "level per cutting condition shared by its tests, or (with --library) its own pooled with the library's "
                         "per-record scatter, weighted by degrees of freedom (docs/loop.md section 3)")
    lp.add_argument("--scale", choices=SCALES, default=SCALES[0],
                    help="with --library: the scale the test runs on, linear (default) or asinh of the force over "
                         "the library baseline's median, library and records alike (cutting.scale)")
    lp.add_argument("--estimate-scale", choices=SCALES, default=None,
                    help="with --library: value the candidate the test decides on on this scale (default: the "
                         "test's own); e.g. --scale linear --estimate-scale asinh (docs/loop.md section 3)")
    lp.add_argument("--null", choices=NULL_DESIGNS, default=DEFAULT_NULL,
                    help="with --library: the seed-split null, halves drawn at random (random_halves, the default; "
                         "docs/preregistered.md, test 18), the first halves in lexicographic order (halves, the "
                         "default before test 18), or one record per test (records)")
    add_extension_options(lp, "the loop's model")
    lb = sub.add_parser("library", help="the effect library: arms x feeds x shared model seeds, cut once")
    _add_common(lb)
    lb.add_argument("--seeds", type=count_at_least_one, default=4, help="model packing seeds (from 1001; at least 3)")
    lb.add_argument("--first-model-seed", type=int, default=None, metavar="S",
                    help="the first of the --seeds model seeds (default 1001; never below it: campaigns use "
                         "the seeds below), e.g. to extend one arm on seeds an earlier library did not cut")
    lb.add_argument("--arms", default=None, help="baseline,edge_radius=60,wear_land=40,... (default: the full design)")
    lb.add_argument("--feeds-mm", default=None, help="comma-separated feeds of the design (mm)")
    lb.add_argument("--speed-m-min", type=finite_float, default=None)
    sy = sub.add_parser("synth", help="a synthetic measured campaign from DEM cuts with a hidden effect")
    _add_common(sy)
    sy.add_argument("--campaign", required=True, help="declared conditions (campaign CSV)")
    sy.add_argument("--hidden", action="append", default=[], help="NAME=VALUE of an undeclared effect (repeatable)")
    sy.add_argument("--answer", required=True, help="where the hidden truth is written (outside --out)")
    sy.add_argument("--strength-scale", type=finite_float, default=1.0, help="true strength / nominal strength")
    sy.add_argument("--noise", type=finite_float, default=None)
    sy.add_argument("--sample-rate-hz", type=finite_float, default=None)
    sy.add_argument("--ringing-hz", type=finite_float, default=None)
    sy.add_argument("--drift-fraction", type=finite_float, default=0.0)
    sy.add_argument("--rng-seed", type=count_at_least_zero, default=0)
    sy.add_argument("--packings", type=int, default=1,
                    help="K: each test's record joins K cuts on K packings of its own (the i-th test: seeds "
                         "from --first-seed + i K)")
    sy.add_argument("--first-seed", type=count_at_least_zero, default=None,
                    help="first packing seed of the records (default --seed); the seeds go to the answer only")
    return ap


def _main(argv=None):
    """Every option, input file and output place is checked before any simulation starts."""
    args = _parser().parse_args(argv)
    out = Path(args.out)
    from slipcast import launcher
    launcher.use_backend(args.backend, args.scheduler)
    return {"synth": _synth, "loop": _loop, "run": _cut, "campaign": _campaign,
            "library": _library}[args.cmd](args, out)


def _library(args, out):
    from . import library
    design = library.design_from_options(args)            # every cell's spec checked before any cut
    library.cells(design)
    check_outputs(out)
    rows = library.build(design, out)
    for r in library.summarise(rows):
        print(json.dumps(r))
    return 0


def _synth(args, out):
    from . import synthetic
    hidden = synthetic.parse_hidden(args.hidden)
    rows = camp.load_campaign(args.campaign)
    kw = dict(strength_scale=args.strength_scale, duration_ms=args.duration_ms, packings=args.packings,
              seed=args.seed if args.first_seed is None else args.first_seed,
              noise=synthetic.DEFAULT_NOISE if args.noise is None else args.noise,
              sample_rate_hz=synthetic.DEFAULT_SAMPLE_RATE_HZ if args.sample_rate_hz is None
              else args.sample_rate_hz,
              ringing_hz=args.ringing_hz, drift_fraction=args.drift_fraction, rng_seed=args.rng_seed,
              params=args.params, timestep_safety=args.timestep_safety, source=args.campaign,
              max_steps=args.max_steps)
    synthetic.plan(rows, args.preset, hidden, **kw)           # options and every cut checked
    check_outputs(out)
    check_output_file(args.answer, "--answer")
    synthetic.generate(rows, args.preset, hidden, out, args.answer, quiet=False, **kw)
    print(f"synthetic campaign: {out} (answer: {args.answer})")
    return 0


def _loop(args, out):
    from . import pipeline
    plan = pipeline.plan(args.experiments, args.preset, params=args.params, seed=args.seed,
                         duration_ms=args.duration_ms, timestep_safety=args.timestep_safety,
                         max_steps=args.max_steps, scatter_seeds=args.scatter_seeds, train=args.train,
                         library=args.library, confirm_seeds=args.confirm_seeds,
                         covariance=args.measured_covariance, test_scale=args.scale,
                         estimate_scale=args.estimate_scale, baseline_extension=args.baseline_extension,
                         null=args.null)
    check_outputs(out)
    rep = pipeline.execute(plan, out)["report"]
    print(f"{rep['verdict']}; Fc MAPE {rep['baseline']['Fc_mape']:.1f} -> {rep['after']['Fc_mape']:.1f} %, "
          f"Ft MAPE {rep['baseline']['Ft_mape']:.1f} -> {rep['after']['Ft_mape']:.1f} %")
    return 0


def _cut(args, out):
    def spec_for(seed):
        return cut_spec(args.preset, feed_mm=args.feed_mm, speed_m_min=args.speed_m_min,
                        rake_deg=args.rake_deg, clearance_deg=args.clearance_deg,
                        edge_radius_um=args.edge_radius_um, wear_land_um=args.wear_land_um,
                        friction=args.friction, width_mm=args.width_mm, params=args.params, seed=seed,
                        duration_ms=args.duration_ms, mass_scaling=args.mass_scaling, vtk=args.vtk,
                        source="command line", timestep_safety=args.timestep_safety,
                        facing_depth_rmax=args.facing_rmax, max_steps=args.max_steps)
    from slipcast import launcher
    spec = spec_for(args.seed)
    if args.checkpoint_every_steps:
        spec = spec.replace(checkpoint_every_steps=args.checkpoint_every_steps)
    if args.seeds > 1:
        [spec_for(s) for s in range(1, args.seeds + 1)]     # every seed's spec checked before any run
    check_outputs(out)
    warn = spec.window_warning()
    if warn:
        print(f"cutting run: warning: {warn}", file=sys.stderr)
    if args.seeds > 1:
        return _run_ensemble(spec_for, args.seeds, out, args.force)
    d = launcher.run(spec, force=args.force, profile=launcher.YadeProfile(threads=args.threads))
    publish(d, out, RESULT_FILES + [p.name for p in d.glob("*.png")])
    print(json.dumps({k: v for k, v in read_summary(d).summary.items()
                      if not isinstance(v, list)}, indent=1))
    return 0


def _campaign(args, out):
    rows = camp.select(camp.load_campaign(args.campaign), args.tests, args.campaign)
    kw = dict(params=args.params, seed=args.seed, duration_ms=args.duration_ms, mass_scaling=args.mass_scaling,
              timestep_safety=args.timestep_safety, source=args.campaign, max_steps=args.max_steps)
    camp.campaign_specs(rows, args.preset, **kw)          # every row checked before any run
    check_outputs(out)
    table = camp.run_campaign(rows, args.preset, out=out, **kw)
    print(camp.format_table(table))
    return 0


def _run_ensemble(spec_for, n, out, force):
    """One cut per packing seed 1..n; ensemble.json / ensemble.csv with mean +- std of every summary number."""
    from slipcast import launcher
    from slipcast.ensemble import mean_std, seeds
    from slipcast.io import atomic_write_json, atomic_write_text
    specs = [spec_for(s) for s in seeds(n)]                # all validated before any run
    dirs = launcher.run_many(specs, quiet=True, force=force)
    per_seed = [read_summary(d).summary for d in dirs]
    mean, std = mean_std(per_seed)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "ensemble.json", {"seeds": seeds(n), "mean": mean, "std": std,
                                              "runs": {s: str(d) for s, d in zip(seeds(n), dirs)}})
    atomic_write_text(out / "ensemble.csv", "quantity,mean,std\n" +
                      "".join(f"{k},{mean[k]!r},{std[k]!r}\n" for k in mean))
    for k in (FC_MEAN, FT_MEAN, "cracks_tensile", "cracks_shear", "n_chips",
              "subsurface_damage_um", "Ra_um"):
        if k in mean:
            print(f"{k:<24} {mean[k]:>10.4g} +- {std[k]:.3g}  (seeds 1..{n})")
    return 0


main = main_guard(_main, "cutting")

if __name__ == "__main__":
    raise SystemExit(main())
