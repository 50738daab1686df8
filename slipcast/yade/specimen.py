"""A bonded specimen in a YADE scene: particles, boundaries, engines, bonds, crack monitor.

The pieces stay separate (packing, bond law, boundaries, monitor); this class
only wires them into one scene ``O`` handed in by the task (no YADE globals).
Its packing is read from the run the launcher built before starting this process
(:func:`built_packing`).
"""
from __future__ import annotations

import math

from slipcast import packing as packings
from slipcast import results
from slipcast.bond import DEFAULT_TIMESTEP_SAFETY
from slipcast.errors import SimulationError
from . import contact_law as bondlaw
from .cracks import CrackMonitor, DEFAULT_PERIOD
from .stepping import advance, run_with_hook

#: steps per O.run call of run_periods (a run stops earlier when told to)
RUN_STEPS_MAX = 10 ** 9



def built_packing(spec: packings.PackingSpec) -> packings.Packing:
    """The packing of *spec* from its complete run (slipcast.launcher.run builds a run's
    packing before it starts the run: spec.requires())."""
    run_dir = results.run_dir_for(spec)
    if not results.is_complete(run_dir, spec):
        raise SimulationError(f"packing {spec.hash} is not built ({run_dir}): the launcher builds a run's "
                              "packing before starting it")
    return packings.load(run_dir)


def boundary_material(O, friction: float, young: float):
    from yade.wrapper import FrictMat
    return O.materials.append(FrictMat(young=young, poisson=1.0, frictionAngle=math.atan(friction), density=1.0))


class BondedSpecimen:
    def __init__(self, O, packing, bond, damping=0.7, density_scaling=1.0,
                 timestep_safety=DEFAULT_TIMESTEP_SAFETY, monitor_period=DEFAULT_PERIOD,
                 frict_ip2=None, x_offset=0.0, y_offset=0.0):
        from yade.wrapper import (ForceResetter, NewtonIntegrator, Bo1_Wall_Aabb, Bo1_Facet_Aabb,
                                  Ig2_Wall_Sphere_ScGeom, Ig2_Facet_Sphere_ScGeom)
        O.reset()
        self.O = O
        self.packing = packing
        self.bond = bond
        self.thickness_m = packing.spec.thickness_m
        self.monitor_period = int(monitor_period)
        self.ids = bondlaw.add_particles(O, packing, bond, x_offset, y_offset)
        if density_scaling != 1.0:
            for i in self.ids:
                s = O.bodies[i].state
                s.mass *= density_scaling
                s.inertia = s.inertia * density_scaling
        self.collider, self.loop, self.handles = bondlaw.interaction_engines(
            bond, extra_bo1=[Bo1_Wall_Aabb(), Bo1_Facet_Aabb()],
            extra_ig2=[Ig2_Wall_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()], frict_ip2=frict_ip2)
        self.newton = NewtonIntegrator(damping=damping)
        O.engines = [ForceResetter(), self.collider, self.loop, self.newton]
        O.dt = timestep_safety * bondlaw.critical_timestep(O, self.ids, bond)
        self.monitor = None
        self.pairs = []
        #: P-wave speed of the (possibly density-scaled) material; a particle
        #: faster than this is numerical instability
        self.v_max = math.sqrt(bond.young_Pa / (packing.spec.density_kg_m3 * density_scaling))

    def install_bonds(self):
        self.pairs, self.radius_reduction = bondlaw.install_bonds(
            self.O, self.bond, self.ids, self.handles, self.thickness_m, self.newton)
        self.monitor = CrackMonitor(self.O, self.pairs, self.bond, self.monitor_period)
        return self.pairs

    # -- checkpoints ------------------------------------------------------
    #: the Python-side attributes a checkpoint keeps (the engines come back with the scene)
    STATE_ATTRS = ("packing", "bond", "thickness_m", "monitor_period", "ids", "pairs", "radius_reduction", "v_max")

    def state(self) -> dict:
        out = {k: getattr(self, k) for k in self.STATE_ATTRS if hasattr(self, k)}
        out["monitor"] = self.monitor.state() if self.monitor else None
        return out

    @classmethod
    def restore(cls, O, state: dict):
        """The specimen of a scene loaded from a checkpoint (O.load done by the caller):
        the engines are found in O.engines in the order __init__ put them."""
        sc = cls.__new__(cls)
        sc.O = O
        for k in cls.STATE_ATTRS:
            if k in state:
                setattr(sc, k, state[k])
        _, sc.collider, sc.loop, sc.newton = O.engines[:4]
        sc.handles = (sc.collider.boundDispatcher.functors[0], sc.loop.geomDispatcher.functors[0],
                      sc.loop.physDispatcher.functors[0], sc.loop.lawDispatcher.functors[0])
        sc.monitor = CrackMonitor.restore(O, state["monitor"]) if state.get("monitor") else None
        return sc

    def advance(self, n=None, every=None, hook=None):
        """Run n steps (default one monitor period), then check for broken bonds.

        With *hook*, ``hook()`` is called every *every* steps inside the period
        (a servo that must act more often than the monitor checks).
        """
        n = n or self.monitor_period
        if hook and every and every < n:
            done = 0
            while done < n:
                k = min(every, n - done)
                advance(self.O, k)
                hook()
                done += k
        else:
            advance(self.O, n)
            if hook:
                hook()
        return self.monitor.check() if self.monitor else 0

    def run_periods(self, on_period, every=None, hook=None, max_periods=None):
        """Run until ``on_period()`` returns True (or *max_periods* monitor periods).

        One ``O.run`` with a PyRunner: ``hook()`` every *every* steps (a servo
        acting more often than the monitor checks; default once a period);
        every monitor period the crack monitor checks, then ``on_period()``.
        Same order as :meth:`advance` in a loop, without O.step's per-call cost.
        """
        P = self.monitor_period
        sub = every if (hook and every and every < P) else P
        per = max(1, round(P / sub))
        count = {"ticks": 0, "periods": 0}

        def tick():
            count["ticks"] += 1
            if hook:
                hook()
            if count["ticks"] % per:
                return
            if self.monitor:
                self.monitor.check()
            count["periods"] += 1
            if on_period() or (max_periods and count["periods"] >= max_periods):
                self.O.pause()
        steps = max_periods * per * sub if max_periods else RUN_STEPS_MAX
        run_with_hook(self.O, steps, sub, tick)
        return count["periods"]

    def bond_voigt_modulus(self) -> float:
        """Affine (Voigt) estimate of the 2D Young's modulus from the installed bonds.

        C_ijkl = 1/(A t) sum_c L^2 [kn n n n n + ks (...)] averaged isotropically in
        2D gives E = S kn (kn + ks)/(3 kn + ks) with S kn -> sum kn_c L_c^2 / (A t).
        An upper bound: random packings relax non-affinely below it.
        """
        O = self.O
        s = 0.0
        r = self.bond.kn_over_ks
        for a, b in self.pairs:
            if not O.interactions.has(a, b):
                continue
            i = O.interactions[a, b]
            L = (O.bodies[a].state.pos - O.bodies[b].state.pos).norm()
            s += i.phys.kn * L * L
        area = self.packing.spec.width_m * self.packing.spec.height_m
        S_kn = s / (area * self.thickness_m)
        return S_kn * (1 + 1 / r) / (3 + 1 / r)

    def extent(self):
        """(xmin, xmax, ymin, ymax) of the particles' outer edges."""
        O = self.O
        xs = [(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1], O.bodies[i].shape.radius) for i in self.ids]
        return (min(x - r for x, y, r in xs), max(x + r for x, y, r in xs),
                min(y - r for x, y, r in xs), max(y + r for x, y, r in xs))

    def positions(self):
        import numpy as np
        O = self.O
        return np.array([[O.bodies[i].state.pos[0], O.bodies[i].state.pos[1], O.bodies[i].shape.radius]
                         for i in self.ids])
