"""Thin entry point executed by slipcast's launcher in a YADE module-mode process.

    python3 yade_scripts/run.py KIND RUN_DIR

reads RUN_DIR/spec.json, runs the task of KIND, writes summary.json.
"""
import json
import sys
import traceback
from pathlib import Path


def main(kind, run_dir):
    import yade
    from yade import O
    from slipcast.harness import Harness
    from slipcast.tasks import resolve
    spec_cls, task = resolve(kind)
    data = json.loads((Path(run_dir) / "spec.json").read_text())
    spec = spec_cls.from_dict(data["spec"], source=str(Path(run_dir) / "spec.json"))
    h = Harness(run_dir, O)
    h.meta(yade_version=yade.config.version)
    summary = task(spec, h)
    h.write_summary(summary)


if __name__ == "__main__":
    try:
        main(sys.argv[1], sys.argv[2])
    except Exception as exc:  # reported to the launcher in one line, traceback in the log
        traceback.print_exc()
        print("@error " + f"{type(exc).__name__}: {exc}".replace("\n", " "), flush=True)
        sys.exit(1)
