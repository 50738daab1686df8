"""The demo: the whole pipeline on the shipped synthetic example campaign, one Markdown report.

    python3 -m cutting.demo --out DIR [--preset tiny] [--campaign examples/synthetic_tiny]

1. packings (compression and cutting specimens);
2. parameters: the fitted set when ``calibration/params/fitted.json`` exists,
   the shipped flat-joint-like set otherwise; the four laboratory tests give
   their macro-properties beside the SCFS card;
3. the measured campaign (synthetic: made by ``python3 -m cutting synth``
   from this project's DEM cuts with an effect it does not declare; the
   answer file beside it is NOT read here) through cutting.pipeline: reference cuts,
   measured vs simulated, model updating and the residual loop;
4. ``report.md`` with every figure copied next to it.

Every number in the report comes from the YADE runs it launches (cached by
spec hash, so a second run is instant).  The demo runs at tiny scale: at
quick scale one cut takes ~20 min on this 2-core machine.
"""
import json
import shutil
import time
from pathlib import Path

from slipcast.cli_util import OneLineParser, main_guard
from slipcast.cli_util import check_outputs
from slipcast.io import atomic_write_text
from slipcast.packing import PRESETS

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "synthetic_tiny"
#: the example campaign's cut settings (its answer file records the same ones)
EXAMPLE_CUT = {"duration_ms": 0.1, "timestep_safety": 1.0}
#: the demo's loop budget: one effect, one refinement pass (the full loop allows more)
DEMO_LOOP = {"max_effects": 1, "refine_passes": 1}


def _fig(src, figs, name):
    """Copy a figure next to the report; return its relative path."""
    figs.mkdir(parents=True, exist_ok=True)
    dst = figs / name
    shutil.copyfile(src, dst)
    return f"{figs.name}/{name}"


def _main(argv=None):
    ap = OneLineParser(prog="cutting.demo")
    ap.add_argument("--out", required=True)
    ap.add_argument("--preset", default="tiny", choices=PRESETS[:2])    # a paper-scale demo would take days
    ap.add_argument("--campaign", default=str(EXAMPLE))
    args = ap.parse_args(argv)
    from calibration import suite
    from slipcast import launcher, packing
    from slipcast.bond import load_params
    from . import pipeline
    from .spec_build import cutting_packing, default_params
    out = Path(args.out)
    t0 = time.time()

    def say(msg):
        print(f"[demo {time.time() - t0:6.0f} s] {msg}", flush=True)

    # the campaign, its histories, every reference cut and the output place: checked before any run
    params = default_params()
    plan = pipeline.plan(args.campaign, args.preset, params=params, log=say, **EXAMPLE_CUT)
    check_outputs(out)
    out.mkdir(parents=True, exist_ok=True)
    say(f"1/4 packings ({args.preset})")
    pk_dir = launcher.run(packing.preset(args.preset, "compression"))
    launcher.run(cutting_packing(args.preset))
    pk = json.loads((pk_dir / packing.PACKING_JSON).read_text())
    say(f"2/4 laboratory tests with {params.relative_to(REPO)} (two at a time)")
    macro, dirs = suite.run_suite(args.preset, load_params(params), quiet=False)
    lab = suite.macro_table(macro, suite.load_card(suite.DEFAULT_CARD))
    say("3/4 the campaign: reference cuts, measured vs simulated, updating and the residual loop")
    res = pipeline.execute(plan, out / "loop", **DEMO_LOOP)
    say("4/4 report")
    lines = report_lines(args, time.time() - t0, pk, params, lab, dirs, plan, res, out / "figures", out)
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
    say(f"report: {out / 'report.md'}")


def report_lines(args, wall_s, pk, params, lab, dirs, plan, res, figs, out):
    """report.md's lines, figures copied into *figs*.  Long because it is one template of the
    report, section after section; each section is a few lines of it."""
    rep, ref, scatter = res["report"], res["reference"], res["scatter"]
    cmp_rows, cmp_metrics = res["comparison"]
    lines = ["# slipcast demo report", "",
             f"Preset `{args.preset}`; wall time {wall_s:.0f} s (cached runs are reused); "
             f"{rep['dem_cuts']} new DEM cuts.", "",
             "## Packing", "",
             f"{pk['n_particles']} particles, porosity {pk['porosity']:.4f}, mean coordination "
             f"{pk['mean_coordination']:.2f}; locked-in contact stress before bonding "
             f"{pk['residual_contact_stress_Pa'] / 1e6:.0f} MPa ({pk['residual_stress_over_strength']:.1f} x the "
             "SCFS tensile strength; removed from the contact geometry at bonding).", "",
             f"## Macro-properties ({params.name}) vs the SCFS card", "",
             "| property | achieved | target | error |", "|---|---|---|---|"]
    for r in lab:
        err = "" if r["relative_error"] is None else f"{100 * r['relative_error']:+.0f} %"
        lines.append(f"| {r['property']} | {r['achieved']:.4g} | {'' if r['target'] is None else r['target']} | {err} |")
    lines += [""]
    for name, d in dirs.items():
        lines += [f"### {name}", "", f"![{name} curve]({_fig(d / 'curve.png', figs, f'{name}_curve.png')})",
                  f"![{name} specimen]({_fig(d / 'specimen.png', figs, f'{name}_specimen.png')})", ""]
    lines += ["## Measured campaign", "",
              f"`{args.campaign}` — {plan.campaign['meta'].get('notes', '')}", "",
              "Before updating (reference cuts, shipped/fitted parameters):", "",
              "| test | h mm | Fc meas N | Fc sim N | Fc err % | Ft meas N | Ft sim N | Ft err % |",
              "|---|---|---|---|---|---|---|---|"]
    feeds = {t["test_id"]: t["feed_mm"] for t in plan.tests}
    for r in cmp_rows:
        lines.append(f"| {r['test_id']} | {feeds[r['test_id']]} | {r['Fc_N_measured']:.2f} | {r['Fc_N_simulated']:.2f} | "
                     f"{r['Fc_N_error_pct']:+.0f} | {r['Ft_N_measured']:.2f} | {r['Ft_N_simulated']:.2f} | "
                     f"{r['Ft_N_error_pct']:+.0f} |")
    lines += ["", f"Fc MAPE {cmp_metrics['Fc_mape']:.1f} % (max {cmp_metrics['Fc_max_pct']:.0f} %), "
              f"Ft MAPE {cmp_metrics['Ft_mape']:.1f} % (max {cmp_metrics['Ft_max_pct']:.0f} %).", ""]
    first = plan.tests[0]["test_id"]
    lines += [f"![forces of {first}]({_fig(Path(ref[first]['run_dir']) / 'forces.png', figs, 'reference_cut_forces.png')})",
              f"![snapshot]({_fig(Path(ref[first]['run_dir']) / 'snapshot_100.png', figs, 'reference_cut_snapshot.png')})",
              "", "## Updating and the loop", "", f"**Verdict:** {rep['verdict']}", "",
              f"Strength scale after updating: {rep['strength_scale']:.3f} (sigma_c and c x s).", "",
              f"The model's own packing scatter (the reference cuts on {plan.scatter_seeds} packing seeds, relative "
              f"std of a mean force): Fc {100 * scatter['Fc']:.0f} %, Ft {100 * scatter['Ft']:.0f} %; it is added to "
              "the residual's standard error, so that a model noisier than the data is not read as a missing effect.",
              "",
              "| | Fc MAPE % | Ft MAPE % | Fc held-out % | Ft held-out % |", "|---|---|---|---|---|",
              f"| after updating only | {rep['baseline']['Fc_mape']:.1f} | {rep['baseline']['Ft_mape']:.1f} | "
              f"{rep['baseline']['held_out']['Fc_mape']:.1f} | {rep['baseline']['held_out']['Ft_mape']:.1f} |",
              f"| after the loop | {rep['after']['Fc_mape']:.1f} | {rep['after']['Ft_mape']:.1f} | "
              f"{rep['after']['held_out']['Fc_mape']:.1f} | {rep['after']['held_out']['Ft_mape']:.1f} |", ""]
    for e in rep["effects_found"]:
        lines.append(f"- effect found: {e['name']}, {e['parameter']} = {e['value']:.4g} {e['unit']} "
                     f"(95 % CI {e['ci_low']:.4g} to {e['ci_high']:.4g}), evidence dAIC {e['evidence']:.1f}")
    lines += ["", f"![residuals]({_fig(out / 'loop' / 'residual_vs_feed.png', figs, 'residual_vs_feed.png')})", "",
              "The campaign is synthetic; what was hidden in it is written in the answer file beside it "
              "(`examples/synthetic_tiny.answer.json`), which neither the loop nor this demo reads.", ""]
    return lines


main = main_guard(_main, "cutting.demo")

if __name__ == "__main__":
    raise SystemExit(main())
