"""Machine/tool compliance: the actual feed is below nominal, the more the larger the force.

h_eff = h - C Ft (the thrust pushes the tool away).  Linearised: dF = -C Ft dF/dh,
with dF/dh from the baseline simulations across feeds (least-squares slope).
Signature amplitude A = C (mm/N) >= 0.  Re-simulated with the reduced feed.
"""
import numpy as np

from . import CutChange, Effect


def features(tests, base, ctx):
    feeds = np.array([t["feed_mm"] for t in tests])
    fc = np.array([base[t["test_id"]]["Fc_N"] for t in tests])
    ft = np.array([base[t["test_id"]]["Ft_N"] for t in tests])
    if len(set(feeds)) < 2:
        return np.zeros((len(tests), 2))
    dfc = np.polyfit(feeds, fc, 1)[0]
    dft = np.polyfit(feeds, ft, 1)[0]
    return np.column_stack([-ft * dfc, -ft * dft])


#: the actual feed never falls below this fraction of the nominal one (a tool deflected
#: past it no longer cuts: the linear compliance model has left its range)
MIN_FEED_FRACTION = 0.05


def cut_change(row, v, ctx):
    """The feed the deflected tool actually cuts: h - C x the measured thrust."""
    return CutChange({"feed_mm": max(row["feed_mm"] * MIN_FEED_FRACTION, row["feed_mm"] - v * ctx.measured_Ft_N)})


EFFECT = Effect("compliance", "compliance_mm_per_N", "mm/N", (0.0, 1e-2), features, cut_change,
                "machine/tool compliance reducing the actual feed")
