"""The reference study's cut at paper scale, run so that it survives interruption.

    python3 -m cutting.paper_cut run [--threads N]     # make paper-cut
    python3 -m cutting.paper_cut save-checkpoint       # make paper-cut-save

The configuration is the study's: the ``paper`` preset (2 x 1 mm once faced,
~9 600 particles), h 0.1 mm, 60 m/min, rake 5 deg, clearance 7 deg, tool
friction 0.2, 1 ms of cutting, packing seed 1, the cut's default time step.
A cut of that size takes hours on a 2-core machine, so it checkpoints
(slipcast.checkpoint) and can be carried from one machine or sitting to the
next through the repository: ``save-checkpoint`` packs the run's latest
checkpoint into ``examples/paper_cut/checkpoint/`` (each file xz-compressed, the
scene from its raw binary archive: 16 MB raw, 6.2 MB gzip, 4.8 MB xz at paper
scale), and ``run`` unpacks it into the run directory when that holds no newer
checkpoint of the same spec, then resumes.  The payload is the same bytes, so a
resumed grid run stays bit-identical.  Once the cut is complete ``run``
publishes its small result files into ``examples/paper_cut/`` and removes the
packed checkpoint.
"""
from __future__ import annotations

import gzip
import json
import lzma
import shutil
from pathlib import Path

from slipcast import checkpoint, launcher
from slipcast.cli_util import OneLineParser, count_at_least_one, main_guard, publish
from slipcast.results import read_summary
from .spec_build import RESULT_FILES, cut_spec
from .tool import DEFAULT_FRICTION

EXAMPLE = launcher.REPO / "examples" / "paper_cut"
PACKED = EXAMPLE / "checkpoint"
#: (file in a checkpoint, file in the packed copy): the scene is stored raw-then-xz, not gzip-then-xz
PACKED_FILES = ((checkpoint.SCENE_FILE, "scene.yade.xz"), (checkpoint.STATE_FILE, checkpoint.STATE_FILE + ".xz"))
XZ_PRESET = 9 | lzma.PRESET_EXTREME
#: a packed file is stored in parts of at most this size (NAME.00, NAME.01, ...): the
#: repository keeps every tracked file under 5 MB, and the scene's archive grows past it
#: as the cut breaks bonds
PART_BYTES = 4 * 1024 * 1024


def _write_parts(path: Path, data: bytes):
    for k in range(0, max(len(data), 1), PART_BYTES):
        (path.parent / f"{path.name}.{k // PART_BYTES:02d}").write_bytes(data[k:k + PART_BYTES])


def _read_parts(path: Path) -> bytes:
    """A packed file from its parts (or from one whole file, as packed before the split)."""
    parts = sorted(path.parent.glob(f"{path.name}.[0-9][0-9]"))
    return b"".join(p.read_bytes() for p in parts) if parts else path.read_bytes()
#: the study's cutting conditions (README: the paper-scale reference cut)
STUDY_CUT = dict(feed_mm=0.1, speed_m_min=60.0, rake_deg=5.0, clearance_deg=7.0, friction=DEFAULT_FRICTION,
                 duration_ms=1.0, seed=1)
#: the time step of the reference cut, x the bond law's bound (the time-step study, README)
PAPER_TIMESTEP_SAFETY = 1.0
#: checkpoint grid: ~9 600 particles at ~0.5e6 particle-steps/s on one core here make 20 000
#: steps ~6 min of wall; a save + reload of the scene costs a few seconds of it
PAPER_CHECKPOINT_EVERY_STEPS = 20_000


def study_spec():
    return cut_spec("paper", source="cutting.paper_cut", timestep_safety=PAPER_TIMESTEP_SAFETY,
                    **STUDY_CUT).replace(checkpoint_every_steps=PAPER_CHECKPOINT_EVERY_STEPS)


#: the cut's wall time, segment by segment over the sittings that ran it (written by hand from
#: each sitting's record, the last segment from the run's provenance; read by cutting.bench)
WALL_TIME_FILE = EXAMPLE / "wall_time.json"


def measured_wall(path=WALL_TIME_FILE):
    """{wall_s_measured, steps_measured, steps_total, wall_s_all_steps_at_measured_rate} from the
    segments of *path* whose wall time was recorded; None when the file is absent."""
    from slipcast.errors import SpecError
    if not Path(path).is_file():
        return None
    try:
        d = json.loads(Path(path).read_text())
        segs = [(int(g["from_step"]), int(g["to_step"]), None if g["wall_s"] is None else float(g["wall_s"]))
                for g in d["segments"]]
    except (ValueError, KeyError, TypeError) as exc:
        raise SpecError(f"{path}: segments: not a list of from_step, to_step, wall_s ({exc})") from None
    for (a, b, _), (c, _, _) in zip(segs, segs[1:]):
        if c != b:
            raise SpecError(f"{path}: segments: step {b} is followed by a segment from step {c}")
    done = [(b - a, w) for a, b, w in segs if w is not None]
    steps = sum(n for n, _ in done)
    wall = sum(w for _, w in done)
    total = segs[-1][1] - segs[0][0]
    return {"wall_s_measured": wall, "steps_measured": steps, "steps_total": total,
            "wall_s_all_steps_at_measured_rate": wall * total / steps if steps else None}


def _packed_meta():
    try:
        return json.loads((PACKED / checkpoint.META_FILE).read_text())
    except (OSError, ValueError):
        return None


def restore_packed(spec, run_dir: Path) -> bool:
    """Unpack the committed checkpoint into *run_dir* if it is of *spec* and newer than the
    run directory's own; returns whether it did."""
    meta = _packed_meta()
    if not meta or meta.get("hash") != spec.hash:
        return False
    own = checkpoint.valid_meta(run_dir, spec.hash)
    if own and own["step"] >= meta["step"]:
        return False
    run_dir.mkdir(parents=True, exist_ok=True)      # the launcher writes spec.json when it resumes
    tmp = run_dir / f"{checkpoint.DIR_NAME}.unpack"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for name, packed in PACKED_FILES:
        data = lzma.decompress(_read_parts(PACKED / packed))
        (tmp / name).write_bytes(gzip.compress(data) if name.endswith(".gz") else data)
    shutil.copyfile(PACKED / checkpoint.META_FILE, tmp / checkpoint.META_FILE)
    for name in (checkpoint.DIR_NAME, checkpoint.DIR_NAME + ".old"):
        shutil.rmtree(run_dir / name, ignore_errors=True)
    tmp.rename(run_dir / checkpoint.DIR_NAME)
    return True


def save_packed(spec, run_dir: Path):
    meta = checkpoint.valid_meta(run_dir, spec.hash)
    if meta is None:
        raise SystemExit(f"cutting.paper_cut: error: no checkpoint of {spec.hash} in {run_dir}")
    src = Path(meta["dir"])
    tmp = EXAMPLE / ".checkpoint.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name, packed in PACKED_FILES:
        data = (src / name).read_bytes()
        if name.endswith(".gz"):
            data = gzip.decompress(data)
        _write_parts(tmp / packed, lzma.compress(data, preset=XZ_PRESET))
    shutil.copyfile(src / checkpoint.META_FILE, tmp / checkpoint.META_FILE)
    shutil.rmtree(PACKED, ignore_errors=True)
    tmp.rename(PACKED)
    size = sum(p.stat().st_size for p in PACKED.iterdir())
    print(f"checkpoint of step {meta['step']} (t = {meta['time_s']:.4e} s) -> {PACKED} ({size / 1e6:.1f} MB)")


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
        save_packed(spec, run_dir)
        return 0
    if not launcher.is_complete(run_dir, spec) and restore_packed(spec, run_dir):
        print(f"restored the committed checkpoint ({PACKED}) into {run_dir}")
    d = launcher.run(spec, profile=launcher.YadeProfile(threads=args.threads))
    publish(d, EXAMPLE, RESULT_FILES + [p.name for p in d.glob("*.png")])
    shutil.rmtree(PACKED, ignore_errors=True)
    s = read_summary(d).summary
    print(json.dumps({k: v for k, v in s.items() if not isinstance(v, list)}, indent=1))
    return 0


main = main_guard(_main, "python3 -m cutting.paper_cut")

if __name__ == "__main__":
    raise SystemExit(main())
