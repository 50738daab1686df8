"""The standard error of a mean force from its own record, in Newtons.

A cutting force record is strongly autocorrelated (a chip loads and unloads the
tool over many samples), so the naive std/sqrt(N) understates the error of the
mean by the square root of the correlation length.  The error comes from batch
means: the steady window is cut into batches each at least BATCH_TAUS integrated
autocorrelation times long (Sokal's automatic window), so the batch means are
close to independent; the 2 x 2 covariance of the (Fc, Ft) batch means divided by
their number is the covariance of the mean.  A record too short for MIN_BATCHES
such batches is flagged (``short``), its error then from MIN_BATCHES batches.
"""
from __future__ import annotations

import math

import numpy as np

#: Sokal's window: sum the autocorrelation out to the first lag M >= SOKAL_C tau(M)
SOKAL_C = 5.0
#: batch length in integrated autocorrelation times: the bias of the batch-means variance is
#: about tau / batch length, so at 5 tau the error is understated by ~10 % (variance ~20 %)
BATCH_TAUS = 5.0
#: fewest batches a standard error is computed from (3 degrees of freedom)
MIN_BATCHES = 4


def integrated_autocorrelation_time(x):
    """tau_int of series *x* in samples (1 for white noise), Sokal's automatic window."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    if n < 4 or not np.any(x != x[0]):
        return 1.0
    d = x - x.mean()
    f = np.fft.rfft(d, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf /= acf[0]
    tau = 1.0
    for m in range(1, n):
        tau += 2.0 * acf[m]
        if m >= SOKAL_C * tau:
            break
    return max(float(tau), 1.0)


def mean_with_covariance(fc, ft):
    """Mean (Fc, Ft) of a steady-window record and the covariance of that mean (N^2).

    Returns {"Fc_N", "Ft_N", "Fc_se_N", "Ft_se_N", "cov_N2", "batches", "tau_samples", "short"}."""
    fc, ft = np.asarray(fc, dtype=float), np.asarray(ft, dtype=float)
    n = len(fc)
    tau = max(integrated_autocorrelation_time(fc), integrated_autocorrelation_time(ft))
    nb = int(n // max(1, math.ceil(BATCH_TAUS * tau)))
    short = nb < MIN_BATCHES
    nb = max(min(nb, n), MIN_BATCHES) if n >= MIN_BATCHES else n
    if nb < 2:
        raise ValueError(f"a record of {n} samples is too short for a standard error")
    bm = np.array([[b.mean() for b in np.array_split(fc, nb)], [b.mean() for b in np.array_split(ft, nb)]])
    cov = np.cov(bm) / nb
    return {"Fc_N": float(fc.mean()), "Ft_N": float(ft.mean()), "Fc_se_N": float(math.sqrt(cov[0, 0])),
            "Ft_se_N": float(math.sqrt(cov[1, 1])), "cov_N2": cov.tolist(), "batches": nb,
            "tau_samples": tau, "short": short}
