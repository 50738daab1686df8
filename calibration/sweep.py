"""Parameter sweeps in yade-batch's table format, run locally, on dask, or by yade-batch.

Table format (yade-batch's): ``#`` comments and blank lines anywhere; the first
other line holds the column headings; one row per run; ``description``
optional; ``=`` repeats the previous row's value; ``!``-prefixed columns are
environment variables for the run (``!OMP_NUM_THREADS``).  Values are
Python literals (numbers, True/False, quoted strings): parsed here with
``ast.literal_eval`` (YADE itself evals them, with ``math``).

Each row is executed by ``yade_scripts/sweep_row.py``, which reads it with
``yade.utils.readParamsFromTable`` (unknown columns rejected) inside a YADE
process started with ``YADE_BATCH=table:LINE`` and writes
``<table>.results/l<LINE>/result.json`` (params as read + summary).  The
collector checks that every result's parameters equal its row's.
A row without a result is run; a row with one is not (re-runs are free).
"""
from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from slipcast import results
from slipcast.cluster import connect, local_cluster, require_dask
from slipcast.errors import SpecError

__all__ = ["parse_table", "check_table", "row_spec", "run_table", "collect", "results_dir", "connect",
           "require_dask", "local_cluster"]

SCRIPT = Path(__file__).resolve().parent.parent / "yade_scripts" / "sweep_row.py"
#: relative tolerance when checking a result's parameters against its row
PARAM_RTOL = 1e-9
#: the columns sweep_row.py reads besides BondSpec's (yade_scripts/sweep_row.py), with their
#: defaults there
ROW_COLUMNS = {"kind": "tension", "preset": "tiny", "seed": 1, "velocity_m_s": 0.0}
ROW_KINDS = ("biaxial", "ucs", "tension", "bending")
#: a line of a Python traceback's last line: "SomeError: message"
_EXC_LINE = re.compile(r"^([A-Za-z_][\w.]*(?:Error|Exception|Exit|Interrupt)): (.+)$")


def parse_table(path):
    from slipcast.io import read_input_text
    path = Path(path)
    heads, rows, prev = None, [], {}
    for n, raw in enumerate(read_input_text(path, "sweep table").splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        toks = line.split()
        if heads is None:
            heads = toks
            if len(set(heads)) != len(heads):
                raise SpecError(f"{path}: line {n}: duplicate column heading")
            continue
        if len(toks) != len(heads):
            raise SpecError(f"{path}: line {n}: {len(toks)} values for {len(heads)} columns")
        vals = {}
        for h, tok in zip(heads, toks):
            if tok == "=":
                if h not in prev:
                    raise SpecError(f"{path}: line {n}: column '{h}': '=' with no previous row")
                vals[h] = prev[h]
                continue
            try:
                vals[h] = tok if (h.startswith("!") or h == "description") else ast.literal_eval(tok)
            except (ValueError, SyntaxError):
                raise SpecError(f"{path}: line {n}: column '{h}': not a literal ({tok!r}; quote strings)") from None
        prev = vals
        params = {k: v for k, v in vals.items() if k != "description" and not k.startswith("!")}
        env = {k[1:]: str(v) for k, v in vals.items() if k.startswith("!")}
        desc = vals.get("description") or ",".join(f"{k}={v}" for k, v in params.items())
        rows.append({"line": n, "description": str(desc), "params": params, "env": env})
    if heads is None or not rows:
        raise SpecError(f"{path}: no rows")
    return rows


def results_dir(table):
    return Path(str(Path(table).resolve()) + ".results")


def result_path(table, line):
    return results_dir(table) / f"l{line}" / "result.json"


def check_table(path):
    """parse_table's rows, each checked as sweep_row.py will read it (columns, kind, preset,
    seed, velocity and the bond fields, and the test spec it builds), before any row runs.
    The first bad row is a one-line SpecError naming the table, the line and the column."""
    from slipcast.bond import BondSpec
    from slipcast.packing import PRESET_SCALE
    rows = parse_table(path)
    bond_fields = list(BondSpec().to_dict())
    allowed = list(ROW_COLUMNS) + bond_fields
    for r in rows:
        where = f"{path}: line {r['line']}"
        p = {**ROW_COLUMNS, **r["params"]}
        unknown = [k for k in r["params"] if k not in allowed]
        if unknown:
            raise SpecError(f"{where}: unknown column '{unknown[0]}' (allowed: {', '.join(allowed)})")
        if p["kind"] not in ROW_KINDS:
            raise SpecError(f"{where}: column 'kind' must be one of {', '.join(ROW_KINDS)} (got {p['kind']!r})")
        if p["preset"] not in PRESET_SCALE:
            raise SpecError(f"{where}: column 'preset' must be one of {', '.join(PRESET_SCALE)} (got {p['preset']!r})")
        if isinstance(p["seed"], bool) or not isinstance(p["seed"], int) or p["seed"] < 0:
            raise SpecError(f"{where}: column 'seed' must be an integer >= 0 (got {p['seed']!r})")
        v = p["velocity_m_s"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
            raise SpecError(f"{where}: column 'velocity_m_s' must be a number >= 0 (0: the suite's own; got {v!r})")
        try:
            row_spec(p, where)
        except SpecError as exc:
            raise SpecError(f"{where}: {exc}") from None
    return rows


def row_spec(params, source):
    """The test spec of a row's parameters (ROW_COLUMNS and BondSpec fields; missing ones at
    their defaults).  velocity_m_s 0 is the suite's own per-test velocity (calibration/suite.py)."""
    from slipcast.bond import BondSpec
    from .suite import suite_specs
    p = {**ROW_COLUMNS, **BondSpec().to_dict(), **params}
    bond = BondSpec.from_dict({k: p[k] for k in BondSpec().to_dict()}, source=source)
    v = float(p["velocity_m_s"])
    return suite_specs(p["preset"], bond, int(p["seed"]), {"velocity_m_s": v} if v else None)[p["kind"]]


def failure_reason(log_path):
    """The one-line reason of a failed row: the last exception line of its log (or the
    launcher's @error line), else its last non-empty line."""
    try:
        lines = [ln.strip() for ln in Path(log_path).read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return "no log"
    for ln in reversed(lines):
        if ln.startswith(results.ERROR_TAG):
            return ln[len(results.ERROR_TAG):]
        m = _EXC_LINE.match(ln)
        if m:
            return f"{m.group(1).rsplit('.', 1)[-1]}: {m.group(2)}"
    return lines[-1][:300] if lines else "empty log"


def _stderr(msg):
    print(msg, file=sys.stderr)


def run_row(table, row, profile=None):
    """Run one row in a module-mode YADE process; returns (line, ok, log path)."""
    from slipcast.launcher import YadeProfile
    profile = profile or YadeProfile()
    table = Path(table).resolve()
    out = result_path(table, row["line"]).parent
    out.mkdir(parents=True, exist_ok=True)
    env = profile.env()
    env.update(row["env"])
    env["YADE_BATCH"] = f"{table}:{row['line']}"
    log = out / results.LOG_FILE
    with open(log, "w") as fh:
        rc = subprocess.run([profile.python, str(SCRIPT)], stdout=fh, stderr=subprocess.STDOUT, env=env,
                            cwd=str(out), stdin=subprocess.DEVNULL).returncode
    return row["line"], rc == 0 and result_path(table, row["line"]).is_file(), str(log)


def _dask_row(table, row):
    return run_row(table, row)


def run_table(table, workers=2, backend="local", scheduler=None, log=_stderr):
    """Run the rows that have no result yet; returns {'ran': [...], 'failed': [(line, desc, log)]}."""
    from slipcast import launcher
    rows = parse_table(table)
    todo = [r for r in rows if not result_path(table, r["line"]).is_file()]
    # the rows' packings first (a row's YADE process only reads its packing); a row whose spec
    # cannot be built fails in its own process and is reported with the others
    deps = {}
    for r in todo:
        try:
            spec = row_spec(r["params"], f"{table}: line {r['line']}")
        except SpecError:
            continue
        deps.update({d.hash: d for d in spec.requires()})
    launcher.run_many(list(deps.values()), workers=workers)
    if backend == "local":
        with ThreadPoolExecutor(max_workers=workers) as ex:
            outcomes = list(ex.map(lambda r: run_row(table, r), todo))
    elif backend == "dask":
        from dask.distributed import Client
        if scheduler:
            client, cluster = connect(scheduler), None
        else:
            cluster = local_cluster(workers)
            client = Client(cluster)
        try:
            futures = [client.submit(_dask_row, str(table), r, pure=False) for r in todo]
            outcomes = client.gather(futures)
        finally:
            client.close()
            if cluster:
                cluster.close()
    else:
        raise SpecError(f"unknown backend '{backend}' (local or dask)")
    by_line = {r["line"]: r for r in rows}
    failed = [(ln, by_line[ln]["description"], lg) for ln, ok, lg in outcomes if not ok]
    for ln, d, lg in failed:
        log(f"sweep: row at line {ln} ({d}) failed: {failure_reason(lg)}; see {lg}")
    return {"ran": [ln for ln, ok, _ in outcomes], "failed": failed}


def collect(table):
    """All rows' results as one pandas DataFrame (missing rows left out, listed in .attrs)."""
    import pandas as pd
    rows = parse_table(table)
    recs, missing = [], []
    for r in rows:
        p = result_path(table, r["line"])
        if not p.is_file():
            missing.append(r["line"])
            continue
        res = json.loads(p.read_text())
        for k, v in r["params"].items():
            got = res["params"].get(k)
            same = (got == v) if not isinstance(v, float) else \
                (isinstance(got, (int, float)) and abs(got - v) <= PARAM_RTOL * max(abs(v), 1e-300))
            if not same:
                raise SpecError(f"{p}: parameter '{k}' is {got!r} in the result but {v!r} in the table row "
                                f"(line {r['line']})")
        recs.append({"line": r["line"], "description": r["description"], **r["params"],
                     **{k: v for k, v in res["summary"].items() if not isinstance(v, (list, dict))}})
    df = pd.DataFrame(recs)
    df.attrs["missing_lines"] = missing
    return df
