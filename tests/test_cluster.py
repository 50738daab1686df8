"""Runs on a dask cluster (launcher.run_many backend "dask"): same results as local runs."""
import pytest

from slipcast import launcher
from slipcast.errors import SpecError
from tests.conftest import smoke_cut_spec


def test_backend_options_are_checked(monkeypatch):
    monkeypatch.delenv(launcher.ENV_BACKEND, raising=False)
    with pytest.raises(SpecError, match="--backend"):
        launcher.use_backend("slurm")
    with pytest.raises(SpecError, match="--scheduler: only with --backend dask"):
        launcher.use_backend("local", "tcp://127.0.0.1:8786")


def test_the_workers_control_is_checked(monkeypatch):
    monkeypatch.delenv(launcher.ENV_WORKERS, raising=False)
    assert launcher.default_workers() == launcher.PARALLEL_RUNS
    monkeypatch.setenv(launcher.ENV_WORKERS, "1")
    assert launcher.default_workers() == 1
    for bad in ("0", "two", "-3"):
        monkeypatch.setenv(launcher.ENV_WORKERS, bad)
        with pytest.raises(SpecError, match="SLIPCAST_WORKERS"):
            launcher.run_many([])


@pytest.mark.smoke
def test_cuts_on_a_local_dask_cluster_match_local_runs(tmp_path):
    """Two smoke cuts (seeds 2, 3) as dask tasks on a LocalCluster (127.0.0.1, launcher.run_many),
    then one of them again as a local YADE process: the same summary, byte for byte."""
    pytest.importorskip("dask.distributed")
    specs = [smoke_cut_spec(seed=s) for s in (2, 3)]
    dirs = launcher.run_many(specs, workers=2, backend="dask")
    assert all(launcher.is_complete(d, sp) for d, sp in zip(dirs, specs))
    local = launcher.run(specs[1], out_dir=tmp_path / "local", quiet=True)
    assert (local / "summary.json").read_bytes() == (dirs[1] / "summary.json").read_bytes()
    assert (local / "history.csv").read_bytes() == (dirs[1] / "history.csv").read_bytes()
