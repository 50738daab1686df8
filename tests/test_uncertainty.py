"""Standard errors of a mean force from its own record (cutting.uncertainty), on AR(1) series
whose integrated autocorrelation time is known exactly: (1 + phi) / (1 - phi)."""
import math

import numpy as np

from cutting import uncertainty


def ar1(n, phi, rng, scale=1.0):
    e = rng.standard_normal(n) * scale
    x = np.empty(n)
    x[0] = e[0] / math.sqrt(1 - phi * phi)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + e[k]
    return x


def test_tau_of_white_noise_and_of_ar1():
    rng = np.random.default_rng(1)
    assert abs(uncertainty.integrated_autocorrelation_time(rng.standard_normal(20000)) - 1.0) < 0.15
    phi = 0.9
    tau = uncertainty.integrated_autocorrelation_time(ar1(50000, phi, rng))
    assert abs(tau / ((1 + phi) / (1 - phi)) - 1) < 0.2, tau


def test_the_standard_error_covers_the_true_mean_at_its_nominal_rate():
    """95 % intervals from the batch-means error hold the true mean (0) in 95 % of records,
    within three binomial standard errors; the naive std/sqrt(N) would hold it in ~40 %."""
    rng = np.random.default_rng(2)
    n, hits, naive = 300, 0, 0
    for _ in range(n):
        fc, ft = ar1(3000, 0.9, rng), ar1(3000, 0.8, rng)
        est = uncertainty.mean_with_covariance(fc, ft)
        hits += abs(est["Fc_N"]) < 1.96 * est["Fc_se_N"]
        naive += abs(fc.mean()) < 1.96 * fc.std() / math.sqrt(len(fc))
    slack = 3 * math.sqrt(0.95 * 0.05 / n)
    assert abs(hits / n - 0.95) <= slack, hits
    assert naive / n < 0.95 - slack, naive


def test_a_record_shorter_than_its_correlation_is_flagged_short():
    rng = np.random.default_rng(3)
    est = uncertainty.mean_with_covariance(ar1(60, 0.97, rng), ar1(60, 0.97, rng))
    assert est["short"] and est["batches"] == uncertainty.MIN_BATCHES
