"""calibration CLI.

    python3 -m calibration run --preset {tiny,quick,paper} [--params FILE] [--card FILE] [--seed N] --out DIR
    python3 -m calibration ratecheck --preset P [--params FILE] --out DIR
    python3 -m calibration signature --preset P [--params FILE] --out DIR
"""
import json
from pathlib import Path

from slipcast.bond import load_params
from slipcast.cli_util import OneLineParser, main_guard
from slipcast.io import atomic_write_json, atomic_write_text
from . import suite


def _fmt_table(rows):
    lines = [f"{'property':<28}{'achieved':>12}{'target':>12}{'error':>10}"]
    for r in rows:
        tgt = "" if r["target"] is None else f"{r['target']:.4g}"
        err = "" if r["relative_error"] is None else f"{100 * r['relative_error']:+.1f}%"
        lines.append(f"{r['property']:<28}{r['achieved']:>12.4g}{tgt:>12}{err:>10}")
    return "\n".join(lines)


def _main(argv=None):
    ap = OneLineParser(prog="calibration")
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("run", "ratecheck", "signature"):
        p = sub.add_parser(name)
        p.add_argument("--preset", choices=["tiny", "quick", "paper"], default="tiny")
        p.add_argument("--params", default=str(suite.DEFAULT_PARAMS))
        p.add_argument("--card", default=str(suite.DEFAULT_CARD))
        p.add_argument("--seed", type=int, default=1)
        p.add_argument("--velocity-m-s", type=float, default=None)
        p.add_argument("--force", action="store_true")
        p.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    bond = load_params(args.params)          # validated before anything runs
    targets = suite.load_card(args.card)
    loading = {}
    if args.velocity_m_s is not None:
        if not args.velocity_m_s > 0:
            from slipcast.errors import SpecError
            raise SpecError(f"--velocity-m-s must be > 0 (got {args.velocity_m_s})")
        loading["velocity_m_s"] = args.velocity_m_s
    out = Path(args.out)
    if args.cmd == "run":
        macro, dirs = suite.run_suite(args.preset, bond, args.seed, loading, quiet=False, force=args.force)
        rows = suite.macro_table(macro, targets)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "macro.json", {**macro, "preset": args.preset, "seed": args.seed,
                                               "params": bond.to_dict(),
                                               "runs": {k: str(v) for k, v in dirs.items()}})
        csv = "property,achieved,target,relative_error\n" + "".join(
            f"{r['property']},{r['achieved']!r},{'' if r['target'] is None else r['target']},"
            f"{'' if r['relative_error'] is None else repr(r['relative_error'])}\n" for r in rows)
        atomic_write_text(out / "macro.csv", csv)
        print(_fmt_table(rows))
    elif args.cmd == "ratecheck":
        from .ratecheck import rate_check
        res = rate_check(args.preset, bond, args.seed, loading)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "ratecheck.json", res)
        for k, v in res.items():
            print(f"{k:<10} peak {v['peak_v']:.4g} -> {v['peak_half_v']:.4g} at v/2: {100 * v['relative_change']:+.2f}%")
    elif args.cmd == "signature":
        from .signature import signature_table
        rows = signature_table(args.preset, bond, args.seed)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "signature.json", rows)
        print(f"{'variant':<44}{'UCS_MPa':>10}{'T_MPa':>9}{'UCS/T':>8}")
        for r in rows:
            print(f"{r['variant']:<44}{r['UCS_MPa']:>10.1f}{r['T_MPa']:>9.2f}{r['UCS_over_T']:>8.2f}")


main = main_guard(_main, "calibration")

if __name__ == "__main__":
    raise SystemExit(main())
