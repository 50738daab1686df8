"""The two-particle bond check in YADE (the modes: slipcast.pair)."""
from __future__ import annotations

import math

from slipcast.pair import STEPS_TO_BREAK, PairSpec
from slipcast.units import out_of_plane_thickness
from .contact_law import interaction_engines, install_bonds, particle_material
from .cracks import CrackMonitor


def task(spec: PairSpec, h):
    from yade import utils
    from yade.wrapper import ForceResetter, NewtonIntegrator
    O = h.O
    bond = spec.bond
    t = out_of_plane_thickness(min(spec.r1_m, spec.r2_m), max(spec.r1_m, spec.r2_m))
    O.reset()
    mat = O.materials.append(particle_material(bond, spec.density_kg_m3))
    b1 = utils.sphere((0, 0, 0), spec.r1_m, material=mat, fixed=True)
    b2 = utils.sphere((spec.r1_m + spec.r2_m, 0, 0), spec.r2_m, material=mat, fixed=True)
    id1, id2 = O.bodies.append([b1, b2])
    collider, loop, handles = interaction_engines(bond)
    newton = NewtonIntegrator(damping=0.0)
    O.engines = [ForceResetter(), collider, loop, newton]
    O.dt = 0.2 * math.sqrt(O.bodies[id1].state.mass / (bond.Ec_Pa * t))
    pairs, _ = install_bonds(O, bond, [id1, id2], handles, t, newton)
    assert len(pairs) == 1, pairs
    inter = O.interactions[id1, id2]
    area = 2 * min(spec.r1_m, spec.r2_m) * t
    L = spec.r1_m + spec.r2_m
    kn_pred = bond.Ec_Pa * area / L
    ks_pred = kn_pred / bond.kn_over_ks
    Ft_pred = bond.sigma_c_Pa * area
    Fs_pred = bond.cohesion_Pa * area
    mon = CrackMonitor(O, pairs, bond, period=1)
    out = {"kn_pred_N_per_m": kn_pred, "tensile_strength_pred_N": Ft_pred, "shear_strength_pred_N": Fs_pred,
           "kn_N_per_m": inter.phys.kn, "ks_N_per_m": inter.phys.ks}
    body2 = O.bodies[id2]

    def run_until_break(vel, max_steps, component):
        """Peak force before the break and the signed normal force (compression > 0) then."""
        body2.state.vel = vel
        peak, fn_at_peak = 0.0, 0.0
        for _ in range(max_steps):
            O.step()
            if mon.check():
                break
            i = O.interactions[id1, id2]
            f = i.phys.normalForce.norm() if component == "n" else i.phys.shearForce.norm()
            if f > peak:
                peak, fn_at_peak = f, i.phys.normalForce.dot(i.geom.normal)
        body2.state.vel = (0, 0, 0)
        return peak, fn_at_peak

    if spec.mode == "tension":
        v = Ft_pred / kn_pred / (STEPS_TO_BREAK * O.dt)
        out["peak_force_N"], _ = run_until_break((v, 0, 0), 3 * STEPS_TO_BREAK, "n")
    elif spec.mode == "shear":
        v = Fs_pred / ks_pred / (STEPS_TO_BREAK * O.dt)
        out["peak_force_N"], fn = run_until_break((0, v, 0), 3 * STEPS_TO_BREAK, "s")
        # the law's criterion: |Fs| > c A + Fn tan(phi); moving sideways stretches the pair a little
        out["normal_force_at_shear_break_N"] = fn
        out["shear_strength_at_Fn_pred_N"] = Fs_pred + fn * math.tan(math.radians(bond.phi_deg))
    elif spec.mode == "stiffness":
        delta = 0.1 * Ft_pred / kn_pred
        steps = 100
        body2.state.vel = (delta / (steps * O.dt), 0, 0)
        O.run(steps, True)
        body2.state.vel = (0, 0, 0)
        O.run(1, True)
        i = O.interactions[id1, id2]
        stretch = (body2.state.pos - O.bodies[id1].state.pos).norm() - L
        out["kn_measured_N_per_m"] = i.phys.normalForce.norm() / stretch
    elif spec.mode == "rolling":
        # compress (2.5 x the tensile break displacement, enough to stay in contact
        # through the sideways motion), then shear to break
        dn = 2.5 * Ft_pred / kn_pred
        body2.state.vel = (-dn / (100 * O.dt), 0, 0)
        O.run(100, True)
        v = (Fs_pred + dn * kn_pred * math.tan(math.radians(bond.phi_deg))) / ks_pred / (STEPS_TO_BREAK * O.dt)
        run_until_break((0, v, 0), 20 * STEPS_TO_BREAK, "s")
        body2.state.angVel = (0, 0, 1e-3 / (1000 * O.dt))   # 1 mrad in 1000 steps
        O.run(1000, True)
        body2.state.angVel = (0, 0, 0)
        O.run(1, True)
        i = O.interactions[id1, id2] if O.interactions.has(id1, id2) else None
        out["in_contact_after_break"] = bool(i is not None and i.isReal)
        out["moment_after_break_Nm"] = float(i.phys.moment_bending.norm()) if out["in_contact_after_break"] else 0.0
        out["normal_force_after_break_N"] = float(i.phys.normalForce.norm()) if out["in_contact_after_break"] else 0.0
        out["rolling_limit_Nm"] = bond.eta_roll * min(spec.r1_m, spec.r2_m) * out["normal_force_after_break_N"]
    elif spec.mode == "bending":
        # spin so the edge load reaches sigma_c A in STEPS_TO_BREAK steps: M = kr theta
        kr = inter.phys.kr
        r = min(spec.r1_m, spec.r2_m)
        body2.state.angVel = (0, 0, Ft_pred * r / 3.0 / kr / (STEPS_TO_BREAK * O.dt))
        peak = 0.0
        for _ in range(3 * STEPS_TO_BREAK):
            O.step()
            i = O.interactions[id1, id2] if O.interactions.has(id1, id2) else None
            if i is not None and i.isReal and not i.phys.cohesionBroken:
                load = -i.phys.normalForce.dot(i.geom.normal) + 3.0 * i.phys.moment_bending.norm() / r
                peak = max(peak, load)
            if mon.check():
                break
        body2.state.angVel = (0, 0, 0)
        out["peak_edge_load_N"] = peak
        out["broke"] = mon.n_total > 0
    out["cracks_tensile"] = mon.n_tensile
    out["cracks_shear"] = mon.n_shear
    h.meta(particles=2, steps=int(O.iter), seed=None)
    return out
