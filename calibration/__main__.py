"""calibration CLI.

    python3 -m calibration run --preset {tiny,tiny_long,quick,paper} [--params FILE] [--card FILE] [--seed N] --out DIR
    python3 -m calibration ratecheck --preset P [--params FILE] --out DIR
    python3 -m calibration signature --preset P [--params FILE] [--variants shipped,parallel_bond,...] --out DIR
    python3 -m calibration fit --card FILE --preset P [--params START] [--tol 0.03] [--max-evals 20] --out DIR
    python3 -m calibration sweep TABLE [--backend local|dask] [--workers N] [--scheduler ADDR]

``--seeds N`` (run, fit) repeats over packing seeds 1..N: mean +- std of every
macro-property (the fit then works on the seed means).
"""

from slipcast.bond import load_params
from slipcast.cli_util import (OneLineParser, count_at_least_one, count_at_least_zero, finite_float, main_guard,
                               require_option)
from slipcast.cli_util import check_outputs
from slipcast.io import atomic_write_json, atomic_write_text, check_output_file
from slipcast.errors import SpecError
from slipcast.packing import PRESETS
from . import suite
from .common import DEFAULT_MAX_STEPS, estimated_max_steps
from .fit import DEFAULT_TOLERANCE

#: a fit tolerance is a relative error: 1 (100 %) or more would call any result converged
TOL_MAX = 1.0


def _fmt_table(rows):
    lines = [f"{'property':<28}{'achieved':>12}{'target':>12}{'error':>10}"]
    for r in rows:
        tgt = "" if r["target"] is None else f"{r['target']:.4g}"
        err = "" if r["relative_error"] is None else f"{100 * r['relative_error']:+.1f}%"
        lines.append(f"{r['property']:<28}{r['achieved']:>12.4g}{tgt:>12}{err:>10}")
    return "\n".join(lines)


def _sweep(args):
    """calibration sweep: every row checked (and the scheduler reached) before any runs."""
    from . import sweep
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


def _parser():
    ap = OneLineParser(prog="calibration")
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("run", "ratecheck", "signature", "fit"):
        p = sub.add_parser(name)
        p.add_argument("--preset", choices=PRESETS, default="tiny")
        p.add_argument("--params", default=str(suite.DEFAULT_PARAMS))
        p.add_argument("--card", default=str(suite.DEFAULT_CARD))
        p.add_argument("--seed", type=count_at_least_zero, default=1)
        p.add_argument("--velocity-m-s", type=finite_float, default=None)
        p.add_argument("--force", action="store_true")
        p.add_argument("--seeds", type=count_at_least_one, default=1)
        p.add_argument("--tol", type=finite_float, default=DEFAULT_TOLERANCE)
        p.add_argument("--max-evals", type=count_at_least_one, default=20)
        p.add_argument("--max-steps", type=count_at_least_one, default=DEFAULT_MAX_STEPS,
                       help=f"refuse a test estimated to need more explicit steps (default {DEFAULT_MAX_STEPS:.0e})")
        p.add_argument("--save-params", default=None, help="fit: where to save the fitted parameter file")
        p.add_argument("--variants", default=None, help="signature: comma-separated variant keys (default all)")
        p.add_argument("--out", required=True)
    sw = sub.add_parser("sweep", help="run a yade-batch table's missing rows and collect all results")
    sw.add_argument("table")
    sw.add_argument("--backend", choices=["local", "dask"], default="local")
    sw.add_argument("--workers", type=count_at_least_one, default=2)
    sw.add_argument("--scheduler", default=None, help="dask scheduler address (default: a LocalCluster)")
    return ap


def _checked(args):
    """(bond, targets, loading, out): every option, input file and output place checked
    before any simulation starts."""
    bond = load_params(args.params)
    targets = suite.load_card(args.card)
    loading = {}
    if args.velocity_m_s is not None:
        require_option(args.velocity_m_s > 0, "--velocity-m-s", f"must be > 0 (got {args.velocity_m_s})")
        loading["velocity_m_s"] = args.velocity_m_s
    require_option(0 < args.tol < TOL_MAX, "--tol", f"must be within (0, {TOL_MAX:g}) (a relative error; got {args.tol})")
    for seed in range(args.seed, args.seed + 1) if args.seeds == 1 else range(1, args.seeds + 1):
        try:
            specs = suite.suite_specs(args.preset, bond, seed, loading)       # the test specs, validated
        except SpecError as exc:
            field = {"seed": "--seed", "velocity_m_s": "--velocity-m-s"}.get(exc.field)
            raise SpecError(f"{field} {exc.reason}" if field and exc.reason else f"{args.params}: {exc}") from None
        for name, spec in specs.items():
            n = estimated_max_steps(spec)
            require_option(n <= args.max_steps, "--velocity-m-s" if args.velocity_m_s else "--max-steps",
                           f"{'= %g m/s ' % spec.velocity_m_s if args.velocity_m_s else ''}gives a {name} test of up "
                           f"to ~{n:.3g} explicit steps, above the budget of {args.max_steps:.3g}: load faster, or "
                           "raise the budget with --max-steps")
    if args.cmd == "signature":
        from .signature import variants
        variants(bond, [k.strip() for k in args.variants.split(",")] if args.variants else None)
    if args.save_params:
        check_output_file(args.save_params, "--save-params")
    return bond, targets, loading, check_outputs(args.out)


def _main(argv=None):
    args = _parser().parse_args(argv)
    if args.cmd == "sweep":
        return _sweep(args)
    bond, targets, loading, out = _checked(args)
    return {"run": _run, "fit": _fit, "ratecheck": _ratecheck, "signature": _signature}[args.cmd](
        args, bond, targets, loading, out)


def _run(args, bond, targets, loading, out):
    if args.seeds > 1:
        macro, spread, dirs = suite.run_ensemble(args.preset, bond, args.seeds, loading)
    else:
        macro, dirs = suite.run_suite(args.preset, bond, args.seed, loading, quiet=False, force=args.force)
        spread = None
    rows = suite.macro_table(macro, targets)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "macro.json", {**macro, "preset": args.preset, "seed": args.seed,
                                           "seeds": args.seeds, "std": spread,
                                           "params": bond.to_dict(),
                                           "runs": {k: str(v) for k, v in dirs.items()}})
    csv = "property,achieved,target,relative_error\n" + "".join(
        f"{r['property']},{r['achieved']!r},{'' if r['target'] is None else r['target']},"
        f"{'' if r['relative_error'] is None else repr(r['relative_error'])}\n" for r in rows)
    atomic_write_text(out / "macro.csv", csv)
    print(_fmt_table(rows))


def _fit(args, bond, targets, loading, out):
    from . import fit as fitmod

    def evaluate(b):
        only = {fitmod.TEST_FOR[t] for t in targets}
        if args.seeds > 1:
            m, _, _ = suite.run_ensemble(args.preset, b, args.seeds, loading, only=only)
        else:
            m, _ = suite.run_suite(args.preset, b, args.seed, loading, only=only)
        return m

    def checkpoint(history):       # a long fit leaves its evaluations so far, atomically
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_json(out / "fit_progress.json", {"card": str(args.card), "preset": args.preset,
                                                      "targets": targets, "history": history})
    res = fitmod.fit(targets, evaluate, bond, tol=args.tol, max_evals=args.max_evals, on_evaluation=checkpoint)
    out.mkdir(parents=True, exist_ok=True)
    res["card"] = str(args.card)
    res["preset"] = args.preset
    res["relative_errors_by_name"] = {k.split("_")[0]: v for k, v in res["relative_errors"].items()}
    atomic_write_json(out / "fit.json", res)
    params = {"_comment": f"fitted by 'calibration fit' to {args.card} at preset {args.preset}: {res['message']}",
              **res["params"]}
    atomic_write_json(out / "fitted_params.json", params)
    if args.save_params:
        atomic_write_json(args.save_params, params)
    _convergence_plot(res, out / "convergence.png")
    print(f"{res['message']} after {res['n_evaluations']} evaluations ({res['wall_s']:.0f} s)")
    for t, e in res["relative_errors"].items():
        print(f"  {t:<10} {res['achieved'][t]:>10.4g}  target {targets[t]:>8.4g}  {100 * e:+.1f}%")


def _ratecheck(args, bond, targets, loading, out):
    from .ratecheck import rate_check
    res = rate_check(args.preset, bond, args.seed, loading)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "ratecheck.json", res)
    for k, v in res.items():
        print(f"{k:<10} peak {v['peak_v']:.4g} -> {v['peak_half_v']:.4g} at v/2: {100 * v['relative_change']:+.2f}%")


def _signature(args, bond, targets, loading, out):
    from .signature import signature_table, variants
    keys = [k.strip() for k in args.variants.split(",")] if args.variants else None
    variants(bond, keys)                  # unknown keys refused before anything runs
    rows = signature_table(args.preset, bond, args.seed, keys)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "signature.json", rows)
    print(f"{'variant':<44}{'UCS_MPa':>10}{'T_MPa':>9}{'UCS/T':>8}")
    for r in rows:
        print(f"{r['variant']:<44}{r['UCS_MPa']:>10.1f}{r['T_MPa']:>9.2f}{r['UCS_over_T']:>8.2f}")


def _convergence_plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from slipcast.io import atomic_save_figure
    fig, ax = plt.subplots(figsize=(6, 4))
    for t in res["relative_errors"]:
        ax.semilogy([ev["evaluation"] for ev in res["history"]],
                    [max(abs(ev["relative_errors"][t]), 1e-4) for ev in res["history"]], "o-", label=t)
    ax.axhline(res["tolerance"], color="k", ls="--", lw=0.8, label="tolerance")
    ax.set_xlabel("DEM evaluation")
    ax.set_ylabel("|relative error|")
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_save_figure(fig, path, dpi=110)
    plt.close(fig)


main = main_guard(_main, "calibration")

if __name__ == "__main__":
    raise SystemExit(main())
