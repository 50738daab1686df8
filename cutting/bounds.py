"""Physical and resource bounds of a cut, each with its reason (used by CutSpec.check and
cutting.spec_build.cut_spec): refused before YADE starts, never found inside a run."""
from __future__ import annotations

import math

from slipcast.units import MM, UM

#: the tool must move well below the material's P-wave speed c = sqrt(Ec / rho): at v = 0.1 c
#: the impact stress rho c v is already 0.1 Ec (2.8 GPa for the shipped set, ~70 x the bond
#: strength); faster, the tool meets the specimen as a shock front, not as a cut
MAX_SPEED_OVER_WAVE_SPEED = 0.1
#: an edge radius above half the faced specimen height indents the whole specimen instead of
#: cutting a layer off it (the rake face is 0.3 x the height long, slipcast/yade/cut.py)
EDGE_RADIUS_MAX_OVER_HEIGHT = 0.5
#: a flank wear land longer than the specimen cannot rub it over its length (the loop's
#: wear_land effect, 100 um per cut at most, stays within it for four cuts of a tiny specimen)
WEAR_LAND_MAX_OVER_LENGTH = 1.0
#: step budget of one cut: ~3 x a paper-scale 1 ms cut at the default step (~3.0e6 steps,
#: ~14 h here by make bench); beyond it a cut runs for days, so it must be asked for (--max-steps)
DEFAULT_MAX_STEPS = 10_000_000


def wave_speed_m_s(spec) -> float:
    """P-wave speed estimate sqrt(Ec / (rho f)) of the (mass-scaled) bonded material."""
    return math.sqrt(spec.bond.Ec_Pa / (spec.packing.density_kg_m3 * spec.mass_scaling))


def faced_height_m(spec) -> float:
    return spec.packing.height_m - spec.facing_depth_rmax * spec.packing.r_max_m


def estimated_steps(spec) -> int:
    """Steps of the cut: duration / the explicit step the scene will use (its bound is computed
    from the smallest possible particle, so the real step is no shorter and the count no larger)."""
    from slipcast.bond import estimated_timestep
    dt = estimated_timestep(spec.packing, spec.bond, spec.timestep_safety, spec.mass_scaling)
    return int(math.ceil(spec.duration_s / dt))


def step_budget_reason(spec, max_steps=DEFAULT_MAX_STEPS):
    """None, or why the cut exceeds *max_steps* (the message names the override)."""
    n = estimated_steps(spec)
    if n <= max_steps:
        return None
    return (f"= {spec.duration_s * 1e3:g} ms needs ~{n:.3g} explicit steps, above the budget of {max_steps:.3g} "
            f"(a paper-scale 1 ms cut needs ~3e6): shorten it, or raise the budget with --max-steps")


def lead_m(spec) -> float:
    """How far the tool's profile reaches ahead of its edge (-x, >= 0), as CutScene builds it."""
    from .tool import profile
    h_faced = faced_height_m(spec)
    rake_len = max(3.0 * spec.feed_m, 0.3 * h_faced)
    return -min(0.0, min(x for x, _ in profile(spec.tool, rake_len, 0.3 * spec.packing.width_m)))


def mm(x):
    return f"{x / MM:.4g} mm"


def um(x):
    return f"{x / UM:.4g} um"
