"""Charge-amplifier drift: a linear trend within a cut (histories only).

No mean-force signature once the steady mean is taken; detected by the
drift check of :func:`cutting.measured.steady_average` over the histories.
"""
import numpy as np

from . import Effect


def features(tests, base, ctx):
    return np.zeros((len(tests), 2))


EFFECT = Effect("drift", "drift_fraction", "-", (-1.0, 1.0), features, None,
                "charge-amplifier drift (linear trend within a cut)", sign=0)
