"""Result files honour the umask; the dask backend listens on loopback only and fails fast on
an unreachable scheduler; a failing sweep row says why on stderr.  No YADE process."""
import os
import socket
import stat

import pytest

from calibration import sweep
from slipcast import io
from slipcast.errors import SpecError


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_atomic_writes_honour_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        io.atomic_write_json(tmp_path / "summary.json", {"a": 1})
        io.atomic_write_csv(tmp_path / "history.csv", ["time_s"], [[0.0]])
        (tmp_path / "log.txt").write_text("plain open()\n")
    finally:
        os.umask(old)
    for name in ("summary.json", "history.csv", "log.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode, name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["history.csv", "log.txt", "summary.json"]


def test_output_checks_leave_nothing_behind(tmp_path):
    io.check_output_dir(tmp_path / "a" / "b")
    io.check_output_file(tmp_path / "x" / "answer.json", "--answer")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "f").write_text("")
    for bad in (tmp_path / "f", tmp_path / "f" / "sub", "/proc/slipcast-x"):
        with pytest.raises(SpecError, match="--out"):
            io.check_output_dir(bad)


def _listening_addresses(proc):
    """(ip, port) of every listening inet socket of *proc* and its children."""
    import psutil
    out = []
    for p in [proc] + proc.children(recursive=True):
        conns = p.net_connections if hasattr(p, "net_connections") else p.connections
        try:
            out += [(c.laddr.ip, c.laddr.port) for c in conns(kind="inet") if c.status == psutil.CONN_LISTEN]
        except psutil.Error:
            pass
    return out


def test_local_cluster_listens_on_loopback_only():
    pytest.importorskip("dask.distributed")
    psutil = pytest.importorskip("psutil")
    from dask.distributed import Client
    cluster = sweep.local_cluster(2)
    try:
        with Client(cluster) as client:
            client.wait_for_workers(2, timeout=60)
            addrs = _listening_addresses(psutil.Process())
    finally:
        cluster.close()
    # scheduler, its HTTP server, two nannies, two workers and their HTTP servers
    assert len(addrs) >= 6, addrs
    assert all(ip in ("127.0.0.1", "::1") for ip, _ in addrs), addrs


def test_an_unreachable_scheduler_fails_fast_in_one_line():
    pytest.importorskip("dask.distributed")
    with socket.socket() as s:            # a port on which nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    import time
    t0 = time.time()
    with pytest.raises(SpecError) as e:
        sweep.connect(f"tcp://127.0.0.1:{port}", timeout_s=2.0)
    assert time.time() - t0 < 15
    msg = str(e.value)
    assert msg.startswith("--scheduler tcp://127.0.0.1:") and "\n" not in msg


def test_a_failing_row_prints_its_reason_on_stderr(tmp_path, capsys, monkeypatch):
    table = tmp_path / "t.table"
    table.write_text("description kind preset seed sigma_c_Pa\na 'tension' 'tiny' 1 20e6\nb = = = 40e6\n")
    logs = {}

    def fake_row(t, row, profile=None):
        log = tmp_path / f"log{row['line']}.txt"
        ok = row["line"] == 2
        log.write_text("starting\n" if ok else "Traceback (most recent call last):\n  File x\n"
                       "slipcast.errors.SimulationError: NaN position of particle 7\n")
        logs[row["line"]] = log
        return row["line"], ok, str(log)
    monkeypatch.setattr(sweep, "run_row", fake_row)
    res = sweep.run_table(table, workers=1)
    assert [f[0] for f in res["failed"]] == [3]
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "line 3" in lines[0] and "SimulationError: NaN position of particle 7" in lines[0]
    assert captured.out == ""


def test_main_guard_turns_file_errors_into_one_line_and_keeps_real_bugs(capsys):
    import errno
    import signal
    from slipcast.cli_util import main_guard
    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        def no_disk(argv):
            raise OSError(errno.ENOSPC, "No space left on device", "/data/out/summary.json")

        def not_text(argv):
            b"\xff".decode("utf-8")

        def bug(argv):
            return 1 / 0
        assert main_guard(no_disk, "x")([]) == 2
        assert capsys.readouterr().err == "x: error: /data/out/summary.json: No space left on device\n"
        assert main_guard(not_text, "x")([]) == 2
        err = capsys.readouterr().err
        assert err.startswith("x: error: ") and "utf-8" in err and len(err.splitlines()) == 1
        with pytest.raises(ZeroDivisionError):       # a real bug is not turned into a quiet exit
            main_guard(bug, "x")([])
    finally:
        for s, h in saved.items():
            signal.signal(s, h)
