"""slipcast CLI.

    python3 -m slipcast pack --preset {tiny,quick,paper} [--shape compression|cutting|beam]
                             [--seed N] [--spec FILE] [--force] --out DIR
    python3 -m slipcast sweep TABLE [--backend local|dask] [--workers N] [--scheduler ADDR]
"""
import json
from pathlib import Path

from . import launcher, packing
from .cli_util import OneLineParser, count_at_least_one, count_at_least_zero, main_guard, publish
from .cli_util import check_outputs
from .io import atomic_write_json


def _main(argv=None):
    ap = OneLineParser(prog="slipcast")
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("pack", help="generate (or reuse) a 2D packing")
    p.add_argument("--preset", choices=sorted(packing.PRESET_SCALE), default=None)
    p.add_argument("--shape", choices=sorted(packing.SHAPES), default="compression")
    p.add_argument("--seed", type=count_at_least_zero, default=None)
    p.add_argument("--spec", help="packing spec JSON (fields of PackingSpec)")
    p.add_argument("--force", action="store_true", help="regenerate even if cached")
    p.add_argument("--out", required=True)
    sw = sub.add_parser("sweep", help="run a yade-batch table's missing rows and collect all results")
    sw.add_argument("table")
    sw.add_argument("--backend", choices=["local", "dask"], default="local")
    sw.add_argument("--workers", type=count_at_least_one, default=2)
    sw.add_argument("--scheduler", default=None, help="dask scheduler address (default: a LocalCluster)")
    args = ap.parse_args(argv)
    # every option, input file and output place is checked before any simulation starts
    if args.cmd == "sweep":
        from . import sweep
        from .errors import SpecError
        from .io import atomic_write_text
        sweep.check_table(args.table)
        if args.scheduler is not None and args.backend != "dask":
            raise SpecError("--scheduler is a dask scheduler address: give it with --backend dask")
        check_outputs(sweep.results_dir(args.table), "the table's results folder")
        if args.backend == "dask":
            sweep.require_dask()
        if args.backend == "dask" and args.scheduler:
            sweep.connect(args.scheduler).close()          # an unreachable scheduler fails here, fast
        res = sweep.run_table(args.table, workers=args.workers, backend=args.backend, scheduler=args.scheduler)
        df = sweep.collect(args.table)
        atomic_write_text(sweep.results_dir(args.table) / "collected.csv", df.to_csv(index=False))
        print(df.to_string(index=False))
        print(f"ran {len(res['ran'])} rows, {len(res['failed'])} failed; collected {len(df)} -> "
              f"{sweep.results_dir(args.table) / 'collected.csv'}")
        return 1 if res["failed"] else 0
    if args.cmd == "pack":
        if args.spec:
            spec = packing.PackingSpec.load(args.spec)
            if args.seed is not None:
                spec = spec.replace(seed=args.seed)
        else:
            spec = packing.preset(args.preset or "tiny", args.shape, seed=1 if args.seed is None else args.seed)
        check_outputs(args.out)
        run_dir = launcher.run(spec, force=args.force)
        meta = json.loads((run_dir / packing.PACKING_JSON).read_text())
        publish(run_dir, args.out, [packing.PACKING_CSV, packing.PACKING_JSON, "spec.json", "provenance.json"])
        summary = {k: meta[k] for k in ("n_particles", "porosity", "width_m", "height_m", "r_min_m", "r_max_m",
                                        "mean_coordination", "residual_contact_stress_Pa",
                                        "residual_stress_over_strength", "thickness_m")}
        summary["hash"] = spec.hash
        summary["cache_dir"] = str(run_dir)
        atomic_write_json(Path(args.out) / "summary.json", summary)
        print(json.dumps(summary, indent=1))


main = main_guard(_main, "slipcast")

if __name__ == "__main__":
    raise SystemExit(main())
