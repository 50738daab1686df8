"""Rate-dependent strength: forces rising with cutting speed.

dF = A F ln(v / v_ref), v_ref the campaign's median speed; amplitude A >= 0
(fractional force increase per e-fold of speed).  Re-simulated by scaling
the bond strengths by (1 + A ln(v / v_ref)) for that test.
"""
import math

import numpy as np

from . import CutChange, Effect


def features(tests, base, ctx):
    v = np.array([t["speed_m_min"] for t in tests])
    vref = float(np.median(v))
    lv = np.log(v / vref)
    fc = np.array([base[t["test_id"]]["Fc_N"] for t in tests])
    ft = np.array([base[t["test_id"]]["Ft_N"] for t in tests])
    return np.column_stack([fc * lv, ft * lv])


def cut_change(row, v, ctx):
    """Bond strengths x (1 + A ln(v / v_ref)) for this test's speed."""
    v_ref = ctx.reference_speed_m_min or row["speed_m_min"]
    return CutChange(strength_factor=1 + v * math.log(row["speed_m_min"] / v_ref))


EFFECT = Effect("rate", "strength_per_log_speed", "-", (0.0, 2.0), features, cut_change,
                "rate-dependent bond strength")
