"""The ucs test in YADE (what it measures and how: calibration.ucs)."""
from __future__ import annotations


from ..specimen import boundary_material
from calibration.ucs import COLUMNS, UCSSpec
from .common import finish, make_specimen, load_until_failure, peak_info, secant_modulus, write_outputs



def task(spec: UCSSpec, h):
    from yade import utils
    O = h.O
    pk, sc = make_specimen(spec, h)
    xmin, xmax, ymin, ymax = sc.extent()
    mat = boundary_material(O, 0.0, spec.bond.young_Pa)
    bot = O.bodies.append(utils.wall((0, ymin, 0), 1, material=mat))
    top = O.bodies.append(utils.wall((0, ymax, 0), 1, material=mat))
    E_voigt = sc.bond_voigt_modulus()
    W, H0, t = xmax - xmin, ymax - ymin, sc.thickness_m
    O.bodies[top].state.vel = (0, -spec.velocity_m_s, 0)

    def measure():
        f = 0.5 * (O.forces.f(top)[1] - O.forces.f(bot)[1])
        return {"step": O.iter, "time_s": O.time,
                "axial_strain": (H0 - (O.bodies[top].state.pos[1] - O.bodies[bot].state.pos[1])) / H0,
                "axial_stress_Pa": f / (W * t)}

    rows = load_until_failure(sc, h, spec, measure, lambda r: r["axial_strain"], "axial_stress_Pa")
    info = peak_info(rows, "axial_stress_Pa", "axial_strain")
    E = secant_modulus(rows, "axial_stress_Pa", "axial_strain")
    write_outputs(h, rows, COLUMNS, sc, "unconfined compression", "axial_strain", "axial_stress_Pa",
                  "axial strain", "axial stress (MPa)")
    return {**finish(h, spec, sc), "UCS_MPa": info["peak"] / 1e6, "E_GPa": E / 1e9, "E_voigt_GPa": E_voigt / 1e9,
            "strain_at_peak": info["strain_at_peak"], "post_peak_min_fraction": info["post_peak_min_fraction"],
            "n_bonds": len(sc.pairs), "bond_coordination": 2 * len(sc.pairs) / len(sc.ids),
            "thickness_m": t}
