"""Dynamometer dynamics: ringing changes histories and peaks, not means.

No mean-force signature (zero features); detected from the histories by
:func:`cutting.loop.history_checks` (a spectral peak carrying much of the
fluctuation power).  Nothing to re-simulate: it is corrected on the data side.
"""
import numpy as np

from . import Effect


def features(tests, base, ctx):
    return np.zeros((len(tests), 2))


EFFECT = Effect("dynamometer", "ringing_frequency_Hz", "Hz", (0.0, 1e6), features, None,
                "dynamometer resonance ringing in the histories", sign=0)
