"""Measured dynamometer data: a campaign folder, validated, averaged, compared.

Folder layout::

    campaign.json     {"material": str, "units": {"force": "N", "time": "s"},
                       "sample_rate_Hz": float, "notes": str [, "steady_only": bool]}
    tests.csv         test_id, feed_mm, speed_m_min, width_mm, rake_deg, clearance_deg
                      [, edge_radius_um, cut_order, tool_id]
    forces/<id>.csv   time_s, Fc_N, Ft_N           (histories; and/or)
    averages.csv      test_id, Fc_N, Ft_N [, Fc_std_N, Ft_std_N]

Every problem is a SpecError naming the file (and line/column/test).

Steady averaging of a history: the tool is engaged where Fc exceeds
``ENGAGE_FRACTION`` of its 90th percentile; the steady window runs from the
first to the last engaged sample, trimmed by ``TRIM_FRACTION`` of its length
at both ends (entry and exit transients).  Drift: the linear trend of Fc over
the window, as a fraction of its mean over the window's duration; more than
``DRIFT_LIMIT`` is flagged (a charge amplifier drifts linearly).
A campaign whose histories hold the steady part of each cut only (``"steady_only": true``,
e.g. a laboratory's export of the steady section, or a synthetic record of joined steady
windows) is averaged over the whole record: no threshold, no trim, which would drop part of
the steady cutting itself and, where the force trends within it, bias the mean.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipcast.errors import SpecError
from slipcast.io import parse_number
from .campaign import load_campaign

ENGAGE_FRACTION = 0.3
TRIM_FRACTION = 0.1
DRIFT_LIMIT = 0.10
MIN_SAMPLES = 50
#: a time column whose sample interval disagrees with campaign.json's rate by
#: more than this factor is a unit mix-up (ms vs s gives 1000)
RATE_MISMATCH_FACTOR = 5.0
HISTORY_COLUMNS = ["time_s", "Fc_N", "Ft_N"]
AVERAGE_COLUMNS = ["test_id", "Fc_N", "Ft_N"]
AVERAGE_OPTIONAL = ["Fc_std_N", "Ft_std_N"]


def _read_numeric_csv(path, required, optional=(), id_col=None):
    from slipcast.io import read_csv_rows
    cols, records = read_csv_rows(path, "CSV file")
    for c in required:
        base = c.rsplit("_", 1)[0] + "_"
        other = [x for x in cols if x != c and x.startswith(base) and x not in optional]
        if c not in cols and other:
            raise SpecError(f"{path}: column '{other[0]}' has the wrong unit: expected '{c}' (SI)")
        if c not in cols:
            raise SpecError(f"{path}: missing column '{c}'")
    for c in cols:
        if c not in required and c not in optional:
            raise SpecError(f"{path}: unknown column '{c}' (expected {', '.join(list(required) + list(optional))})")
    out = {c: [] for c in cols}
    out["_line"] = []
    for n, row in records:
        out["_line"].append(n)
        for c in cols:
            v = row[c]
            if c == id_col:
                out[c].append(v)
                continue
            out[c].append(parse_number(v, path, n, c))
    return out


def load(folder):
    """The measured campaign in *folder*: {"meta", "tests", "histories", "averages", "folder"},
    every file checked (a bad one is a one-line SpecError naming it)."""
    folder = Path(folder)
    if not folder.exists():
        raise SpecError(f"{folder}: campaign folder not found (a folder with campaign.json, tests.csv, forces/)")
    if not folder.is_dir():
        raise SpecError(f"{folder}: is a file, not a campaign folder (campaign.json, tests.csv, forces/)")
    meta = _load_meta(folder / "campaign.json")
    tests = load_campaign(folder / "tests.csv")
    for r in tests:
        for c in ("feed_mm", "speed_m_min", "width_mm"):
            if not r[c] > 0:
                raise SpecError(f"{folder / 'tests.csv'}: test '{r['test_id']}': column '{c}' must be > 0 (got {r[c]})")
    ids = {r["test_id"] for r in tests}
    histories = _load_histories(folder / "forces", ids, meta["sample_rate_Hz"])
    averages = _load_averages(folder / "averages.csv", ids)
    missing = sorted(ids - set(histories) - set(averages))
    if missing:
        raise SpecError(f"{folder}: test '{missing[0]}' has neither forces/{missing[0]}.csv nor a row in averages.csv")
    return {"meta": meta, "tests": tests, "histories": histories, "averages": averages, "folder": str(folder)}


def _load_meta(meta_path):
    from slipcast.io import load_json_file
    meta = load_json_file(meta_path, "campaign.json")
    if not isinstance(meta, dict):
        raise SpecError(f"{meta_path}: must be a JSON object")
    for k in ("material", "units", "sample_rate_Hz"):
        if k not in meta:
            raise SpecError(f"{meta_path}: missing field '{k}'")
    units = meta["units"]
    if not isinstance(units, dict) or units.get("force") != "N" or units.get("time") != "s":
        raise SpecError(f"{meta_path}: field 'units' must be {{\"force\": \"N\", \"time\": \"s\"}} (got {units!r})")
    rate = meta["sample_rate_Hz"]
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not rate > 0:
        raise SpecError(f"{meta_path}: field 'sample_rate_Hz' must be > 0 (got {rate!r})")
    if not isinstance(meta.get("steady_only", False), bool):
        raise SpecError(f"{meta_path}: field 'steady_only' must be true or false (got {meta['steady_only']!r})")
    return meta


def _load_histories(fdir, ids, rate):
    """{test id: {"time_s", "Fc_N", "Ft_N"}} from forces/<test id>.csv (none without the folder)."""
    histories = {}
    if not fdir.is_dir():
        return histories
    for p in sorted(fdir.glob("*.csv")):
        tid = p.stem
        if tid not in ids:
            raise SpecError(f"{p}: unknown test id '{tid}' (not in tests.csv)")
        d = _read_numeric_csv(p, HISTORY_COLUMNS)
        t = np.array(d["time_s"])
        if len(t) < MIN_SAMPLES:
            raise SpecError(f"{p}: history too short to average ({len(t)} samples < {MIN_SAMPLES})")
        if np.any(np.diff(t) <= 0):
            k = d["_line"][int(np.argmax(np.diff(t) <= 0)) + 1]
            raise SpecError(f"{p}: line {k}: time_s is not increasing")
        dt = float(np.median(np.diff(t)))
        ratio = dt * rate
        if ratio > RATE_MISMATCH_FACTOR or ratio < 1 / RATE_MISMATCH_FACTOR:
            raise SpecError(f"{p}: column 'time_s': sample interval {dt:.3g} s disagrees with sample_rate_Hz "
                            f"{rate:g} of campaign.json by x{ratio:.3g} (time in ms?)")
        histories[tid] = {"time_s": t, "Fc_N": np.array(d["Fc_N"]), "Ft_N": np.array(d["Ft_N"])}
    return histories


def _load_averages(ap, ids):
    """{test id: {column: value}} from averages.csv (none without the file)."""
    averages = {}
    if not ap.is_file():
        return averages
    d = _read_numeric_csv(ap, AVERAGE_COLUMNS, AVERAGE_OPTIONAL, id_col="test_id")
    seen = set()
    for k, tid in enumerate(d["test_id"]):
        line = d["_line"][k]
        if tid not in ids:
            raise SpecError(f"{ap}: line {line}: unknown test id '{tid}'")
        if tid in seen:
            raise SpecError(f"{ap}: line {line}: duplicate test id '{tid}'")
        seen.add(tid)
        averages[tid] = {c: d[c][k] for c in d if c not in ("test_id", "_line")}
        for c in ("Fc_N", "Ft_N"):
            if not averages[tid][c] > 0:
                raise SpecError(f"{ap}: line {line}: column '{c}' must be > 0 (got {averages[tid][c]})")
    return averages


def steady_average(hist, steady_only=False):
    """Mean/std of Fc, Ft over the steady window, with the window and the drift
    (*steady_only*: the whole record is the steady window)."""
    t, fc, ft = hist["time_s"], hist["Fc_N"], hist["Ft_N"]
    if steady_only:
        if len(fc) < MIN_SAMPLES:
            raise SpecError(f"history: {len(fc)} samples, fewer than {MIN_SAMPLES} to average")
        a, b = 0, len(fc) - 1
    else:
        thr = ENGAGE_FRACTION * np.percentile(fc, 90)
        eng = np.flatnonzero(fc > thr)
        if len(eng) < MIN_SAMPLES // 2:
            raise SpecError("history: too few engaged samples to average")
        a, b = eng[0], eng[-1]
        trim = int(TRIM_FRACTION * (b - a))
        a, b = a + trim, b - trim
    sel = slice(a, b + 1)
    slope = np.polyfit(t[sel], fc[sel], 1)[0]
    mean_fc = float(fc[sel].mean())
    drift = float(slope * (t[b] - t[a]) / mean_fc) if mean_fc else 0.0
    from .uncertainty import mean_with_covariance
    err = mean_with_covariance(fc[sel], ft[sel])       # the error of the mean from the record itself
    return {"Fc_N": mean_fc, "Ft_N": float(ft[sel].mean()), "Fc_std_N": float(fc[sel].std()),
            "Ft_std_N": float(ft[sel].std()), "window_s": [float(t[a]), float(t[b])],
            "drift_fraction": drift, "drift_flag": abs(drift) > DRIFT_LIMIT,
            "Fc_std_N_of_mean": err["Fc_se_N"], "Ft_std_N_of_mean": err["Ft_se_N"], "cov_N2": err["cov_N2"],
            "error_batches": err["batches"], "record_short": err["short"]}


def measured_means(campaign):
    """{test_id: {Fc_N, Ft_N, ...}} from histories (preferred) or averages; a history that
    cannot be averaged is a one-line SpecError naming its test and file."""
    out = {}
    for r in campaign["tests"]:
        tid = r["test_id"]
        if tid in campaign["histories"]:
            try:
                out[tid] = steady_average(campaign["histories"][tid],
                                          steady_only=campaign.get("meta", {}).get("steady_only", False))
            except SpecError as exc:
                where = Path(campaign.get("folder", ".")) / "forces" / f"{tid}.csv"
                raise SpecError(f"{where}: test '{tid}': {exc}") from None
        else:
            a = dict(campaign["averages"][tid])
            if a.get("Fc_std_N") and a.get("Ft_std_N"):     # declared: read as errors of the means
                a["cov_N2"] = [[a["Fc_std_N"] ** 2, 0.0], [0.0, a["Ft_std_N"] ** 2]]
                a["Fc_std_N_of_mean"], a["Ft_std_N_of_mean"] = a["Fc_std_N"], a["Ft_std_N"]
            out[tid] = a
    return out


def compare(measured, simulated):
    """Per-test residuals (sim - meas) in N and %, MAPE and max |%| of Fc and Ft."""
    rows = []
    for tid, m in measured.items():
        if tid not in simulated:
            continue
        s = simulated[tid]
        row = {"test_id": tid}
        for k in ("Fc_N", "Ft_N"):
            row[f"{k}_measured"] = m[k]
            row[f"{k}_simulated"] = s[k]
            row[f"{k}_residual"] = s[k] - m[k]
            row[f"{k}_error_pct"] = 100.0 * (s[k] - m[k]) / m[k]
        rows.append(row)
    metrics = {}
    for k in ("Fc", "Ft"):
        e = np.abs([r[f"{k}_N_error_pct"] for r in rows])
        metrics[f"{k}_mape"] = float(e.mean()) if len(e) else float("nan")
        metrics[f"{k}_max_pct"] = float(e.max()) if len(e) else float("nan")
    return rows, metrics
