"""The demo: the whole pipeline on the shipped synthetic example campaign, one Markdown report.

    python3 -m cutting.demo --out DIR [--campaign examples/synthetic_tiny]
        [--library cutting/libraries/tiny] [--confirm-seeds 2]

1. packings (compression and cutting specimens) of the library's preset;
2. laboratory tests with the parameter set the library was cut with (the SCFS card
   calibrated at that preset, ``make calibrate-tiny``) on the fit's own packing seeds:
   the macro-properties beside the card and the fit's tolerance;
3. the measured campaign (synthetic: ``make example-campaign``, made from this project's
   DEM cuts on packings of its own with an effect it does not declare; the answer file
   beside it is NOT read here) through :mod:`cutting.pipeline` on the shipped effect
   library: updating, the noise-aware test of every candidate, detection limits, and the
   found effect re-cut in DEM on the model seeds (errors before and after from those cuts);
4. ``report.md`` with every figure copied next to it.

Every number in the report comes from the YADE runs it launches or from the committed
library's rows (cached by spec hash, so a second run is instant).
"""
import json
import shutil
import time
from pathlib import Path

from slipcast.cli_util import OneLineParser, count_at_least_zero, main_guard
from slipcast.cli_util import check_outputs
from slipcast.io import atomic_write_text

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "examples" / "synthetic_tiny"
LIBRARY = REPO / "cutting" / "libraries" / "tiny"
#: the laboratory tests run on the calibration's own packing seeds 1..LAB_SEEDS (make
#: calibrate-tiny fits the mean of 3), so the demo shows what the fit reached
LAB_SEEDS = 3
#: the found effect is re-cut on this many model seeds, paired with the updated baseline on the
#: same seeds (every cut the library does not hold, tests at one condition sharing a cut: at
#: most 2 feeds x 2 arms = 4 cuts a seed, ~200 s for two at a time here). One seed keeps
#: `make demo` within 10 min on 2 cores; the report puts the library's all-seed interpolated
#: errors beside them, and `cutting loop --confirm-seeds N` takes more
CONFIRM_SEEDS = 1


def _fig(src, figs, name):
    """Copy a figure next to the report; return its relative path."""
    figs.mkdir(parents=True, exist_ok=True)
    dst = figs / name
    shutil.copyfile(src, dst)
    return f"{figs.name}/{name}"


def _main(argv=None):
    ap = OneLineParser(prog="cutting.demo")
    ap.add_argument("--out", required=True)
    ap.add_argument("--campaign", default=str(EXAMPLE))
    ap.add_argument("--library", default=str(LIBRARY))
    ap.add_argument("--confirm-seeds", type=count_at_least_zero, default=CONFIRM_SEEDS)
    args = ap.parse_args(argv)
    from calibration import suite
    from slipcast import launcher, packing
    from . import pipeline
    from .library import bond_of, load as load_library
    from .spec_build import cutting_packing
    out = Path(args.out)
    t0 = time.time()

    def say(msg):
        print(f"[demo {time.time() - t0:6.0f} s] {msg}", flush=True)

    # the library, the campaign, its histories and the output place: checked before any run
    design, lib_rows = load_library(args.library)
    preset, bond = design.preset, bond_of(design)
    plan = pipeline.plan(args.campaign, preset, params=design.params and str(REPO / design.params), log=say,
                         library=args.library, confirm_seeds=args.confirm_seeds)
    check_outputs(out)
    out.mkdir(parents=True, exist_ok=True)
    say(f"1/4 packings ({preset})")
    pk_dir = launcher.run(packing.preset(preset, "compression"))
    launcher.run(cutting_packing(preset))
    pk = json.loads((pk_dir / packing.PACKING_JSON).read_text())
    say(f"2/4 laboratory tests with {design.params or 'the shipped set'} on seeds 1-{LAB_SEEDS} (two at a time)")
    mean, std, dirs = suite.run_ensemble(preset, bond, LAB_SEEDS)
    lab = suite.macro_table(mean, suite.load_card(suite.DEFAULT_CARD))
    say(f"3/4 the campaign on the effect library {args.library} ({len(lib_rows)} cuts): updating, the test, "
        f"confirmation cuts on {args.confirm_seeds} model seeds")
    res = pipeline.execute(plan, out / "loop")
    say("4/4 report")
    lines = report_lines(args, time.time() - t0, pk, design, lib_rows, lab, std, dirs[1], plan, res["report"],
                         out / "figures", out)
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
    say(f"report: {out / 'report.md'}")


def _lab_lines(design, lab, std, dirs, figs):
    from calibration.fit import DEFAULT_TOLERANCE
    lines = [f"## Macro-properties ({design.params or 'the shipped set'}) vs the SCFS card", "",
             f"Mean +- seed-to-seed SD of packing seeds 1-{LAB_SEEDS} (the fit's own seeds); the fit stops at "
             f"{100 * DEFAULT_TOLERANCE:.0f} % on every target it has a parameter for.", "",
             "| property | achieved | +- SD | target | error | within the fit's tolerance |", "|---|---|---|---|---|---|"]
    for r in lab:
        err = r["relative_error"]
        within = "" if err is None else ("yes" if abs(err) <= DEFAULT_TOLERANCE else "no")
        lines.append(f"| {r['property']} | {r['achieved']:.4g} | {std.get(r['property'], float('nan')):.2g} | "
                     f"{'' if r['target'] is None else r['target']} | "
                     f"{'' if err is None else f'{100 * err:+.1f} %'} | {within} |")
    lines += ["", "The flat-joint-like set has no parameter of its own for the modulus of rupture: the fit "
              "reaches E, nu, UCS and T, and MOR is what the bending test then gives.", ""]
    for name, d in dirs.items():
        d = Path(d)
        lines += [f"### {name} (seed 1)", "", f"![{name} curve]({_fig(d / 'curve.png', figs, f'{name}_curve.png')})",
                  f"![{name} specimen]({_fig(d / 'specimen.png', figs, f'{name}_specimen.png')})", ""]
    return lines


def _loop_lines(rep, figs, out):
    from .library_loop import error_row as row, null_source
    lines = ["## Updating and the loop", "", f"**Verdict:** {rep['verdict']}", "", f"{rep['strength_update']}.", ""]
    for e in rep["effects_found"]:
        lines.append(f"**Effect found:** {e['name']}, {e['parameter']} = {e['value']:.3g} {e['unit']} "
                     f"(95 % interval {e['ci_low']:.3g} to {e['ci_high']:.3g}), evidence {e['evidence']:.1f} "
                     f"against a threshold of {rep['threshold']:.1f}, p = {e['p_value']:.3f}.")
    lines += ["", "Errors (MAPE over the campaign's tests; held-out: each test predicted with the strength fitted "
              "on the others) from " + rep["errors_from"] + ":", "",
              "| | Fc MAPE % | Ft MAPE % | Fc held-out % | Ft held-out % |", "|---|---|---|---|---|",
              row("before", rep["baseline"]), row("after", rep["after"])]
    if rep.get("library_errors"):
        lines += [row("before (library interpolation, all model seeds)", rep["library_errors"]["baseline"]),
                  row("after (library interpolation, all model seeds)", rep["library_errors"]["after"])]
    lines += ["", f"{rep['dem_cuts']} new DEM cuts for the confirmation (a cut the library holds is not cut again).",
              "", "Every candidate (detection limit: the smallest value this campaign's design detects with 80 % "
              "power against the library's noise):", "",
              "| candidate | estimate | 95 % interval | evidence | p | detection limit | call |",
              "|---|---|---|---|---|---|---|"]
    for c in rep["candidates"]:
        lines.append(f"| {c['name']} | {c['value']:.3g} | {c['ci_low']:.3g} to {c['ci_high']:.3g} | "
                     f"{c['evidence']:.2f} | {c['p_value']:.3f} | {c['detection_limit']:.3g} | {c['call']} |")
    lines += ["", f"Threshold {rep['threshold']:.2f}: at most {rep['alpha']:g} false alarms per campaign over all "
              f"candidates ({null_source(rep)}); chi2/dof of the final model "
              f"{rep['chi2_per_dof']:.2f}" + (f" ({rep['chi2_flag']})" if rep["chi2_flag"] else "") + ".", "",
              f"![residuals]({_fig(out / 'loop' / 'residual_vs_feed.png', figs, 'residual_vs_feed.png')})",
              f"![evidence]({_fig(out / 'loop' / 'evidence.png', figs, 'evidence.png')})", ""]
    after = (rep.get("confirmation_runs") or {}).get("after") or []
    if after and (Path(after[0]) / "forces.png").is_file():
        lines += ["A confirmation cut (the found effect at its estimate, first model seed):", "",
                  f"![forces]({_fig(Path(after[0]) / 'forces.png', figs, 'confirmation_cut_forces.png')})", ""]
    return lines


def report_lines(args, wall_s, pk, design, lib_rows, lab, std, lab_dirs, plan, rep, figs, out):
    """report.md's lines, figures copied into *figs*: section after section."""
    lines = ["# slipcast demo report", "",
             f"Preset `{design.preset}`; wall time {wall_s:.0f} s (cached runs are reused); "
             f"{rep['dem_cuts']} new DEM cuts in the loop.", "",
             "## Packing", "",
             f"{pk['n_particles']} particles, porosity {pk['porosity']:.4f}, mean coordination "
             f"{pk['mean_coordination']:.2f}; locked-in contact stress before bonding "
             f"{pk['residual_contact_stress_Pa'] / 1e6:.0f} MPa ({pk['residual_stress_over_strength']:.1f} x the "
             "SCFS tensile strength; removed from the contact geometry at bonding).", ""]
    lines += _lab_lines(design, lab, std, lab_dirs, figs)
    arms = ", ".join(a.name for a in design.arms)
    lines += ["## The effect library", "",
              f"`{args.library}`: {len(lib_rows)} cuts, arms {arms} x h {', '.join(f'{f:g}' for f in design.feeds_mm)} mm "
              f"x model seeds {min(design.seeds)}-{max(design.seeds)} (the same packings in every arm: each "
              f"signature is a paired difference); {design.speed_m_min:g} m/min, {design.duration_ms:g} ms cuts. "
              "`make effect-library` regenerates it.", "",
              "## Measured campaign", "",
              f"`{args.campaign}` — {plan.campaign['meta'].get('notes', '')}", "",
              "| test | h mm | cut order | Fc meas N | +- | Ft meas N | +- |", "|---|---|---|---|---|---|---|"]
    order = {t["test_id"]: t.get("cut_order", "") for t in plan.tests}
    for r in rep["per_test"]:
        lines.append(f"| {r['test_id']} | {r['feed_mm']:g} | {order[r['test_id']]} | {r['Fc_N_measured']:.2f} | "
                     f"{r['Fc_se_N_measured']:.2f} | {r['Ft_N_measured']:.2f} | {r['Ft_se_N_measured']:.2f} |")
    lines += ["", "(+-: the standard error of the mean from the record itself, batch means over its steady part.)", ""]
    lines += _loop_lines(rep, figs, out)
    lines += ["The campaign is synthetic; what was hidden in it is written in the answer file beside it "
              "(`examples/synthetic_tiny.answer.json`), which neither the loop nor this demo reads.", ""]
    return lines


main = main_guard(_main, "cutting.demo")

if __name__ == "__main__":
    raise SystemExit(main())
