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
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .errors import SpecError

SCRIPT = Path(__file__).resolve().parent.parent / "yade_scripts" / "sweep_row.py"
#: relative tolerance when checking a result's parameters against its row
PARAM_RTOL = 1e-9


def parse_table(path):
    from .io import read_input_text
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


def run_row(table, row, profile=None):
    """Run one row in a module-mode YADE process; returns (line, ok, log path)."""
    from .launcher import YadeProfile
    profile = profile or YadeProfile()
    table = Path(table).resolve()
    out = result_path(table, row["line"]).parent
    out.mkdir(parents=True, exist_ok=True)
    env = profile.env()
    env.update(row["env"])
    env["YADE_BATCH"] = f"{table}:{row['line']}"
    log = out / "log.txt"
    with open(log, "w") as fh:
        rc = subprocess.run([profile.python, str(SCRIPT)], stdout=fh, stderr=subprocess.STDOUT, env=env,
                            cwd=str(out), stdin=subprocess.DEVNULL).returncode
    return row["line"], rc == 0 and result_path(table, row["line"]).is_file(), str(log)


def _dask_row(table, row):
    return run_row(table, row)


def run_table(table, workers=2, backend="local", scheduler=None, log=print):
    """Run the rows that have no result yet; returns {'ran': [...], 'failed': [(line, desc, log)]}."""
    rows = parse_table(table)
    todo = [r for r in rows if not result_path(table, r["line"]).is_file()]
    if backend == "local":
        with ThreadPoolExecutor(max_workers=workers) as ex:
            outcomes = list(ex.map(lambda r: run_row(table, r), todo))
    elif backend == "dask":
        from dask.distributed import Client, LocalCluster
        if scheduler:
            client, cluster = Client(scheduler), None
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, host="127.0.0.1")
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
        log(f"sweep: row at line {ln} ({d}) failed; see {lg}")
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
