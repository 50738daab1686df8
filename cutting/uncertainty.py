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


# --------------------------------------------------------------------------- pooled errors
#: the measured-covariance rules of the test: each record's own batch means, one noise level
#: per cutting condition shared by its tests (:func:`pooled_covariances`), or the record's own
#: pooled with the effect library's per-cut scatter (:func:`shrunk_covariances`)
OWN_RULE = "own"
COVARIANCE_RULES = (OWN_RULE, "pooled", "shrunk")
#: the rules that need the effect library (its per-cut scatter)
LIBRARY_RULES = ("shrunk",)
#: the rules a campaign alone can apply
CAMPAIGN_RULES = tuple(r for r in COVARIANCE_RULES if r not in LIBRARY_RULES)


def _with_covariance(m, cov):
    """Measured-means entry *m* given covariance *cov* (2 x 2, N^2) in place of its own, which is
    kept as ``cov_N2_own``; its standard errors follow."""
    m["cov_N2_own"] = m["cov_N2"]
    _set_covariance(m, np.asarray(cov, dtype=float).tolist())


def _set_covariance(m, cov):
    """Entry *m*'s ``cov_N2`` := *cov*, its standard errors of the mean from it."""
    m["cov_N2"] = cov
    m["Fc_std_N_of_mean"], m["Ft_std_N_of_mean"] = math.sqrt(cov[0][0]), math.sqrt(cov[1][1])


def own_covariances(means):
    """*means* with every test's own record covariance back in ``cov_N2`` (where a rule put
    another there and kept the record's as ``cov_N2_own``); entries without one are unchanged."""
    out = {}
    for tid, m in means.items():
        m = dict(m)
        if "cov_N2_own" in m:
            _set_covariance(m, m.pop("cov_N2_own"))
        out[tid] = m
    return out


#: the test conditions a noise level is shared over: all of tests.csv's but the order of the
#: cut (a worn tool's record is still pooled with the sharp one's: the scatter of a mean force
#: is the fracture's, which the feed, speed and tool angles set)
POOL_KEYS = ("feed_mm", "speed_m_min", "rake_deg", "clearance_deg")


def pooled_covariances(tests, means):
    """*means* ({test_id: measured_means entry}) with each test's ``cov_N2`` replaced by its
    condition's pooled one; the record's own kept as ``cov_N2_own``.

    Why: a cutting force is right-skewed (a record that caught a large chip has a high mean
    *and* a wide scatter), so a record's own error grows with its mean, and weighting tests by
    their own inverse variance pulls a fit towards the low records -- on the K = 3 loop-check
    a 60 um edge then reads as 24-31 um (docs/loop.md section 3).  Pooled, the tests of one
    condition (:data:`POOL_KEYS`) share one noise level per unit of record length and width:
    sum_i nu_i C_i T_i / b_i^2 over sum_i nu_i, nu_i = batches - 1 degrees of freedom, T_i the
    steady window's length, b_i the width of cut; each test's covariance is that times
    b_i^2 / T_i (the variance of a mean falls as the record grows).  A test with declared
    errors only (no history, no window) keeps its own; so does a condition of one test."""
    out = {tid: dict(m) for tid, m in means.items()}
    groups = {}
    for t in tests:
        m = means[t["test_id"]]
        if "window_s" not in m or "error_batches" not in m:
            continue
        groups.setdefault(tuple(float(t[k]) for k in POOL_KEYS), []).append(t)
    for members in groups.values():
        if len(members) < 2:
            continue
        num, den = np.zeros((2, 2)), 0.0
        for t in members:
            m = means[t["test_id"]]
            nu = float(m["error_batches"]) - 1.0
            length = float(m["window_s"][1]) - float(m["window_s"][0])
            num += nu * np.asarray(m["cov_N2"], dtype=float) * length / float(t["width_mm"]) ** 2
            den += nu
        unit = num / den
        for t in members:
            m = out[t["test_id"]]
            length = float(m["window_s"][1]) - float(m["window_s"][0])
            _with_covariance(m, unit * float(t["width_mm"]) ** 2 / length)
    return out


def shrunk_covariances(tests, means, prior, prior_dof):
    """*means* with each test's ``cov_N2`` replaced by the degrees-of-freedom-weighted pool of
    two estimates of one covariance: (nu0 C_prior + nu C_own) / (nu0 + nu), the record's own
    kept as ``cov_N2_own``.

    *prior* ({test_id: 2 x 2, N^2}): what the effect library says a record of that length
    scatters by under the null (its baseline's per-cut covariance over the record's length in
    cut windows, :func:`cutting.gls.library_record_covariances`); *prior_dof* nu0: the degrees of
    freedom of that estimate (model seeds - 1); nu = the record's batches - 1.

    Why: a record's own batch-means covariance is unbiased on average but, from a few batches
    of a right-skewed force, far too small for most records (on the tiny library the median
    cut's own SE^2 is 3 x or more below the seed-to-seed variance of the cut means in 18 of 28
    arm-feed-force cells, while the mean SE^2 matches it; docs/preregistered.md, test 9), and an
    understated C_meas inflates every candidate's evidence.  No constant is chosen: the weights
    are the two estimates' degrees of freedom, so a long record (many batches) keeps its own
    error and a record of one tiny cut mostly takes the library's.  A test with declared errors
    only (no batches) keeps its own."""
    if prior_dof <= 0:
        raise ValueError(f"the library's covariance has {prior_dof} degrees of freedom; at least 1 is needed")
    out = {tid: dict(m) for tid, m in means.items()}
    for t in tests:
        m = out[t["test_id"]]
        if "error_batches" not in m or t["test_id"] not in prior:
            continue
        nu = float(m["error_batches"]) - 1.0
        own = np.asarray(m["cov_N2"], dtype=float)
        _with_covariance(m, (prior_dof * np.asarray(prior[t["test_id"]], dtype=float) + nu * own) / (prior_dof + nu))
    return out
