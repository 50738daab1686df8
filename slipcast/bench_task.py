"""Benchmark runs inside YADE: the toolkit's cut loop vs a bare YADE loop, same engines.

Modes (each on a fresh cut scene of the given preset, same spec):
  bare      O.run(steps) with the cut's engines, no Python in the loop
  toolkit   the cutting run's loop: one O.run with a PyRunner hook every monitor
            period: crack monitor, tool forces and position recorded
  nomonitor the toolkit loop without the crack monitor (its overhead)
Reports particle-steps per second.
"""
from __future__ import annotations

import dataclasses
import time

from slipcast.spec import Spec, require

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
        require(self.preset in ("tiny", "quick", "paper"), "preset", "must be tiny, quick or paper")
        require(self.mode in MODES, "mode", f"must be one of {MODES}")
        require(self.steps > 0 and self.warmup_steps >= 0, "steps", "must be > 0")
        require(self.threads >= 1, "threads", f"must be >= 1 (got {self.threads})")


def task(spec: BenchSpec, h):
    from cutting.run import CutScene
    from cutting.spec_build import cut_spec
    from slipcast.engine import advance
    O = h.O
    cspec = cut_spec(spec.preset, feed_mm=0.1 * (0.2 if spec.preset == "tiny" else 1.0), speed_m_min=60.0)
    cspec = cspec.replace(timestep_safety=spec.timestep_safety)
    if int(O.numThreads) != spec.threads:      # the hash must say what ran (the launcher profile sets threads)
        from slipcast.errors import SimulationError
        raise SimulationError(f"threads: the spec asks for {spec.threads}, YADE runs {O.numThreads} "
                              f"(launch with YadeProfile(threads={spec.threads}))")
    cs = CutScene(cspec, O)
    sc = cs.sc
    advance(O, spec.warmup_steps)
    rows = []
    t0 = time.perf_counter()
    if spec.mode == "bare":
        O.run(spec.steps, True)
    else:
        from slipcast.engine import run_with_hook
        P = sc.monitor_period
        n = spec.steps // P

        def hook():
            if spec.mode == "toolkit":
                sc.monitor.check()
            fx, fy = cs.tool_force()
            rows.append((O.time, fx, fy, sc.monitor.n_tensile, sc.monitor.n_shear, cs.tool_x()))
        run_with_hook(O, n * P, P, hook)
    wall = time.perf_counter() - t0
    steps = spec.steps if spec.mode == "bare" else (spec.steps // sc.monitor_period) * sc.monitor_period
    h.meta(particles=len(sc.ids), steps=int(O.iter), seed=1)
    return {"mode": spec.mode, "preset": spec.preset, "n_particles": len(sc.ids), "steps": steps,
            "wall_s": wall, "particle_steps_per_s": len(sc.ids) * steps / wall, "dt_s": O.dt,
            "n_bonds": len(sc.pairs), "cracks": sc.monitor.n_total,
            "threads": int(O.numThreads), "monitor_period": int(sc.monitor_period),
            "timestep_safety": spec.timestep_safety, "mass_scaling": cspec.mass_scaling}
