"""The YADE-process side of a run: progress, metadata, state checks, results.

Used by :mod:`slipcast.yade.entry` and by the tasks it calls.  The tagged stdout lines
(slipcast.results: ``@progress``, ``@meta``, ``@resumed``, ``@checkpoint``) are read by
:mod:`slipcast.launcher`.
"""
from __future__ import annotations

import math
import threading
from pathlib import Path

from slipcast import results
from slipcast.checkpoint import Checkpoint, Stopped
from slipcast.errors import SimulationError
from slipcast.io import atomic_write_json, atomic_write_csv


class Harness:
    def __init__(self, run_dir, O, spec_hash=""):
        self.run_dir = Path(run_dir)
        self.O = O
        #: set by the entry point's signal handler: save a checkpoint and stop at the next chance
        self.stop = threading.Event()
        self.checkpoint = Checkpoint(self.run_dir, spec_hash, stop_requested=self.stop.is_set)
        #: True once the task has asked for its checkpoint (it can save one when told to stop)
        self.checkpointing = False

    # -- checkpoints -----------------------------------------------------
    def resume_state(self):
        """The task's saved state (scene loaded into O) if the run has a checkpoint, else None.
        A task that calls this is one that checkpoints (:meth:`checkpoint_if_due`)."""
        self.checkpointing = True
        if not self.checkpoint.available():
            return None
        state = self.checkpoint.load(self.O)
        src = state["_resumed_from"]
        self.meta(resumed_from_step=src["step"])
        print(results.tagged(results.RESUMED_TAG, {"step": src["step"], "time": src["time_s"],
                                                    "saved_utc": src["saved_utc"]}), flush=True)
        return state

    def _save(self, state_fn):
        self.checkpoint.save(self.O, state_fn())
        print(results.tagged(results.CHECKPOINT_TAG, {"step": int(self.O.iter), "time": float(self.O.time)}),
              flush=True)

    def checkpoint_and_reload(self, state_fn, restore_fn):
        """A checkpoint on the step grid: save, then carry on from what was saved -- the scene
        loaded back from the file and the task's state through *restore_fn* -- exactly as a
        run resumed from it will.  (YADE's load is deterministic but does not reproduce the
        in-memory scene bit for bit, so a run that did not reload would part from one that
        resumed.)  Raises Stopped afterwards if the run was asked to stop."""
        self._save(state_fn)
        restore_fn(self.checkpoint.load(self.O))
        if self.stop.is_set():
            raise Stopped(f"stopped on request at step {self.O.iter}; checkpoint saved")

    def stop_if_requested(self):
        """Off the step grid: a stop request ends the run now; it resumes from the last grid checkpoint."""
        if self.stop.is_set():
            last = self.checkpoint.available()
            where = f"the checkpoint of step {last['step']}" if last else "the start (no checkpoint yet)"
            raise Stopped(f"stopped on request at step {self.O.iter}; a re-run resumes from {where}")

    def checkpoint_if_due(self, state_fn):
        """Save a checkpoint when one is due (wall time, or a stop request); raise Stopped
        after saving if the run was asked to stop.  Call with the simulation stopped."""
        if not self.checkpoint.due():
            return
        self._save(state_fn)
        if self.stop.is_set():
            raise Stopped(f"stopped on request at step {self.O.iter}; checkpoint saved")

    # -- reporting -------------------------------------------------------
    def progress(self, step, time_s, name, value, fraction, particles=None):
        p = {"step": int(step), "time": float(time_s), "name": name, "value": float(value),
             "fraction": float(fraction)}
        if particles:
            p["particles"] = int(particles)
        print(results.tagged(results.PROGRESS_TAG, p), flush=True)

    def meta(self, **kw):
        print(results.tagged(results.META_TAG, kw), flush=True)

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
    def write_history(self, columns, rows, name=results.HISTORY_FILE):
        atomic_write_csv(self.run_dir / name, columns, rows)

    def write_summary(self, summary: dict):
        atomic_write_json(self.run_dir / results.SUMMARY_FILE, summary)
