"""The packing run in YADE: radius expansion in a fixed box, then damped relaxation
(the method: slipcast.packing's docstring), stored as packing.csv + packing.json."""
from __future__ import annotations

import math

from slipcast.packing import PackingSpec, draw_radii, save

__all__ = ["generate", "task"]

#: radius fraction at which expansion starts (area fraction ~ 0.87*0.25^2 ~ 5 %:
#: random centres rarely overlap, so no explosive start)
GROWTH_START = 0.25
#: number of expansion stages and steps per stage
GROWTH_STAGES = 40
GROWTH_STEPS_PER_STAGE = 300
#: relaxation stops when unbalanced force ratio falls below this, or after RELAX_MAX_STEPS
RELAX_UNBALANCED = 1e-3
RELAX_MAX_STEPS = 60000
#: genesis-only elastic modulus; the geometry, not the stiffness, sets the overlaps
GENESIS_YOUNG_PA = 28e9
#: non-viscous damping of the genesis (quasi-static expansion)
GENESIS_DAMPING = 0.7
#: reference values used only to express locked-in stress (SCFS card; docs/scfs.md)
REFERENCE_EC_PA = 28.0e9
REFERENCE_STRENGTH_PA = 25e6

def _expand_and_relax(O, spec, bodies, r, report):
    """Grow the radii to *r* in GROWTH_STAGES stages, then relax until the unbalanced force
    falls below RELAX_UNBALANCED (or RELAX_MAX_STEPS)."""
    from yade import utils
    total_steps = GROWTH_STAGES * GROWTH_STEPS_PER_STAGE
    for stage in range(1, GROWTH_STAGES + 1):
        g = GROWTH_START + (1 - GROWTH_START) * stage / GROWTH_STAGES
        for b, ri in zip(bodies, r):
            rad = ri * g
            b.shape.radius = rad
            b.state.mass = spec.density_kg_m3 * 4.0 / 3.0 * math.pi * rad ** 3
            b.state.inertia = (0.4 * b.state.mass * rad ** 2,) * 3
        O.dt = 0.5 * utils.PWaveTimeStep()
        O.run(GROWTH_STEPS_PER_STAGE, True)
        if report:
            report(O.iter, O.time, "growth", g, O.iter / (total_steps + RELAX_MAX_STEPS / 4))
    relaxed = O.iter
    while O.iter - relaxed < RELAX_MAX_STEPS:
        O.run(1000, True)
        ub = utils.unbalancedForce()
        if report:
            report(O.iter, O.time, "unbalanced", ub, min(1.0, O.iter / (total_steps + RELAX_MAX_STEPS / 4)))
        if ub == ub and ub < RELAX_UNBALANCED:
            break


def _contact_stats(O, ids):
    """(number of sphere-sphere contacts, their mean overlap strain d / (R1 + R2))."""
    import numpy as np
    first = ids[0]
    strains, n_contacts = [], 0
    for i in O.interactions:
        if not i.isReal or i.id1 < first or i.id2 < first:
            continue
        d = i.geom.penetrationDepth
        if d <= 0:
            continue
        n_contacts += 1
        r1, r2 = O.bodies[i.id1].shape.radius, O.bodies[i.id2].shape.radius
        strains.append(d / (r1 + r2))
    return n_contacts, float(np.mean(strains)) if strains else 0.0


def generate(spec: PackingSpec, O, report=None) -> dict:
    """Run the genesis in the (fresh) YADE scene *O*; return arrays and metadata."""
    import numpy as np
    from yade import utils
    from yade.wrapper import (FrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                              Bo1_Wall_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom,
                              Ig2_Wall_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                              Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator)

    x, y, r = draw_radii(spec)
    O.reset()
    mat = O.materials.append(FrictMat(young=GENESIS_YOUNG_PA, poisson=1.0 / 3.0, frictionAngle=0.0,
                                      density=spec.density_kg_m3))
    walls = [utils.wall((0, 0, 0), 0, material=mat), utils.wall((spec.width_m, 0, 0), 0, material=mat),
             utils.wall((0, 0, 0), 1, material=mat), utils.wall((0, spec.height_m, 0), 1, material=mat)]
    O.bodies.append(walls)
    ids = []
    for xi, yi, ri in zip(x, y, r):
        b = utils.sphere((xi, yi, 0.0), ri * GROWTH_START, material=mat)
        b.state.blockedDOFs = "zXY"
        ids.append(O.bodies.append(b))
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                        [Ip2_FrictMat_FrictMat_FrictPhys()],
                        [Law2_ScGeom_FrictPhys_CundallStrack()]),
        NewtonIntegrator(damping=GENESIS_DAMPING),
    ]
    bodies = [O.bodies[i] for i in ids]
    _expand_and_relax(O, spec, bodies, r, report)
    pos = np.array([[b.state.pos[0], b.state.pos[1]] for b in bodies])
    n_contacts, mean_strain = _contact_stats(O, ids)
    area = spec.width_m * spec.height_m
    meta = {
        "n_particles": int(len(r)),
        "porosity": float(1 - np.sum(np.pi * r ** 2) / area),
        "width_m": spec.width_m,
        "height_m": spec.height_m,
        "r_min_m": float(r.min()),
        "r_max_m": float(r.max()),
        "thickness_m": spec.thickness_m,
        "mean_coordination": float(2 * n_contacts / len(r)),
        "unbalanced_force": float(utils.unbalancedForce()),
        "genesis_steps": int(O.iter),
        "residual_contact_strain": mean_strain,
        "residual_contact_stress_Pa": REFERENCE_EC_PA * mean_strain,
        "residual_stress_over_strength": REFERENCE_EC_PA * mean_strain / REFERENCE_STRENGTH_PA,
    }
    return {"x_m": pos[:, 0], "y_m": pos[:, 1], "r_m": r, "meta": meta}


def task(spec: PackingSpec, h):
    res = generate(spec, h.O, report=h.progress)
    save(h.run_dir, res, spec)
    h.meta(seed=spec.seed, particles=res["meta"]["n_particles"], steps=int(h.O.iter))
    return res["meta"]
