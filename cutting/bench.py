"""make bench: the cut's own loop vs bare YADE, crack-monitor overhead, genesis times,
paper-scale estimate.

    python3 -m cutting.bench --out bench [--paper] [--steps N]

A bench run (BenchSpec) cuts, on a fresh cut scene of the given preset, in one of three modes:
  bare      O.run(steps) with the cut's engines, no Python in the loop
  toolkit   the cut's own loop (slipcast.yade.cut.CutRecorder under run_with_hook): crack
            monitor, tool forces and position, snapshots, state checks, progress
  nomonitor the same recorder with the crack check switched off (the monitor's overhead)
and reports particle-steps per second.

Writes bench/bench.json.  Runs are interleaved (bare, toolkit, nomonitor,
repeated) so machine noise hits all modes alike; the best of the repeats is
kept for each mode.  The paper-scale 1 ms wall time is extrapolated from the
measured particle-steps/s and the step count 1 ms needs at the cut's dt,
unless a full paper cut has been run (then its provenance wall time is used).
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from slipcast import launcher
from slipcast.cli_util import OneLineParser, check_outputs, count_at_least_one, main_guard
from slipcast.io import atomic_write_json
from slipcast.packing import PRESETS
from slipcast.results import read_summary
from slipcast.spec import Spec, require
from slipcast.tasks import register
from .spec_build import cutting_packing

MODES = ("bare", "toolkit", "nomonitor")


@dataclasses.dataclass(frozen=True)
class BenchSpec(Spec):
    KIND = "bench"
    preset: str = "quick"
    mode: str = "bare"
    steps: int = 5000
    warmup_steps: int = 500
    timestep_safety: float = 0.5
    repeat: int = 0   # part of the hash only: lets a benchmark be re-measured
    #: OpenMP threads of the YADE process (the launcher's profile sets them; recorded in the hash)
    threads: int = 1

    def check(self):
        require(self.preset in PRESETS, "preset", f"must be one of {', '.join(PRESETS)} (got {self.preset!r})")
        require(self.mode in MODES, "mode", f"must be one of {MODES}")
        require(self.steps > 0 and self.warmup_steps >= 0, "steps", "must be > 0")
        require(self.threads >= 1, "threads", f"must be >= 1 (got {self.threads})")

    def cut(self):
        """The cut the bench runs: 60 m/min, h 0.1 mm (0.02 mm at tiny scale)."""
        from .spec_build import cut_spec
        feed_mm = 0.1 * (0.2 if self.preset in ("tiny", "tiny_long") else 1.0)
        return cut_spec(self.preset, feed_mm=feed_mm, speed_m_min=60.0).replace(timestep_safety=self.timestep_safety)

    def requires(self):
        return (self.cut().packing,)


register(BenchSpec, "slipcast.yade.bench:task")


REPEATS = 2


def measure(preset, steps, warmup, modes=("bare", "toolkit", "nomonitor"), threads=1):
    best = {}
    profile = launcher.YadeProfile(threads=threads)
    for rep in range(REPEATS):
        for mode in modes:
            d = launcher.run(BenchSpec(preset=preset, mode=mode, steps=steps, warmup_steps=warmup, repeat=rep,
                                       threads=threads), quiet=True, force=True, profile=profile)
            r = read_summary(d).summary
            if mode not in best or r["particle_steps_per_s"] > best[mode]["particle_steps_per_s"]:
                best[mode] = r
    return best


def _main(argv=None):
    ap = OneLineParser(prog="cutting.bench")
    ap.add_argument("--out", default="bench")
    ap.add_argument("--steps", type=count_at_least_one, default=4000)
    ap.add_argument("--paper", action="store_true", help="also measure paper scale (slower)")
    args = ap.parse_args(argv)
    out = check_outputs(Path(args.out))        # before any run
    res = {}
    for preset in ("quick",) + (("paper",) if args.paper else ()):
        b = measure(preset, args.steps, 500)
        res[preset] = b
        print(f"{preset}: bare {b['bare']['particle_steps_per_s']:.3g}  toolkit {b['toolkit']['particle_steps_per_s']:.3g}"
              f"  no-monitor {b['nomonitor']['particle_steps_per_s']:.3g} particle-steps/s", flush=True)
    gen = {}
    for preset in PRESETS:
        d = launcher.run(cutting_packing(preset), quiet=True)
        prov = read_summary(d).provenance
        gen[preset] = {"wall_s": prov["wall_s"], "particles": prov.get("particles")}
    q = res["quick"]
    summary = {
        "quick_toolkit_over_bare": q["toolkit"]["particle_steps_per_s"] / q["bare"]["particle_steps_per_s"],
        "quick_monitor_overhead": 1 - q["toolkit"]["particle_steps_per_s"] / q["nomonitor"]["particle_steps_per_s"],
        "quick": q, "genesis": gen,
    }
    if "paper" in res:
        p = res["paper"]
        summary["paper_toolkit_over_bare"] = p["toolkit"]["particle_steps_per_s"] / p["bare"]["particle_steps_per_s"]
        steps_1ms = 1e-3 / p["toolkit"]["dt_s"]
        summary["paper_cut_wall_s"] = steps_1ms * p["toolkit"]["n_particles"] / p["toolkit"]["particle_steps_per_s"]
        summary["paper_cut_wall_s_is"] = "extrapolated from measured particle-steps/s x steps for 1 ms"
        t = p["toolkit"]
        summary["paper_settings"] = {k: t[k] for k in ("dt_s", "threads", "mass_scaling", "monitor_period",
                                                        "timestep_safety")}
        summary["paper"] = p
        # the one parallel setting left: two OpenMP threads in one process (toolkit loop)
        j2 = measure("paper", args.steps, 500, modes=("toolkit",), threads=2)["toolkit"]
        summary["paper_threads2"] = j2
        summary["paper_threads2_over_threads1"] = j2["particle_steps_per_s"] / t["particle_steps_per_s"]
        print(f"paper -j2: toolkit {j2['particle_steps_per_s']:.3g} particle-steps/s "
              f"({summary['paper_threads2_over_threads1']:.3f} x -j1, {j2['threads']} threads)", flush=True)
    from .paper_cut import measured_wall
    wall = measured_wall()
    if wall:                  # the complete paper cut, timed over the sittings that ran it
        summary["paper_cut_wall_s_measured"] = wall["wall_s_measured"]
        summary["paper_cut_wall_s_measured_is"] = (
            f"sum of the recorded segments of the paper cut ({wall['steps_measured']} of {wall['steps_total']} "
            "steps; examples/paper_cut/wall_time.json), each beside other jobs as recorded there")
        summary["paper_cut_wall"] = wall
    atomic_write_json(out / "bench.json", summary)
    print(json.dumps({k: v for k, v in summary.items() if not isinstance(v, dict)}, indent=1))


main = main_guard(_main, "cutting.bench")

if __name__ == "__main__":
    raise SystemExit(main())
