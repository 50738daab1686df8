"""Thin entry point executed by slipcast's launcher in a YADE module-mode process.

    python3 yade_scripts/run.py KIND RUN_DIR

reads RUN_DIR/spec.json, runs the task of KIND (resumed from RUN_DIR/checkpoint
when the task supports it and one is there), writes summary.json, removes the
checkpoint.  SIGTERM, SIGHUP and SIGINT ask the run to stop: a task that
checkpoints saves one at its next chance and the process exits with
slipcast.checkpoint.EXIT_STOPPED; a task that does not stops at once.
"""
import json
import signal
import sys
import traceback
from pathlib import Path

STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)


def main(kind, run_dir):
    from slipcast.checkpoint import Stopped
    import yade
    from yade import O
    from slipcast.harness import Harness
    from slipcast.tasks import resolve
    spec_cls, task = resolve(kind)
    data = json.loads((Path(run_dir) / "spec.json").read_text())
    spec = spec_cls.from_dict(data["spec"], source=str(Path(run_dir) / "spec.json"))
    h = Harness(run_dir, O, spec.hash)

    def ask_to_stop(signum, _frame):
        name = signal.Signals(signum).name
        print(f"@stopping {name}", flush=True)
        if not h.checkpointing:        # nothing to save: stop now
            raise Stopped(f"stopped by {name} (this kind of run keeps no checkpoint)")
        h.stop.set()
    for sig in STOP_SIGNALS:
        signal.signal(sig, ask_to_stop)
    h.meta(yade_version=yade.config.version)
    summary = task(spec, h)
    h.write_summary(summary)
    h.checkpoint.clear()


if __name__ == "__main__":
    from slipcast.checkpoint import EXIT_STOPPED, Stopped
    try:
        main(sys.argv[1], sys.argv[2])
    except Stopped as exc:
        print("@stopped " + str(exc), flush=True)
        sys.exit(EXIT_STOPPED)
    except Exception as exc:  # reported to the launcher in one line, traceback in the log
        traceback.print_exc()
        print("@error " + f"{type(exc).__name__}: {exc}".replace("\n", " "), flush=True)
        sys.exit(1)
