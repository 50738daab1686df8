"""The YADE-process side of a run: progress, metadata, state checks, results.

Used by ``yade_scripts/run.py`` (the thin entry point) and by the tasks it
calls.  Lines tagged ``@progress``/``@meta``/``@error`` on stdout are read by
:mod:`slipcast.launcher`.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from .errors import SimulationError
from .io import atomic_write_json, atomic_write_csv


class Harness:
    def __init__(self, run_dir, O):
        self.run_dir = Path(run_dir)
        self.O = O

    # -- reporting -------------------------------------------------------
    def progress(self, step, time_s, name, value, fraction):
        print("@progress " + json.dumps({"step": int(step), "time": float(time_s), "name": name,
                                         "value": float(value), "fraction": float(fraction)}), flush=True)

    def meta(self, **kw):
        print("@meta " + json.dumps(kw, default=float), flush=True)

    # -- sanity ----------------------------------------------------------
    def check_state(self, ids, v_max):
        """Raise if a particle position is NaN or any speed exceeds *v_max*.

        *v_max* is the P-wave speed of the material: a particle moving faster
        than elastic waves is numerical instability (runaway kinetic energy).
        """
        O = self.O
        for i in ids:
            s = O.bodies[i].state
            p, v = s.pos, s.vel
            if not (math.isfinite(p[0]) and math.isfinite(p[1])):
                raise SimulationError(f"NaN position of particle {i} at step {O.iter}")
            if v.norm() > v_max:
                raise SimulationError(f"runaway kinetic energy: particle {i} at {v.norm():.3g} m/s "
                                      f"> P-wave speed {v_max:.3g} m/s at step {O.iter}")

    # -- results ---------------------------------------------------------
    def write_history(self, columns, rows, name="history.csv"):
        atomic_write_csv(self.run_dir / name, columns, rows)

    def write_summary(self, summary: dict):
        atomic_write_json(self.run_dir / "summary.json", summary)
