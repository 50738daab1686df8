"""Candidate missing effects: one module each, registered here.

Each module defines ``EFFECT``, an :class:`Effect` with

* ``parameter``/``unit``/``bounds``: the physical parameter and its range;
* ``features(tests, base, ctx)``: the linearised change of the mean forces
  (dFc, dFt in N, one row per test) per unit of the *signature amplitude*;
  this is the effect's residual signature, used to rank candidates;
* ``cut_change(row, value, ctx)``: how the effect enters the DEM model, a
  :class:`CutChange` (cut_spec keywords and a factor on the bond strengths:
  geometric effects are re-simulated), given the test's declared row and its
  :class:`Context`; None for effects that live on the measurement side only
  (they change histories, not means, and are detected from the histories).

A new effect is added by adding a module and listing it in ``MODULES``.
"""
from __future__ import annotations

import dataclasses
import importlib
from typing import Callable, Optional

MODULES = ["edge_radius", "wear_land", "compliance", "friction", "rate", "dynamometer", "drift"]


@dataclasses.dataclass(frozen=True)
class Context:
    """What re-simulating an effect needs from the campaign beside a test's declared row."""
    #: the test's measured thrust (N): a compliant tool deflects under the real force
    measured_Ft_N: float = 0.0
    #: the campaign's median cutting speed: rate dependence is relative to it (None: the test's own)
    reference_speed_m_min: Optional[float] = None


@dataclasses.dataclass(frozen=True)
class CutChange:
    """How an effect at one value changes one test's cut."""
    #: cut_spec keywords (user units) that replace the row's
    kwargs: dict = dataclasses.field(default_factory=dict)
    #: factor on the bond strengths (sigma_c and c together)
    strength_factor: float = 1.0


@dataclasses.dataclass(frozen=True)
class Effect:
    name: str
    parameter: str
    unit: str
    bounds: tuple
    features: Callable
    cut_change: Optional[Callable]
    description: str
    #: sign the amplitude must have to be physical (+1, -1, or 0 for either)
    sign: int = 1


def all_effects():
    return [importlib.import_module(f"{__name__}.{m}").EFFECT for m in MODULES]


def apply(row: dict, bond, values: dict, ctx: Context = Context()):
    """(row, bond) of a cut with the effects *values* ({name: parameter}) added.

    Each effect's ``cut_change`` gives the cut_spec keywords it changes (edge radius,
    wear land, feed, friction) and a factor on the bond strengths (rate); effects
    without one (measurement side) leave both unchanged.  *ctx*: what the test's
    re-simulation needs from the campaign.  Used alike by the synthetic-campaign
    generator, the loop's DEM simulator and the library loop's confirmation cuts.
    """
    by_name = {e.name: e for e in all_effects()}
    row = dict(row)
    for name, v in values.items():
        eff = by_name[name]
        if eff.cut_change is None:
            continue
        change = eff.cut_change(row, v, ctx)
        row.update(change.kwargs)
        if change.strength_factor != 1.0:
            bond = bond.with_strength_scale(change.strength_factor)
    return row, bond
