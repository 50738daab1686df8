"""The crack monitor: every bond breakage, typed by the criterion that broke it.

The cohesive law leaves no crack record.  Its two failure branches leave
different traces (see :mod:`slipcast.bond`):

* tensile criterion ``-Fn > normalAdhesion`` -> the interaction is erased;
* shear criterion ``|Fs| > shearAdhesion + Fn tan(phi)`` -> ``cohesionBroken``.

The monitor keeps the set of intact bonded pairs and is called every
``period`` steps by the driver loop (no PyRunner string callback).  A pair
that is gone while it was intact at the last check broke in tension; a pair
whose ``cohesionBroken`` flag is up broke in shear.  The one ambiguity is a
bond broken in shear and separated within the same period: it is counted as
tensile; :data:`DEFAULT_PERIOD` keeps that window short (tests compare period
1 with the default).  A pair broken in tension that touches again within the
period is a new interaction (``iterMadeReal`` differs; a new CohFrictPhys has
``cohesionBroken`` True by default): it is counted as tensile, not shear.  When a bond breaks the monitor also gives the broken
contact its post-breakage properties: rolling limit ``eta_roll * r`` (the
flat-joint-like residual rotation resistance) and friction ``mu``.

With ``bond.bending_breaks`` (the parallel-bond-like variant) the monitor also
applies the bending criterion of :mod:`slipcast.bond` to every intact bond at
each check, ``-Fn + 3 |M| / r >= normalAdhesion``, and breaks the bonds that
meet it (typed tensile): the law itself never breaks a bond in bending.  A bond
may therefore be overloaded in bending for up to one period before it breaks.
"""
from __future__ import annotations

TENSILE = "tensile"
SHEAR = "shear"
#: steps between checks: ~2 steps' worth of Python work per check at quick
#: scale, so ~4 % overhead; a break is typed within 50 steps (< 1 % of a test)
DEFAULT_PERIOD = 50


class CrackMonitor:
    def __init__(self, O, pairs, bond, period: int = DEFAULT_PERIOD):
        self.O = O
        self.period = int(period)
        # pair -> step at which its bonded interaction became real: an interaction
        # of the same pair made later is a new (frictional) contact, so the bond
        # broke in tension and the particles touched again within the period
        self.intact = {p: O.interactions[p[0], p[1]].iterMadeReal for p in pairs}
        self.n_bonds0 = len(self.intact)
        #: bonded particles have the lowest ids (added before any boundary body),
        #: so a pair above this id is a boundary contact with no cohesion flag
        self.max_id = max((max(p) for p in pairs), default=-1)
        self.records = []          # (step, time_s, x_m, y_m, id1, id2, type)
        self.n_tensile = 0
        self.n_shear = 0
        self.tan_mu = bond.mu
        self.eta_roll = bond.eta_roll
        self.rolling = bond.rolling_after_break
        self.bending = bond.bending_breaks
        # pair -> 3 / r, r the joint's half-width (smaller radius), for the bending criterion
        self.bend_lever = ({p: 3.0 / min(O.bodies[p[0]].shape.radius, O.bodies[p[1]].shape.radius)
                            for p in pairs} if self.bending else {})
        self.n_bending = 0    # of the tensile cracks, how many the bending criterion made

    @property
    def n_total(self):
        return self.n_tensile + self.n_shear

    def check(self):
        """Find and type the bonds broken since the last call.

        One pass over all interactions (C++ iteration, cheaper than one lookup
        per bond) collects the pairs still bonded; only the few pairs missing
        from it are looked up individually to tell shear from tensile.  One
        function on purpose: it is the hot loop of every run (once per monitor period over
        all interactions), where a call per pair would cost.
        """
        O = self.O
        still = set()
        hi = self.max_id
        bent = []
        if self.bending:
            lever = self.bend_lever
            for i in O.interactions:
                if i.id1 <= hi and i.id2 <= hi and not i.phys.cohesionBroken:
                    pair = (i.id1, i.id2)
                    ph = i.phys
                    fn = ph.normalForce.dot(i.geom.normal)      # > 0 compression
                    if pair in lever and -fn + lever[pair] * ph.moment_bending.norm() >= ph.normalAdhesion:
                        bent.append((pair, i))
                    else:
                        still.add(pair)
        else:
            for i in O.interactions:
                if i.id1 <= hi and i.id2 <= hi and not i.phys.cohesionBroken:
                    still.add((i.id1, i.id2))
        broken = []
        for pair, inter in bent:
            if pair not in self.intact:
                continue
            ph = inter.phys
            ph.cohesionBroken = True
            ph.normalAdhesion = 0.0
            ph.shearAdhesion = 0.0
            ph.moment_bending = (0, 0, 0)
            self.n_bending += 1
            broken.append((pair, TENSILE, inter))
            still.add(pair)        # typed here, not by the lookup below
        for pair, made in self.intact.items():
            if pair in still:
                continue
            i = O.interactions[pair[0], pair[1]] if O.interactions.has(pair[0], pair[1]) else None
            if i is None or not i.isReal or i.iterMadeReal != made:
                broken.append((pair, TENSILE, None))
            elif i.phys.cohesionBroken:
                broken.append((pair, SHEAR, i))
        for pair, kind, inter in broken:
            del self.intact[pair]
            b1, b2 = O.bodies[pair[0]], O.bodies[pair[1]]
            p1, p2 = b1.state.pos, b2.state.pos
            r1, r2 = b1.shape.radius, b2.shape.radius
            w = r1 / (r1 + r2)   # contact point on the centre line
            x = p1[0] + w * (p2[0] - p1[0])
            y = p1[1] + w * (p2[1] - p1[1])
            if kind == SHEAR or inter is not None:
                ph = inter.phys
                ph.maxRollPl = self.eta_roll * min(r1, r2) if self.rolling else 0.0
                ph.tangensOfFrictionAngle = self.tan_mu
            if kind == SHEAR:
                self.n_shear += 1
            else:
                self.n_tensile += 1
            self.records.append((O.iter, O.time, x, y, pair[0], pair[1], kind))
        return len(broken)

    # -- checkpoints ------------------------------------------------------
    def state(self) -> dict:
        """Everything but the scene, as plain data (slipcast.checkpoint)."""
        return {k: v for k, v in self.__dict__.items() if k != "O"}

    @classmethod
    def restore(cls, O, state: dict):
        mon = cls.__new__(cls)
        mon.__dict__.update(state)
        mon.O = O
        return mon

    def bonded_fraction(self):
        return len(self.intact) / self.n_bonds0 if self.n_bonds0 else 0.0

    CSV_COLUMNS = ["step", "time_s", "x_m", "y_m", "id1", "id2", "type"]

    def write(self, path):
        from slipcast.io import atomic_write_csv
        atomic_write_csv(path, self.CSV_COLUMNS, self.records)
