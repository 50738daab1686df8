"""The flat-joint-like bond: YADE's cohesive-frictional law set up to mimic PFC's flat joint.

PFC's flat joint (Potyondy 2012) is a bonded interface of finite size: it breaks
in tension (strength sigma_c) or in shear (cohesion c, friction angle phi_b),
and, unlike the parallel bond, the broken interface keeps resisting relative
rotation.  This module maps it onto ``CohFrictMat`` +
``Ip2_CohFrictMat_CohFrictMat_CohFrictPhys`` +
``Law2_ScGeom6D_CohFrictPhys_CohesionMoment`` of YADE 2023.02a.

Mapping (t = out-of-plane thickness, :mod:`slipcast.units`; r = min(R1, R2);
L = R1 + R2; A = 2 r t the joint area, as PFC's 2D contact area)

=====================  ======================================  =====================
spec field             YADE attribute (per bonded contact)     unit / formula
=====================  ======================================  =====================
Ec_Pa                  phys.kn = Ec * A / L                    N/m (PFC's deformability)
kn_over_ks             phys.ks = kn / kn_over_ks               N/m
sigma_c_Pa             phys.normalAdhesion = sigma_c * A       N   (tensile break)
cohesion_Pa            phys.shearAdhesion  = c * A             N
phi_deg                phys.tangensOfFrictionAngle = tan(phi)  - while bonded
mu                     tan(friction) after breakage            -
alpha_kr               phys.kr = alpha_kr * ks * R1 * R2       N m/rad
eta_roll               phys.maxRollPl = eta_roll * r           m   (after breakage)
interaction_range      Ig2 interactionDetectionFactor at the bonding step only
=====================  ======================================  =====================

Why set the adhesions per contact instead of through ``normalCohesion``?  In
2023.02a ``normalAdhesion = normalCohesion * min(R1,R2)^2`` (a stress times
Rmin^2, no pi, no thickness), which is not the 2D joint area; setting the
forces directly makes the strengths true stresses on A.

Material ``young`` = 2 Ec (= Ec t / r_mean with t = 2 r_mean): contacts that
form after bonding (frictional only) then get YADE's kn = 2 E R1R2/(R1+R2),
equal to Ec A / L for equal radii.

Failure, as coded in the law: tension ``-Fn > normalAdhesion`` erases the
interaction (``fragile``); shear ``|Fs| > shearAdhesion + Fn tan(phi)`` sets
``cohesionBroken`` (contact lives on, frictional).  Bending never breaks a bond
in this law.  ``bending_breaks`` adds PFC's parallel-bond criterion on top
(Potyondy & Cundall 2004): the largest normal stress on the joint edge,
``sigma = -Fn/A + |M| r / I`` with the 2D joint of width 2r and thickness t
(A = 2 r t, I = t (2r)^3 / 12), reaches sigma_c, i.e.
``-Fn + 3 |M| / r >= sigma_c A`` (t drops out).  The crack monitor checks it
at every check and breaks such a bond (typed tensile: the edge opens).  It is
off in the flat-joint-like set: a flat joint under bending opens on one side
only and keeps carrying load through its compressed side and, once broken,
through the rolling limit below.  With kn/ks = 3 and alpha_kr = 1 the bending
stiffness kr = ks R1 R2 equals PFC's parallel-bond value kn I / A = kn r^2 / 3
for equal radii, so the two variants differ only in their failure and
post-failure rules.

Rolling after breakage: intact bonds get ``maxRollPl = -1`` (elastic in
bending, no rolling limit); when the crack monitor sees a bond break it sets
``maxRollPl = eta_roll * r``; new contacts get it from the material's
``etaRoll``.  ``rolling_after_break`` switches ``always_use_moment_law``: off
gives a parallel-bond-like law (no moment once broken).

Bonds are installed once, stress-free (``unp`` = current penetration, shear
force and moment zeroed) with the integrator paused for the creation step, as
measured in docs/yade.md; contacts that form later are frictional.
Then the locked-in overlaps of the genesis are removed from the contact
geometry (:func:`remove_locked_in_overlap`), so a broken bond leaves two
particles that touch at their installation gap, not overlapping ones.
"""
from __future__ import annotations

import dataclasses
import math

from .spec import Spec, require

#: temporary strength used during the bonding step so no range bond breaks
#: before its real strength and stress-free state are installed
BONDING_STRENGTH_PA = 1e30


@dataclasses.dataclass(frozen=True)
class BondSpec(Spec):
    KIND = "bond"
    LATER_FIELDS = ("bending_breaks",)
    Ec_Pa: float = 28.0e9
    kn_over_ks: float = 3.0
    mu: float = 0.2
    sigma_c_Pa: float = 40e6
    cohesion_Pa: float = 400e6
    phi_deg: float = 30.0
    interaction_range: float = 1.1
    alpha_kr: float = 1.0
    eta_roll: float = 0.5
    rolling_after_break: bool = True
    #: PFC parallel-bond failure: the bending moment loads the bond's edge
    #: (``-Fn + 3|M|/r >= sigma_c A``, checked by the crack monitor); off for the
    #: flat joint, whose compressed side keeps the joint closed under bending
    bending_breaks: bool = False

    def check(self):
        require(self.Ec_Pa > 0, "Ec_Pa", f"must be > 0 (got {self.Ec_Pa})")
        require(self.kn_over_ks >= 1.0, "kn_over_ks", f"must be >= 1 (got {self.kn_over_ks})")
        require(0 <= self.mu <= 2, "mu", f"must be within [0, 2] (got {self.mu})")
        require(self.sigma_c_Pa > 0, "sigma_c_Pa", f"must be > 0 (got {self.sigma_c_Pa})")
        require(self.cohesion_Pa > 0, "cohesion_Pa", f"must be > 0 (got {self.cohesion_Pa})")
        require(0 <= self.phi_deg < 90, "phi_deg", f"must be within [0, 90) (got {self.phi_deg})")
        require(1.0 <= self.interaction_range <= 2.0, "interaction_range",
                f"must be within [1, 2] (got {self.interaction_range})")
        require(self.alpha_kr >= 0, "alpha_kr", f"must be >= 0 (got {self.alpha_kr})")
        require(self.eta_roll >= 0, "eta_roll", f"must be >= 0 (got {self.eta_roll})")

    @property
    def young_Pa(self) -> float:
        return 2.0 * self.Ec_Pa


def load_params(path) -> BondSpec:
    """A bond parameter file (JSON object of BondSpec fields; '_comment' keys allowed).

    Every field must be given: a missing one is refused, not filled in.  BondSpec's own
    defaults are not the shipped set (cohesion 400 MPa there, 200 MPa in
    calibration/params/flatjoint.json), so a silent fill would run a material nobody wrote."""
    from .errors import SpecError
    from .io import load_json_file
    data = load_json_file(path, "params file")
    if isinstance(data, dict):
        data = {k: v for k, v in data.items() if not k.startswith("_")}
    bond = BondSpec.from_dict(data, source=str(path))        # unknown fields and bad values first
    missing = [f.name for f in dataclasses.fields(BondSpec) if f.name not in data]
    if missing:
        raise SpecError(f"{path}: missing field '{missing[0]}' (a params file gives every field: "
                        f"{', '.join(f.name for f in dataclasses.fields(BondSpec))}; "
                        "start from calibration/params/flatjoint.json)")
    return bond


# --------------------------------------------------------------------------- YADE side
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
    :mod:`slipcast.packing`).  Stress-free bonds hide them only while intact: a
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


def critical_timestep(O, ids, bond: BondSpec, coordination_bound: float = 6.0) -> float:
    """Stable explicit step for the bonded material.

    The stiffest contact has kn <= Ec * t (A/L <= t); a particle with
    ``coordination_bound`` such contacts has k <= c * Ec * t, so
    dt = min sqrt(m / k) over particles, a conservative 2D bound that does not
    skip stress-free bonds (GlobalStiffnessTimeStepper does: docs/yade.md).
    """
    mins = min(O.bodies[i].state.mass for i in ids)
    r = [O.bodies[i].shape.radius for i in ids]
    t = min(r) + max(r)   # bound on thickness for the range of radii present
    return math.sqrt(mins / (coordination_bound * bond.Ec_Pa * t))


def estimated_timestep(packing_spec, bond: BondSpec, safety: float, density_scaling: float = 1.0,
                       coordination_bound: float = 6.0) -> float:
    """The explicit step :func:`critical_timestep` x *safety* will give, from the spec alone
    (before YADE starts): the lightest possible particle (radius r_min_m, masses x
    *density_scaling*) and the thickness bound r_min_m + r_max_m.  A packing's smallest
    particle is no smaller, so the real step is no shorter than this."""
    r = packing_spec.r_min_m
    mass = packing_spec.density_kg_m3 * density_scaling * 4.0 / 3.0 * math.pi * r ** 3
    t = packing_spec.r_min_m + packing_spec.r_max_m
    return safety * math.sqrt(mass / (coordination_bound * bond.Ec_Pa * t))
