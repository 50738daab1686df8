import json
import subprocess
import sys

import pytest

from slipcast.bond import BondSpec, load_params
from slipcast.errors import SpecError
from slipcast.packing import PackingSpec, preset
from tests.conftest import REPO


@pytest.mark.parametrize("field,value,needle", [
    ("width_m", -1e-3, "width_m"), ("height_m", 0.0, "height_m"), ("r_min_m", 0.0, "r_min_m"),
    ("r_max_m", 1e-6, "r_max_m"), ("porosity", 0.9, "porosity"), ("porosity", float("nan"), "porosity"),
    ("width_m", float("inf"), "width_m"), ("seed", 1.5, "seed"), ("porosity", "0.13", "porosity"),
    ("seed", True, "seed"), ("colour", 3, "colour"),
])
def test_packing_spec_rejects_bad_values(field, value, needle):
    d = PackingSpec().to_dict()
    d[field] = value
    with pytest.raises(SpecError) as e:
        PackingSpec.from_dict(d, source="x.json")
    msg = str(e.value)
    assert needle in msg and "x.json" in msg and "\n" not in msg


@pytest.mark.parametrize("field,value", [("Ec_Pa", -1.0), ("kn_over_ks", 0.5), ("sigma_c_Pa", 0.0),
                                         ("phi_deg", 95.0), ("interaction_range", 0.9),
                                         ("rolling_after_break", 1), ("eta_roll", -0.1)])
def test_bond_spec_rejects_bad_values(field, value):
    d = BondSpec().to_dict()
    d[field] = value
    with pytest.raises(SpecError, match=field):
        BondSpec.from_dict(d)


def test_hash_is_canonical_and_sensitive():
    a = PackingSpec(porosity=0.1 + 0.03)
    b = PackingSpec(porosity=0.13)
    assert a.hash == b.hash
    assert PackingSpec(seed=2).hash != b.hash
    assert BondSpec().hash != PackingSpec().hash
    # the hash is a function of the JSON content only
    c = PackingSpec.from_dict(json.loads(json.dumps(b.to_dict())))
    assert c.hash == b.hash


def test_presets_sizes():
    tiny, quick, paper = (preset(p) for p in ("tiny", "quick", "paper"))
    assert 200 <= tiny.expected_count() <= 600
    assert 2000 <= quick.expected_count() <= 3000
    assert 9000 <= paper.expected_count() <= 10200
    cut = preset("paper", "cutting")
    assert (cut.width_m, cut.height_m) == (2e-3, 1e-3)


def test_tiny_long_is_tiny_with_a_cutting_specimen_twice_as_long():
    """tiny_long: tiny's lab specimens, a cutting specimen of twice the length and the same
    height, and a default cut duration that grows with the length (the same share of the path)."""
    from cutting.spec_build import cut_length_scale, cut_spec
    for shape in ("compression", "beam"):
        assert preset("tiny_long", shape).hash == preset("tiny", shape).hash
    short, long_ = preset("tiny", "cutting"), preset("tiny_long", "cutting")
    assert (long_.width_m, long_.height_m) == (2 * short.width_m, short.height_m)
    assert [cut_length_scale(p) for p in ("tiny", "quick", "paper")] == [0.2, 0.5, 1.0]
    assert cut_spec("tiny_long", 0.06, 120).duration_s == pytest.approx(2 * cut_spec("tiny", 0.06, 120).duration_s)


def test_cut_packing_allows_for_the_facing():
    """The cut's packing is generated taller by the facing depth: faced, it is the nominal 2 x 1 mm."""
    from cutting.spec_build import cut_spec
    for facing in (4.0, 0.0, 2.5):
        s = cut_spec("paper", 0.1, 60, facing_depth_rmax=facing)
        assert s.packing.width_m == 2e-3
        assert s.packing.height_m - s.facing_depth_rmax * s.packing.r_max_m == pytest.approx(1e-3, rel=1e-9)
    assert cut_spec("paper", 0.1, 60).facing_depth_rmax > 0
    with pytest.raises(SpecError, match="--facing-rmax"):      # named as the user gave it
        cut_spec("tiny", 0.05, 60, facing_depth_rmax=-1)


def test_params_file_errors(tmp_path):
    p = tmp_path / "p.json"
    p.write_text('{"sigma_c_Pa": 1e6, "bogus": 1}')
    with pytest.raises(SpecError, match="bogus"):
        load_params(p)
    with pytest.raises(SpecError, match="not found"):
        load_params(tmp_path / "missing.json")


def test_cli_bad_spec_one_line_no_output(tmp_path):
    spec = tmp_path / "bad.json"
    spec.write_text(json.dumps({**PackingSpec().to_dict(), "r_max_m": 1e-6}))
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "slipcast", "pack", "--spec", str(spec), "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "r_max_m" in lines[0] and "bad.json" in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_later_field_at_default_keeps_the_hash():
    from slipcast.bond import BondSpec
    import json
    b = BondSpec()
    d = b.to_dict()
    assert "bending_breaks" in d and "bending_breaks" not in json.loads(b.canonical())["spec"]
    assert b.replace(bending_breaks=True).hash != b.hash
