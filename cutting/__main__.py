"""cutting CLI.

    python3 -m cutting run --preset {tiny,quick,paper} --feed-mm H --speed-m-min V
        [--rake-deg A --clearance-deg G --edge-radius-um R --wear-land-um VB --friction MU
         --width-mm B --params FILE --seed N --duration-ms T --mass-scaling F --vtk --force] --out DIR
    python3 -m cutting campaign --campaign FILE.csv --preset P [--params FILE --seed N] --out DIR
    python3 -m cutting loop --experiments DIR --preset P [--train T1,T2] --out DIR
"""
import json
from pathlib import Path

from slipcast.cli_util import OneLineParser, main_guard, publish
from . import campaign as camp
from .spec_build import cut_spec, RESULT_FILES


def _add_common(p):
    p.add_argument("--preset", choices=["tiny", "quick", "paper"], default="tiny")
    p.add_argument("--params", default=None, help="bond parameter file (default: fitted, else shipped)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--duration-ms", type=float, default=None)
    p.add_argument("--mass-scaling", type=float, default=1.0)
    p.add_argument("--force", action="store_true")
    p.add_argument("--out", required=True)


def _main(argv=None):
    ap = OneLineParser(prog="cutting")
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="one orthogonal cut")
    _add_common(r)
    r.add_argument("--feed-mm", type=float, required=True, help="uncut chip thickness h")
    r.add_argument("--speed-m-min", type=float, required=True)
    r.add_argument("--rake-deg", type=float, default=5.0)
    r.add_argument("--clearance-deg", type=float, default=7.0)
    r.add_argument("--edge-radius-um", type=float, default=0.0)
    r.add_argument("--wear-land-um", type=float, default=0.0)
    r.add_argument("--friction", type=float, default=0.2)
    r.add_argument("--width-mm", type=float, default=2.5)
    r.add_argument("--vtk", action="store_true")
    c = sub.add_parser("campaign", help="a campaign CSV of cuts")
    _add_common(c)
    c.add_argument("--campaign", required=True)
    lp = sub.add_parser("loop", help="update, find the missing effect, report before/after")
    _add_common(lp)
    lp.add_argument("--experiments", required=True, help="measured campaign folder")
    lp.add_argument("--train", default=None, help="comma-separated test ids used for updating (default all)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.cmd == "loop":
        from . import loop, measured
        camp_data = measured.load(args.experiments)          # validated before any DEM run
        means = measured.measured_means(camp_data)
        sim = loop.dem_simulator(args.preset, params=args.params, seed=args.seed, duration_ms=args.duration_ms,
                                 quiet=False)
        train = set(args.train.split(",")) if args.train else None
        rep = loop.run_loop(camp_data["tests"], means, sim, train_ids=train)
        rep["history_checks"] = loop.history_checks(camp_data["histories"]) if camp_data["histories"] else {}
        loop.write_report(rep, out, camp_data["tests"], means)
        print(f"{rep['verdict']}; Fc MAPE {rep['baseline']['Fc_mape']:.1f} -> {rep['after']['Fc_mape']:.1f} %, "
              f"Ft MAPE {rep['baseline']['Ft_mape']:.1f} -> {rep['after']['Ft_mape']:.1f} %")
        return 0
    if args.cmd == "run":
        spec = cut_spec(args.preset, feed_mm=args.feed_mm, speed_m_min=args.speed_m_min, rake_deg=args.rake_deg,
                        clearance_deg=args.clearance_deg, edge_radius_um=args.edge_radius_um,
                        wear_land_um=args.wear_land_um, friction=args.friction, width_mm=args.width_mm,
                        params=args.params, seed=args.seed, duration_ms=args.duration_ms,
                        mass_scaling=args.mass_scaling, vtk=args.vtk, source="command line")
        from slipcast import launcher
        d = launcher.run(spec, force=args.force)
        publish(d, out, RESULT_FILES + [p.name for p in d.glob("*.png")])
        print(json.dumps({k: v for k, v in json.loads((d / "summary.json").read_text()).items()
                          if not isinstance(v, list)}, indent=1))
    else:
        rows = camp.load_campaign(args.campaign)
        table = camp.run_campaign(rows, args.preset, params=args.params, seed=args.seed,
                                  duration_ms=args.duration_ms, mass_scaling=args.mass_scaling, out=out)
        print(camp.format_table(table))


main = main_guard(_main, "cutting")

if __name__ == "__main__":
    raise SystemExit(main())
