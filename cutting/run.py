"""The orthogonal cutting run.

Specimen: a bonded packing L x H (cutting shape).  Boundary conditions
(held = fixed particles, the rest of the workpiece):

* the bottom (``HOLD_DEPTH`` x Rmax): the cylinder below the cut;
* the far end (x = 0; the tool enters at x = L and cuts towards it), over
  the full height by default -- PFC's fixed walls in the reference study's
  Figure 10 -- or only below y_top - ``far_end_free_feeds`` x h;
* the entry end below the machined surface minus a free band of
  ``ENTRY_END_FREE_BAND_RMAX`` x Rmax: the workpiece the tool has already
  passed.  Without it a specimen held at the bottom only is a cantilever
  pushed at its top corner (measured at tiny scale: a bending crack along
  the bottom hold at the entry end on the first chip).

The top is free.  Measured alternatives (tiny, h 50 um): the far end free
above 3 h split the block from the tool edge to the corner of the held far
end (a Brazilian-like split between load and support); held over the full
height, the surface skin ahead of the tool buckles as a column against it
(seen at quick scale too).  Both are size effects of a specimen only 27
(tiny) to 130 (paper) mean particle diameters long; they are expected to
weaken as the specimen grows (not measured at paper scale).

Entry: the specimen's entry corner is pre-cut to a taper at ``entry_ramp_deg``
from the top surface down to the tool's depth at the entry end, so the uncut
chip thickness grows from 0 to h while the tool enters -- as it does over the
first revolution of a plunge cut.  A square corner (``entry_ramp_deg`` 90)
puts the whole rake face against a free end face at once: the layer ahead is
then loaded like a UCS specimen (measured at tiny and quick scale: an entry
peak of the order of UCS x h -- quick, h 0.1 mm: 55 N/mm --, axial-splitting
cracks running along the layer to the far end, and a force after it that no
longer grows with h).

Top surface: the genesis confines the packing between walls, and a wall
orders the particles next to it.  Measured on every cached packing (tiny,
quick, all seeds; particle centres per band of 1 Rmax below the top edge):
the first band holds ~1.2 x the bulk count (an ordered row), the second only
~0.7 x (a depleted layer), the third ~1.1 x; the bulk count is reached at 3-4
Rmax.  A bonded specimen with that surface has a stiff skin over a weak
layer, and the tool peels the skin off ahead of it (see above).  The
specimen is therefore faced before bonding: particles whose centre lies
within ``facing_depth_rmax`` x Rmax of the top edge are removed, as a facing
cut before the test cut would remove the surface of a real blank.  The
uncut chip thickness h is measured from the faced top's mean line
(cutting.post.surface_level), not from its highest particle.  The packing is
generated taller by the facing depth (cutting.spec_build.cutting_packing), so
the faced specimen has the preset's nominal height (paper: 2 x 1 mm, ~9 600
particles as in the reference study).

Tool: rigid facets (cutting/tool.py) moving in -x at the cutting speed, its
edge at depth h below the top, starting ``START_GAP`` x Rmax outside the
specimen; tool-particle friction from the tool spec (default 0.2), set
through a MatchMaker so it is independent of particle friction.

Forces: Fc = sum of x forces on the tool facets (along the cutting
direction), Ft = sum of y forces (thrust, pushing the tool away from the
workpiece), per unit width of cut through the project's thickness t
(slipcast.units): F / t in N/m, reported in N/mm, and x width in N.
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from slipcast.bond import BondSpec
from slipcast.packing import PackingSpec
from slipcast.spec import Spec, require
from slipcast.units import MM
from slipcast.errors import SpecError
from .tool import ToolSpec, build, profile
from . import post
from slipcast.engine import run_with_hook

#: depth of the held boundary layers, in units of Rmax
HOLD_DEPTH = 2.0
#: initial gap between tool edge and specimen, in units of Rmax
START_GAP = 2.0
#: a cut must travel at least this far (in Rmax) inside the specimen to have a history to average
MIN_ENGAGED_TRAVEL_RMAX = 4.0
#: entry taper angle: 30 deg puts the uncut chip thickness at h after 1.7 h of travel
#: (a shorter taper approaches the square corner, a longer one eats the steady window)
DEFAULT_ENTRY_RAMP_DEG = 30.0
#: facing cut before bonding, in Rmax: the wall-ordered top row and the depleted
#: layer under it reach ~3-4 Rmax deep in every cached packing (module doc)
DEFAULT_FACING_DEPTH_RMAX = 4.0
#: depth (in h) of the far end left free above its held part
DEFAULT_FAR_END_FREE_FEEDS = 0.0
#: free band (in Rmax) between the machined surface and the held part of the entry end
ENTRY_END_FREE_BAND_RMAX = 4.0
#: snapshot times as fractions of the duration (reference study: 0, .1, .3, .7, 1 ms of 1 ms)
SNAPSHOT_FRACTIONS = (0.0, 0.1, 0.3, 0.7, 1.0)
STATE_CHECK_EVERY = 50
#: wall seconds between progress lines (the launcher prints at most one per 5 s)
PROGRESS_WALL_S = 5.0


@dataclasses.dataclass(frozen=True)
class CutSpec(Spec):
    KIND = "cut"
    #: 2: the start gap is measured from the tool's leading point (a rounded edge
    #: started inside the specimen before, by up to r_e - START_GAP Rmax)
    #: 3: development only; 4: pre-cut entry taper (entry_ramp_deg), entry end held below the cut,
    #: far-end hold depth (far_end_free_feeds), steady window v2 (cutting/post.py)
    #: 5: development only (faced top, h from the highest particle); 6: the top faced before
    #: bonding (facing_depth_rmax), h measured from the top surface's mean line
    KIND_VERSION = 6
    LATER_FIELDS = ("checkpoint_every_steps",)
    #: generated taller by the facing depth (cutting.spec_build.cutting_packing): 2 x 1 mm once faced
    packing: PackingSpec = PackingSpec(width_m=2 * MM, height_m=1 * MM + DEFAULT_FACING_DEPTH_RMAX * PackingSpec.r_max_m)
    bond: BondSpec = BondSpec()
    tool: ToolSpec = ToolSpec()
    feed_m: float = 0.1 * MM
    speed_m_s: float = 1.0
    duration_s: float = 1e-3
    width_of_cut_m: float = 2.5 * MM
    damping: float = 0.7
    #: masses x f (dt x sqrt f).  Measured to change the answer (tiny, 3-seed means of Fc at
    #: h 25/50 um: 1.50/2.53 unscaled, 2.66/1.73 at f 4, 4.25/5.36 at f 16): off by default
    mass_scaling: float = 1.0
    #: explicit step as a fraction of slipcast.bond.critical_timestep: the largest step whose
    #: statistics agree with the smallest's in the time-step study (README; validation/timestep.py):
    #: 1.5 already breaks more bonds (paired, 5 seeds: +31 +- 11 tensile cracks vs 0.5)
    timestep_safety: float = 1.0
    #: steps between crack checks and force records.  One check is a Python pass
    #: over all interactions (~12 ms at quick scale, measured): every 100 steps
    #: cost 7.4 % (make bench), every 200 steps halves that; forces are still
    #: sampled every ~70 ns, far above any dynamometer's rate
    monitor_period: int = 200
    #: angle of the pre-cut entry taper from the top surface (90 = square corner, no taper)
    entry_ramp_deg: float = DEFAULT_ENTRY_RAMP_DEG
    #: facing cut before bonding: particles with centres this many Rmax below the top are removed
    facing_depth_rmax: float = DEFAULT_FACING_DEPTH_RMAX
    #: the far end is free above y_top - this x h (0: held over the full height)
    far_end_free_feeds: float = DEFAULT_FAR_END_FREE_FEEDS
    #: hold the entry end below the machined surface (see module doc)
    entry_end_held: bool = True
    vtk: bool = False
    #: 0: checkpoints every SLIPCAST_CHECKPOINT_S of wall time (a resumed run is a
    #: statistically equivalent continuation, not the same numbers); N > 0: a checkpoint
    #: every N steps, from which the run itself carries on, so that a run resumed from any
    #: of them ends bit-identical to one never stopped (at one thread).  Part of the spec:
    #: the reload perturbs the trajectory at the last bit
    checkpoint_every_steps: int = 0

    def check(self):
        from . import bounds
        from .bounds import mm, um
        require(self.feed_m > 0, "feed_m", f"must be > 0 (got {mm(self.feed_m)})")
        require(self.feed_m < 0.8 * self.packing.height_m, "feed_m",
                f"= {mm(self.feed_m)} must be below 0.8 x the specimen height ({mm(self.packing.height_m)})")
        require(self.facing_depth_rmax >= 0, "facing_depth_rmax", f"must be >= 0 (got {self.facing_depth_rmax})")
        faced = bounds.faced_height_m(self)
        require(self.feed_m < 0.8 * faced, "facing_depth_rmax",
                f"= {self.facing_depth_rmax:g} leaves {mm(faced)} of specimen height, too little for a feed of "
                f"{mm(self.feed_m)} (the faced height must exceed feed / 0.8)")
        require(self.speed_m_s > 0, "speed_m_s", f"must be > 0 (got {self.speed_m_s:g} m/s)")
        c = bounds.wave_speed_m_s(self)
        vmax = bounds.MAX_SPEED_OVER_WAVE_SPEED * c
        require(self.speed_m_s <= vmax, "speed_m_s",
                f"= {self.speed_m_s:.4g} m/s ({self.speed_m_s * 60:.4g} m/min) must be below "
                f"{bounds.MAX_SPEED_OVER_WAVE_SPEED:g} x the material's P-wave speed sqrt(Ec/rho) = {c:.0f} m/s, "
                f"i.e. {vmax:.0f} m/s ({vmax * 60:.0f} m/min): faster, the tool hits the specimen as a shock, "
                f"not a cut")
        require(self.duration_s > 0, "duration_s", f"must be > 0 (got {self.duration_s * 1e3:g} ms)")
        require(self.width_of_cut_m > 0, "width_of_cut_m", f"must be > 0 (got {mm(self.width_of_cut_m)})")
        require(0 <= self.damping < 1, "damping", "must be within [0, 1)")
        require(self.mass_scaling >= 1, "mass_scaling", f"must be >= 1 (got {self.mass_scaling:g})")
        require(0 < self.timestep_safety <= 1.5, "timestep_safety",
                f"must be within (0, 1.5] (got {self.timestep_safety:g})")
        require(self.monitor_period >= 1, "monitor_period", "must be >= 1")
        require(self.checkpoint_every_steps >= 0 and self.checkpoint_every_steps % self.monitor_period == 0,
                "checkpoint_every_steps", f"must be 0 or a multiple of monitor_period {self.monitor_period} "
                f"(got {self.checkpoint_every_steps})")
        require(self.far_end_free_feeds >= 0, "far_end_free_feeds", f"must be >= 0 (got {self.far_end_free_feeds})")
        require(self.far_end_free_feeds * self.feed_m < self.packing.height_m - 2 * HOLD_DEPTH * self.packing.r_max_m,
                "far_end_free_feeds", "leaves no held far end below the free depth")
        require(5.0 <= self.entry_ramp_deg <= 90.0, "entry_ramp_deg",
                f"must be within [5, 90] (got {self.entry_ramp_deg})")
        re_max = bounds.EDGE_RADIUS_MAX_OVER_HEIGHT * faced
        require(self.tool.edge_radius_m <= re_max, "edge_radius_m",
                f"= {um(self.tool.edge_radius_m)} must be at most {bounds.EDGE_RADIUS_MAX_OVER_HEIGHT:g} x the faced "
                f"specimen height ({um(re_max)}): a larger edge indents the whole specimen instead of cutting it")
        vb_max = bounds.WEAR_LAND_MAX_OVER_LENGTH * self.packing.width_m
        require(self.tool.wear_land_m <= vb_max, "wear_land_m",
                f"= {um(self.tool.wear_land_m)} must be at most {bounds.WEAR_LAND_MAX_OVER_LENGTH:g} x the specimen "
                f"length ({um(vb_max)}): a longer land cannot rub the specimen over its length")
        rmax = self.packing.r_max_m
        travel = self.speed_m_s * self.duration_s
        need = (START_GAP + MIN_ENGAGED_TRAVEL_RMAX) * rmax + bounds.lead_m(self)
        require(travel > need, "duration_s",
                f"= {self.duration_s * 1e3:g} ms: the tool travels {um(travel)} and does not engage the specimen "
                f"(it starts {um(START_GAP * rmax + bounds.lead_m(self))} away and must cut "
                f"{um(MIN_ENGAGED_TRAVEL_RMAX * rmax)}): cut longer or faster")

    def window_warning(self):
        """None, or one line saying that the steady window will be capped: the tool's travel
        (about speed x duration) is too short for the entry taper plus one h to fit inside
        post.STEADY_MAX_SKIP_FRACTION of it, so the mean force includes the entry transient.
        (Measured: the quick reference campaign at h 0.15 / 0.2 mm, cutting/campaigns.)"""
        travel = self.speed_m_s * self.duration_s - START_GAP * self.packing.r_max_m
        need = post.steady_skip_wanted(travel, self.feed_m, self.entry_ramp_length_m)
        if need <= post.steady_skip(travel, self.feed_m, self.entry_ramp_length_m):
            return None
        return (f"steady window capped: taper + h = {need * 1e6:.0f} um of ~{travel * 1e6:.0f} um of travel "
                f"(> {post.STEADY_MAX_SKIP_FRACTION:.0%}); the mean force includes the entry transient "
                f"(longer duration_s or smaller feed_m)")

    @property
    def entry_ramp_length_m(self) -> float:
        """Length along x of the entry taper (0 for a square corner)."""
        if self.entry_ramp_deg >= 90.0:
            return 0.0
        return self.feed_m / math.tan(math.radians(self.entry_ramp_deg))


class CutScene:
    """The bonded specimen, held boundary and moving tool of a cut, in scene O."""

    def __init__(self, spec: CutSpec, O):
        from yade.wrapper import Ip2_FrictMat_FrictMat_FrictPhys, MatchMaker, FrictMat
        from slipcast.scene import BondedSpecimen
        from slipcast.specimen import ensure_packing
        pk = ensure_packing(spec.packing)
        PARTICLE_MAT, TOOL_MAT = 0, 1     # material ids: particles first, then the tool
        ip2 = Ip2_FrictMat_FrictMat_FrictPhys(
            frictAngle=MatchMaker(matches=((PARTICLE_MAT, TOOL_MAT, math.atan(spec.tool.friction)),), algo="min"))
        sc = BondedSpecimen(O, pk, spec.bond, damping=spec.damping, density_scaling=spec.mass_scaling,
                            timestep_safety=spec.timestep_safety, monitor_period=spec.monitor_period,
                            frict_ip2=ip2)
        assert O.bodies[sc.ids[0]].material.id == PARTICLE_MAT
        xmin, xmax, ymin, ymax = sc.extent()
        self.n_faced = self._face_top(O, sc, ymax - spec.facing_depth_rmax * pk.spec.r_max_m)
        xmin, xmax, ymin, ymax = sc.extent()
        # the top surface h is measured from: the mean line of the top profile.  The highest
        # particle edge of a faced top stands 6.5-9.1 um above it (tiny packings, seeds 1-4):
        # measured from there, a nominal h of 25 um would cut only ~17 um deep
        ytop = post.surface_level(sc.positions(), 2 * pk.spec.r_max_m)
        self.n_removed = self._cut_entry_taper(O, sc, spec, xmax, ytop)
        sc.install_bonds()
        rmax = pk.spec.r_max_m
        # the far end is held below y_far (the full height by default; see the module doc
        # for what each choice does to the layer the tool pushes)
        y_far = ytop - spec.far_end_free_feeds * spec.feed_m
        # the entry end is held below the machined surface (minus a free band
        # for subsurface damage): it is the workpiece the tool has already cut
        y_entry = ytop - spec.feed_m - ENTRY_END_FREE_BAND_RMAX * rmax
        def is_held(x, y):
            if y < ymin + HOLD_DEPTH * rmax:
                return True
            if x < xmin + HOLD_DEPTH * rmax and y < y_far:
                return True
            return spec.entry_end_held and x > xmax - HOLD_DEPTH * rmax and y < y_entry
        held = [k for k, i in enumerate(sc.ids) if is_held(O.bodies[i].state.pos[0], O.bodies[i].state.pos[1])]
        for k in held:
            b = O.bodies[sc.ids[k]]
            b.dynamic = False
            b.state.vel = (0, 0, 0)
            b.state.angVel = (0, 0, 0)
        tmat = O.materials.append(FrictMat(young=spec.bond.young_Pa, poisson=1.0, density=1.0,
                                           frictionAngle=math.atan(spec.tool.friction)))
        assert tmat == TOOL_MAT
        L, H = xmax - xmin, ymax - ymin
        rake_len = max(3.0 * spec.feed_m, 0.3 * H)
        # a rounded edge reaches ahead (-x) of its lowest point: the gap is kept
        # from the tool's leading point, so the tool never starts inside the specimen
        lead = min(0.0, min(x for x, _ in profile(spec.tool, rake_len, 0.3 * L)))
        self.tip = (xmax + START_GAP * rmax - lead, ytop - spec.feed_m)
        travel = spec.speed_m_s * spec.duration_s
        if travel <= START_GAP * rmax + MIN_ENGAGED_TRAVEL_RMAX * rmax:
            raise SpecError(f"duration_s: the tool travels {travel * 1e6:.1f} um in {spec.duration_s:g} s and does "
                            f"not engage the specimen (gap {START_GAP * rmax * 1e6:.1f} um): cut longer or faster")
        self.tool_ids, self.tool_pts = build(O, spec.tool, self.tip, rake_len, 0.3 * L, tmat,
                                             (-spec.speed_m_s, 0, 0))
        self.x0_tool = O.bodies[self.tool_ids[0]].state.pos[0]
        self.O, self.sc, self.pk, self.held = O, sc, pk, held
        self.bounds = (xmin, xmax, ymin, ymax)
        self.y_top = ytop

    #: the Python-side attributes a checkpoint keeps (the scene itself is saved by YADE)
    STATE_ATTRS = ("n_faced", "n_removed", "tip", "tool_ids", "tool_pts", "x0_tool", "held", "bounds", "y_top")

    def state(self) -> dict:
        return {**{k: getattr(self, k) for k in self.STATE_ATTRS}, "specimen": self.sc.state()}

    @classmethod
    def restore(cls, O, state: dict):
        """The cut scene of a scene loaded from a checkpoint (O.load done by the caller)."""
        from slipcast.scene import BondedSpecimen
        cs = cls.__new__(cls)
        for k in cls.STATE_ATTRS:
            setattr(cs, k, state[k])
        cs.O = O
        cs.sc = BondedSpecimen.restore(O, state["specimen"])
        cs.pk = cs.sc.packing
        return cs

    @staticmethod
    def _erase(O, sc, gone):
        for i in gone:
            O.bodies.erase(i)
        keep = set(gone)
        sc.ids = [i for i in sc.ids if i not in keep]
        return len(gone)

    @classmethod
    def _face_top(cls, O, sc, y_cut):
        """Erase the particles whose centre lies above y_cut (the facing cut); returns how many."""
        return cls._erase(O, sc, [i for i in sc.ids if O.bodies[i].state.pos[1] > y_cut])

    @classmethod
    def _cut_entry_taper(cls, O, sc, spec, xmax, ytop):
        """Erase the particles whose centre lies above the entry taper; returns how many."""
        L = spec.entry_ramp_length_m
        if L <= 0:
            return 0
        x0 = xmax - L
        gone = []
        for i in sc.ids:
            x, y = O.bodies[i].state.pos[0], O.bodies[i].state.pos[1]
            if x > x0 and y > ytop - spec.feed_m * (x - x0) / L:
                gone.append(i)
        return cls._erase(O, sc, gone)

    def tool_force(self):
        fx = fy = 0.0
        f = self.O.forces.f
        for i in self.tool_ids:
            v = f(i)
            fx += v[0]
            fy += v[1]
        return fx, fy

    def tool_x(self):
        return self.tip[0] + self.O.bodies[self.tool_ids[0]].state.pos[0] - self.x0_tool


class CutRecorder:
    """The cut's recorder, called every monitor period: crack check, force row, snapshots,
    state checks, progress.  Its counters and rows are plain data (checkpointed)."""

    def __init__(self, spec: CutSpec, cs: CutScene, h, n_chunks: int, t_start: float):
        self.spec, self.cs, self.h = spec, cs, h
        self.n_chunks, self.t_start = n_chunks, t_start
        self.per_mm = 1.0 / cs.sc.thickness_m * MM   # N -> N/mm of width through the thickness convention
        self.k = 0
        self.iter_start = cs.O.iter
        self.rows, self.snaps = [], []
        self.snap_todo = list(SNAPSHOT_FRACTIONS)   # taken when the simulated time reaches f x duration
        self.last_progress = 0.0                   # wall clock of the last progress line (not checkpointed)

    STATE_ATTRS = ("n_chunks", "t_start", "iter_start", "k", "rows", "snaps", "snap_todo")

    def state(self) -> dict:
        return {a: getattr(self, a) for a in self.STATE_ATTRS}

    def restore(self, state: dict):
        for a in self.STATE_ATTRS:
            setattr(self, a, state[a])
        self.last_progress = 0.0

    def __call__(self, final=False):
        cs, sc, O, P = self.cs, self.cs.sc, self.cs.O, self.spec.monitor_period
        k = self.k
        if k:
            sc.monitor.check()
        fx, fy = cs.tool_force()
        tx = cs.tool_x()
        self.rows.append((O.time, fx * self.per_mm, fy * self.per_mm, sc.monitor.n_tensile, sc.monitor.n_shear, tx))
        todo = self.snap_todo
        while todo and (O.time - self.t_start >= todo[0] * self.n_chunks * P * O.dt * (1 - 1e-9) or final):
            frac = todo.pop(0)
            self.snaps.append((frac, O.time, sc.positions(), list(sc.monitor.records), tx, set(sc.monitor.intact)))
            if self.spec.vtk:
                from yade import export
                export.VTKExporter(str(self.h.run_dir / f"vtk_{int(100 * frac):03d}")).exportSpheres()
        if k % STATE_CHECK_EVERY == 0 and k:
            self.h.check_state(sc.ids, sc.v_max)
        now = time.monotonic()
        if k == 0 or now - self.last_progress >= PROGRESS_WALL_S:
            self.last_progress = now
            self.h.progress(O.iter, O.time, "Fc_N_per_mm", fx * self.per_mm, k / self.n_chunks,
                            particles=len(sc.ids))
        self.k = k + 1


def task(spec: CutSpec, h):
    """The cut, resumed from the run's checkpoint when there is one (slipcast.checkpoint)."""
    O = h.O
    saved = h.resume_state()
    if saved:
        cs = CutScene.restore(O, saved["scene"])
        rec = CutRecorder(spec, cs, h, saved["recorder"]["n_chunks"], saved["recorder"]["t_start"])
        rec.restore(saved["recorder"])
    else:
        cs = CutScene(spec, O)
        P = spec.monitor_period
        rec = CutRecorder(spec, cs, h, max(1, int(math.ceil(spec.duration_s / O.dt)) // P), O.time)
        rec()
    P = spec.monitor_period

    def state():
        return {"scene": rec.cs.state(), "recorder": rec.state()}

    def restore(saved):
        rec.cs = CutScene.restore(O, saved["scene"])
        rec.restore(saved["recorder"])

    def between(on_grid=False):
        if not spec.checkpoint_every_steps:
            h.checkpoint_if_due(state)
        elif on_grid:
            h.checkpoint_and_reload(state, restore)
        else:
            h.stop_if_requested()
    # one O.run per ~2 s of wall (checkpoints between them); the monitor and recorder run every period
    grid = (rec.iter_start, spec.checkpoint_every_steps) if spec.checkpoint_every_steps else None
    run_with_hook(O, rec.n_chunks * P - (O.iter - rec.iter_start), P, rec, between=between, grid=grid)
    cs = rec.cs               # a grid checkpoint replaced the scene objects
    sc, pk, held, tip, tool_pts = cs.sc, cs.pk, cs.held, cs.tip, cs.tool_pts
    xmin, xmax, ymin, ymax = cs.bounds
    rmax = pk.spec.r_max_m
    hfeed = spec.feed_m
    t_scale = sc.thickness_m
    if rec.snap_todo:
        rec(final=True)     # the last snapshot(s) at the final state
    rows, snaps = rec.rows, rec.snaps
    cols = ["time_s", "Fc_N_per_mm", "Ft_N_per_mm", "cracks_tensile", "cracks_shear", "tool_x_m"]
    h.write_history(cols, rows)
    sc.monitor.write(h.run_dir / "cracks.csv")
    arr = np.array(rows, dtype=float)
    mask = post.steady_mask(arr[:, 5], xmax, hfeed, spec.entry_ramp_length_m)
    fc_m, fc_s = post.force_stats(arr[:, 1], mask)
    ft_m, ft_s = post.force_stats(arr[:, 2], mask)
    # chips, damage, surface at the end
    index = {bid: k for k, bid in enumerate(sc.ids)}
    pairs = [(index[a], index[b]) for a, b in sc.monitor.intact]
    pos = sc.positions()
    lab, work, chip_sizes = post.chips(len(sc.ids), pairs, held)
    tool_x_end = arr[-1, 5]
    x_lo, x_hi = max(tool_x_end, xmin), xmax
    y_surf = cs.y_top - hfeed
    crack_xy = [(r[2], r[3]) for r in sc.monitor.records]
    depth = post.damage_depth(crack_xy, y_surf, x_lo, x_hi)
    xs, zs = post.surface_profile(pos, work, x_lo + 2 * rmax, x_hi - 2 * rmax, 2 * rmax)
    ra, rz = post.roughness(zs)
    mon = sc.monitor
    from .figures import forces_figure, snapshot_figure
    forces_figure(h.run_dir / "forces.png", arr, mask)
    for frac, t, p, recs, tx, intact in snaps:
        pr = [(index[a], index[b]) for a, b in intact]
        lab_s, work_s, _ = post.chips(len(sc.ids), pr, held)
        snapshot_figure(h.run_dir / f"snapshot_{int(round(100 * frac)):03d}.png", p, recs, lab_s, work_s,
                        [(x + tx - tip[0], y) for x, y in tool_pts], t, (xmin, xmax, ymin, ymax))
    h.meta(seed=spec.packing.seed, particles=len(sc.ids), steps=int(O.iter), dt_s=O.dt,
           mass_scaling=spec.mass_scaling)
    width_mm = spec.width_of_cut_m / MM
    total = mon.n_total
    return {
        "Fc_mean_N_per_mm": fc_m, "Ft_mean_N_per_mm": ft_m, "Fc_std_N_per_mm": fc_s, "Ft_std_N_per_mm": ft_s,
        "Fc_mean_N": fc_m * width_mm, "Ft_mean_N": ft_m * width_mm, "Ft_over_Fc": ft_m / fc_m if fc_m else float("nan"),
        "cracks_tensile": mon.n_tensile, "cracks_shear": mon.n_shear,
        "tensile_fraction": mon.n_tensile / total if total else float("nan"),
        "n_chips": len(chip_sizes), "chip_sizes_particles": chip_sizes,
        "subsurface_damage_um": depth * 1e6, "Ra_um": ra * 1e6, "Rz_um": rz * 1e6,
        "steady_window_s": [float(arr[mask, 0].min()), float(arr[mask, 0].max())],
        "steady_skip_um": post.steady_skip(xmax - arr[:, 5].min(), hfeed, spec.entry_ramp_length_m) * 1e6,
        "entry_taper_um": spec.entry_ramp_length_m * 1e6, "entry_taper_removed_particles": cs.n_removed,
        "facing_depth_um": spec.facing_depth_rmax * rmax * 1e6, "facing_removed_particles": cs.n_faced,
        "top_surface_below_highest_particle_um": (ymax - cs.y_top) * 1e6,
        "feed_mm": hfeed / MM, "speed_m_s": spec.speed_m_s, "width_of_cut_mm": width_mm,
        "n_particles": len(sc.ids), "steps": int(O.iter), "dt_s": O.dt, "thickness_m": t_scale,
        "bonded_fraction_end": mon.bonded_fraction(),
    }
