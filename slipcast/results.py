"""What a run leaves behind, and how it is read: one place for the file names, the
stdout tags of the YADE process and the reader of a run's results.

Run directory ``<root>/<kind>/<hash>/`` (or a given folder)::

    spec.json        written first: kind, hash, spec, and where its spec class and task live
    log.txt          the YADE process's stdout+stderr (tagged lines below included)
    history.csv      time histories (task-specific columns, units in names)
    cracks.csv       every broken bond (slipcast.yade.cracks)
    summary.json     the task's results
    *.png            figures
    provenance.json  written last, atomically: status "complete", git commit, YADE version, ...

A run is complete iff provenance.json says so and its hash matches the spec.

The YADE process talks to the launcher through lines on stdout that start with a tag
(:data:`PROGRESS_TAG` ... :data:`STOPPED_TAG`) followed by JSON or one line of text.
Everything that reads a run's output goes through :func:`read_summary` (a :class:`Result`).
"""
from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

SPEC_FILE = "spec.json"
LOG_FILE = "log.txt"
HISTORY_FILE = "history.csv"
CRACKS_FILE = "cracks.csv"
SUMMARY_FILE = "summary.json"
PROVENANCE_FILE = "provenance.json"

PROGRESS_TAG = "@progress "
META_TAG = "@meta "
ERROR_TAG = "@error "
RESUMED_TAG = "@resumed "
CHECKPOINT_TAG = "@checkpoint "
STOPPING_TAG = "@stopping "
STOPPED_TAG = "@stopped "

#: the repository root (run directories default to <REPO>/runs)
REPO = Path(__file__).resolve().parent.parent


def tagged(tag: str, payload) -> str:
    """One stdout line: *tag* then *payload* (JSON for a dict, else one line of text)."""
    text = json.dumps(payload, default=float) if isinstance(payload, dict) else str(payload).replace("\n", " ")
    return tag + text


def runs_root() -> Path:
    return Path(os.environ.get("SLIPCAST_RUNS", REPO / "runs"))


def run_dir_for(spec, out_dir=None) -> Path:
    return Path(out_dir) if out_dir else runs_root() / spec.KIND / spec.hash


def provenance(run_dir) -> dict | None:
    """provenance.json of *run_dir*, or None when it is missing or unreadable."""
    try:
        return json.loads((Path(run_dir) / PROVENANCE_FILE).read_text())
    except (OSError, ValueError):
        return None


def is_complete(run_dir, spec) -> bool:
    prov = provenance(run_dir)
    return bool(prov) and prov.get("status") == "complete" and prov.get("hash") == spec.hash


@dataclasses.dataclass(frozen=True)
class Result:
    """The results of one run: its directory and summary.json (``result["Fc_mean_N_per_mm"]``)."""
    run_dir: Path
    summary: dict

    def __getitem__(self, key):
        return self.summary[key]

    def get(self, key, default=None):
        return self.summary.get(key, default)

    @property
    def provenance(self) -> dict | None:
        return provenance(self.run_dir)

    def path(self, name: str) -> Path:
        return self.run_dir / name

    def history(self):
        """history.csv as a pandas DataFrame (columns with their units in their names)."""
        import pandas as pd
        return pd.read_csv(self.run_dir / HISTORY_FILE)


def read_summary(run_dir) -> Result:
    """The :class:`Result` of *run_dir* (its summary.json)."""
    run_dir = Path(run_dir)
    return Result(run_dir, json.loads((run_dir / SUMMARY_FILE).read_text()))
