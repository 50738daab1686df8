"""The flat-joint signature: UCS/T of the shipped set and what each ingredient contributes.

Variants (all else equal): the shipped set; rolling resistance off after
breakage; bending breaks bonds (PFC's parallel-bond edge criterion, see
slipcast.bond); the parallel-bond-like law (both: bending breaks bonds and
nothing resists rotation once broken); cohesion equal to the tensile strength;
the interaction range reset to 1.0 (touching neighbours only).
"""
from slipcast.bond import BondSpec
from .suite import run_suite


def variants(bond: BondSpec):
    return [
        ("shipped flat-joint-like set", bond),
        ("rolling resistance off after breakage", bond.replace(rolling_after_break=False, eta_roll=0.0)),
        ("bending breaks bonds", bond.replace(bending_breaks=True)),
        ("parallel-bond-like (bending breaks, no rolling after)",
         bond.replace(bending_breaks=True, rolling_after_break=False, eta_roll=0.0)),
        ("cohesion = tensile strength", bond.replace(cohesion_Pa=bond.sigma_c_Pa)),
        ("interaction range 1.0", bond.replace(interaction_range=1.0)),
    ]


def signature_table(preset, bond, seed=1):
    rows = []
    for name, b in variants(bond):
        m, _ = run_suite(preset, b, seed, only=("ucs", "tension"))
        rows.append({"variant": name, "UCS_MPa": m["UCS_MPa"], "T_MPa": m["T_MPa"], "UCS_over_T": m["UCS_over_T"],
                     "tensile_crack_fraction_ucs": m["tensile_crack_fraction_ucs"], "params": b.to_dict()})
    return rows
