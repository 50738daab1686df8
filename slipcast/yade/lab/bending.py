"""The bending test in YADE (what it measures and how: calibration.bending)."""
from __future__ import annotations


from ..specimen import boundary_material
from calibration.bending import COLUMNS, BendingSpec
from .common import finish, make_specimen, load_until_failure, peak_info, write_outputs

#: support span as a fraction of the beam length (overhang 10 % each side)
SPAN_FRACTION = 0.8
#: cylinder radius in units of beam depth (bounded below by 3 Rmax)
CYLINDER_RADIUS_OVER_DEPTH = 0.15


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
