"""The flat-joint signature: UCS/T of the shipped set and what each ingredient contributes.

Variants (all else equal): the shipped set; rolling resistance off after
breakage; bending breaks bonds (PFC's parallel-bond edge criterion, see
slipcast.bond); the parallel-bond-like law (both: bending breaks bonds and
nothing resists rotation once broken); cohesion equal to the tensile strength;
the interaction range reset to 1.0 (touching neighbours only).
"""
from slipcast.bond import BondSpec
from slipcast.errors import SpecError
from .suite import load_macro, run_specs, suite_specs


#: the variants by key (``--variants`` on the CLI): name and how the bond differs from the shipped one
VARIANTS = {
    "shipped": ("shipped flat-joint-like set", {}),
    "no_rolling": ("rolling resistance off after breakage", {"rolling_after_break": False, "eta_roll": 0.0}),
    "bending": ("bending breaks bonds", {"bending_breaks": True}),
    "parallel_bond": ("parallel-bond-like (bending breaks, no rolling after)",
                      {"bending_breaks": True, "rolling_after_break": False, "eta_roll": 0.0}),
    "c_eq_sigma": ("cohesion = tensile strength", None),     # depends on the bond: see variants()
    "range_1": ("interaction range 1.0", {"interaction_range": 1.0}),
}
SIGNATURE_TESTS = ("ucs", "tension")      # longest first


def variants(bond: BondSpec, keys=None):
    """[(key, name, bond)] for *keys* (default: all, in the order of VARIANTS)."""
    keys = list(VARIANTS) if not keys else list(keys)
    unknown = [k for k in keys if k not in VARIANTS]
    if unknown:
        raise SpecError(f"--variants: unknown variant {unknown[0]!r} (known: {', '.join(VARIANTS)})")
    out = []
    for k in keys:
        name, change = VARIANTS[k]
        change = {"cohesion_Pa": bond.sigma_c_Pa} if change is None else change
        out.append((k, name, bond.replace(**change) if change else bond))
    return out


def signature_table(preset, bond, seed=1, keys=None):
    """UCS and direct tension of every variant, all tests in one pool (two YADE processes side by side)."""
    vs = variants(bond, keys)
    jobs = [(k, t, suite_specs(preset, b, seed)[t]) for t in SIGNATURE_TESTS for k, _, b in vs]
    dirs = run_specs([s for _, _, s in jobs])
    rows = []
    for k, name, b in vs:
        m = load_macro({t: d for (kk, t, _), d in zip(jobs, dirs) if kk == k})
        rows.append({"key": k, "variant": name, "UCS_MPa": m["UCS_MPa"], "T_MPa": m["T_MPa"],
                     "UCS_over_T": m["UCS_over_T"], "tensile_crack_fraction_ucs": m["tensile_crack_fraction_ucs"],
                     "params": b.to_dict()})
    return rows
