"""Building a CutSpec from user-facing units (mm, m/min, um), with one-line errors."""
from __future__ import annotations

import dataclasses
from pathlib import Path

from slipcast import packing
from slipcast.bond import load_params
from slipcast.errors import SpecError
from slipcast.units import MM, UM, M_PER_MIN
from .run import CutSpec, DEFAULT_FACING_DEPTH_RMAX
from .tool import ToolSpec

SHIPPED_PARAMS = Path(__file__).resolve().parent.parent / "calibration" / "params" / "flatjoint.json"
#: written by the calibrator (issue 4); used by cuts when present
FITTED_PARAMS = Path(__file__).resolve().parent.parent / "calibration" / "params" / "fitted.json"
#: simulated time at paper scale; shorter presets scale it with their length
PAPER_DURATION_S = 1.0e-3
RESULT_FILES = ["spec.json", "provenance.json", "history.csv", "summary.json", "cracks.csv"]


def default_params():
    return FITTED_PARAMS if FITTED_PARAMS.is_file() else SHIPPED_PARAMS


def cutting_packing(preset, seed=1, facing_depth_rmax=DEFAULT_FACING_DEPTH_RMAX):
    """The packing a cut of *preset* is made from: the preset's cutting specimen
    (paper: 2 x 1 mm) generated taller by the facing depth, so that after the
    facing cut (CutSpec.facing_depth_rmax) the specimen has its nominal height
    and, at paper scale, the reference study's particle count."""
    pk = packing.preset(preset, "cutting", seed)
    # rounded so the spec (and its hash) reads 1.04e-3, not 1.0399999999999999e-3
    return dataclasses.replace(pk, height_m=round(pk.height_m + facing_depth_rmax * pk.r_max_m, 12))


def cut_spec(preset, feed_mm, speed_m_min, rake_deg=5.0, clearance_deg=7.0, edge_radius_um=0.0,
             wear_land_um=0.0, friction=0.2, width_mm=2.5, params=None, seed=1, duration_ms=None,
             mass_scaling=1.0, vtk=False, source="<cut>", bond=None, timestep_safety=None,
             facing_depth_rmax=None):
    for name, v in (("feed_mm", feed_mm), ("speed_m_min", speed_m_min), ("width_mm", width_mm)):
        if not (isinstance(v, (int, float)) and v == v and v > 0):
            raise SpecError(f"{source}: field '{name}' must be > 0 (got {v})")
    if duration_ms is not None and not duration_ms > 0:
        raise SpecError(f"{source}: field 'duration_ms' must be > 0 (got {duration_ms})")
    facing = DEFAULT_FACING_DEPTH_RMAX if facing_depth_rmax is None else facing_depth_rmax
    if not (isinstance(facing, (int, float)) and facing == facing and facing >= 0):
        raise SpecError(f"{source}: field 'facing_depth_rmax' must be >= 0 (got {facing})")
    pk = cutting_packing(preset, seed, facing)
    if bond is None:
        bond = load_params(params or default_params())
    try:
        tool = ToolSpec(rake_deg=float(rake_deg), clearance_deg=float(clearance_deg),
                        edge_radius_m=float(edge_radius_um) * UM, wear_land_m=float(wear_land_um) * UM,
                        friction=float(friction))
        duration = duration_ms * 1e-3 if duration_ms else PAPER_DURATION_S * packing.PRESET_SCALE[preset]
        return CutSpec(packing=pk, bond=bond, tool=tool, feed_m=float(feed_mm) * MM,
                       speed_m_s=float(speed_m_min) * M_PER_MIN, duration_s=duration,
                       width_of_cut_m=float(width_mm) * MM, mass_scaling=float(mass_scaling), vtk=vtk,
                       **({} if timestep_safety is None else {"timestep_safety": float(timestep_safety)}),
                       facing_depth_rmax=float(facing))
    except SpecError as exc:
        raise SpecError(f"{source}: {exc}") from None
