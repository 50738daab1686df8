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
import math
import random

from slipcast.bond import BondSpec
from slipcast.packing import PackingSpec, preset
from slipcast.spec import Spec, require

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


def _elastic_energy(law) -> float:
    # no twist term: the bond has no twist spring (alphaKtw 0, slipcast.bond), and the law's
    # twistElastEnergy() divides by that zero stiffness (NaN)
    return law.normElastEnergy() + law.shearElastEnergy() + law.bendingElastEnergy()


def task(spec: RestSpec, h):
    from slipcast.scene import BondedSpecimen
    from slipcast.specimen import ensure_packing
    O = h.O
    pk = ensure_packing(spec.packing)
    sc = BondedSpecimen(O, pk, spec.bond, damping=0.0, timestep_safety=spec.timestep_safety)
    sc.install_bonds()
    law = sc.handles[3]
    rng = random.Random(spec.velocity_seed)
    for i in sc.ids:
        O.bodies[i].state.vel = (rng.gauss(0, spec.thermal_speed_m_s), rng.gauss(0, spec.thermal_speed_m_s), 0)
    O.trackEnergy = True
    n_steps = int(math.ceil(spec.duration_s / O.dt))
    every = max(1, n_steps // ENERGY_SAMPLES)
    rows = []

    def sample():
        e = dict(O.energy.items())
        kin = e.get("kinetic", 0.0)
        dissip = sum(v for k, v in e.items() if k not in ("kinetic", "gravWork"))
        el = _elastic_energy(law)
        rows.append((O.time, kin, el, dissip, kin + el + dissip, sc.monitor.n_tensile + sc.monitor.n_shear))

    O.step()                       # energies are filled in by the first step
    sample()
    done = 1
    while done < n_steps:
        k = min(every, n_steps - done)
        sc.advance(k)
        done += k
        sample()
        h.progress(O.iter, O.time, "E_total_J", rows[-1][4], done / n_steps)
    h.write_history(["time_s", "kinetic_J", "elastic_J", "dissipated_J", "total_J", "bonds_broken"], rows)
    e0 = rows[0][4]
    drift = [(r[4] - e0) / e0 for r in rows]
    h.meta(seed=spec.packing.seed, particles=len(sc.ids), steps=int(O.iter), dt_s=O.dt)
    return {
        "dt_s": O.dt, "steps": int(O.iter), "n_particles": len(sc.ids), "n_bonds": sc.monitor.n_bonds0,
        "energy_initial_J": e0, "energy_drift_end": drift[-1], "energy_drift_max_abs": max(abs(d) for d in drift),
        "bonds_broken": rows[-1][5], "bonded_fraction_end": sc.monitor.bonded_fraction(),
        "timestep_safety": spec.timestep_safety,
    }
