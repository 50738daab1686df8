"""The two-particle bond check in YADE (the modes: slipcast.pair)."""
from __future__ import annotations

import math

from slipcast.pair import STEPS_TO_BREAK, PairSpec
from slipcast.units import out_of_plane_thickness
from .contact_law import interaction_engines, install_bonds, particle_material
from .cracks import CrackMonitor


class _Pair:
    """The two bonded particles in scene O and the bond law's predictions for them."""

    def __init__(self, spec: PairSpec, O):
        from yade import utils
        from yade.wrapper import ForceResetter, NewtonIntegrator
        self.spec, self.O, self.bond = spec, O, spec.bond
        bond = spec.bond
        t = out_of_plane_thickness(min(spec.r1_m, spec.r2_m), max(spec.r1_m, spec.r2_m))
        O.reset()
        mat = O.materials.append(particle_material(bond, spec.density_kg_m3))
        b1 = utils.sphere((0, 0, 0), spec.r1_m, material=mat, fixed=True)
        b2 = utils.sphere((spec.r1_m + spec.r2_m, 0, 0), spec.r2_m, material=mat, fixed=True)
        self.id1, self.id2 = O.bodies.append([b1, b2])
        collider, loop, handles = interaction_engines(bond)
        newton = NewtonIntegrator(damping=0.0)
        O.engines = [ForceResetter(), collider, loop, newton]
        O.dt = 0.2 * math.sqrt(O.bodies[self.id1].state.mass / (bond.Ec_Pa * t))
        pairs, _ = install_bonds(O, bond, [self.id1, self.id2], handles, t, newton)
        assert len(pairs) == 1, pairs
        self.inter = O.interactions[self.id1, self.id2]
        area = 2 * min(spec.r1_m, spec.r2_m) * t
        self.L = spec.r1_m + spec.r2_m
        self.kn_pred = bond.Ec_Pa * area / self.L
        self.ks_pred = self.kn_pred / bond.kn_over_ks
        self.Ft_pred = bond.sigma_c_Pa * area
        self.Fs_pred = bond.cohesion_Pa * area
        self.mon = CrackMonitor(O, pairs, bond, period=1)
        self.body2 = O.bodies[self.id2]

    def interaction(self):
        O = self.O
        return O.interactions[self.id1, self.id2] if O.interactions.has(self.id1, self.id2) else None

    def run_until_break(self, vel, max_steps, component):
        """Peak force before the break and the signed normal force (compression > 0) then."""
        O, body2, mon = self.O, self.body2, self.mon
        body2.state.vel = vel
        peak, fn_at_peak = 0.0, 0.0
        for _ in range(max_steps):
            O.step()
            if mon.check():
                break
            i = O.interactions[self.id1, self.id2]
            f = i.phys.normalForce.norm() if component == "n" else i.phys.shearForce.norm()
            if f > peak:
                peak, fn_at_peak = f, i.phys.normalForce.dot(i.geom.normal)
        body2.state.vel = (0, 0, 0)
        return peak, fn_at_peak


def _tension(p: _Pair):
    v = p.Ft_pred / p.kn_pred / (STEPS_TO_BREAK * p.O.dt)
    return {"peak_force_N": p.run_until_break((v, 0, 0), 3 * STEPS_TO_BREAK, "n")[0]}


def _shear(p: _Pair):
    v = p.Fs_pred / p.ks_pred / (STEPS_TO_BREAK * p.O.dt)
    peak, fn = p.run_until_break((0, v, 0), 3 * STEPS_TO_BREAK, "s")
    # the law's criterion: |Fs| > c A + Fn tan(phi); moving sideways stretches the pair a little
    return {"peak_force_N": peak, "normal_force_at_shear_break_N": fn,
            "shear_strength_at_Fn_pred_N": p.Fs_pred + fn * math.tan(math.radians(p.bond.phi_deg))}


def _stiffness(p: _Pair):
    O, body2 = p.O, p.body2
    delta = 0.1 * p.Ft_pred / p.kn_pred
    steps = 100
    body2.state.vel = (delta / (steps * O.dt), 0, 0)
    O.run(steps, True)
    body2.state.vel = (0, 0, 0)
    O.run(1, True)
    i = O.interactions[p.id1, p.id2]
    stretch = (body2.state.pos - O.bodies[p.id1].state.pos).norm() - p.L
    return {"kn_measured_N_per_m": i.phys.normalForce.norm() / stretch}


def _rolling(p: _Pair):
    O, body2, bond, spec = p.O, p.body2, p.bond, p.spec
    # compress (2.5 x the tensile break displacement, enough to stay in contact
    # through the sideways motion), then shear to break
    dn = 2.5 * p.Ft_pred / p.kn_pred
    body2.state.vel = (-dn / (100 * O.dt), 0, 0)
    O.run(100, True)
    v = (p.Fs_pred + dn * p.kn_pred * math.tan(math.radians(bond.phi_deg))) / p.ks_pred / (STEPS_TO_BREAK * O.dt)
    p.run_until_break((0, v, 0), 20 * STEPS_TO_BREAK, "s")
    body2.state.angVel = (0, 0, 1e-3 / (1000 * O.dt))   # 1 mrad in 1000 steps
    O.run(1000, True)
    body2.state.angVel = (0, 0, 0)
    O.run(1, True)
    i = p.interaction()
    out = {"in_contact_after_break": bool(i is not None and i.isReal)}
    out["moment_after_break_Nm"] = float(i.phys.moment_bending.norm()) if out["in_contact_after_break"] else 0.0
    out["normal_force_after_break_N"] = float(i.phys.normalForce.norm()) if out["in_contact_after_break"] else 0.0
    out["rolling_limit_Nm"] = bond.eta_roll * min(spec.r1_m, spec.r2_m) * out["normal_force_after_break_N"]
    return out


def _bending(p: _Pair):
    O, body2, spec = p.O, p.body2, p.spec
    # spin so the edge load reaches sigma_c A in STEPS_TO_BREAK steps: M = kr theta
    kr = p.inter.phys.kr
    r = min(spec.r1_m, spec.r2_m)
    body2.state.angVel = (0, 0, p.Ft_pred * r / 3.0 / kr / (STEPS_TO_BREAK * O.dt))
    peak = 0.0
    for _ in range(3 * STEPS_TO_BREAK):
        O.step()
        i = p.interaction()
        if i is not None and i.isReal and not i.phys.cohesionBroken:
            load = -i.phys.normalForce.dot(i.geom.normal) + 3.0 * i.phys.moment_bending.norm() / r
            peak = max(peak, load)
        if p.mon.check():
            break
    body2.state.angVel = (0, 0, 0)
    return {"peak_edge_load_N": peak, "broke": p.mon.n_total > 0}


MODE_RUNS = {"tension": _tension, "shear": _shear, "stiffness": _stiffness, "rolling": _rolling, "bending": _bending}


def task(spec: PairSpec, h):
    p = _Pair(spec, h.O)
    out = {"kn_pred_N_per_m": p.kn_pred, "tensile_strength_pred_N": p.Ft_pred, "shear_strength_pred_N": p.Fs_pred,
           "kn_N_per_m": p.inter.phys.kn, "ks_N_per_m": p.inter.phys.ks}
    out.update(MODE_RUNS[spec.mode](p))
    out["cracks_tensile"] = p.mon.n_tensile
    out["cracks_shear"] = p.mon.n_shear
    h.meta(particles=2, steps=int(h.O.iter), seed=None)
    return out
