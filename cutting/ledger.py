"""The cut ledger: the steady-window means of finished cuts, by spec hash, in a CSV the
project commits.

The run cache (SLIPCAST_RUNS) holds whole run directories and need not outlive the machine.
A long check whose cuts feed a decision (the library loop-check's DEM confirmation cuts,
:func:`cutting.library_loop.confirm`) writes each cut's means here the moment it finishes, so
a check stopped part-way -- a session's end, another machine, a run cache wiped -- takes them
from the ledger instead of cutting them again.  A row stands for the spec hash it names: the
hash covers every input of the cut, so a changed spec is a new row (as in the run cache and
in an effect library's library.csv, which holds the same means for its own cells).

Columns: ``spec_hash``, ``arm`` and ``tests`` and ``seed`` (what the cut was for, in words;
not read back as data), ``Fc_N_per_mm``, ``Ft_N_per_mm`` (:data:`cutting.cut.FC_MEAN` /
``FT_MEAN`` of its summary), ``resumed_from_step`` (0: one process; the step its last process
resumed from otherwise) and ``git_commit`` (the code that cut it, from its provenance).
"""
from __future__ import annotations

import math
from pathlib import Path

from slipcast.errors import SpecError

COLUMNS = ("spec_hash", "arm", "tests", "seed", "Fc_N_per_mm", "Ft_N_per_mm", "resumed_from_step", "git_commit")
#: the columns read back as finite numbers (the rest are text)
NUMBERS = ("Fc_N_per_mm", "Ft_N_per_mm")


def load(path) -> dict:
    """{spec hash: row} of the ledger at *path* ({} when there is none yet).  A malformed
    ledger is a one-line SpecError naming the file, the line and the field: a wrong force
    must not pass as a cut."""
    from slipcast.io import parse_number, read_csv_rows
    path = Path(path)
    if not path.is_file():
        return {}
    heads, rows = read_csv_rows(path, "cut ledger")
    missing = [c for c in COLUMNS if c not in heads]
    if missing:
        raise SpecError(f"{path}: line 1: cut ledger without the column '{missing[0]}'")
    out = {}
    for n, r in rows:
        if not r["spec_hash"]:
            raise SpecError(f"{path}: line {n}: column 'spec_hash' is empty")
        if r["spec_hash"] in out:
            raise SpecError(f"{path}: line {n}: column 'spec_hash': {r['spec_hash']} is in the ledger twice")
        out[r["spec_hash"]] = {**r, **{c: parse_number(r[c], path, n, c) for c in NUMBERS}}
    return out


def row_of(spec, result, arm="", tests=(), seed=""):
    """The ledger row of the finished cut of *spec*, from its read *result*
    (:func:`slipcast.results.read_summary` of its run directory)."""
    from .cut import FC_MEAN, FT_MEAN
    from .library import resumed_from_step
    prov = result.provenance
    fc, ft = float(result[FC_MEAN]), float(result[FT_MEAN])
    if not (math.isfinite(fc) and math.isfinite(ft)):
        raise SpecError(f"{result.run_dir}: the cut's mean forces are not finite (Fc {fc}, Ft {ft}); "
                        "not put in a ledger")
    resumed = resumed_from_step(prov)
    return {"spec_hash": spec.hash, "arm": arm, "tests": " ".join(str(t) for t in tests), "seed": str(seed),
            "Fc_N_per_mm": fc, "Ft_N_per_mm": ft, "resumed_from_step": "" if resumed is None else str(resumed),
            "git_commit": str((prov or {}).get("git_commit", ""))}


def write(path, rows: dict):
    """Rewrite the ledger at *path* with *rows* ({spec hash: row}, in their order), atomically:
    a stop while writing leaves the previous ledger whole."""
    from slipcast.io import atomic_write_csv
    atomic_write_csv(path, list(COLUMNS), [[r[c] for c in COLUMNS] for r in rows.values()])
