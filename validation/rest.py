"""The rest check: a bonded specimen at rest, undamped, with small thermal velocities.

What it measures is the integrator, not the material.  Every particle gets a
random velocity (Gaussian, ``thermal_speed_m_s`` per component, seeded); with
no damping and no load the total energy -- kinetic + elastic (normal, shear and
bending spring energy of the cohesive law) + dissipated -- must stay
constant, and with a thermal strain far below the bond's breaking strain no
bond may break.  Leapfrog (YADE's NewtonIntegrator) conserves energy to
O((omega dt)^2) below its stability limit and grows it without bound above,
so energy drift and spontaneous breaks show where the step is too large.
"""
from __future__ import annotations

import dataclasses

from slipcast.bond import BondSpec
from slipcast.packing import PackingSpec, preset
from slipcast.spec import Spec, require
from slipcast.tasks import register

#: per-component thermal speed: the strain it causes is ~ v / c_P = 0.1 / ~4 800 m/s
#: ~ 2e-5, ~40 x below the bond's tensile strain sigma_c / E, so a correct step breaks nothing
DEFAULT_THERMAL_SPEED_M_S = 0.1
#: simulated time at rest: ~100 P-wave transits of the tiny specimen (0.4 mm / ~4 800 m/s)
DEFAULT_REST_TIME_S = 10e-6
#: energy samples over the run
ENERGY_SAMPLES = 50


@dataclasses.dataclass(frozen=True)
class RestSpec(Spec):
    KIND = "rest"
    packing: PackingSpec = preset("tiny", "cutting", seed=1)
    bond: BondSpec = BondSpec()
    timestep_safety: float = 0.5
    thermal_speed_m_s: float = DEFAULT_THERMAL_SPEED_M_S
    duration_s: float = DEFAULT_REST_TIME_S
    velocity_seed: int = 1

    def check(self):
        require(0 < self.timestep_safety <= 4.0, "timestep_safety", f"must be within (0, 4] (got {self.timestep_safety})")
        require(self.thermal_speed_m_s > 0, "thermal_speed_m_s", f"must be > 0 (got {self.thermal_speed_m_s})")
        require(0 < self.duration_s <= 1e-3, "duration_s", f"must be within (0, 1e-3] s (got {self.duration_s})")


register(RestSpec, "slipcast.yade.rest:task")
