"""Ensemble statistics of the validation checks (pure Python + scipy, no YADE).

Every ensemble check compares runs on the same packing seeds, so the
comparisons are *paired*: the seed-to-seed scatter of the packing cancels in
each difference, and what is left is tested against its own standard error.
The critical values are Student's t for n - 1 degrees of freedom (a normal
2 SE rule would be too lenient at n = 3-5: t(0.975, 4) = 2.78).
"""
from __future__ import annotations

import math

#: one-sided level of every "greater than" / "at least" rule (2.5 %, the upper tail of a
#: two-sided 95 % interval; "2 SE" in the normal limit)
ALPHA_ONE_SIDED = 0.025


def t_crit(n, alpha=ALPHA_ONE_SIDED):
    """Student-t quantile t(1 - alpha, n - 1): the multiple of the standard error a mean of
    *n* values must clear for a one-sided test at level *alpha*."""
    if n < 2:
        raise ValueError("a standard error needs at least two seeds")
    from scipy.stats import t
    return float(t.ppf(1.0 - alpha, n - 1))


def mean_se(values):
    """(mean, sample std (ddof 1), standard error of the mean, n)."""
    v = [float(x) for x in values]
    n = len(v)
    if n < 2:
        raise ValueError("a standard error needs at least two seeds")
    m = sum(v) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1))
    return m, sd, sd / math.sqrt(n), n


def paired_increase(before, after, alpha=ALPHA_ONE_SIDED):
    """One-sided paired test that *after* exceeds *before* (same seeds, same order).

    Returns the per-seed differences, their mean, std, standard error, the
    critical multiple t and ``passed`` = mean difference > t x SE."""
    if len(before) != len(after):
        raise ValueError("paired values need the same seeds")
    d = [b - a for a, b in zip(before, after)]
    m, sd, se, n = mean_se(d)
    t = t_crit(n, alpha)
    return {"differences": d, "mean_difference": m, "std_difference": sd, "se_difference": se,
            "n": n, "t_crit": t, "threshold": t * se, "passed": m > t * se}


def lower_bound(values, alpha=ALPHA_ONE_SIDED):
    """(mean, SE, one-sided lower confidence bound mean - t SE)."""
    m, _, se, n = mean_se(values)
    return m, se, m - t_crit(n, alpha) * se


def upper_bound(values, alpha=ALPHA_ONE_SIDED):
    """(mean, SE, one-sided upper confidence bound mean + t SE)."""
    m, _, se, n = mean_se(values)
    return m, se, m + t_crit(n, alpha) * se
