"""How a loop report is scored against its answer: the tolerances of the loop-check's columns
and the errors they compare (one definition for the check, the design report's ceilings of
those columns and the re-simulating loop-check)."""
from __future__ import annotations

import math

import numpy as np

#: a recovered value within 25 % of the truth: what a campaign's effect estimate needs to be useful
PARAM_TOL = 0.25
#: the error after updating with the found effect at most half the error before
ERROR_RATIO = 0.5
#: the quartiles a spread of estimates is stated by (lower, median, upper)
QUARTILES = (25, 50, 75)


def mean_mape(e):
    """The mean of an error's Fc and Ft MAPEs (%): the loop-check's before and after."""
    return 0.5 * (e["Fc_mape"] + e["Ft_mape"])


def first_named(hidden, found):
    """How a loop's first found effect meets the one *hidden* effect {name: truth}: (name, truth,
    first found effect or None, named correctly, relative error of its value or None).  One rule
    for the re-simulating loop-check and the library loop-check."""
    (name, truth), = hidden.items()
    first = found[0] if found else None
    named = first is not None and first["name"] == name
    rel = abs(first["value"] - truth) / truth if named and truth else None
    return name, truth, first, named, rel


def within_share(estimates, truth):
    """The share of *estimates* within PARAM_TOL of *truth* (the loop-check's "value within")."""
    est = np.asarray(estimates, dtype=float)
    return float(np.mean(np.abs(est - truth) <= PARAM_TOL * abs(truth))) if truth else math.nan


def spread(estimates, truth):
    """(lower quartile, median, upper quartile, share within PARAM_TOL of *truth*) of a set of
    estimates: how an estimate spread is stated in the design report and the loop-check notes."""
    lo, med, hi = np.percentile(np.asarray(estimates, dtype=float), QUARTILES)
    return float(lo), float(med), float(hi), within_share(estimates, truth)


def tol_text():
    """PARAM_TOL as the tables write it ("25 %")."""
    return f"{100 * PARAM_TOL:g} %"
