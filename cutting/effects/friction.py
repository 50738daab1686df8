"""Tool-workpiece friction other than the assumed 0.2: the Ft/Fc split shifts.

Rake-face force balance (rake angle a, normal force N, friction mu N):
Fc = N (cos a + mu sin a), Ft = N (mu cos a - sin a); so per unit d(mu):
dFc = N sin a, dFt = N cos a, with N = Fc / (cos a + mu0 sin a) from the baseline.
Amplitude = d(mu), either sign.  Re-simulated with friction mu0 + d(mu).
"""
import math

import numpy as np

from . import CutChange, Effect
from ..tool import DEFAULT_FRICTION

MU0 = DEFAULT_FRICTION


def features(tests, base, ctx):
    out = []
    for t in tests:
        a = math.radians(t["rake_deg"])
        n = base[t["test_id"]]["Fc_N"] / (math.cos(a) + MU0 * math.sin(a))
        out.append((n * math.sin(a), n * math.cos(a)))
    return np.array(out)


EFFECT = Effect("friction", "delta_friction", "-", (-0.2, 0.6), features,
                lambda row, v, ctx: CutChange({"friction": MU0 + v}), "tool-workpiece friction other than 0.2", sign=0)
