"""Cutting-edge radius (ploughing): a feed-independent force, larger in Ft than in Fc.

Signature: dFc = A b, dFt = PLOUGH_FT_OVER_FC * A b for every test (b = width
of cut), A >= 0 in N/mm.  The ratio 2 is the typical ploughing-force split
(Albrecht 1960); the DEM re-simulation, not this ratio, sets the value of r.
"""
import numpy as np

from . import CutChange, Effect

PLOUGH_FT_OVER_FC = 2.0


def features(tests, base, ctx):
    b = np.array([t["width_mm"] for t in tests])
    return np.column_stack([b, PLOUGH_FT_OVER_FC * b])


def cut_change(row, v, ctx):
    return CutChange({"edge_radius_um": v})


EFFECT = Effect("edge_radius", "edge_radius_um", "um", (0.0, 80.0), features, cut_change,
                "rounded cutting edge ploughing the surface")
