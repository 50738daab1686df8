"""Direct tension: the top grip layer is pulled up at constant velocity -> T.

Grip layers are the particles whose centres lie within ``GRIP_DEPTH`` (in
units of Rmax) of the top and bottom edges; they are made non-dynamic (the
"fixed together" upper row of the reference study): the top grip moves at
+velocity, the bottom grip is held.  Tensile stress = sum of the bond forces
on the top grip / (W t); strain = grip separation change / H0.
"""
from __future__ import annotations

import dataclasses

from slipcast.tasks import register
from .common import QuasiStaticSpec

#: history.csv's columns
COLUMNS = ["step", "time_s", "axial_strain", "axial_stress_Pa", "cracks_tensile", "cracks_shear"]


@dataclasses.dataclass(frozen=True)
class TensionSpec(QuasiStaticSpec):
    KIND = "tension"
    max_strain: float = 0.01


register(TensionSpec, "slipcast.yade.lab.tension:task")
