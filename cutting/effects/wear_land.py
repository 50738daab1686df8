"""Flank wear land growing with cut order: Ft rising with cumulative cut length.

Signature: dFt = A n b, dFc = MU_FLANK * dFt, n = cut_order (1, 2, ...), A >= 0.
The flank rubs the machined surface: its normal force adds to Ft, its friction
(MU_FLANK, the tool-specimen friction 0.2) to Fc.  Re-simulated as a wear
land VB = value * n (um per cut).
"""
import numpy as np

from . import CutChange, Effect
from ..tool import DEFAULT_FRICTION

MU_FLANK = DEFAULT_FRICTION


def features(tests, base, ctx):
    n = np.array([t.get("cut_order", k + 1) for k, t in enumerate(tests)], dtype=float)
    b = np.array([t["width_mm"] for t in tests])
    return np.column_stack([MU_FLANK * n * b, n * b])


EFFECT = Effect("wear_land", "wear_land_um_per_cut", "um/cut", (0.0, 100.0), features,
                lambda row, v, ctx: CutChange({"wear_land_um": v * row.get("cut_order", 1)}),
                "flank wear land growing with cut order")
