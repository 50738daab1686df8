"""The demo: packing -> bonded specimen tests -> a cut, with a Markdown report.

    python3 -m slipcast.demo --out DIR [--preset tiny]

Every number in the report comes from the YADE runs it launches (cached by
spec hash, so a second run is instant).
"""
import argparse
import json
import time
from pathlib import Path

from slipcast.cli_util import main_guard
from slipcast.io import atomic_write_text


def _main(argv=None):
    ap = argparse.ArgumentParser(prog="slipcast.demo")
    ap.add_argument("--out", required=True)
    ap.add_argument("--preset", default="tiny", choices=["tiny", "quick"])
    args = ap.parse_args(argv)
    from calibration import suite
    from cutting.spec_build import cut_spec
    from slipcast import launcher, packing
    from slipcast.bond import load_params
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    print(f"[demo] 1/3 packing ({args.preset})", flush=True)
    pk_dir = launcher.run(packing.preset(args.preset, "compression"))
    pk = json.loads((pk_dir / packing.PACKING_JSON).read_text())
    print("[demo] 2/3 calibration tests (biaxial, UCS, tension, bending)", flush=True)
    bond = load_params(suite.DEFAULT_PARAMS)
    macro, dirs = suite.run_suite(args.preset, bond, quiet=False)
    rows = suite.macro_table(macro, suite.load_card(suite.DEFAULT_CARD))
    print("[demo] 3/3 orthogonal cut", flush=True)
    # 120 m/min: at much higher speeds the impact stress rho c v alone breaks bonds
    cut_dir = launcher.run(cut_spec(args.preset, feed_mm=0.025 if args.preset == "tiny" else 0.05,
                                    speed_m_min=120.0, duration_ms=0.1 if args.preset == "tiny" else None),
                           quiet=False)
    cut = json.loads((cut_dir / "summary.json").read_text())
    lines = ["# slipcast demo report", "",
             f"Preset `{args.preset}`; wall time {time.time() - t0:.0f} s (cached runs are reused).", "",
             "## Packing", "",
             f"{pk['n_particles']} particles, porosity {pk['porosity']:.4f}, mean coordination "
             f"{pk['mean_coordination']:.2f}; locked-in contact stress before bonding "
             f"{pk['residual_contact_stress_Pa'] / 1e6:.0f} MPa ({pk['residual_stress_over_strength']:.1f} x the "
             "SCFS tensile strength; removed from the contact geometry at bonding).", "",
             "## Macro-properties (shipped flat-joint-like parameters) vs the SCFS card", "",
             "| property | achieved | target | error |", "|---|---|---|---|"]
    for r in rows:
        err = "" if r["relative_error"] is None else f"{100 * r['relative_error']:+.0f} %"
        lines.append(f"| {r['property']} | {r['achieved']:.4g} | {'' if r['target'] is None else r['target']} | {err} |")
    lines += [""]
    for name, d in dirs.items():
        lines += [f"### {name}", "", f"![{name} curve]({d / 'curve.png'})", f"![{name} specimen]({d / 'specimen.png'})", ""]
    lines += ["## Cut", "", f"h = {cut['feed_mm']} mm at {cut['speed_m_s']} m/s: Fc = {cut['Fc_mean_N_per_mm']:.2f} N/mm, "
              f"Ft = {cut['Ft_mean_N_per_mm']:.2f} N/mm, tensile cracks {100 * cut['tensile_fraction']:.0f} %, "
              f"{cut['n_chips']} chips, damage depth {cut['subsurface_damage_um']:.0f} um.", "",
              f"![forces]({cut_dir / 'forces.png'})", f"![snapshot]({cut_dir / 'snapshot_100.png'})", ""]
    atomic_write_text(out / "report.md", "\n".join(lines) + "\n")
    print(f"[demo] report: {out / 'report.md'}")


main = main_guard(_main, "slipcast.demo")

if __name__ == "__main__":
    raise SystemExit(main())
