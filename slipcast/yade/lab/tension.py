"""The tension test in YADE (what it measures and how: calibration.tension)."""
from __future__ import annotations


from calibration.tension import COLUMNS, TensionSpec
from .common import finish, make_specimen, load_until_failure, peak_info, secant_modulus, write_outputs

#: grip depth in units of Rmax: two particle layers, enough that the grips themselves do not fail
GRIP_DEPTH = 2.0


def task(spec: TensionSpec, h):
    O = h.O
    pk, sc = make_specimen(spec, h)
    xmin, xmax, ymin, ymax = sc.extent()
    g = GRIP_DEPTH * pk.spec.r_max_m
    top = [i for i in sc.ids if O.bodies[i].state.pos[1] > ymax - g]
    bot = [i for i in sc.ids if O.bodies[i].state.pos[1] < ymin + g]
    for i in top + bot:
        b = O.bodies[i]
        b.dynamic = False
        b.state.vel = (0, spec.velocity_m_s if i in top else 0.0, 0)
        b.state.angVel = (0, 0, 0)
    W, t = xmax - xmin, sc.thickness_m
    y0_top = sum(O.bodies[i].state.pos[1] for i in top) / len(top)
    y0_bot = sum(O.bodies[i].state.pos[1] for i in bot) / len(bot)
    L0 = y0_top - y0_bot

    def measure():
        f = -sum(O.forces.f(i)[1] for i in top)   # bonds pull the top grip down
        yt = sum(O.bodies[i].state.pos[1] for i in top) / len(top)
        return {"step": O.iter, "time_s": O.time, "axial_strain": (yt - y0_bot - L0) / L0,
                "axial_stress_Pa": f / (W * t)}

    rows = load_until_failure(sc, h, spec, measure, lambda r: r["axial_strain"], "axial_stress_Pa")
    info = peak_info(rows, "axial_stress_Pa", "axial_strain")
    write_outputs(h, rows, COLUMNS, sc, "direct tension", "axial_strain", "axial_stress_Pa",
                  "axial strain", "tensile stress (MPa)")
    return {**finish(h, spec, sc), "T_MPa": info["peak"] / 1e6, "E_tension_GPa": secant_modulus(rows, "axial_stress_Pa", "axial_strain") / 1e9,
            "strain_at_peak": info["strain_at_peak"], "post_peak_min_fraction": info["post_peak_min_fraction"]}
