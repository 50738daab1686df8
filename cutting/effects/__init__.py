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
