"""dask clusters for run_many and sweeps: a LocalCluster on the loopback interface, or a
given scheduler that must answer quickly."""
from __future__ import annotations

from .errors import SpecError

#: how long a given --scheduler may take to answer (distributed's default is 30 s)
SCHEDULER_TIMEOUT_S = 5.0
#: every socket of the LocalCluster (scheduler, its HTTP server, nannies, workers and their
#: HTTP servers) listens here only: distributed 2022.12 opens the HTTP servers on all
#: interfaces even with dashboard_address=None
LOOPBACK = "127.0.0.1"


def local_cluster(workers):
    """A dask LocalCluster whose every socket listens on the loopback interface only."""
    from dask.distributed import LocalCluster
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host=LOOPBACK,
                        dashboard_address=None, worker_dashboard_address=f"{LOOPBACK}:0",
                        scheduler_kwargs={"dashboard_address": f"{LOOPBACK}:0"})


def require_dask():
    """--backend dask needs python3-distributed (make setup installs it)."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError as exc:
        raise SpecError(f"--backend dask: dask.distributed cannot be imported ({exc}); run 'make setup'") from None


def connect(scheduler, timeout_s=SCHEDULER_TIMEOUT_S):
    """A dask Client of the given scheduler address, or a one-line SpecError within *timeout_s*."""
    require_dask()
    from dask.distributed import Client
    try:
        return Client(scheduler, timeout=timeout_s)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        why = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise SpecError(f"--scheduler {scheduler}: no dask scheduler answered within {timeout_s:g} s ({why})") from None
