"""Checkpoints, resume and stop signals (slipcast.checkpoint, launcher, yade_scripts/run.py)."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from slipcast import checkpoint
from slipcast.checkpoint import Checkpoint, valid_meta
from slipcast.results import provenance
from tests.conftest import REPO, smoke_cut_spec


class FakeScene:
    """Stands in for YADE's Omega: save() writes a file, iter/time are plain numbers."""

    def __init__(self, it=10, t=1e-6):
        self.iter, self.time, self.loaded = it, t, None

    def save(self, path):
        with open(path, "w") as fh:
            fh.write(f"scene at {self.iter}")

    def load(self, path):
        with open(path) as fh:
            self.loaded = fh.read()


def test_save_load_replace_and_clear(tmp_path):
    ck = Checkpoint(tmp_path, "abc123", every_s=0)
    assert ck.available() is None
    ck.save(FakeScene(10), {"rows": [(1.0, 2.0)]})
    ck.save(FakeScene(20), {"rows": [(1.0, 2.0), (3.0, 4.0)]})
    meta = valid_meta(tmp_path, "abc123")
    assert meta["step"] == 20 and valid_meta(tmp_path, "other") is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint"]   # the older one is gone
    O = FakeScene()
    state = ck.load(O)
    assert O.loaded == "scene at 20" and state["rows"] == [(1.0, 2.0), (3.0, 4.0)]
    assert state["_resumed_from"]["step"] == 20
    ck.clear()
    assert list(tmp_path.iterdir()) == []


def test_a_half_written_checkpoint_is_not_used(tmp_path):
    ck = Checkpoint(tmp_path, "abc123", every_s=0)
    ck.save(FakeScene(10), {})
    (tmp_path / "checkpoint" / checkpoint.STATE_FILE).unlink()
    assert valid_meta(tmp_path, "abc123") is None
    # a save killed before its rename leaves the previous one (.old) usable
    ck2 = Checkpoint(tmp_path / "b", "h", every_s=0)
    (tmp_path / "b").mkdir()
    ck2.save(FakeScene(5), {})
    (tmp_path / "b" / "checkpoint").rename(tmp_path / "b" / "checkpoint.old")
    assert valid_meta(tmp_path / "b", "h")["step"] == 5


def test_due_by_wall_time_or_stop_request(tmp_path):
    stop = {"v": False}
    ck = Checkpoint(tmp_path, "h", every_s=3600, stop_requested=lambda: stop["v"])
    assert not ck.due()
    stop["v"] = True
    assert ck.due()
    assert not Checkpoint(tmp_path, "h", every_s=0).due()        # 0: only on request


def test_every_s_from_env(monkeypatch):
    monkeypatch.setenv(checkpoint.ENV_EVERY, "12.5")
    assert checkpoint.every_s_from_env() == 12.5
    monkeypatch.setenv(checkpoint.ENV_EVERY, "often")
    with pytest.raises(ValueError, match=checkpoint.ENV_EVERY):
        checkpoint.every_s_from_env()


# ------------------------------------------------------------------ real YADE
#: the resume check's cut: the smoke cut (0.03 ms) on a step grid
RESUME_CUT = dict(duration_ms=0.03)
#: its step grid: ~44 000 steps at dt 6.8e-10 s, so four grid checkpoints before the end
RESUME_GRID_STEPS = 10_000


def _children_of_run(run_dir):
    out = subprocess.run(["pgrep", "-f", f"yade_scripts/run.py cut {run_dir}"], capture_output=True, text=True)
    return out.stdout.split()


#: the stop check's cut: a spec no other test runs (a cached run would end before the signal)
SIGTERM_CUT = dict(duration_ms=0.035)


def _start_cli(out, env):
    spec = smoke_cut_spec(**SIGTERM_CUT)
    cmd = [sys.executable, "-m", "cutting", "run", "--preset", "tiny", "--feed-mm", str(spec.feed_m * 1e3),
           "--speed-m-min", "120", "--duration-ms", str(SIGTERM_CUT["duration_ms"]),
           "--timestep-safety", str(spec.timestep_safety), "--out", str(out)]
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(pred, timeout=600):
    t0 = time.time()
    while not pred():
        if time.time() - t0 > timeout:
            raise AssertionError("timed out")
        time.sleep(0.2)


@pytest.mark.smoke
def test_killed_run_resumes_to_the_uninterrupted_result(runs_root, tmp_path):
    """SIGKILL the launching process part-way: its YADE child saves a checkpoint and exits
    (parent-death signal), nothing keeps running, and the re-run resumes from the
    checkpoint and ends with the same files as an uninterrupted run."""
    from slipcast import launcher
    spec = smoke_cut_spec(**RESUME_CUT).replace(checkpoint_every_steps=RESUME_GRID_STEPS)
    ref = launcher.run(spec, out_dir=tmp_path / "ref", quiet=True)
    run_dir = tmp_path / "killed"
    code = ("import sys; sys.path.insert(0, %r); from slipcast import launcher; from tests.conftest import "
            "smoke_cut_spec; launcher.run(smoke_cut_spec(duration_ms=%r).replace(checkpoint_every_steps=%d), "
            "out_dir=%r, quiet=True)" % (str(REPO), RESUME_CUT["duration_ms"], RESUME_GRID_STEPS, str(run_dir)))
    p = subprocess.Popen([sys.executable, "-c", code], cwd=REPO)
    _wait_for(lambda: valid_meta(run_dir, spec.hash) is not None)
    p.kill()
    p.wait()
    _wait_for(lambda: not _children_of_run(run_dir), timeout=120)
    meta = valid_meta(run_dir, spec.hash)
    assert meta and meta["step"] > 0 and not (run_dir / "summary.json").exists()
    launcher.run(spec, out_dir=run_dir, quiet=True)
    assert "@resumed" in (run_dir / "log.txt").read_text()
    assert not (run_dir / "checkpoint").exists()
    for f in ("summary.json", "history.csv", "cracks.csv"):
        assert (run_dir / f).read_bytes() == (ref / f).read_bytes(), f
    from cutting import library                     # the library row says which cut was resumed, and from where
    assert library.resumed_from_step(provenance(run_dir)) == meta["step"]
    assert library.resumed_from_step(provenance(ref)) == 0


@pytest.mark.smoke
def test_sigterm_to_the_cli_leaves_a_checkpoint_and_no_child(tmp_path):
    out = tmp_path / "o"
    env = dict(os.environ, **{checkpoint.ENV_EVERY: "0"})      # only the checkpoint the stop writes
    p = _start_cli(out, env)
    spec = smoke_cut_spec(**SIGTERM_CUT)
    from slipcast import launcher
    run_dir = launcher.run_dir_for(spec)
    _wait_for(lambda: "@progress" in ((run_dir / "log.txt").read_text() if (run_dir / "log.txt").exists() else ""))
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=180)
    assert p.returncode == 143, err
    assert len(err.strip().splitlines()) >= 1 and "resume" in err.strip().splitlines()[-1]
    assert not _children_of_run(run_dir)
    assert valid_meta(run_dir, spec.hash) is not None
    assert not (run_dir / "provenance.json").exists()


#: two cuts no other test runs, launched side by side by run_many
RUN_MANY_CUTS = (dict(duration_ms=0.036), dict(duration_ms=0.037))


@pytest.mark.smoke
def test_sigterm_to_a_run_many_caller_stops_every_child_with_a_checkpoint(tmp_path):
    """A command running cuts side by side (launcher.run_many: campaigns, the effect library,
    the loop) that gets SIGTERM stops all its YADE children -- each leaves a checkpoint -- and
    exits; nothing keeps running to race a re-run for the run directory."""
    from slipcast import launcher
    specs = [smoke_cut_spec(**kw) for kw in RUN_MANY_CUTS]
    dirs = [launcher.run_dir_for(sp) for sp in specs]
    code = ("import sys; sys.path.insert(0, %r); from slipcast import launcher, cli_util; "
            "from tests.conftest import smoke_cut_spec; cli_util.install_stop_signals(); "
            "launcher.run_many([smoke_cut_spec(**kw) for kw in %r], workers=2)" % (str(REPO), RUN_MANY_CUTS))
    env = dict(os.environ, **{checkpoint.ENV_EVERY: "0"})      # only the checkpoints the stop writes
    p = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, env=env, stderr=subprocess.PIPE, text=True)

    def both_stepping():
        return all("@progress" in ((d / "log.txt").read_text() if (d / "log.txt").exists() else "") for d in dirs)
    _wait_for(both_stepping)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=180)
    for sp, d in zip(specs, dirs):
        assert not _children_of_run(d), d
        assert valid_meta(d, sp.hash) is not None, d
        assert not (d / "provenance.json").exists()
