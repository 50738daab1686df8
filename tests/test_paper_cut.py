"""The paper cut's committed checkpoint: packed per file and unpacked to the same payload."""
import gzip
import json

from cutting import paper_cut
from slipcast import checkpoint


def _fake_checkpoint(run_dir, spec_hash, step):
    d = run_dir / checkpoint.DIR_NAME
    d.mkdir(parents=True)
    (d / checkpoint.SCENE_FILE).write_bytes(gzip.compress(b"scene bytes " * 1000))
    (d / checkpoint.STATE_FILE).write_bytes(b"state bytes " * 100)
    (d / checkpoint.META_FILE).write_text(json.dumps({"hash": spec_hash, "step": step, "time_s": 1e-6,
                                                       "saved_utc": "2026-01-01T00:00:00Z"}))


def test_a_packed_file_larger_than_a_part_is_split_and_joined(tmp_path, monkeypatch):
    """Every tracked file stays under 5 MB: a packed file is stored in PART_BYTES parts."""
    monkeypatch.setattr(paper_cut, "PART_BYTES", 1000)
    data = bytes(range(256)) * 10
    paper_cut._write_parts(tmp_path / "x.xz", data)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.xz.00", "x.xz.01", "x.xz.02"]
    assert max(p.stat().st_size for p in tmp_path.iterdir()) <= 1000
    assert paper_cut._read_parts(tmp_path / "x.xz") == data


def test_pack_then_unpack_gives_the_same_payload(tmp_path, monkeypatch):
    monkeypatch.setattr(paper_cut, "EXAMPLE", tmp_path / "example")
    monkeypatch.setattr(paper_cut, "PACKED", tmp_path / "example" / "checkpoint")
    spec = paper_cut.study_spec()
    src = tmp_path / "run_a"
    _fake_checkpoint(src, spec.hash, 20001)
    paper_cut.save_packed(spec, src)
    assert sorted(p.name for p in (tmp_path / "example" / "checkpoint").iterdir()) == \
        sorted([checkpoint.META_FILE] + [packed + ".00" for _, packed in paper_cut.PACKED_FILES])
    dst = tmp_path / "run_b"
    assert paper_cut.restore_packed(spec, dst)
    a, b = src / checkpoint.DIR_NAME, dst / checkpoint.DIR_NAME
    assert gzip.decompress((b / checkpoint.SCENE_FILE).read_bytes()) == \
        gzip.decompress((a / checkpoint.SCENE_FILE).read_bytes())
    assert (b / checkpoint.STATE_FILE).read_bytes() == (a / checkpoint.STATE_FILE).read_bytes()
    assert checkpoint.valid_meta(dst, spec.hash)["step"] == 20001
    assert not paper_cut.restore_packed(spec, dst)          # not newer than the run's own


def test_a_packed_checkpoint_of_another_spec_is_not_used(tmp_path, monkeypatch):
    monkeypatch.setattr(paper_cut, "EXAMPLE", tmp_path / "example")
    monkeypatch.setattr(paper_cut, "PACKED", tmp_path / "example" / "checkpoint")
    spec = paper_cut.study_spec()
    (tmp_path / "example" / "checkpoint").mkdir(parents=True)
    (tmp_path / "example" / "checkpoint" / checkpoint.META_FILE).write_text(json.dumps({"hash": "0123456789ab",
                                                                                      "step": 5}))
    assert not paper_cut.restore_packed(spec, tmp_path / "run_b")
    assert not (tmp_path / "run_b").exists()


def test_the_committed_paper_cut_is_of_the_study_spec():
    """The repository holds either the cut's checkpoint, of the spec the code builds today
    (a change to the cut that changes its hash makes it stale: re-run or drop it), or the
    finished cut's results."""
    if paper_cut.PACKED.exists():
        meta = json.loads((paper_cut.PACKED / checkpoint.META_FILE).read_text())
        assert meta["hash"] == paper_cut.study_spec().hash
    else:
        assert (paper_cut.EXAMPLE / "summary.json").is_file()


def test_the_measured_wall_time_sums_the_recorded_segments_only(tmp_path):
    import pytest
    from slipcast.errors import SpecError
    f = tmp_path / "wall_time.json"
    segs = [{"from_step": 1, "to_step": 101, "wall_s": 10.0}, {"from_step": 101, "to_step": 201, "wall_s": None},
            {"from_step": 201, "to_step": 401, "wall_s": 30.0}]
    f.write_text(json.dumps({"segments": segs}))
    w = paper_cut.measured_wall(f)
    assert (w["wall_s_measured"], w["steps_measured"], w["steps_total"]) == (40.0, 300, 400)
    assert w["wall_s_all_steps_at_measured_rate"] == pytest.approx(40.0 * 400 / 300)
    segs[2]["from_step"] = 202                                     # a hole between two segments
    f.write_text(json.dumps({"segments": segs}))
    with pytest.raises(SpecError, match="wall_time.json: segments: step 201"):
        paper_cut.measured_wall(f)
    assert paper_cut.measured_wall(tmp_path / "absent.json") is None
