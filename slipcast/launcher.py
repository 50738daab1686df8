"""Run one simulation in its own YADE process and leave a run directory.

"What to run" (a spec + a task name) is split from "how to launch YADE here"
(:class:`YadeProfile`).  YADE runs in module mode: Debian's python3 with YADE's
py folder on PYTHONPATH; it opens no socket (the ``yade`` launcher opens a
telnet console and an XMLRPC server on all interfaces).

The run directory's files and the child's tagged stdout lines are
:mod:`slipcast.results`'s.  Before a run starts, the runs it depends on
(``spec.requires()``: its packing) are run, so a YADE process never starts another.
A complete run is reused (``force`` redoes it); an interrupted one resumes
from its checkpoint (``checkpoint/``, slipcast.checkpoint) when it left one
for the same spec, and is redone otherwise.

One run directory is built by one process at a time: :func:`run` holds an
exclusive lock (``<run_dir>.lock``, flock) while it checks, starts and
finishes the run, so a second process asking for the same spec waits and then
finds it complete.  Stopping: when the caller is interrupted (Ctrl-C, or
SIGTERM/SIGHUP through slipcast.cli_util) the YADE child is sent SIGTERM and
given :data:`STOP_GRACE_S` to save its checkpoint and exit; a child whose
parent dies gets SIGTERM from the kernel (PR_SET_PDEATHSIG), never runs on alone.
"""
from __future__ import annotations

import contextlib
import ctypes
import datetime
import fcntl
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from . import checkpoint, tasks
from .errors import SimulationError
from .io import atomic_write_json
from .results import (ERROR_TAG, META_TAG, PROGRESS_TAG, PROVENANCE_FILE, REPO, RESUMED_TAG, SPEC_FILE,
                      SUMMARY_FILE, LOG_FILE, is_complete, run_dir_for, runs_root)

__all__ = ["REPO", "ENTRY", "YadeProfile", "run", "run_many", "use_backend", "is_complete", "run_dir_for",
           "runs_root", "git_commit", "run_lock", "PARALLEL_RUNS"]

ENTRY = REPO / "yade_scripts" / "run.py"
#: progress lines are printed at most this often (s)
PROGRESS_INTERVAL_S = 5.0
#: seconds a stopping child gets to write its checkpoint before it is killed (a paper-scale
#: scene saves in ~1 s; the child notices the request within one ~2 s chunk)
STOP_GRACE_S = 60.0
#: prctl option: the kernel signals the child when its parent dies
_PR_SET_PDEATHSIG = 1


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
        env.setdefault("OMP_NUM_THREADS", "1")   # -j1 is fastest here (docs/yade.md; make bench re-measures -j2)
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


@contextlib.contextmanager
def run_lock(run_dir):
    """Exclusive lock on *run_dir* (a sibling file, so the directory itself may be replaced).
    Yields the lock file's descriptor: a YADE child given it (``pass_fds``) holds the lock
    as long as it lives, so a launcher killed before its child cannot let a second launcher
    recreate the run directory under a child that is still writing (or checkpointing) it."""
    run_dir = Path(run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    with open(run_dir.parent / f".{run_dir.name}.lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        # released when the last descriptor of this open file closes (ours at the end of the
        # with, a child's when it exits): no explicit LOCK_UN, which would free the child's too
        yield fh.fileno()


def _die_with_parent():
    """preexec_fn of the YADE child: SIGTERM when the launching process dies (Linux)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _stop_child(proc):
    """Ask the child to checkpoint and exit (SIGTERM), kill it after STOP_GRACE_S."""
    if proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=STOP_GRACE_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def run(spec, out_dir=None, force=False, timeout_s=None, quiet=False, profile=None) -> Path:
    """Run *spec* (its KIND names the task) in a YADE process, after the runs it requires;
    return the run dir."""
    run_dir = run_dir_for(spec, out_dir)
    if not force and is_complete(run_dir, spec):
        return run_dir
    if force or checkpoint.valid_meta(run_dir, spec.hash) is None:    # a resumed run holds its state
        for dep in spec.requires():
            run(dep, quiet=True, timeout_s=timeout_s)
    with run_lock(run_dir) as lock_fd:
        if not force and is_complete(run_dir, spec):      # made by another process while we waited
            return run_dir
        return _run_locked(spec, run_dir, force, timeout_s, quiet, profile, lock_fd)


#: the YADE children running now (every launching thread's), so that a stop request that
#: reaches the main thread can stop them all before the process exits
_LIVE = set()
_LIVE_LOCK = threading.Lock()


def stop_all_children():
    """SIGTERM every running YADE child (each checkpoints and exits) and wait for them."""
    with _LIVE_LOCK:
        procs = list(_LIVE)
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        _stop_child(p)


def _follow(proc, log, spec, quiet):
    """Copy the child's output into *log* while reading its tagged lines (slipcast.results);
    returns (the @meta fields, the @error reason or None)."""
    meta, error, last_print = {}, None, 0.0
    rate = {"step": None, "t": None}
    for line in proc.stdout:
        log.write(line)
        if line.startswith(PROGRESS_TAG):
            log.flush()
            p = json.loads(line[len(PROGRESS_TAG):])
            now = time.time()
            if rate["step"] is None:
                rate.update(step=p.get("step", 0), t=now, frac=p.get("fraction", 0.0))
            if not quiet and (now - last_print > PROGRESS_INTERVAL_S or p.get("fraction", 0) >= 1):
                last_print = now
                _print_progress(spec, p, rate, now)
        elif line.startswith(RESUMED_TAG):
            r = json.loads(line[len(RESUMED_TAG):])
            if not quiet:
                print(f"[{spec.KIND} {spec.hash}] resumed from the checkpoint of {r['saved_utc']}: "
                      f"step {r['step']}, t={r['time']:.4e} s", file=sys.stderr, flush=True)
        elif line.startswith(META_TAG):
            meta.update(json.loads(line[len(META_TAG):]))
        elif line.startswith(ERROR_TAG):
            error = line[len(ERROR_TAG):].strip()
    return meta, error


def _run_locked(spec, run_dir, force, timeout_s, quiet, profile, lock_fd=None):
    resume = None if force else checkpoint.valid_meta(run_dir, spec.hash)
    if resume is None:
        if run_dir.exists():
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True)
    atomic_write_json(run_dir / SPEC_FILE, {"kind": spec.KIND, "hash": spec.hash, "spec": spec.to_dict(),
                                            "spec_class": tasks.ref_of(type(spec)), "task": tasks.task_of(spec)})
    (run_dir / PROVENANCE_FILE).unlink(missing_ok=True)
    profile = profile or YadeProfile()
    cmd = [profile.python, str(ENTRY), spec.KIND, str(run_dir)]
    start = time.time()
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    commit = git_commit()            # the code the run started with (the checkout may move on while it runs)
    timed_out = threading.Event()
    with open(run_dir / LOG_FILE, "a" if resume else "w") as log, \
            subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             env=profile.env(), stdin=subprocess.DEVNULL, cwd=str(run_dir),
                             preexec_fn=_die_with_parent, pass_fds=(lock_fd,) if lock_fd is not None else ()) as proc:
        with _LIVE_LOCK:
            _LIVE.add(proc)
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
            meta, error = _follow(proc, log, spec, quiet)
            rc = proc.wait()
        except KeyboardInterrupt:      # Ctrl-C, or SIGTERM/SIGHUP through cli_util.Terminated
            _stop_child(proc)
            raise
        finally:
            with _LIVE_LOCK:
                _LIVE.discard(proc)
            if timer:
                timer.cancel()
    if timed_out.is_set():
        raise SimulationError(f"{spec.KIND} run timed out after {timeout_s:.0f} s; see {run_dir}/log.txt")
    if rc == checkpoint.EXIT_STOPPED:
        raise SimulationError(f"{spec.KIND} run stopped on request; re-run the same spec to resume "
                              f"({run_dir}/checkpoint)")
    if rc != 0:
        reason = error or ("segfault" if rc in (-11, 139) else f"exit status {rc}")
        raise SimulationError(f"{spec.KIND} run failed: {reason}; see {run_dir}/log.txt")
    if not (run_dir / SUMMARY_FILE).is_file():
        raise SimulationError(f"{spec.KIND} run wrote no {SUMMARY_FILE}; see {run_dir}/{LOG_FILE}")
    wall = time.time() - start
    prov = {
        "status": "complete", "kind": spec.KIND, "hash": spec.hash,
        "git_commit": commit, "command": cmd,
        "started_utc": started,
        "ended_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "wall_s": round(wall, 3), "python": profile.python, "yade_py": profile.pythonpath,
        **meta,
    }
    atomic_write_json(run_dir / PROVENANCE_FILE, prov)
    return run_dir


#: YADE processes run side by side by run_many: this machine has 2 cores and one
#: thread per process is the fastest setting (docs/yade.md)
PARALLEL_RUNS = 2
#: run controls of run_many (like SLIPCAST_RUNS, they say where runs go, not what is computed):
#: "local" (YADE processes on this machine) or "dask" (one task per run on a dask cluster:
#: a LocalCluster on 127.0.0.1, or the scheduler at SLIPCAST_SCHEDULER)
ENV_BACKEND = "SLIPCAST_BACKEND"
#: how many YADE processes a run_many called without *workers* runs side by side (default
#: PARALLEL_RUNS): 1 leaves a core to another long run (the paper cut beside a loop-check)
ENV_WORKERS = "SLIPCAST_WORKERS"
ENV_SCHEDULER = "SLIPCAST_SCHEDULER"
BACKENDS = ("local", "dask")


def use_backend(backend, scheduler=None):
    """Make *backend* (and *scheduler*) the default of every run_many in this process and
    the processes it starts; the CLIs' --backend / --scheduler.  A given scheduler is
    contacted now, so an address where nothing answers fails before any run."""
    from .errors import SpecError
    if backend not in BACKENDS:
        raise SpecError(f"--backend: must be one of {', '.join(BACKENDS)} (got {backend!r})")
    if scheduler and backend != "dask":
        raise SpecError("--scheduler: only with --backend dask")
    if backend == "dask":
        from .cluster import connect, require_dask
        require_dask()
        if scheduler:
            connect(scheduler).close()
    os.environ[ENV_BACKEND] = backend
    if scheduler:
        os.environ[ENV_SCHEDULER] = scheduler
    else:
        os.environ.pop(ENV_SCHEDULER, None)


def _run_quietly(spec, force):
    """One run on a dask worker (a plain function: dask pickles it by reference)."""
    return str(run(spec, quiet=True, force=force))


def _run_on_dask(specs, workers, force, scheduler):
    from dask.distributed import Client
    from .cluster import connect, local_cluster
    cluster = None if scheduler else local_cluster(workers)
    client = connect(scheduler) if scheduler else Client(cluster)
    try:
        futures = [client.submit(_run_quietly, sp, force, pure=False) for sp in specs]
        return [Path(p) for p in client.gather(futures)]
    finally:
        client.close()
        if cluster:
            cluster.close()


def default_workers():
    """SLIPCAST_WORKERS if set (an integer >= 1), else PARALLEL_RUNS."""
    from .errors import SpecError
    text = os.environ.get(ENV_WORKERS)
    if text is None:
        return PARALLEL_RUNS
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise SpecError(f"{ENV_WORKERS}: must be an integer >= 1 (got {text!r})")
    return n


def _run_requirements(specs):
    """The runs *specs* require (their packings), one each, before any of them starts: runs side
    by side then never wait on the same packing's lock."""
    for dep in {d.hash: d for sp in specs for d in sp.requires()}.values():
        run(dep, quiet=True)


def run_many(specs, workers=None, quiet=True, force=False, backend=None, scheduler=None):
    """Run *specs* (in their order, *workers* YADE processes at a time, default
    :func:`default_workers`; cached by spec hash);
    return their run dirs.  The runs they require (their packings) are made first, one
    each, so that processes running side by side never wait on the same packing's lock.  *backend* / *scheduler* default to SLIPCAST_BACKEND /
    SLIPCAST_SCHEDULER (:func:`use_backend`); on dask the run directories must be on a
    file system the workers share (SLIPCAST_RUNS)."""
    from concurrent.futures import ThreadPoolExecutor
    specs = list(specs)
    workers = default_workers() if workers is None else workers
    backend = backend or os.environ.get(ENV_BACKEND, "local")
    scheduler = scheduler or os.environ.get(ENV_SCHEDULER) or None
    _run_requirements(specs)
    if backend == "dask":
        return _run_on_dask(specs, max(1, workers), force, scheduler)
    pool = ThreadPoolExecutor(max_workers=max(1, workers))
    try:
        return list(pool.map(lambda sp: run(sp, quiet=quiet, force=force), specs))
    except KeyboardInterrupt:      # Ctrl-C or SIGTERM/SIGHUP reach the main thread, not the pool's
        pool.shutdown(wait=False, cancel_futures=True)
        stop_all_children()
        raise
    finally:
        pool.shutdown(wait=True)


@contextlib.contextmanager
def completed(specs, workers=None, quiet=True, force=False):
    """``with completed(specs) as runs: for index, run_dir in runs: ...`` -- the runs of *specs*
    as each finishes, *workers* YADE processes at a time (default :func:`default_workers`), so a
    caller can store each result the moment it is there and a free core takes the next spec at
    once (run_many returns when the whole list is done).  On dask (SLIPCAST_BACKEND) the runs
    are made by :func:`run_many`, given in order.

    A stop request (Ctrl-C, SIGTERM; while waiting for a run or in the caller's own code)
    stops every running child, which checkpoints.  After a failed run, or a caller that raises
    or leaves the loop, no spec is started and the runs already going are waited for (as
    run_many does), so their work is not thrown away."""
    runs = _completed(specs, workers, quiet, force)
    try:
        yield runs
    except KeyboardInterrupt:
        stop_all_children()
        raise
    finally:
        runs.close()


def _completed(specs, workers, quiet, force):
    """The generator behind :func:`completed`."""
    from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
    specs = list(specs)
    workers = max(1, default_workers() if workers is None else workers)
    if os.environ.get(ENV_BACKEND, "local") == "dask":
        yield from enumerate(run_many(specs, workers=workers, quiet=quiet, force=force))
        return
    _run_requirements(specs)
    pool = ThreadPoolExecutor(max_workers=workers)
    queue, running = iter(enumerate(specs)), {}

    def start_next():                   # started here only, so a failure or a stop starts nothing more
        for i, sp in queue:
            running[pool.submit(run, sp, quiet=quiet, force=force)] = i
            return
    try:
        for _ in range(workers):
            start_next()
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in sorted(finished, key=running.get):
                i = running.pop(fut)
                run_dir = fut.result()              # a failed run raises here
                start_next()                        # the free core goes on before the caller stores
                yield i, run_dir
    except KeyboardInterrupt:
        pool.shutdown(wait=False, cancel_futures=True)
        stop_all_children()
        raise
    finally:
        pool.shutdown(wait=True)


def _print_progress(spec, p, rate, now):
    """One progress line: step, simulated time, the observable, particle-steps/s and the ETA,
    both measured since the first progress line of this process (a resumed run's
    earlier steps are not counted as its speed)."""
    frac = p.get("fraction", 0.0)
    elapsed = now - rate["t"]
    done = frac - rate["frac"]
    eta = f"{elapsed * (1 - frac) / done:6.0f} s" if done > 0.001 and elapsed > 0 else "     ?"
    steps = p.get("step", 0) - rate["step"]
    speed = (f"  {steps * p['particles'] / elapsed:.3g} particle-steps/s"
             if p.get("particles") and elapsed > 0 and steps > 0 else "")
    obs = p.get("name", "")
    val = p.get("value", float("nan"))
    print(f"[{spec.KIND} {spec.hash}] step {p.get('step', 0):>9d}  t={p.get('time', 0):.3e} s  "
          f"{obs}={val:.4g}{speed}  {100 * frac:5.1f}%  ETA {eta}", file=sys.stderr, flush=True)
