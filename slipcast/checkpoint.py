"""Checkpoints of a running simulation, inside its run directory.

A checkpoint is a folder ``<run_dir>/checkpoint/``: the YADE scene
(``scene.yade.gz``, YADE's binary archive: doubles saved exactly), the task's
own Python state (``state.pkl``: histories so far, crack monitor, counters)
and ``meta.json`` (spec hash, step, simulated time, when it was written).  It
is written into a temporary folder and renamed into place, so a run killed
while saving keeps its previous checkpoint.  A completed run keeps none
(:meth:`Checkpoint.clear`, called by the entry point after summary.json).

When checkpoints are taken is a run control, not part of the spec (it does
not change what is computed): every :data:`DEFAULT_EVERY_S` of wall time
(``SLIPCAST_CHECKPOINT_S`` in the environment overrides it; 0 switches it off),
and whenever the run is asked to stop (SIGTERM / SIGHUP / SIGINT, see
``slipcast/yade/entry.py``).
"""
from __future__ import annotations

import json
import os
import pickle
import shutil
import time
from pathlib import Path

from .io import atomic_write_json

#: wall time between checkpoints: a paper-scale scene (~10 000 particles) saves in about a
#: second, so every 5 minutes costs < 1 % and loses at most 5 minutes of an interrupted run
DEFAULT_EVERY_S = 300.0
ENV_EVERY = "SLIPCAST_CHECKPOINT_S"
DIR_NAME = "checkpoint"
SCENE_FILE = "scene.yade.gz"
STATE_FILE = "state.pkl"
META_FILE = "meta.json"
#: exit status of a YADE process that stopped on request after writing a checkpoint
#: (EX_TEMPFAIL: "try again", which is what resuming does)
EXIT_STOPPED = 75


class Stopped(Exception):
    """Raised in the YADE process when the run was asked to stop and has saved a checkpoint."""


def every_s_from_env() -> float:
    raw = os.environ.get(ENV_EVERY)
    if raw is None:
        return DEFAULT_EVERY_S
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"{ENV_EVERY} must be a number of seconds (got {raw!r})") from None
    return value


def valid_meta(run_dir, spec_hash):
    """The checkpoint's meta dict if *run_dir* holds a complete checkpoint of *spec_hash*, else None."""
    for name in (DIR_NAME, DIR_NAME + ".old"):
        d = Path(run_dir) / name
        try:
            meta = json.loads((d / META_FILE).read_text())
        except (OSError, ValueError):
            continue
        if meta.get("hash") == spec_hash and (d / SCENE_FILE).is_file() and (d / STATE_FILE).is_file():
            return {**meta, "dir": str(d)}
    return None


class Checkpoint:
    """Save and restore one run's state (used inside the YADE process)."""

    def __init__(self, run_dir, spec_hash, every_s=None, stop_requested=None):
        self.run_dir = Path(run_dir)
        self.hash = spec_hash
        self.every_s = every_s_from_env() if every_s is None else float(every_s)
        self.stop_requested = stop_requested or (lambda: False)
        self.last_save = time.monotonic()
        self.n_saved = 0

    @property
    def dir(self) -> Path:
        return self.run_dir / DIR_NAME

    def available(self):
        return valid_meta(self.run_dir, self.hash)

    def due(self) -> bool:
        if self.stop_requested():
            return True
        return self.every_s > 0 and time.monotonic() - self.last_save >= self.every_s

    def save(self, O, state: dict):
        tmp = self.run_dir / f"{DIR_NAME}.tmp-{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
        O.save(str(tmp / SCENE_FILE))
        with open(tmp / STATE_FILE, "wb") as fh:
            pickle.dump(state, fh, protocol=pickle.HIGHEST_PROTOCOL)
            fh.flush()
            os.fsync(fh.fileno())
        atomic_write_json(tmp / META_FILE, {"hash": self.hash, "step": int(O.iter), "time_s": float(O.time),
                                            "saved_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
        old = self.run_dir / (DIR_NAME + ".old")
        if old.exists():
            shutil.rmtree(old)
        if self.dir.exists():
            self.dir.rename(old)
        tmp.rename(self.dir)
        if old.exists():
            shutil.rmtree(old)
        self.last_save = time.monotonic()
        self.n_saved += 1

    def load(self, O) -> dict:
        """Load the latest checkpoint into scene *O*; return the task's state."""
        meta = self.available()
        d = Path(meta["dir"])
        O.load(str(d / SCENE_FILE))
        with open(d / STATE_FILE, "rb") as fh:
            state = pickle.load(fh)
        return {**state, "_resumed_from": meta}

    def clear(self):
        for name in (DIR_NAME, DIR_NAME + ".old"):
            shutil.rmtree(self.run_dir / name, ignore_errors=True)
        for p in self.run_dir.glob(f"{DIR_NAME}.tmp-*"):
            shutil.rmtree(p, ignore_errors=True)
