"""What a library of fewer model seeds would have estimated: seed subsets of one library, no DEM cut.

    python3 -m cutting.seed_subsets --library cutting/libraries/tiny_edge60 \\
        --loopcheck cutting/loopchecks/tiny_k3 --case edge_radius_60 [--sizes 12 18] \\
        [--draws 200] [--rule own|pooled] [--out DIR]

For every subset size S, *draws* subsets of S of the library's complete seeds are drawn without
replacement (one generator, seed :data:`SUBSET_RNG_SEED`); on each, the test's estimate of the
hidden effect (the best value of its scan, :meth:`cutting.gls.Fixed.evidence`, the value
:func:`cutting.gls.test_campaign` reports, threshold or not) is taken on every campaign of the
case, and the subset is summed up by the campaigns' median estimate and their share within
25 % of the truth.  The table gives, per S, the 5 / 50 / 95 % points of both over the subsets,
beside the full library's own figures.

Read it as a lower bound of how much an S-seed library's reading moves from one set of seeds
to another: subsets of one N-seed library share seeds (two S-subsets of N share S^2 / N on
average), so independent S-seed libraries scatter more; the variance of a subset's mean is
(N - S) / (N - 1) times that of independent draws (finite-population correction).
Writes seed_subsets.md/.json into --out (default: the library folder).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipcast.cli_util import main_guard
from slipcast.errors import SpecError
from slipcast.io import load_json_file

from . import gls
from .scores import PARAM_TOL, tol_text, within_share

#: the generator of the subsets (fixed: the table is reproducible)
SUBSET_RNG_SEED = 20261220
#: the points of the subsets' distribution the table states
PERCENTILES = (5, 50, 95)


def case_campaigns(loopcheck, case, rule):
    """[(campaign name, tests, measured means, hidden value)] of one case folder of a library
    loop-check, and the hidden effect's name."""
    from .covariance_check import campaign_means
    root = Path(loopcheck)
    cdirs = sorted(p for p in (root / "campaigns" / case).glob("c*") if p.is_dir()) \
        if (root / "campaigns" / case).is_dir() else []
    if not cdirs:
        raise SpecError(f"--case {case}: no campaign folder under {root / 'campaigns' / case}")
    out, names = [], set()
    for cdir in cdirs:
        ans_path = root / "answers" / case / f"{cdir.name}.json"
        hidden = load_json_file(ans_path, f"answer file of {cdir}").get("hidden_effects") or {}
        if len(hidden) != 1:
            raise SpecError(f"{ans_path}: hidden_effects holds {len(hidden)} effects; "
                            "this check estimates one hidden effect")
        (name, value), = hidden.items()
        names.add(name)
        tests, means = campaign_means(cdir, rule)
        out.append((cdir.name, tests, means, float(value)))
    if len(names) != 1:
        raise SpecError(f"--case {case}: its campaigns hide different effects ({', '.join(sorted(names))})")
    return out, names.pop()


def estimates(model, campaigns, effect):
    """[estimate of *effect* per campaign] by *model* (a :class:`cutting.gls.LibraryModel`)."""
    if effect not in model.candidates:
        raise SpecError(f"the library has no arm of the hidden effect '{effect}' "
                        f"(candidates: {', '.join(model.candidates) or 'none'})")
    out = []
    for _, tests, means, _ in campaigns:
        y, C_meas = gls.measured_vector(tests, means)
        ev, _ = gls.Fixed.build(model, tests, C_meas).evidence(y[None])
        out.append(float(ev[effect][1][0]))
    return out


def summary(est, truth):
    return {"median_estimate": float(np.median(est)), "within_share": within_share(est, truth)}


def subsets(model, campaigns, effect, size, draws, rng):
    """[summary] of *draws* random subsets of *size* of the model's seeds."""
    n = len(model.seeds)
    if not gls.MIN_MODEL_SEEDS <= size <= n:
        raise SpecError(f"--sizes {size}: a subset holds {gls.MIN_MODEL_SEEDS}-{n} of the library's {n} seeds")
    truth = campaigns[0][3]
    out = []
    for _ in range(draws):
        pick = sorted(rng.choice(n, size=size, replace=False))
        sub = model.subset([model.seeds[i] for i in pick])
        out.append(summary(estimates(sub, campaigns, effect), truth))
    return out


def check(model, campaigns, effect, sizes, draws):
    truth = campaigns[0][3]
    rng = np.random.default_rng(SUBSET_RNG_SEED)
    full = summary(estimates(model, campaigns, effect), truth)
    by_size = {}
    for s in sizes:
        rows = subsets(model, campaigns, effect, s, draws, rng)
        by_size[s] = {key: [float(np.percentile([r[key] for r in rows], q)) for q in PERCENTILES]
                      for key in ("median_estimate", "within_share")}
    return {"effect": effect, "truth": truth, "campaigns": [c[0] for c in campaigns],
            "full": {"seeds": len(model.seeds), **full}, "draws": draws, "percentiles": list(PERCENTILES),
            "sizes": {str(s): v for s, v in by_size.items()}}


def table(res):
    pct = " / ".join(f"{q}" for q in res["percentiles"])
    lines = [f"| model seeds | subsets | median estimate ({pct} %) | share within {tol_text()} ({pct} %) |",
             "|---|---|---|---|",
             f"| {res['full']['seeds']} (the library) | 1 | {res['full']['median_estimate']:.3g} | "
             f"{res['full']['within_share']:.2f} |"]
    for s, v in res["sizes"].items():
        lines.append(f"| {s} | {res['draws']} | " + " / ".join(f"{x:.3g}" for x in v["median_estimate"])
                     + " | " + " / ".join(f"{x:.2f}" for x in v["within_share"]) + " |")
    return lines


def _main(argv=None):
    from slipcast.cli_util import OneLineParser, count_at_least_one
    from slipcast.io import atomic_write_json, atomic_write_text
    from .library import load as load_library
    from .uncertainty import CAMPAIGN_RULES
    ap = OneLineParser(prog="cutting.seed_subsets")
    ap.add_argument("--library", required=True)
    ap.add_argument("--loopcheck", required=True, help="a library loop-check folder (campaigns/, answers/)")
    ap.add_argument("--case", required=True, help="a case folder under campaigns/ (one hidden effect)")
    ap.add_argument("--sizes", nargs="+", type=count_at_least_one, default=[12])
    ap.add_argument("--draws", type=count_at_least_one, default=200)
    ap.add_argument("--rule", choices=CAMPAIGN_RULES, default="own",
                    help="the measured covariance rule")
    ap.add_argument("--out", default=None, help="where seed_subsets.md/.json go (default: the library folder)")
    args = ap.parse_args(argv)
    _, rows = load_library(args.library)
    model = gls.LibraryModel.from_rows(rows)
    campaigns, effect = case_campaigns(args.loopcheck, args.case, args.rule)
    res = check(model, campaigns, effect, args.sizes, args.draws)     # all computed before anything is written
    res.update({"library": str(args.library), "loopcheck": str(args.loopcheck), "case": args.case, "rule": args.rule})
    cmd = (f"python3 -m cutting.seed_subsets --library {args.library} --loopcheck {args.loopcheck} --case {args.case} "
           f"--sizes {' '.join(map(str, args.sizes))} --draws {args.draws} --rule {args.rule}")
    lines = [f"# {effect} = {res['truth']:g}: the estimate on subsets of the library's model seeds", "",
             f"Campaigns {args.loopcheck}/campaigns/{args.case} ({len(campaigns)}); the test's estimate on each "
             f"(measured covariance rule `{args.rule}`), summed up per subset by the campaigns' median and "
             f"their share within {tol_text()} of the truth. Subsets of one library share seeds: their spread "
             f"is a lower bound of independent libraries'. `{cmd}`.", ""] + table(res)
    out = Path(args.out or args.library)
    atomic_write_json(out / "seed_subsets.json", res)
    atomic_write_text(out / "seed_subsets.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


main = main_guard(_main, "cutting.seed_subsets")


if __name__ == "__main__":
    raise SystemExit(main())
