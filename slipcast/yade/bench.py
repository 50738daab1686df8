"""The bench run in YADE: the cut's own loop (CutRecorder) timed against bare O.run
(the modes: cutting.bench)."""
from __future__ import annotations

import time

from cutting.bench import BenchSpec
from slipcast.errors import SimulationError
from .cut import CutRecorder, CutScene
from .stepping import advance, run_with_hook


def task(spec: BenchSpec, h):
    O = h.O
    cspec = spec.cut()
    if int(O.numThreads) != spec.threads:      # the hash must say what ran (the launcher profile sets threads)
        raise SimulationError(f"threads: the spec asks for {spec.threads}, YADE runs {O.numThreads} "
                              f"(launch with YadeProfile(threads={spec.threads}))")
    cs = CutScene(cspec, O)
    specimen = cs.sc
    advance(O, spec.warmup_steps)
    P = specimen.monitor_period
    n = spec.steps // P
    t0 = time.perf_counter()
    if spec.mode == "bare":
        O.run(spec.steps, True)
        steps = spec.steps
    else:
        recorder = CutRecorder(cspec, cs, h, max(1, n), O.time, check_cracks=spec.mode == "toolkit")
        recorder()
        run_with_hook(O, n * P, P, recorder)
        steps = n * P
    wall = time.perf_counter() - t0
    h.meta(particles=len(specimen.ids), steps=int(O.iter), seed=1)
    return {"mode": spec.mode, "preset": spec.preset, "n_particles": len(specimen.ids), "steps": steps,
            "wall_s": wall, "particle_steps_per_s": len(specimen.ids) * steps / wall, "dt_s": O.dt,
            "n_bonds": len(specimen.pairs), "cracks": specimen.monitor.n_total,
            "threads": int(O.numThreads), "monitor_period": int(P),
            "timestep_safety": spec.timestep_safety, "mass_scaling": cspec.mass_scaling}
