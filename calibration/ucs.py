"""Unconfined compression: the top platen moves down at constant velocity -> UCS, E.

Specimen W x H (compression shape); frictionless rigid platens (walls) touch
its top and bottom edges; no lateral walls.  Axial stress = mean of the two
platen forces / (W t) with the project's thickness t; axial strain = platen
approach / H0.  E is the secant modulus at 50 % of the peak; UCS the peak.
"""
from __future__ import annotations

import dataclasses

from slipcast.tasks import register
from .common import QuasiStaticSpec

#: history.csv's columns
COLUMNS = ["step", "time_s", "axial_strain", "axial_stress_Pa", "cracks_tensile", "cracks_shear"]


@dataclasses.dataclass(frozen=True)
class UCSSpec(QuasiStaticSpec):
    KIND = "ucs"


register(UCSSpec, "slipcast.yade.lab.ucs:task")
