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

This module is the spec and the arithmetic of the mapping (no YADE); the law is set up in
the scene by :mod:`slipcast.yade.contact_law`.
Then the locked-in overlaps of the genesis are removed from the contact
geometry (:func:`remove_locked_in_overlap`), so a broken bond leaves two
particles that touch at their installation gap, not overlapping ones.
"""
from __future__ import annotations

import dataclasses
import math

from .spec import Spec, require

#: explicit step as a fraction of the bond law's stable step (slipcast.yade.contact_law.
#: critical_timestep), one rule for the laboratory tests and the cuts: the largest step whose
#: paired statistics agree with those of a 4 x shorter one (the time-step study, README
#: "The time step"; validation/timestep_study.md: 1.5 breaks more bonds in a cut)
DEFAULT_TIMESTEP_SAFETY = 1.0
#: bound on a particle's bonded contacts in the stable-step estimate (2D: 6 neighbours)
COORDINATION_BOUND = 6.0
#: the bond set the time-step study validated DEFAULT_TIMESTEP_SAFETY on (the shipped one:
#: kn/ks 3, rolling stiffness alpha_kr 1).  Its rotational mode is faster than its
#: translational one by a known factor; a set whose rotational mode is faster still (a
#: stiffer shear spring, kn/ks < 3, or stiffer rolling) gets its step shortened by that
#: ratio (:func:`rotational_cap`)
VALIDATED_KN_OVER_KS = 3.0
VALIDATED_ALPHA_KR = 1.0


def rotational_cap(bond, size_ratio: float) -> float:
    """Factor (<= 1) on the translational stable step for *bond*'s rotational mode.

    A disc spinning about z against its bonds has (per contact) the tangential spring
    ks r^2 plus the rolling spring kr = alpha_kr ks r r' (slipcast.yade.contact_law), r' up
    to size_ratio r, against I = 2/5 m r^2: omega_rot^2 / omega_tr^2 = 2.5 (1 + q alpha_kr) /
    (kn/ks).  The translational bound (critical_timestep) ignores it; the time-step study
    validated the step for the VALIDATED set, so the step is kept at that set's margin:
    x sqrt(ratio of the validated set's omega_rot/omega_tr to this set's, squared) when below 1.
    Measured: at kn/ks = 1 (a tiny-preset fit) and safety 1 every bending beam broke ~136 bonds
    in its first steps, before any load; the shipped set gets exactly 1 (no change)."""
    q = float(size_ratio)
    ratio = (bond.kn_over_ks * (1.0 + q * VALIDATED_ALPHA_KR)) / (VALIDATED_KN_OVER_KS * (1.0 + q * bond.alpha_kr))
    return 1.0 if ratio >= 1.0 else math.sqrt(ratio)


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

    def with_strength_scale(self, s: float) -> "BondSpec":
        """The same bond with both strengths (sigma_c and cohesion) x *s*: the strength scale
        of model updating and of synthetic campaigns."""
        return self.replace(sigma_c_Pa=self.sigma_c_Pa * s, cohesion_Pa=self.cohesion_Pa * s)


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


def estimated_timestep(packing_spec, bond: BondSpec, safety: float, density_scaling: float = 1.0,
                       coordination_bound: float = COORDINATION_BOUND) -> float:
    """The explicit step :func:`slipcast.yade.contact_law.critical_timestep` x *safety* will give, from the spec alone
    (before YADE starts): the lightest possible particle (radius r_min_m, masses x
    *density_scaling*) and the thickness bound r_min_m + r_max_m.  A packing's smallest
    particle is no smaller, so the real step is no shorter than this."""
    r = packing_spec.r_min_m
    mass = packing_spec.density_kg_m3 * density_scaling * 4.0 / 3.0 * math.pi * r ** 3
    t = packing_spec.r_min_m + packing_spec.r_max_m
    cap = rotational_cap(bond, packing_spec.r_max_m / packing_spec.r_min_m)
    return safety * cap * math.sqrt(mass / (coordination_bound * bond.Ec_Pa * t))
