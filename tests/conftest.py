import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


@pytest.fixture(scope="session", autouse=True)
def runs_root(tmp_path_factory):
    """All runs of the test session go to one temp cache (packings are shared)."""
    root = tmp_path_factory.mktemp("runs")
    old = os.environ.get("SLIPCAST_RUNS")
    os.environ["SLIPCAST_RUNS"] = str(root)
    yield root
    if old is None:
        os.environ.pop("SLIPCAST_RUNS", None)
    else:
        os.environ["SLIPCAST_RUNS"] = old


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
