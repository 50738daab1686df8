"""Four-point bending of a beam -> modulus of rupture (MOR).

Beam L x d (beam shape, 3 mm long at paper scale).  Two rigid support
cylinders (fixed spheres of radius R_s in the plane: disks) under the beam at
x = c +- S/2 with span S = SPAN_FRACTION L; two loading cylinders on top at
x = c +- S/6 (load span S/3, third-point loading) move down at constant
velocity.  F is the total vertical force on the loading cylinders, b the
project's thickness t, d the beam depth.  With a = (S - S/3)/2 = S/3 between
each support and its loading point, the bending moment between the loading
points is F a / 2 and

    MOR = 3 F (S - S/3) / (2 b d^2) = F S / (b d^2)        (third-point loading)

evaluated at the peak force.  Strain column: mid-span deflection / S.
"""
from __future__ import annotations

import dataclasses

from slipcast.tasks import register
from .common import QuasiStaticSpec

#: history.csv's columns
COLUMNS = ["step", "time_s", "deflection_m", "deflection_over_span", "force_N", "flexural_stress_Pa",
           "cracks_tensile", "cracks_shear"]


@dataclasses.dataclass(frozen=True)
class BendingSpec(QuasiStaticSpec):
    KIND = "bending"
    max_strain: float = 0.02


register(BendingSpec, "slipcast.yade.lab.bending:task")
