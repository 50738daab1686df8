"""The rest check in YADE (what it measures and why: validation.rest)."""
from __future__ import annotations

import math
import random

from validation.rest import ENERGY_SAMPLES, RestSpec
from .specimen import BondedSpecimen, built_packing


def _elastic_energy(law) -> float:
    # no twist term: the bond has no twist spring (alphaKtw 0, slipcast.bond), and the law's
    # twistElastEnergy() divides by that zero stiffness (NaN)
    return law.normElastEnergy() + law.shearElastEnergy() + law.bendingElastEnergy()


def task(spec: RestSpec, h):
    O = h.O
    pk = built_packing(spec.packing)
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
