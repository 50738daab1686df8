"""One sweep row: read by yade.utils.readParamsFromTable, run, result.json written.

Executed by slipcast's sweep runner (module mode, YADE_BATCH=table:LINE) or by
plain ``yade-batch TABLE yade_scripts/sweep_row.py``.  Columns: ``kind``
(biaxial | ucs | tension | bending), ``preset``, ``seed``, ``velocity_m_s``
and any BondSpec field; unknown columns are rejected by YADE.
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
    from slipcast.bond import BondSpec
    from slipcast.harness import Harness
    from slipcast.io import atomic_write_json
    from slipcast.tasks import resolve
    from calibration.suite import suite_specs
    # velocity_m_s 0 = the suite's own per-test velocity (calibration/suite.py)
    defaults = {"kind": "tension", "preset": "tiny", "seed": 1, "velocity_m_s": 0.0,
                **BondSpec().to_dict()}
    utils.readParamsFromTable(noTableOk=False, **defaults)
    from yade.params import table
    description = O.tags["description"]   # read before the task resets the scene
    params = {k: getattr(table, k) for k in defaults}
    bond = BondSpec.from_dict({k: params[k] for k in BondSpec().to_dict()}, source=os.environ["YADE_BATCH"])
    v = float(params["velocity_m_s"])
    spec = suite_specs(params["preset"], bond, int(params["seed"]),
                       loading={"velocity_m_s": v} if v else None)[params["kind"]]
    tfile, line = os.environ["YADE_BATCH"].rsplit(":", 1)
    out = Path(tfile + ".results") / f"l{line}"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "spec.json", {"kind": spec.KIND, "hash": spec.hash, "spec": spec.to_dict()})
    _, task = resolve(spec.KIND)
    summary = task(spec, Harness(out, O))
    atomic_write_json(out / "result.json", {"line": int(line), "params": params, "summary": summary,
                                            "description": description})


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)   # yade-batch's interpreter would otherwise wait in its console
