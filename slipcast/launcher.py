"""Run one simulation in its own YADE process and leave a run directory.

"What to run" (a spec + a task name) is split from "how to launch YADE here"
(:class:`YadeProfile`).  YADE runs in module mode: Debian's python3 with YADE's
py folder on PYTHONPATH; it opens no socket (the ``yade`` launcher opens a
telnet console and an XMLRPC server on all interfaces).

Run directory ``<root>/<kind>/<hash>/`` (or a given folder)::

    spec.json        written first: kind, hash, spec
    log.txt          the child's stdout+stderr
    history.csv      time histories (task-specific columns, units in names)
    summary.json     the task's results
    *.png            figures
    provenance.json  written last, atomically: status "complete", git commit,
                     YADE version, command, seed, start/end, wall time, steps,
                     particles

A run is complete iff provenance.json says so and its hash matches the spec:
a complete run is reused (``force`` redoes it); an interrupted one is redone.
"""
from __future__ import annotations

import datetime
import glob
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from .errors import SimulationError
from .io import atomic_write_json

REPO = Path(__file__).resolve().parent.parent
ENTRY = REPO / "yade_scripts" / "run.py"
#: progress lines are printed at most this often (s)
PROGRESS_INTERVAL_S = 5.0
PROGRESS_TAG = "@progress "
META_TAG = "@meta "
ERROR_TAG = "@error "


def runs_root() -> Path:
    return Path(os.environ.get("SLIPCAST_RUNS", REPO / "runs"))


class YadeProfile:
    """How to start YADE in module mode on this machine."""

    def __init__(self, python=None, pythonpath=None, threads=None):
        self.threads = threads       # OpenMP threads of the YADE process (None: OMP_NUM_THREADS or 1)
        self.python = python or os.environ.get("SLIPCAST_YADE_PYTHON", "/usr/bin/python3")
        self.pythonpath = pythonpath or os.environ.get("SLIPCAST_YADE_PY") or self._find_py()

    @staticmethod
    def _find_py():
        cands = sorted(glob.glob("/usr/lib/*/yade-double/py")) + sorted(glob.glob("/usr/lib/*/yade/py"))
        if not cands:
            raise SimulationError("YADE not found (no /usr/lib/*/yade-double/py): run 'make setup'")
        return cands[0]

    def env(self):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([self.pythonpath, str(REPO)])
        if self.threads:
            env["OMP_NUM_THREADS"] = str(int(self.threads))
        env.setdefault("OMP_NUM_THREADS", "1")   # -j1 is fastest here (yade-notes; make bench re-measures -j2)
        env["PYTHONUNBUFFERED"] = "1"
        env["MPLBACKEND"] = "Agg"
        return env


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return out.stdout.strip() + ("+dirty" if dirty else "") if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def is_complete(run_dir, spec) -> bool:
    prov = Path(run_dir) / "provenance.json"
    if not prov.is_file():
        return False
    try:
        data = json.loads(prov.read_text())
    except json.JSONDecodeError:
        return False
    return data.get("status") == "complete" and data.get("hash") == spec.hash


def run_dir_for(spec, out_dir=None) -> Path:
    return Path(out_dir) if out_dir else runs_root() / spec.KIND / spec.hash


def run(spec, out_dir=None, force=False, timeout_s=None, quiet=False, profile=None) -> Path:
    """Run *spec* (its KIND names the task) in a YADE process; return the run dir."""
    run_dir = run_dir_for(spec, out_dir)
    if not force and is_complete(run_dir, spec):
        return run_dir
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    atomic_write_json(run_dir / "spec.json", {"kind": spec.KIND, "hash": spec.hash, "spec": spec.to_dict()})
    profile = profile or YadeProfile()
    cmd = [profile.python, str(ENTRY), spec.KIND, str(run_dir)]
    start = time.time()
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    commit = git_commit()            # the code the run started with (the checkout may move on while it runs)
    meta, error, last_print = {}, None, 0.0
    timed_out = threading.Event()
    with open(run_dir / "log.txt", "w") as log, \
            subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             env=profile.env(), stdin=subprocess.DEVNULL, cwd=str(run_dir)) as proc:
        log.write("$ " + " ".join(cmd) + "\n")
        log.flush()

        def _kill():
            timed_out.set()
            proc.kill()
        timer = threading.Timer(timeout_s, _kill) if timeout_s else None
        if timer:
            timer.daemon = True
            timer.start()
        try:
            for line in proc.stdout:
                log.write(line)
                if line.startswith(PROGRESS_TAG):
                    log.flush()
                    p = json.loads(line[len(PROGRESS_TAG):])
                    now = time.time()
                    if not quiet and (now - last_print > PROGRESS_INTERVAL_S or p.get("fraction", 0) >= 1):
                        last_print = now
                        _print_progress(spec, p, now - start)
                elif line.startswith(META_TAG):
                    meta.update(json.loads(line[len(META_TAG):]))
                elif line.startswith(ERROR_TAG):
                    error = line[len(ERROR_TAG):].strip()
            rc = proc.wait()
        except KeyboardInterrupt:
            proc.kill()
            raise
        finally:
            if timer:
                timer.cancel()
    if timed_out.is_set():
        raise SimulationError(f"{spec.KIND} run timed out after {timeout_s:.0f} s; see {run_dir}/log.txt")
    if rc != 0:
        reason = error or ("segfault" if rc in (-11, 139) else f"exit status {rc}")
        raise SimulationError(f"{spec.KIND} run failed: {reason}; see {run_dir}/log.txt")
    if not (run_dir / "summary.json").is_file():
        raise SimulationError(f"{spec.KIND} run wrote no summary.json; see {run_dir}/log.txt")
    wall = time.time() - start
    prov = {
        "status": "complete", "kind": spec.KIND, "hash": spec.hash,
        "git_commit": commit, "command": cmd,
        "started_utc": started,
        "ended_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "wall_s": round(wall, 3), "python": profile.python, "yade_py": profile.pythonpath,
        **meta,
    }
    atomic_write_json(run_dir / "provenance.json", prov)
    return run_dir


#: YADE processes run side by side by run_many: this machine has 2 cores and one
#: thread per process is the fastest setting (../shared/yade-notes.md)
PARALLEL_RUNS = 2


def run_many(specs, workers=PARALLEL_RUNS, quiet=True, force=False):
    """Run *specs* (in their order, *workers* YADE processes at a time; cached by spec hash);
    return their run dirs.  Their packings are made first, one each, so that processes
    running side by side never race to make the same packing."""
    from concurrent.futures import ThreadPoolExecutor
    specs = list(specs)
    for pk in {sp.packing.hash: sp.packing for sp in specs if hasattr(sp, "packing")}.values():
        run(pk, quiet=True)
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        return list(pool.map(lambda sp: run(sp, quiet=quiet, force=force), specs))


def _print_progress(spec, p, elapsed):
    frac = p.get("fraction", 0.0)
    eta = f"{elapsed * (1 - frac) / frac:6.0f} s" if frac > 0.01 else "     ?"
    obs = p.get("name", "")
    val = p.get("value", float("nan"))
    print(f"[{spec.KIND} {spec.hash}] step {p.get('step', 0):>9d}  t={p.get('time', 0):.3e} s  "
          f"{obs}={val:.4g}  {100 * frac:5.1f}%  ETA {eta}", file=sys.stderr, flush=True)
