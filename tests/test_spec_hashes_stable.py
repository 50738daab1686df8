"""Spec hashes pinned: a run's identity (its cache and run directory) does not change when
code moves.  One representative spec of every run kind, the paper-scale study cut included
(its run directory and committed checkpoint are named by this hash)."""
import pytest

#: name -> hash, measured before the files moved into their layers (docs/architecture.md);
#: the laboratory kinds re-pinned on purpose when their KIND_VERSION went to 2 (default step
#: 0.5 -> 1.0 of the stable bound), and to 3 (the rotational mode's cap; calibration.common.QuasiStaticSpec)
PINNED = {
    "bench_tiny_toolkit": "16e7655e3526",
    "bending_quick": "851c94578e39",   # lab kind 3 (rotational cap)
    "bending_tiny": "86d8e33a0e70",   # lab kind 3 (rotational cap)
    "bending_tiny_default_bond_fast": "a6fed3265c0e",   # lab kind 3 (rotational cap)
    "biaxial_quick": "6ec9014f1850",   # lab kind 3 (rotational cap)
    "biaxial_tiny": "74e8b21e37aa",   # lab kind 3 (rotational cap)
    "biaxial_tiny_default_bond_fast": "21b9fcadf4e3",   # lab kind 3 (rotational cap)
    "cut_quick_edge": "bb7ba8866a49",
    "cut_tiny_smoke": "5c62a7f689aa",
    "packing_quick_cutting_seed3": "dd16677c9c49",
    "packing_tiny_compression": "fe5354897dea",
    "pair_bending_default_bond": "03fd74bf2676",
    "pair_tension": "25b8fb1b3be4",
    "paper_cut": "c2c21a977de0",
    "rest_default": "39a495cdb7d7",
    "rest_safety1_seed2": "fa2fdf6deaee",
    "selftest_ok": "06daf9606702",
    "tension_quick": "dd163e4d6313",   # lab kind 3 (rotational cap)
    "tension_tiny": "5372e8a14749",   # lab kind 3 (rotational cap)
    "tension_tiny_default_bond_fast": "d2ec59f58951",   # lab kind 3 (rotational cap)
    "ucs_quick": "cb94ee971947",   # lab kind 3 (rotational cap)
    "ucs_tiny": "0633e33b8e6e",   # lab kind 3 (rotational cap)
    "ucs_tiny_default_bond_fast": "9c8198d98a00",   # lab kind 3 (rotational cap)
}


def _specs():
    from calibration.suite import suite_specs
    from cutting.paper_cut import study_spec
    from cutting.spec_build import cut_spec
    from slipcast.bond import BondSpec, load_params
    from slipcast.packing import preset
    from calibration.suite import DEFAULT_PARAMS
    from slipcast.pair import PairSpec
    from slipcast.selftest import SelfTestSpec
    from cutting.bench import BenchSpec
    from validation.rest import RestSpec
    shipped = load_params(DEFAULT_PARAMS)
    out = {
        "packing_tiny_compression": preset("tiny", "compression", 1),
        "packing_quick_cutting_seed3": preset("quick", "cutting", 3),
        "pair_tension": PairSpec(bond=shipped),
        "pair_bending_default_bond": PairSpec(mode="bending"),
        "selftest_ok": SelfTestSpec(mode="ok", steps=50),
        "bench_tiny_toolkit": BenchSpec(preset="tiny", mode="toolkit", steps=400, warmup_steps=10),
        "rest_default": RestSpec(),
        "rest_safety1_seed2": RestSpec(timestep_safety=1.0, velocity_seed=2),
        "paper_cut": study_spec(),
        "cut_tiny_smoke": cut_spec("tiny", feed_mm=0.025, speed_m_min=120.0, duration_ms=0.03, seed=1)
        .replace(timestep_safety=1.0),
        "cut_quick_edge": cut_spec("quick", feed_mm=0.1, speed_m_min=60.0, edge_radius_um=20.0,
                                   wear_land_um=10.0, friction=0.3, seed=2),
    }
    for preset_name in ("tiny", "quick"):
        for test, sp in suite_specs(preset_name, shipped, 1).items():
            out[f"{test}_{preset_name}"] = sp
    for test, sp in suite_specs("tiny", BondSpec(), 2, loading={"velocity_m_s": 0.2}).items():
        out[f"{test}_tiny_default_bond_fast"] = sp
    return out


def test_paper_cut_hash():
    assert _specs()["paper_cut"].hash == "c2c21a977de0"


@pytest.mark.parametrize("name", sorted(PINNED))
def test_spec_hash_pinned(name):
    assert _specs()[name].hash == PINNED[name]


def test_every_spec_is_pinned():
    assert sorted(_specs()) == sorted(PINNED)


def test_paper_cut_checkpoint_unpickles_without_yade():
    """The committed checkpoint's state pickles slipcast.packing.Packing/PackingSpec and
    slipcast.bond.BondSpec: those stay importable there (and YADE-free) so a later session
    resumes the run."""
    import io
    import lzma
    import pickle
    import sys
    from pathlib import Path
    from cutting.paper_cut import _read_parts
    packed = Path(__file__).resolve().parent.parent / "examples" / "paper_cut" / "checkpoint" / "state.pkl.xz"
    if not (packed.parent / "meta.json").is_file():
        pytest.skip("no committed checkpoint (the paper cut completed)")
    seen = set()

    class Recording(pickle.Unpickler):
        def find_class(self, module, name):
            seen.add((module, name))
            return super().find_class(module, name)
    state = Recording(io.BytesIO(lzma.decompress(_read_parts(packed)))).load()
    assert {("slipcast.packing", "Packing"), ("slipcast.bond", "BondSpec")} <= seen
    assert set(state) == {"scene", "recorder"}
    assert not any(m == "yade" or m.startswith("yade.") for m in sys.modules)
