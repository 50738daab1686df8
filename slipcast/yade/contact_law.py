"""The flat-joint-like bond in a YADE scene: material, engines, bond installation, stable step.

The mapping from the spec's fields to YADE's attributes, and why, is slipcast.bond's
docstring; this module applies it.
"""
from __future__ import annotations

import math

from slipcast.bond import BondSpec, COORDINATION_BOUND, rotational_cap

#: temporary strength used during the bonding step so no range bond breaks
#: before its real strength and stress-free state are installed
BONDING_STRENGTH_PA = 1e30


def particle_material(bond: BondSpec, density: float):
    from yade.wrapper import CohFrictMat
    return CohFrictMat(young=bond.young_Pa, poisson=1.0 / bond.kn_over_ks,
                       frictionAngle=math.atan(bond.mu), density=density,
                       isCohesive=True, fragile=True, momentRotationLaw=True,
                       normalCohesion=BONDING_STRENGTH_PA, shearCohesion=BONDING_STRENGTH_PA,
                       alphaKr=bond.alpha_kr, alphaKtw=0.0,
                       etaRoll=bond.eta_roll, etaTwist=-1.0)


def add_particles(O, packing, bond: BondSpec, x_offset=0.0, y_offset=0.0):
    """Spheres of *packing* in scene *O*, locked to the x-y plane; returns their ids."""
    from yade import utils
    mat = O.materials.append(particle_material(bond, packing.spec.density_kg_m3))
    ids = []
    for x, y, r in zip(packing.x, packing.y, packing.r):
        b = utils.sphere((float(x) + x_offset, float(y) + y_offset, 0.0), float(r), material=mat)
        b.state.blockedDOFs = "zXY"
        ids.append(O.bodies.append(b))
    return ids


def interaction_engines(bond: BondSpec, extra_bo1=(), extra_ig2=(), frict_ip2=None):
    """(collider, interaction loop, cohesive law) for a bonded specimen plus boundaries."""
    from yade.wrapper import (InsertionSortCollider, Bo1_Sphere_Aabb, InteractionLoop,
                              Ig2_Sphere_Sphere_ScGeom6D, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                              Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom6D_CohFrictPhys_CohesionMoment,
                              Law2_ScGeom_FrictPhys_CundallStrack)
    bo1 = Bo1_Sphere_Aabb(label="bo1Sphere")
    ig2 = Ig2_Sphere_Sphere_ScGeom6D(label="ig2Sphere")
    law = Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True,
                                                    always_use_moment_law=bond.rolling_after_break,
                                                    label="cohLaw")
    ip2c = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=False,
                                                    label="ip2Coh")
    collider = InsertionSortCollider([bo1, *extra_bo1])
    loop = InteractionLoop([ig2, *extra_ig2],
                           [ip2c, frict_ip2 or Ip2_FrictMat_FrictMat_FrictPhys()],
                           [law, Law2_ScGeom_FrictPhys_CundallStrack()])
    return collider, loop, (bo1, ig2, ip2c, law)


def install_bonds(O, bond: BondSpec, ids, handles, thickness_m: float, newton):
    """Bond every pair of *ids* within the interaction range; stress-free; returns bond pairs.

    *handles* is the tuple returned by :func:`interaction_engines`; *newton* the
    NewtonIntegrator (paused for the creation step).
    """
    bo1, ig2, ip2c, law = handles
    idset = set(ids)
    bo1.aabbEnlargeFactor = bond.interaction_range
    ig2.interactionDetectionFactor = bond.interaction_range
    ip2c.setCohesionNow = True
    newton.dead = True
    O.run(1, True)
    newton.dead = False
    ip2c.setCohesionNow = False
    bo1.aabbEnlargeFactor = -1.0   # back to plain contact detection
    ig2.interactionDetectionFactor = 1.0
    tan_phi = math.tan(math.radians(bond.phi_deg))
    pairs = []
    for i in O.interactions:
        if not i.isReal or i.id1 not in idset or i.id2 not in idset:
            continue
        p = i.phys
        if not p.cohesionBroken and p.normalAdhesion > 0:
            r1, r2 = O.bodies[i.id1].shape.radius, O.bodies[i.id2].shape.radius
            area = 2.0 * min(r1, r2) * thickness_m
            p.kn = bond.Ec_Pa * area / (r1 + r2)
            p.ks = p.kn / bond.kn_over_ks
            p.kr = bond.alpha_kr * p.ks * r1 * r2
            p.normalAdhesion = bond.sigma_c_Pa * area
            p.shearAdhesion = bond.cohesion_Pa * area
            p.tangensOfFrictionAngle = tan_phi
            p.maxRollPl = -1.0          # intact: elastic in bending
            p.unp = i.geom.penetrationDepth   # stress-free installation
            p.shearForce = (0, 0, 0)
            p.normalForce = (0, 0, 0)
            p.moment_bending = (0, 0, 0)
            p.moment_twist = (0, 0, 0)
            pairs.append((i.id1, i.id2))
    reduction = remove_locked_in_overlap(O, pairs)
    O.forces.f(0, sync=True)   # stale per-thread force buffers would kick particles
    return pairs, reduction


def remove_locked_in_overlap(O, pairs):
    """Reduce each particle's contact radius by half its largest overlap; keep bonds stress-free.

    At 13 % area porosity a 2D packing is denser than its jamming point, so
    the genesis leaves overlaps of ~2 % of the contact length (reported by
    :mod:`slipcast.yade.genesis`).  Stress-free bonds hide them only while intact: a
    pair broken in tension would still overlap and the new frictional contact
    would push it apart with ~10x the bond strength.  PFC's flat joint avoids
    this because the broken joint keeps its installation gap; here the same
    is obtained by shrinking radii (masses and inertia unchanged) so that no
    pair overlaps, and moving every bond's reference ``unp`` by the same
    amount.  The packing's porosity (mass distribution) is unchanged; the
    contact geometry is that of the installation gap.  Returns the mean
    relative radius reduction.
    """
    shrink = {}
    for a, b in pairs:
        d = O.interactions[a, b].geom.penetrationDepth
        if d > 0:
            shrink[a] = max(shrink.get(a, 0.0), 0.5 * d)
            shrink[b] = max(shrink.get(b, 0.0), 0.5 * d)
    rel = []
    for bid, s in shrink.items():
        sh = O.bodies[bid].shape
        rel.append(s / sh.radius)
        sh.radius -= s
    for a, b in pairs:
        p = O.interactions[a, b].phys
        p.unp -= shrink.get(a, 0.0) + shrink.get(b, 0.0)
    n = len({i for pr in pairs for i in pr})
    return sum(rel) / n if n else 0.0


def critical_timestep(O, ids, bond: BondSpec, coordination_bound: float = COORDINATION_BOUND) -> float:
    """Stable explicit step for the bonded material.

    The stiffest contact has kn <= Ec * t (A/L <= t); a particle with
    ``coordination_bound`` such contacts has k <= c * Ec * t, so
    dt = min sqrt(m / k) over particles, a conservative 2D bound that does not
    skip stress-free bonds (GlobalStiffnessTimeStepper does: docs/yade.md); times the
    rotational mode's cap (slipcast.bond.rotational_cap: 1 for the shipped set, shorter for
    a stiffer shear or rolling spring).
    """
    mins = min(O.bodies[i].state.mass for i in ids)
    r = [O.bodies[i].shape.radius for i in ids]
    t = min(r) + max(r)   # bound on thickness for the range of radii present
    # the rotational mode's margin (slipcast.bond.rotational_cap): 1 for the validated set
    cap = rotational_cap(bond, max(r) / min(r))
    return cap * math.sqrt(mins / (coordination_bound * bond.Ec_Pa * t))
