"""Four-point bending of a beam -> modulus of rupture (MOR).

Beam L x d (beam shape, 3 mm long at paper scale).  Two rigid support
cylinders (fixed spheres of radius R_s in the plane: disks) under the beam at
x = c +- S/2 with span S = SPAN_FRACTION L; two loading cylinders on top at
x = c +- S/6 (load span S/3, third-point loading) move down at constant
velocity.  F is the total vertical force on the loading cylinders, b the
project's thickness t, d the beam depth.  With a = (S - S/3)/2 = S/3 between
each support and its loading point, the bending moment between the loading
points is F a / 2 and

    MOR = 3 F (S - S/3) / (2 b d^2) = F S / (b d^2)        (third-point loading)

evaluated at the peak force.  Strain column: mid-span deflection / S.
"""
from __future__ import annotations

import dataclasses

from slipcast.scene import boundary_material
from .common import QuasiStaticSpec, finish, make_specimen, load_until_failure, peak_info, write_outputs

#: support span as a fraction of the beam length (overhang 10 % each side)
SPAN_FRACTION = 0.8
#: cylinder radius in units of beam depth (bounded below by 3 Rmax)
CYLINDER_RADIUS_OVER_DEPTH = 0.15
COLUMNS = ["step", "time_s", "deflection_m", "deflection_over_span", "force_N", "flexural_stress_Pa",
           "cracks_tensile", "cracks_shear"]


@dataclasses.dataclass(frozen=True)
class BendingSpec(QuasiStaticSpec):
    KIND = "bending"
    max_strain: float = 0.02


def task(spec: BendingSpec, h):
    from yade import utils
    O = h.O
    pk, sc = make_specimen(spec, h)
    xmin, xmax, ymin, ymax = sc.extent()
    L, d, t = xmax - xmin, ymax - ymin, sc.thickness_m
    S = SPAN_FRACTION * L
    c = 0.5 * (xmin + xmax)
    Rs = max(CYLINDER_RADIUS_OVER_DEPTH * d, 3 * pk.spec.r_max_m)
    mat = boundary_material(O, 0.0, spec.bond.young_Pa)

    def cylinder(x, y):
        b = utils.sphere((x, y, 0), Rs, material=mat, fixed=True)
        return O.bodies.append(b)
    sup = [cylinder(c - S / 2, ymin - Rs), cylinder(c + S / 2, ymin - Rs)]
    load = [cylinder(c - S / 6, ymax + Rs), cylinder(c + S / 6, ymax + Rs)]
    for i in load:
        O.bodies[i].state.vel = (0, -spec.velocity_m_s, 0)
    y0 = O.bodies[load[0]].state.pos[1]
    # mid-span deflection measured on the particles nearest the bottom centre
    mid = sorted(sc.ids, key=lambda i: (O.bodies[i].state.pos[0] - c) ** 2 + (O.bodies[i].state.pos[1] - ymin) ** 2)[:3]
    ymid0 = sum(O.bodies[i].state.pos[1] for i in mid) / 3
    ysup0 = 0.0

    def measure():
        f = sum(O.forces.f(i)[1] for i in load)  # particles push the loading cylinders up
        defl = ymid0 - sum(O.bodies[i].state.pos[1] for i in mid) / 3
        return {"step": O.iter, "time_s": O.time, "deflection_m": defl, "deflection_over_span": defl / S,
                "force_N": f, "flexural_stress_Pa": f * S / (t * d * d)}

    rows = load_until_failure(sc, h, spec, measure, lambda r: (y0 - O.bodies[load[0]].state.pos[1]) / S,
                              "flexural_stress_Pa")
    info = peak_info(rows, "flexural_stress_Pa", "deflection_over_span")
    write_outputs(h, rows, COLUMNS, sc, "four-point bending", "deflection_over_span", "flexural_stress_Pa",
                  "mid-span deflection / span", "flexural stress F S/(b d^2) (MPa)")
    return {**finish(h, spec, sc), "MOR_MPa": info["peak"] / 1e6, "peak_force_N": max(r["force_N"] for r in rows),
            "span_m": S, "depth_m": d, "post_peak_min_fraction": info["post_peak_min_fraction"]}
