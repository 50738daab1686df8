"""Candidate missing effects: one module each, registered here.

Each module defines ``EFFECT``, an :class:`Effect` with

* ``parameter``/``unit``/``bounds``: the physical parameter and its range;
* ``features(tests, base, ctx)``: the linearised change of the mean forces
  (dFc, dFt in N, one row per test) per unit of the *signature amplitude*;
  this is the effect's residual signature, used to rank candidates;
* ``cut_kwargs(row, value)``: how the effect enters the DEM model (extra
  cut_spec keyword arguments: geometric effects are re-simulated), or None
  for effects that live on the measurement side only (they change
  histories, not means, and are detected from the histories).

A new effect is added by adding a module and listing it in ``MODULES``.
"""
from __future__ import annotations

import dataclasses
import importlib
from typing import Callable, Optional

MODULES = ["edge_radius", "wear_land", "compliance", "friction", "rate", "dynamometer", "drift"]


@dataclasses.dataclass(frozen=True)
class Effect:
    name: str
    parameter: str
    unit: str
    bounds: tuple
    features: Callable
    cut_kwargs: Optional[Callable]
    description: str
    #: sign the amplitude must have to be physical (+1, -1, or 0 for either)
    sign: int = 1


def all_effects():
    return [importlib.import_module(f"{__name__}.{m}").EFFECT for m in MODULES]


def apply(row: dict, bond, values: dict):
    """(row, bond) of a cut with the effects *values* ({name: parameter}) added.

    Geometric effects change the cut's conditions through their ``cut_kwargs``
    (edge radius, wear land, ...); a ``_strength_factor`` entry scales the bond
    strengths (sigma_c and c).  Effects without ``cut_kwargs`` (measurement
    side) leave both unchanged.  Used alike by the synthetic-campaign generator
    and by the loop's DEM simulator.
    """
    by_name = {e.name: e for e in all_effects()}
    row = dict(row)
    for name, v in values.items():
        eff = by_name[name]
        kw = dict(eff.cut_kwargs(row, v)) if eff.cut_kwargs else {}
        factor = kw.pop("_strength_factor", None)
        row.update(kw)
        if factor:
            bond = bond.with_strength_scale(factor)
    return row, bond
