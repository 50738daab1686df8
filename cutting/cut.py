"""The orthogonal cut: its spec and why its boundary conditions are what they are.

The cut runs in YADE (slipcast.yade.cut); this module holds what is decided before it
starts.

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

Tool: rigid facets (cutting/tool.py's profile, built by slipcast.yade.cut) moving in -x at the cutting speed, its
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

from slipcast.bond import BondSpec, DEFAULT_TIMESTEP_SAFETY
from slipcast.packing import PackingSpec
from slipcast.spec import Spec, require
from slipcast.tasks import register
from slipcast.units import MM
from .tool import ToolSpec
from . import post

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
#: the steady-window mean forces in a cut's summary.json, per mm of width (what campaigns,
#: ensembles and the validation checks read)
FC_MEAN = "Fc_mean_N_per_mm"
FT_MEAN = "Ft_mean_N_per_mm"
#: the steady window [t0, t1] (s) of a cut's summary.json, over which FC_MEAN and FT_MEAN are taken
STEADY_WINDOW = "steady_window_s"


def steady_mask(time_s, summary):
    """The samples of a cut's history (its *time_s* array) inside its summary's steady window."""
    w0, w1 = summary[STEADY_WINDOW]
    return (time_s >= w0) & (time_s <= w1)


@dataclasses.dataclass(frozen=True)
class CutSpec(Spec):
    KIND = "cut"
    #: 6: the start gap measured from the tool's leading point, the pre-cut entry taper, the
    #: entry end held below the cut, the far-end hold depth, the steady window of
    #: cutting/post.py, the top faced before bonding with h from its mean line (the git log
    #: says what each earlier version lacked)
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
    #: explicit step as a fraction of slipcast.yade.contact_law.critical_timestep: the largest step whose
    #: statistics agree with the smallest's in the time-step study (README; validation/timestep.py):
    #: 1.5 already breaks more bonds (paired, 5 seeds: +31 +- 11 tensile cracks vs 0.5)
    timestep_safety: float = DEFAULT_TIMESTEP_SAFETY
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


register(CutSpec, "slipcast.yade.cut:task")
