"""Two bonded particles loaded kinematically: checks the bond law against its mapping.

Modes
  tension   particle 2 pulled along the centre line until the bond breaks
  shear     particle 2 moved normal to the centre line (no normal force) until it breaks
  stiffness a small normal stretch, kn from force / stretch
  rolling   shear break under a small compression, then particle 2 spun about z:
            the moment carried by the broken contact is recorded
  bending   particle 2 spun about z from the intact state: the edge load
            -Fn + 3|M|/r of the bending criterion is recorded up to the break

Particle 1 is fixed, particle 2 is non-dynamic with an imposed velocity.
The crack monitor runs every step here, so the recorded type is exact.
"""
from __future__ import annotations

import dataclasses

from .bond import BondSpec
from .spec import Spec, require
from .tasks import register

MODES = ("tension", "shear", "stiffness", "rolling", "bending")
#: imposed displacement per step as a fraction of the break displacement:
#: 1/2000 keeps the force resolution at 0.05 % of the strength
STEPS_TO_BREAK = 2000


@dataclasses.dataclass(frozen=True)
class PairSpec(Spec):
    KIND = "pair"
    mode: str = "tension"
    r1_m: float = 5e-6
    r2_m: float = 10e-6
    bond: BondSpec = BondSpec()
    density_kg_m3: float = 2200.0

    def check(self):
        require(self.mode in MODES, "mode", f"must be one of {MODES} (got {self.mode!r})")
        require(self.r1_m > 0 and self.r2_m > 0, "r1_m", "radii must be > 0")


register(PairSpec, "slipcast.yade.pair:task")
