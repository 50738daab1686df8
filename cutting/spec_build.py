"""Building a CutSpec from user-facing units (mm, m/min, um), with one-line errors."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from slipcast import packing
from slipcast.bond import load_params
from slipcast.errors import SpecError
from slipcast.units import MM, UM, M_PER_MIN
from slipcast import results
from .cut import CutSpec, DEFAULT_FACING_DEPTH_RMAX
from .tool import DEFAULT_FRICTION, ToolSpec
from .bounds import DEFAULT_MAX_STEPS, step_budget_reason

SHIPPED_PARAMS = Path(__file__).resolve().parent.parent / "calibration" / "params" / "flatjoint.json"
#: written by 'calibration fit --save-params' (make calibrate); used by cuts when present
FITTED_PARAMS = Path(__file__).resolve().parent.parent / "calibration" / "params" / "fitted.json"
#: simulated time at paper scale; shorter presets scale it with their length
PAPER_DURATION_S = 1.0e-3
RESULT_FILES = [results.SPEC_FILE, results.PROVENANCE_FILE, results.HISTORY_FILE, results.SUMMARY_FILE,
                results.CRACKS_FILE]


def default_params():
    return FITTED_PARAMS if FITTED_PARAMS.is_file() else SHIPPED_PARAMS


def cut_length_scale(preset):
    """The preset's cutting specimen length over the paper's (2 mm): the default cut duration
    scales with it, so every preset cuts the same share of its specimen."""
    return packing.preset(preset, "cutting").width_m / packing.preset("paper", "cutting").width_m


def cutting_packing(preset, seed=1, facing_depth_rmax=DEFAULT_FACING_DEPTH_RMAX):
    """The packing a cut of *preset* is made from: the preset's cutting specimen
    (paper: 2 x 1 mm) generated taller by the facing depth, so that after the
    facing cut (CutSpec.facing_depth_rmax) the specimen has its nominal height
    and, at paper scale, the reference study's particle count."""
    pk = packing.preset(preset, "cutting", seed)
    # rounded so the spec (and its hash) reads 1.04e-3, not 1.0399999999999999e-3
    return dataclasses.replace(pk, height_m=round(pk.height_m + facing_depth_rmax * pk.r_max_m, 12))


#: the CutSpec / ToolSpec / PackingSpec field behind each cut_spec keyword (user units): an
#: error on the field is reported under the keyword's user-facing name
FIELD_OF_KEYWORD = {"feed_mm": "feed_m", "speed_m_min": "speed_m_s", "duration_ms": "duration_s",
                    "width_mm": "width_of_cut_m", "rake_deg": "rake_deg", "clearance_deg": "clearance_deg",
                    "edge_radius_um": "edge_radius_m", "wear_land_um": "wear_land_m", "friction": "friction",
                    "mass_scaling": "mass_scaling", "timestep_safety": "timestep_safety",
                    "facing_depth_rmax": "facing_depth_rmax", "seed": "seed"}
KEYWORD_OF_FIELD = {v: k for k, v in FIELD_OF_KEYWORD.items()}
#: the command-line option of each keyword (cutting run / campaign / synth / loop)
OPTION_OF_KEYWORD = {**{k: "--" + k.replace("_", "-") for k in FIELD_OF_KEYWORD},
                     "facing_depth_rmax": "--facing-rmax"}


def column_labels(row):
    """User-facing names for a campaign row: its columns by column, the rest by option."""
    return {**OPTION_OF_KEYWORD, **{k: f"column '{k}'" for k in row if k in FIELD_OF_KEYWORD}}


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def cut_spec(preset, feed_mm, speed_m_min, rake_deg=5.0, clearance_deg=7.0, edge_radius_um=0.0,
             wear_land_um=0.0, friction=DEFAULT_FRICTION, width_mm=2.5, params=None, seed=1, duration_ms=None,
             mass_scaling=1.0, vtk=False, source="<cut>", bond=None, timestep_safety=None,
             facing_depth_rmax=None, labels=None, max_steps=DEFAULT_MAX_STEPS):
    """A validated CutSpec from user units.  Every error is one line: *source*, then the
    field as the user gave it (*labels*: keyword -> name; default the command-line options),
    then the reason.  The cut's estimated step count must stay within *max_steps*."""
    lab = {**OPTION_OF_KEYWORD, **(labels or {})}

    def bad(kw, reason):
        raise SpecError(f"{source}: {lab[kw]} {reason}")
    if preset not in packing.PRESET_SCALE:
        raise SpecError(f"{source}: unknown preset '{preset}' (choose from {', '.join(packing.PRESET_SCALE)})")
    for kw, v in (("feed_mm", feed_mm), ("speed_m_min", speed_m_min), ("width_mm", width_mm)):
        if not (_finite(v) and v > 0):
            bad(kw, f"must be > 0 (got {v})")
    for kw, v in (("rake_deg", rake_deg), ("clearance_deg", clearance_deg), ("friction", friction),
                  ("mass_scaling", mass_scaling)):
        if not _finite(v):
            bad(kw, f"must be a finite number (got {v})")
    for kw, v in (("edge_radius_um", edge_radius_um), ("wear_land_um", wear_land_um)):
        if not (_finite(v) and v >= 0):
            bad(kw, f"must be >= 0 (got {v})")
    if duration_ms is not None and not (_finite(duration_ms) and duration_ms > 0):
        bad("duration_ms", f"must be > 0 (got {duration_ms})")
    if timestep_safety is not None and not _finite(timestep_safety):
        bad("timestep_safety", f"must be a finite number (got {timestep_safety})")
    facing = DEFAULT_FACING_DEPTH_RMAX if facing_depth_rmax is None else facing_depth_rmax
    if not (_finite(facing) and facing >= 0):
        bad("facing_depth_rmax", f"must be >= 0 (got {facing})")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        bad("seed", f"must be an integer >= 0 (got {seed})")
    if bond is None:
        bond = load_params(params or default_params())     # its errors name the params file
    try:
        pk = cutting_packing(preset, seed, facing)
        tool = ToolSpec(rake_deg=float(rake_deg), clearance_deg=float(clearance_deg),
                        edge_radius_m=float(edge_radius_um) * UM, wear_land_m=float(wear_land_um) * UM,
                        friction=float(friction))
        duration = duration_ms * 1e-3 if duration_ms else PAPER_DURATION_S * cut_length_scale(preset)
        spec = CutSpec(packing=pk, bond=bond, tool=tool, feed_m=float(feed_mm) * MM,
                       speed_m_s=float(speed_m_min) * M_PER_MIN, duration_s=duration,
                       width_of_cut_m=float(width_mm) * MM, mass_scaling=float(mass_scaling), vtk=vtk,
                       **({} if timestep_safety is None else {"timestep_safety": float(timestep_safety)}),
                       facing_depth_rmax=float(facing))
    except SpecError as exc:
        kw = KEYWORD_OF_FIELD.get(exc.field)
        if kw and exc.reason:
            raise SpecError(f"{source}: {lab[kw]} {exc.reason}") from None
        raise SpecError(f"{source}: {exc}") from None
    why = step_budget_reason(spec, max_steps)
    if why:
        bad("duration_ms", why)
    return spec
