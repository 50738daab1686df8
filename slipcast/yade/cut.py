"""The orthogonal cut in YADE: the specimen (faced, tapered, held), the moving tool, the
recorder called every monitor period, and the task.  What each boundary condition is
for: cutting.cut's docstring."""
from __future__ import annotations

import math
import time

import numpy as np

from cutting import post
from cutting.cut import (CutSpec, ENTRY_END_FREE_BAND_RMAX, FC_MEAN, FT_MEAN, HOLD_DEPTH,
                         MIN_ENGAGED_TRAVEL_RMAX, START_GAP)
from cutting.tool import ToolSpec, face_names, face_triangle, flank_indices, profile
from slipcast.errors import SpecError
from slipcast.units import MM
from slipcast import results
from .specimen import BondedSpecimen, built_packing
from .stepping import run_with_hook

#: snapshot times as fractions of the duration (reference study: 0, .1, .3, .7, 1 ms of 1 ms)
SNAPSHOT_FRACTIONS = (0.0, 0.1, 0.3, 0.7, 1.0)
STATE_CHECK_EVERY = 50
#: wall seconds between progress lines (the launcher prints at most one per 5 s)
PROGRESS_WALL_S = 5.0


def build_tool(O, tool: ToolSpec, tip_xy, rake_len, clearance_len, material, velocity):
    """Facets of the tool in scene O, edge at *tip_xy*, moving with *velocity*; returns ids."""
    from yade import utils
    pts = [(x + tip_xy[0], y + tip_xy[1]) for x, y in profile(tool, rake_len, clearance_len)]
    faces = list(zip(pts[:-1], pts[1:])) + [(pts[-1], pts[0])]   # the top face closes it
    ids = []
    for p1, p2 in faces:
        f = utils.facet(face_triangle(p1, p2), material=material, fixed=True)
        f.state.vel = velocity
        ids.append(O.bodies.append(f))
    return ids, pts


def flank_ids(tool: ToolSpec, tool_ids):
    """The ids of the tool's faces behind its edge (wear land, clearance face): the flank force."""
    n = len(face_names(tool))
    if n != len(tool_ids):
        raise RuntimeError(f"the tool {tool} has {len(tool_ids)} faces, its profile names {n}")
    return [tool_ids[k] for k in flank_indices(tool)]


class CutScene:
    """The bonded specimen, held boundary and moving tool of a cut, in scene O."""

    def __init__(self, spec: CutSpec, O):
        from yade.wrapper import Ip2_FrictMat_FrictMat_FrictPhys, MatchMaker, FrictMat
        pk = built_packing(spec.packing)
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
        self.tool_ids, self.tool_pts = build_tool(O, spec.tool, self.tip, rake_len, 0.3 * L, tmat,
                                             (-spec.speed_m_s, 0, 0))
        self.flank_ids = flank_ids(spec.tool, self.tool_ids)
        self.x0_tool = O.bodies[self.tool_ids[0]].state.pos[0]
        self.O, self.sc, self.pk, self.held = O, sc, pk, held
        self.bounds = (xmin, xmax, ymin, ymax)
        self.y_top = ytop

    #: the Python-side attributes a checkpoint keeps (the scene itself is saved by YADE)
    STATE_ATTRS = ("n_faced", "n_removed", "tip", "tool_ids", "tool_pts", "x0_tool", "held", "bounds", "y_top")

    def state(self) -> dict:
        return {**{k: getattr(self, k) for k in self.STATE_ATTRS}, "specimen": self.sc.state()}

    @classmethod
    def restore(cls, O, state: dict, tool: ToolSpec):
        """The cut scene of a scene loaded from a checkpoint (O.load done by the caller); its
        flank faces follow from *tool* (the spec's) and the saved tool ids."""
        cs = cls.__new__(cls)
        for k in cls.STATE_ATTRS:
            setattr(cs, k, state[k])
        cs.flank_ids = flank_ids(tool, cs.tool_ids)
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

    def tool_force(self, ids=None):
        """(fx, fy) on the tool's faces *ids* (default: all of them)."""
        fx = fy = 0.0
        f = self.O.forces.f
        for i in self.tool_ids if ids is None else ids:
            v = f(i)
            fx += v[0]
            fy += v[1]
        return fx, fy

    def tool_x(self):
        return self.tip[0] + self.O.bodies[self.tool_ids[0]].state.pos[0] - self.x0_tool


class CutRecorder:
    """The cut's recorder, called every monitor period: crack check, force row, snapshots,
    state checks, progress.  Its counters and rows are plain data (checkpointed)."""

    def __init__(self, spec: CutSpec, cs: CutScene, h, n_chunks: int, t_start: float, check_cracks=True):
        self.spec, self.cs, self.h = spec, cs, h
        #: False only for the bench's measure of the monitor's cost (cutting.bench)
        self.check_cracks = check_cracks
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
        if k and self.check_cracks:
            sc.monitor.check()
        fx, fy = cs.tool_force()
        gx, gy = cs.tool_force(cs.flank_ids)
        tx = cs.tool_x()
        self.rows.append((O.time, fx * self.per_mm, fy * self.per_mm, sc.monitor.n_tensile, sc.monitor.n_shear, tx,
                          gx * self.per_mm, gy * self.per_mm))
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
    rec = _run(spec, h)
    return _finish(spec, h, rec)


def _run(spec: CutSpec, h):
    """Set up (or resume) the cut and run it to its end; returns the recorder."""
    O = h.O
    saved = h.resume_state()
    if saved:
        cs = CutScene.restore(O, saved["scene"], spec.tool)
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
        rec.cs = CutScene.restore(O, saved["scene"], spec.tool)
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
    return rec


def _finish(spec: CutSpec, h, rec):
    """history.csv, cracks.csv, the figures and the summary of a cut that has run.  Long
    because it is the cut's summary: every number it reports is computed here, in order."""
    O = h.O
    cs = rec.cs               # a grid checkpoint replaced the scene objects
    sc, pk, held, tip, tool_pts = cs.sc, cs.pk, cs.held, cs.tip, cs.tool_pts
    xmin, xmax, ymin, ymax = cs.bounds
    rmax = pk.spec.r_max_m
    feed = spec.feed_m
    t_scale = sc.thickness_m
    if rec.snap_todo:
        rec(final=True)     # the last snapshot(s) at the final state
    rows, snaps = rec.rows, rec.snaps
    cols = ["time_s", "Fc_N_per_mm", "Ft_N_per_mm", "cracks_tensile", "cracks_shear", "tool_x_m",
            "Fc_flank_N_per_mm", "Ft_flank_N_per_mm"]
    # rows of a checkpoint written before the flank force was recorded: no flank force there
    rows = [tuple(r) + (math.nan,) * (len(cols) - len(r)) for r in rows]
    h.write_history(cols, rows)
    sc.monitor.write(h.run_dir / results.CRACKS_FILE)
    arr = np.array(rows, dtype=float)
    mask = post.steady_mask(arr[:, 5], xmax, feed, spec.entry_ramp_length_m)
    fc_m, fc_s = post.force_stats(arr[:, 1], mask)
    ft_m, ft_s = post.force_stats(arr[:, 2], mask)
    flank = post.flank_stats(arr[:, 6], arr[:, 7], mask)
    # chips, damage, surface at the end
    index = {bid: k for k, bid in enumerate(sc.ids)}
    pairs = [(index[a], index[b]) for a, b in sc.monitor.intact]
    pos = sc.positions()
    lab, work, chip_sizes = post.chips(len(sc.ids), pairs, held)
    tool_x_end = arr[-1, 5]
    x_lo, x_hi = max(tool_x_end, xmin), xmax
    y_surf = cs.y_top - feed
    crack_xy = [(r[2], r[3]) for r in sc.monitor.records]
    depth = post.damage_depth(crack_xy, y_surf, x_lo, x_hi)
    xs, zs = post.surface_profile(pos, work, x_lo + 2 * rmax, x_hi - 2 * rmax, 2 * rmax)
    ra, rz = post.roughness(zs)
    mon = sc.monitor
    from cutting.figures import forces_figure, snapshot_figure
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
        FC_MEAN: fc_m, FT_MEAN: ft_m, "Fc_std_N_per_mm": fc_s, "Ft_std_N_per_mm": ft_s,
        "Fc_mean_N": fc_m * width_mm, "Ft_mean_N": ft_m * width_mm, "Ft_over_Fc": ft_m / fc_m if fc_m else float("nan"),
        "cracks_tensile": mon.n_tensile, "cracks_shear": mon.n_shear,
        "tensile_fraction": mon.n_tensile / total if total else float("nan"),
        "n_chips": len(chip_sizes), "chip_sizes_particles": chip_sizes,
        "subsurface_damage_um": depth * 1e6, "Ra_um": ra * 1e6, "Rz_um": rz * 1e6,
        "steady_window_s": [float(arr[mask, 0].min()), float(arr[mask, 0].max())],
        "steady_skip_um": post.steady_skip(xmax - arr[:, 5].min(), feed, spec.entry_ramp_length_m) * 1e6,
        "entry_taper_um": spec.entry_ramp_length_m * 1e6, "entry_taper_removed_particles": cs.n_removed,
        "facing_depth_um": spec.facing_depth_rmax * rmax * 1e6, "facing_removed_particles": cs.n_faced,
        "top_surface_below_highest_particle_um": (ymax - cs.y_top) * 1e6,
        "feed_mm": feed / MM, "speed_m_s": spec.speed_m_s, "width_of_cut_mm": width_mm,
        "n_particles": len(sc.ids), "steps": int(O.iter), "dt_s": O.dt, "thickness_m": t_scale,
        "bonded_fraction_end": mon.bonded_fraction(),
        **flank,
    }
