"""The time-step study: the largest explicit step whose statistics agree with the smallest's.

    python3 -m validation.timestep [--safeties 0.25,0.5,1,1.5] [--cut-safeties 0.5,1,1.5] [--seeds 5]
        [--workers 2] --out DIR

The step is ``timestep_safety`` x the bond law's bound (slipcast.bond.critical_timestep,
coordination 6, smallest mass).  Two ensembles, paired on packing seeds (every
step size sees the same packings):

* rest: the bonded tiny specimen at rest, undamped, thermal velocities
  (validation.rest): energy drift and spontaneous bond breaks;
* cut: a tiny cut (h 25 um, 120 m/min, 0.05 ms: the tool enters and cuts ~80 um):
  Fc and Ft averaged over the whole history (the run's steady window is too short at
  this length to be the measure), tensile cracks, bonded fraction at the end.

A step size agrees with the smallest when, for every cut statistic, the mean
paired difference is within AGREE_Z standard errors of zero *and* within
AGREE_REL of the smallest step's mean (an equivalence margin: a noisy
ensemble alone must not make a bad step "agree"), and when at rest no bond
breaks and the energy drift stays below REST_DRIFT_MAX.
"""
from __future__ import annotations

import math
from pathlib import Path

from slipcast import launcher
from slipcast.cli_util import OneLineParser, main_guard
from slipcast.io import atomic_write_json, atomic_write_text
from slipcast.packing import preset
from slipcast.results import read_summary

#: paired-difference z beyond which two step sizes disagree (two-sided ~5 %)
AGREE_Z = 2.0
#: equivalence margin on a cut statistic, relative to the smallest step's mean: the
#: seed-to-seed CV of a tiny cut's mean force is 0.3-1 (README), so a shift below
#: 20 % of the mean is well inside one packing's scatter
AGREE_REL = 0.20
#: largest relative energy drift at rest: leapfrog's energy error is O((omega dt)^2) and
#: bounded below its stability limit; a few % of a thermal bath is still "conserved"
REST_DRIFT_MAX = 0.05
DEFAULT_SAFETIES = (0.25, 0.5, 1.0, 1.5)
CUT = dict(feed_mm=0.025, speed_m_min=120.0, duration_ms=0.05)
CUT_KEYS = ("Fc_history_mean_N_per_mm", "Ft_history_mean_N_per_mm", "cracks_tensile", "bonded_fraction_end")
REST_KEYS = ("energy_drift_max_abs", "bonds_broken")


def rest_spec(safety, seed):
    from validation.rest import RestSpec
    return RestSpec(packing=preset("tiny", "cutting", seed=seed), timestep_safety=float(safety), velocity_seed=seed)


def cut_spec_at(safety, seed):
    from cutting.spec_build import cut_spec
    return cut_spec("tiny", seed=seed, **CUT).replace(timestep_safety=float(safety))


def mean_se(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    n = len(xs)
    if n == 0:
        return float("nan"), float("nan")
    m = sum(xs) / n
    if n < 2:
        return m, float("nan")
    var = sum((x - m) ** 2 for x in xs) / (n - 1)
    return m, math.sqrt(var / n)


def with_history_means(summary, run_dir):
    """The summary plus Fc and Ft averaged over the whole force history (N/mm)."""
    hist = read_summary(run_dir).history()
    return {**summary, "Fc_history_mean_N_per_mm": float(hist.Fc_N_per_mm.mean()),
            "Ft_history_mean_N_per_mm": float(hist.Ft_N_per_mm.mean())}


def analyse(rest, cut, safeties):
    """rest/cut: {safety: [summary per seed]} (same seed order; *cut* may hold fewer safeties
    than *rest*).  Returns the table rows and the choice."""
    ref = min(cut)
    rows = []
    for s in safeties:
        row = {"timestep_safety": s}
        for k in REST_KEYS:
            row[f"rest_{k}"] = mean_se([r[k] for r in rest[s]])
        row["rest_bonds_broken_max"] = max(r["bonds_broken"] for r in rest[s])
        agree = row["rest_bonds_broken_max"] == 0 and max(r["energy_drift_max_abs"] for r in rest[s]) <= REST_DRIFT_MAX
        row["cut_ran"] = s in cut
        for k in CUT_KEYS:
            if s not in cut:
                row[f"cut_{k}"] = row[f"cut_{k}_diff"] = (float("nan"), float("nan"))
                continue
            row[f"cut_{k}"] = mean_se([c[k] for c in cut[s]])
            d = [a[k] - b[k] for a, b in zip(cut[s], cut[ref])]
            dm, dse = mean_se(d)
            row[f"cut_{k}_diff"] = (dm, dse)
            if s != ref:
                m_ref = mean_se([c[k] for c in cut[ref]])[0]
                z_ok = not (dse > 0) or abs(dm) <= AGREE_Z * dse
                rel_ok = abs(dm) <= AGREE_REL * abs(m_ref) if m_ref else abs(dm) == 0
                agree = agree and z_ok and rel_ok
        row["agrees_with_smallest"] = bool(agree)
        rows.append(row)
    ok = [r["timestep_safety"] for r in rows if r["agrees_with_smallest"] and r["cut_ran"]]
    # the largest step such that it and every smaller one agree (cut and rest)
    chosen = ref
    for r in rows:
        if not r["cut_ran"]:
            continue
        if not r["agrees_with_smallest"]:
            break
        chosen = r["timestep_safety"]
    return rows, chosen, ok


def _fmt(ms):
    m, se = ms
    return f"{m:.4g} ± {se:.2g}" if math.isfinite(se) else f"{m:.4g}"


def markdown(rows, chosen, seeds):
    head = ["safety", "rest: max |energy drift|", "rest: bonds broken (max)", "Fc N/mm (history mean)", "ΔFc",
            "Ft N/mm (history mean)", "ΔFt",
            "tensile cracks", "Δcracks", "bonded fraction", "Δbonded", "agrees"]
    out = [f"Seeds {seeds[0]}-{seeds[-1]} (paired); mean ± standard error over seeds; Δ = paired difference "
           f"from the smallest step.", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        out.append("| " + " | ".join([
            f"{r['timestep_safety']:g}", _fmt(r["rest_energy_drift_max_abs"]), str(r["rest_bonds_broken_max"]),
            _fmt(r["cut_Fc_history_mean_N_per_mm"]), _fmt(r["cut_Fc_history_mean_N_per_mm_diff"]),
            _fmt(r["cut_Ft_history_mean_N_per_mm"]), _fmt(r["cut_Ft_history_mean_N_per_mm_diff"]),
            _fmt(r["cut_cracks_tensile"]), _fmt(r["cut_cracks_tensile_diff"]),
            _fmt(r["cut_bonded_fraction_end"]), _fmt(r["cut_bonded_fraction_end_diff"]),
            ("yes" if r["agrees_with_smallest"] else "no") + ("" if r["cut_ran"] else " (rest only)")]) + " |")
    out += ["", f"Largest step agreeing with the smallest (and all between): timestep_safety {chosen:g}."]
    return "\n".join(out) + "\n"


def _main(argv=None):
    ap = OneLineParser(prog="python3 -m validation.timestep", description=__doc__.split("\n")[0])
    ap.add_argument("--safeties", default=",".join(f"{s:g}" for s in DEFAULT_SAFETIES))
    ap.add_argument("--cut-safeties", default=None, help="the cut ensemble's safeties (default: --safeties)")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--workers", type=int, default=launcher.PARALLEL_RUNS)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    def floats(opt, text):
        try:
            return sorted(float(x) for x in text.split(","))
        except ValueError:
            ap.error(f"argument {opt}: a comma-separated list of numbers (got {text!r})")
    safeties = floats("--safeties", args.safeties)
    cut_safeties = floats("--cut-safeties", args.cut_safeties) if args.cut_safeties else safeties
    if args.seeds < 2:
        ap.error("argument --seeds: must be >= 2 (a standard error needs two packings)")
    if args.workers < 1:
        ap.error("argument --workers: must be >= 1")
    seeds = list(range(1, args.seeds + 1))
    specs = ([rest_spec(s, k) for s in safeties for k in seeds] +
             [cut_spec_at(s, k) for s in cut_safeties for k in seeds])
    out = Path(args.out)
    dirs = launcher.run_many(specs, workers=args.workers)
    summ = [read_summary(d).summary for d in dirs]
    n, m = len(safeties) * len(seeds), len(seeds)
    rest = {s: summ[i * m:(i + 1) * m] for i, s in enumerate(safeties)}
    cut = {s: [with_history_means(summ[n + i * m + j], dirs[n + i * m + j]) for j in range(m)]
           for i, s in enumerate(cut_safeties)}
    rows, chosen, _ = analyse(rest, cut, safeties)
    md = markdown(rows, chosen, seeds)
    print(md)
    atomic_write_json(out / "timestep.json", {"rows": rows, "chosen_timestep_safety": chosen, "seeds": seeds,
                                              "cut": CUT, "runs": [f"{d.parent.name}/{d.name}" for d in dirs],
                                              "rule": {"AGREE_Z": AGREE_Z, "AGREE_REL": AGREE_REL,
                                                       "REST_DRIFT_MAX": REST_DRIFT_MAX}})
    atomic_write_text(out / "timestep.md", md)


main = main_guard(_main, "python3 -m validation.timestep")

if __name__ == "__main__":
    raise SystemExit(main())
