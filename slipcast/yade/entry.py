"""The YADE process of one run (``yade_scripts/run.py KIND RUN_DIR`` calls :func:`main`).

Reads RUN_DIR/spec.json, runs the task the kind registered (resumed from RUN_DIR/checkpoint
when the task supports it and one is there), writes summary.json, removes the checkpoint.
SIGTERM, SIGHUP and SIGINT ask the run to stop: a task that checkpoints saves one at its
next chance and the process exits with slipcast.checkpoint.EXIT_STOPPED; a task that does
not stops at once.
"""
import json
import signal
import sys
import traceback
from pathlib import Path

from slipcast import results, tasks
from slipcast.checkpoint import EXIT_STOPPED, Stopped

STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)


def load_run(run_dir):
    """(spec, task function) of the run directory's spec.json."""
    path = Path(run_dir) / results.SPEC_FILE
    data = json.loads(path.read_text())
    spec_cls = tasks.load(data["spec_class"])
    spec = spec_cls.from_dict(data["spec"], source=str(path))
    if spec.KIND != data["kind"]:
        raise ValueError(f"{path}: kind '{data['kind']}' but its spec class is of kind '{spec.KIND}'")
    return spec, tasks.load(data["task"])


def run_task(kind, run_dir):
    import yade
    from yade import O
    from .harness import Harness
    spec, task = load_run(run_dir)
    if spec.KIND != kind:
        raise ValueError(f"{run_dir}: the command line says kind '{kind}', spec.json '{spec.KIND}'")
    harness = Harness(run_dir, O, spec.hash)

    def ask_to_stop(signum, _frame):
        name = signal.Signals(signum).name
        print(results.tagged(results.STOPPING_TAG, name), flush=True)
        if not harness.checkpointing:        # nothing to save: stop now
            raise Stopped(f"stopped by {name} (this kind of run keeps no checkpoint)")
        harness.stop.set()
    for sig in STOP_SIGNALS:
        signal.signal(sig, ask_to_stop)
    harness.meta(yade_version=yade.config.version)
    summary = task(spec, harness)
    harness.write_summary(summary)
    harness.checkpoint.clear()


def main(argv):
    """Exit status: 0, EXIT_STOPPED (stopped on request, checkpoint saved) or 1 (failed; the
    reason on one tagged line for the launcher, the traceback in the log)."""
    try:
        run_task(argv[0], argv[1])
    except Stopped as exc:
        print(results.tagged(results.STOPPED_TAG, exc), flush=True)
        return EXIT_STOPPED
    except Exception as exc:  # noqa: BLE001 - reported to the launcher in one line
        traceback.print_exc()
        print(results.tagged(results.ERROR_TAG, f"{type(exc).__name__}: {exc}"), flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
