"""Seed ensembles: mean and standard deviation of a run's scalar results over packing seeds.

Packing randomness is a real source of scatter (the reference study reports
none); every CLI that takes ``--seeds N`` runs seeds 1..N and reports
mean +- sample standard deviation (ddof 1) of each number all seeds produced.
"""
from __future__ import annotations

import math
import numbers


def seeds(n: int):
    """The packing seeds of an ensemble of *n* (1..n, the same for every CLI)."""
    return list(range(1, n + 1))


def mean_std(per_seed):
    """({key: mean}, {key: std}) over the numeric scalar keys present in every dict of *per_seed*.

    Booleans and non-finite values are left out; one member gives std 0."""
    if not per_seed:
        raise ValueError("empty ensemble")
    keys = [k for k, v in per_seed[0].items()
            if isinstance(v, numbers.Real) and not isinstance(v, bool)
            and all(isinstance(m.get(k), numbers.Real) and not isinstance(m.get(k), bool)
                    and math.isfinite(m[k]) for m in per_seed)]
    n = len(per_seed)
    mean = {k: sum(m[k] for m in per_seed) / n for k in keys}
    std = {k: (math.sqrt(sum((m[k] - mean[k]) ** 2 for m in per_seed) / (n - 1)) if n > 1 else 0.0) for k in keys}
    return mean, std
