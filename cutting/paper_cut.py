"""The reference study's cut at paper scale, run so that it survives interruption.

    python3 -m cutting.paper_cut run [--threads N]     # make paper-cut
    python3 -m cutting.paper_cut save-checkpoint       # make paper-cut-save

The configuration is the study's: the ``paper`` preset (2 x 1 mm once faced,
~9 600 particles), h 0.1 mm, 60 m/min, rake 5 deg, clearance 7 deg, tool
friction 0.2, 1 ms of cutting, packing seed 1, the cut's default time step.
A cut of that size takes hours on a 2-core machine, so it checkpoints
(slipcast.checkpoint) and can be carried from one machine or sitting to the
next through the repository: ``save-checkpoint`` packs the run's latest
checkpoint into ``examples/paper_cut/checkpoint.tar.xz`` (xz: the scene file
compresses further), and ``run`` unpacks it into the run directory when that
holds no newer checkpoint of the same spec, then resumes.  Once the cut is
complete ``run`` publishes its small result files into ``examples/paper_cut/``
and removes the packed checkpoint.
"""
from __future__ import annotations

import json
import tarfile
from pathlib import Path

from slipcast import checkpoint, launcher
from slipcast.cli_util import OneLineParser, count_at_least_one, main_guard, publish
from slipcast.io import atomic_write_json, read_json
from .spec_build import RESULT_FILES, cut_spec

EXAMPLE = launcher.REPO / "examples" / "paper_cut"
ARCHIVE = EXAMPLE / "checkpoint.tar.xz"
#: the study's cutting conditions (README: the paper-scale reference cut)
STUDY_CUT = dict(feed_mm=0.1, speed_m_min=60.0, rake_deg=5.0, clearance_deg=7.0, friction=0.2,
                 duration_ms=1.0, seed=1)
#: the time step of the reference cut, x the bond law's bound (the time-step study, README)
PAPER_TIMESTEP_SAFETY = 1.0
#: checkpoint grid: ~9 600 particles at ~0.5e6 particle-steps/s on one core here make 20 000
#: steps ~6 min of wall; a save + reload of the scene costs a few seconds of it
PAPER_CHECKPOINT_EVERY_STEPS = 20_000


def study_spec():
    return cut_spec("paper", source="cutting.paper_cut", timestep_safety=PAPER_TIMESTEP_SAFETY,
                    **STUDY_CUT).replace(checkpoint_every_steps=PAPER_CHECKPOINT_EVERY_STEPS)


def _archive_meta():
    if not ARCHIVE.is_file():
        return None
    with tarfile.open(ARCHIVE, "r:xz") as tar:
        fh = tar.extractfile(f"{checkpoint.DIR_NAME}/{checkpoint.META_FILE}")
        return json.loads(fh.read()) if fh else None


def restore_archive(spec, run_dir: Path) -> bool:
    """Unpack the committed checkpoint into *run_dir* if it is of *spec* and newer than the
    run directory's own; returns whether it did."""
    meta = _archive_meta()
    if not meta or meta.get("hash") != spec.hash:
        return False
    own = checkpoint.valid_meta(run_dir, spec.hash)
    if own and own["step"] >= meta["step"]:
        return False
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(run_dir / "spec.json", {"kind": spec.KIND, "hash": spec.hash, "spec": spec.to_dict()})
    for name in (checkpoint.DIR_NAME, checkpoint.DIR_NAME + ".old"):
        target = run_dir / name
        if target.exists():
            import shutil
            shutil.rmtree(target)
    with tarfile.open(ARCHIVE, "r:xz") as tar:
        tar.extractall(run_dir, filter="data")
    return True


def save_archive(spec, run_dir: Path):
    meta = checkpoint.valid_meta(run_dir, spec.hash)
    if meta is None:
        raise SystemExit(f"cutting.paper_cut: error: no checkpoint of {spec.hash} in {run_dir}")
    EXAMPLE.mkdir(parents=True, exist_ok=True)
    tmp = ARCHIVE.with_name("." + ARCHIVE.name + ".tmp")
    with tarfile.open(tmp, "w:xz", preset=9) as tar:
        tar.add(meta["dir"], arcname=checkpoint.DIR_NAME)
    tmp.replace(ARCHIVE)
    print(f"checkpoint of step {meta['step']} (t = {meta['time_s']:.4e} s) -> {ARCHIVE} "
          f"({ARCHIVE.stat().st_size / 1e6:.1f} MB)")


def _main(argv=None):
    ap = OneLineParser(prog="python3 -m cutting.paper_cut", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--threads", type=count_at_least_one, default=1)
    sub.add_parser("save-checkpoint")
    args = ap.parse_args(argv)
    spec = study_spec()
    run_dir = launcher.run_dir_for(spec)
    if args.cmd == "save-checkpoint":
        save_archive(spec, run_dir)
        return 0
    if not launcher.is_complete(run_dir, spec) and restore_archive(spec, run_dir):
        print(f"restored the committed checkpoint ({ARCHIVE}) into {run_dir}")
    d = launcher.run(spec, profile=launcher.YadeProfile(threads=args.threads))
    publish(d, EXAMPLE, RESULT_FILES + [p.name for p in d.glob("*.png")])
    ARCHIVE.unlink(missing_ok=True)
    s = read_json(d / "summary.json")
    print(json.dumps({k: v for k, v in s.items() if not isinstance(v, list)}, indent=1))
    return 0


main = main_guard(_main, "python3 -m cutting.paper_cut")

if __name__ == "__main__":
    raise SystemExit(main())
