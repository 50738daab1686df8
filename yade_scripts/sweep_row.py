"""One sweep row: read by yade.utils.readParamsFromTable, run, result.json written.

Executed by calibration's sweep runner (module mode, YADE_BATCH=table:LINE) or by
plain ``yade-batch TABLE yade_scripts/sweep_row.py``.  Columns: ``kind``
(biaxial | ucs | tension | bending), ``preset``, ``seed``, ``velocity_m_s``
and any BondSpec field; unknown columns are rejected by YADE.  The sweep runner
builds the rows' packings before it starts them; under yade-batch this script asks the
launcher for the row's packing first (a packing run of its own when it is not cached).
"""
import os
import sys
from pathlib import Path

# the repository root: from this file, or (under the yade launcher, where
# __file__ may name the launcher) from the script path on the command line
for _cand in [globals().get("__file__", "")] + list(sys.argv):
    if _cand.endswith("sweep_row.py"):
        sys.path.insert(0, str(Path(_cand).resolve().parent.parent))


def main():
    from yade import O, utils
    from calibration.sweep import ROW_COLUMNS, row_spec
    from slipcast import launcher, tasks
    from slipcast.bond import BondSpec
    from slipcast.io import atomic_write_json
    from slipcast.yade.harness import Harness
    defaults = {**ROW_COLUMNS, **BondSpec().to_dict()}
    utils.readParamsFromTable(noTableOk=False, **defaults)
    from yade.params import table
    description = O.tags["description"]   # read before the task resets the scene
    params = {k: getattr(table, k) for k in defaults}
    spec = row_spec(params, os.environ["YADE_BATCH"])
    for dep in spec.requires():
        launcher.run(dep, quiet=True)
    tfile, line = os.environ["YADE_BATCH"].rsplit(":", 1)
    out = Path(tfile + ".results") / f"l{line}"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "spec.json", {"kind": spec.KIND, "hash": spec.hash, "spec": spec.to_dict()})
    summary = tasks.load(tasks.task_of(spec))(spec, Harness(out, O))
    atomic_write_json(out / "result.json", {"line": int(line), "params": params, "summary": summary,
                                            "description": description})


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)   # yade-batch's interpreter would otherwise wait in its console
