import json

import pytest

from slipcast import launcher
from slipcast.results import read_summary
from slipcast.errors import SimulationError
from slipcast.selftest import SelfTestSpec

pytestmark = pytest.mark.smoke


def test_ok_run_writes_run_dir_and_opens_no_socket():
    spec = SelfTestSpec(mode="ok", steps=50)
    d = launcher.run(spec, quiet=True, force=True)
    assert d.name == spec.hash and d.parent.name == "selftest"
    for f in ("spec.json", "log.txt", "summary.json", "provenance.json"):
        assert (d / f).is_file(), f
    prov = json.loads((d / "provenance.json").read_text())
    assert prov["status"] == "complete" and prov["yade_version"].startswith("2023")
    assert prov["steps"] == 50 and prov["particles"] == 3
    summary = read_summary(d).summary
    assert summary["listening_sockets"] == []
    # reused, not recomputed
    mtime = (d / "provenance.json").stat().st_mtime_ns
    assert launcher.run(spec, quiet=True) == d
    assert (d / "provenance.json").stat().st_mtime_ns == mtime


@pytest.mark.parametrize("mode,needle", [("raise", "deliberate failure"), ("nan", "NaN position"),
                                         ("runaway", "runaway kinetic energy"), ("exit", "exit status 3")])
def test_failures_become_simulation_errors(mode, needle):
    spec = SelfTestSpec(mode=mode, steps=10)
    with pytest.raises(SimulationError) as e:
        launcher.run(spec, quiet=True, force=True)
    msg = str(e.value)
    assert needle in msg
    assert str(launcher.run_dir_for(spec)) in msg
    assert not launcher.is_complete(launcher.run_dir_for(spec), spec)


def test_timeout():
    spec = SelfTestSpec(mode="sleep", steps=10)
    with pytest.raises(SimulationError, match="timed out"):
        launcher.run(spec, quiet=True, force=True, timeout_s=3)


def test_interrupted_run_is_not_complete():
    spec = SelfTestSpec(mode="ok", steps=20)
    d = launcher.run(spec, quiet=True, force=True)
    (d / "provenance.json").unlink()     # as if killed before the end
    assert not launcher.is_complete(d, spec)
    launcher.run(spec, quiet=True)
    assert launcher.is_complete(d, spec)


def test_two_processes_asking_for_one_run_build_it_once(tmp_path):
    """Two launchers (separate processes) start the same spec at once: the run lock makes
    the second wait and reuse the first's complete run; the YADE process starts once."""
    import subprocess
    import sys
    from tests.conftest import REPO
    spec = SelfTestSpec(mode="sleep", steps=7)
    code = ("import sys; sys.path.insert(0, %r); from slipcast import launcher; "
            "from slipcast.selftest import SelfTestSpec; "
            "print(launcher.run(SelfTestSpec(mode='sleep', steps=7), quiet=True))" % str(REPO))
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=600)[0].strip() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    d = launcher.run_dir_for(spec)
    assert outs == [str(d), str(d)]
    assert (d / "log.txt").read_text().count("$ ") == 1          # one YADE process wrote it
    assert launcher.is_complete(d, spec)


def test_a_child_given_the_lock_keeps_it_after_the_launcher_lets_go(tmp_path):
    """The run lock passes to the YADE child (pass_fds): while the child lives, a second
    launcher cannot take the run directory, even after the first has left run_lock."""
    import fcntl
    import subprocess
    from slipcast.launcher import run_lock
    run_dir = tmp_path / "runs" / "abc"
    with run_lock(run_dir) as fd:
        child = subprocess.Popen(["sleep", "30"], pass_fds=(fd,))
    lock = run_dir.parent / ".abc.lock"
    try:
        with open(lock, "a") as fh:
            with pytest.raises(BlockingIOError):
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        child.kill()
        child.wait()
    with open(lock, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)     # free once the child is gone


def test_a_run_resuming_from_its_checkpoint_does_not_build_its_dependencies(tmp_path, monkeypatch):
    """The checkpoint holds what the run was built from (the paper cut's packing): resuming
    must not first spend minutes regenerating it; a fresh run builds it first."""
    from slipcast import checkpoint

    class Dep:
        KIND, hash = "packing", "dep000000000"

        def requires(self):
            return ()

    class Spec:
        KIND, hash = "cut", "abc000000000"

        def requires(self):
            return (Dep(),)
    built = []
    monkeypatch.setattr(launcher, "_run_locked", lambda spec, run_dir, *a: built.append(spec.KIND) or run_dir)
    monkeypatch.setattr(checkpoint, "valid_meta", lambda run_dir, h: {"step": 10} if h == Spec.hash else None)
    launcher.run(Spec(), out_dir=tmp_path / "run")
    assert built == ["cut"]
    monkeypatch.setattr(checkpoint, "valid_meta", lambda run_dir, h: None)
    built.clear()
    launcher.run(Spec(), out_dir=tmp_path / "run2")
    assert built == ["packing", "cut"]


def test_completed_yields_as_runs_finish_and_starts_nothing_after_a_failure(monkeypatch):
    """Runs stream out in the order they finish; a failed run raises, no further spec starts,
    and the run still going is waited for (its work is kept)."""
    import threading
    import time
    import types
    started, finished = [], []
    fast_done = threading.Event()

    def spec(name):
        return types.SimpleNamespace(hash=name, requires=lambda: [])

    def fake_run(sp, **kw):
        started.append(sp.hash)
        if sp.hash == "slow":
            fast_done.wait(10)
        if sp.hash == "bad":
            raise RuntimeError("bad run")
        if sp.hash == "going":
            time.sleep(0.2)
        finished.append(sp.hash)
        return sp.hash
    monkeypatch.setattr(launcher, "run", fake_run)
    monkeypatch.setenv(launcher.ENV_BACKEND, "local")
    out = []
    with launcher.completed([spec("slow"), spec("fast"), spec("next")], workers=2) as runs:
        for i, d in runs:
            out.append((i, d))
            if d == "fast":                        # the slow run ends only after the fast one is out
                fast_done.set()
    assert out[0] == (1, "fast") and sorted(out) == [(0, "slow"), (1, "fast"), (2, "next")]
    started.clear(); finished.clear(); fast_done.clear()
    with pytest.raises(RuntimeError, match="bad run"), \
            launcher.completed([spec("bad"), spec("going"), spec("never")], workers=2) as runs:
        list(runs)
    assert "never" not in started and finished == ["going"]


def test_a_stop_in_the_callers_code_stops_the_runs_still_going(monkeypatch):
    """Ctrl-C while the caller stores a result (not while waiting for a run): the children still
    running are asked to stop, and nothing else starts."""
    import threading
    import types
    stopped, started = threading.Event(), []

    def fake_run(sp, **kw):
        started.append(sp.hash)
        if sp.hash == "long":
            assert stopped.wait(10), "the run going was not stopped"
        return sp.hash
    monkeypatch.setattr(launcher, "run", fake_run)
    monkeypatch.setattr(launcher, "stop_all_children", stopped.set)
    monkeypatch.setenv(launcher.ENV_BACKEND, "local")
    specs = [types.SimpleNamespace(hash=h, requires=lambda: []) for h in ("long", "short", "later", "never")]
    with pytest.raises(KeyboardInterrupt), launcher.completed(specs, workers=2) as runs:
        for i, d in runs:
            if d == "short":                         # "later" has just taken its core
                raise KeyboardInterrupt
    assert stopped.is_set() and "never" not in started
