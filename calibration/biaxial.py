"""Biaxial compression with servo-controlled confinement -> E, nu, peak deviatoric stress.

Four frictionless rigid walls touch the specimen (W x H).  Phase 1: all four
walls are servo-controlled to the confining stress sigma_0 (isotropic
consolidation) until every wall is within ``CONSOLIDATION_TOL``.  Phase 2: the
top platen moves down at constant velocity; the lateral walls stay under
servo control.

Servo (PFC's gain plus an integral term): every ``SERVO_EVERY`` steps (several
times per monitor period) each lateral wall gets the velocity
    v = G e + I,   I <- I + SERVO_INTEGRAL G e,   e = sigma_wall - sigma_0,
    G = alpha * A / (k_w * S * dt),   S = SERVO_EVERY
with A = H t its area, k_w the sum of the normal stiffnesses of its contacts,
alpha = ``SERVO_ALPHA``.  PFC's purely proportional servo lags a dilating
specimen by (dilation rate / G); the integral term removes that lag.  Clamped to |v| <= ``SERVO_VMAX_FACTOR`` x the platen
velocity (the servo must be allowed to outrun the platen or confinement
drifts once dilation starts: docs/yade.md).  Running it every S
steps instead of every step keeps its cost small (a Python servo every step
cost ~35 %; every 10 steps it reads 4 forces and ~80 contacts).

Definitions (compression and shortening positive):
  axial strain    eps_a = (H0 - H) / H0;  lateral strain eps_l = (W - W0) / W0
  volumetric (2D) eps_v = eps_a - eps_l
  q = sigma_axial - sigma_lateral;  E = secant of q(eps_a) at 50 % of peak q
  nu = slope of eps_l vs eps_a (least squares) between 10 % and 50 % of peak q
Servo quality is reported as the largest relative confinement error over the
linear range (q <= 50 % of peak) of the wall stress averaged over
SERVO_REPORT_WINDOW records (and, instantaneous, over the whole pre-peak
branch, where crack bursts near the peak jolt the walls).
"""
from __future__ import annotations

import dataclasses

from slipcast.spec import require
from slipcast.tasks import register
from .common import QuasiStaticSpec

#: history.csv's columns
COLUMNS = ["step", "time_s", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_Pa",
           "lateral_stress_Pa", "deviatoric_stress_Pa", "cracks_tensile", "cracks_shear"]


@dataclasses.dataclass(frozen=True)
class BiaxialSpec(QuasiStaticSpec):
    KIND = "biaxial"
    confining_stress_Pa: float = 1e6

    def check(self):
        super().check()
        require(self.confining_stress_Pa > 0, "confining_stress_Pa",
                f"must be > 0 (got {self.confining_stress_Pa})")


register(BiaxialSpec, "slipcast.yade.lab.biaxial:task")
