"""slipcast CLI.

    python3 -m slipcast pack --preset {tiny,tiny_long,quick,paper} [--shape compression|cutting|beam]
                             [--seed N] [--spec FILE] [--force] --out DIR

(Sweeps of laboratory tests are calibration's: ``python3 -m calibration sweep TABLE``.)
"""
import json
from pathlib import Path

from . import launcher, packing, results
from .cli_util import OneLineParser, count_at_least_zero, main_guard, publish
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
    args = ap.parse_args(argv)
    # every option, input file and output place is checked before any simulation starts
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
        publish(run_dir, args.out, [packing.PACKING_CSV, packing.PACKING_JSON, results.SPEC_FILE,
                                    results.PROVENANCE_FILE])
        summary = {k: meta[k] for k in ("n_particles", "porosity", "width_m", "height_m", "r_min_m", "r_max_m",
                                        "mean_coordination", "residual_contact_stress_Pa",
                                        "residual_stress_over_strength", "thickness_m")}
        summary["hash"] = spec.hash
        summary["cache_dir"] = str(run_dir)
        atomic_write_json(Path(args.out) / results.SUMMARY_FILE, summary)
        print(json.dumps(summary, indent=1))


main = main_guard(_main, "slipcast")

if __name__ == "__main__":
    raise SystemExit(main())
