"""Test layers (pytest.ini): ``unit`` (pure Python, no YADE) and ``smoke`` (real YADE,
tiny runs: a run completes and its outputs are consistent).  A test marked neither is
``unit``; every ``smoke`` test is also marked ``yade`` (so ``-m "not yade"`` is the
unit layer as before).  The physics checks are not here: ``make validate``.

The smoke runs are shared through session fixtures (``smoke_cut``, ``smoke_suite``)
and one temp run cache (``SLIPCAST_RUNS``) for the whole session.
"""
import os
import sys
from pathlib import Path

# one BLAS thread: the small matrices of the unit tests gain nothing from more, and beside
# running YADE processes a threaded BLAS spends 20 ms on a 10 x 10 inverse (measured)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from slipcast.results import read_summary  # noqa: E402 - after the repository is on the path

#: the smoke cut: tiny preset, 120 m/min, 0.03 ms (60 um of travel: 20 um to reach the
#: specimen, then 40 um into the entry taper of a 25 um cut), time step at 1.0 x the bond law's bound.
#: Short on purpose: it checks that a cut runs and writes consistent outputs, not
#: what the forces are (make validate's feed and edge checks cut 0.15 ms on 5 seeds).
SMOKE_CUT = dict(speed_m_min=120.0, duration_ms=0.03)
SMOKE_TIMESTEP_SAFETY = 1.0
SMOKE_FEED_MM = 0.025
#: the smoke laboratory tests load every specimen at 0.2 m/s (4-32 x the quasi-static
#: suite's velocities; masses x 100 as there): a smoke run must finish and be
#: consistent, not quasi-static (make validate's quasi_static check is)
SMOKE_LOADING = {"velocity_m_s": 0.2}
#: the rounded-tool cut (tests/test_cutting.py): a 40 um edge starts 60 um from the
#: specimen and a cut must engage 40 um more (CutSpec.check), so it runs at 360 m/min
#: for 0.02 ms (120 um of travel) to stay short
ROUNDED_CUT = dict(edge_radius_um=40.0, speed_m_min=360.0, duration_ms=0.02)


def pytest_collection_modifyitems(config, items):
    for item in items:
        names = {m.name for m in item.iter_markers()}
        if "smoke" in names or "yade" in names:
            if "smoke" not in names:
                item.add_marker(pytest.mark.smoke)
            if "yade" not in names:
                item.add_marker(pytest.mark.yade)
        elif "unit" not in names:
            item.add_marker(pytest.mark.unit)


@pytest.fixture(scope="session", autouse=True)
def runs_root(tmp_path_factory):
    """All runs of the test session go to one temp cache (packings and smoke runs are shared)."""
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


def smoke_cut_spec(**kw):
    from cutting.spec_build import cut_spec
    return cut_spec("tiny", **{"feed_mm": SMOKE_FEED_MM, "seed": 1, **SMOKE_CUT, **kw}).replace(
        timestep_safety=SMOKE_TIMESTEP_SAFETY)


def smoke_suite_specs():
    from calibration import suite
    from slipcast.bond import load_params
    return suite.suite_specs("tiny", load_params(suite.DEFAULT_PARAMS), loading=SMOKE_LOADING)


@pytest.fixture(scope="session")
def smoke_runs(runs_root):
    """The session's longer YADE runs in one pool, two processes side by side, longest first:
    the smoke cut (seeds 1 and 2), the rounded-tool cut and the four laboratory tests
    (tiny, seed 1, shipped set, SMOKE_LOADING).  Their packings are made first, two at a time."""
    from slipcast import launcher
    lab = smoke_suite_specs()
    specs = [smoke_cut_spec(), smoke_cut_spec(seed=2), smoke_cut_spec(**ROUNDED_CUT)] + \
            [lab[n] for n in ("biaxial", "ucs", "bending", "tension")]
    launcher.run_many(list({sp.packing.hash: sp.packing for sp in specs}.values()))
    return dict(zip((sp.hash for sp in specs), launcher.run_many(specs)))


@pytest.fixture(scope="session")
def smoke_cut(smoke_runs):
    """(summary, run dir) of the smoke cut (seed 1, h 25 um)."""
    d = smoke_runs[smoke_cut_spec().hash]
    return read_summary(d).summary, d


@pytest.fixture(scope="session")
def smoke_suite(smoke_runs):
    """{test name: (summary, run dir, spec)} of the four laboratory tests of smoke_runs."""
    specs = smoke_suite_specs()
    return {n: (read_summary(smoke_runs[sp.hash]).summary, smoke_runs[sp.hash], sp)
            for n, sp in specs.items()}
