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


# --------------------------------------------------------------------------- pooled errors
def _entry(cov, window, batches):
    return {"Fc_N": 1.0, "Ft_N": 0.5, "cov_N2": cov, "window_s": window, "error_batches": batches}


def _test(tid, feed, width=2.0, order=1):
    return {"test_id": tid, "feed_mm": feed, "speed_m_min": 120.0, "rake_deg": 5.0, "clearance_deg": 7.0,
            "width_mm": width, "cut_order": order}


def test_pooling_weights_by_degrees_of_freedom_and_scales_by_record_length_and_width():
    """Two tests of one condition (different cut order, width and record length) share one noise
    level per unit length and width; a test of another condition, alone, and a test with
    declared errors only keep their own."""
    tests = [_test("A", 0.03, 2.0, 1), _test("B", 0.03, 4.0, 2), _test("C", 0.06), _test("D", 0.03)]
    means = {"A": _entry([[4.0, 1.0], [1.0, 2.0]], [0.0, 1.0], 5),        # 4 dof, unit 4/4 = 1 per mm^2 s
             "B": _entry([[8.0, 0.0], [0.0, 8.0]], [0.0, 2.0], 3),        # 2 dof, unit 8 * 2 / 16 = 1
             "C": _entry([[9.0, 0.0], [0.0, 9.0]], [0.0, 1.0], 4),
             "D": {"Fc_N": 1.0, "Ft_N": 0.5, "cov_N2": [[1.0, 0.0], [0.0, 1.0]]}}
    out = uncertainty.pooled_covariances(tests, means)
    unit = (4 * np.array([[4.0, 1.0], [1.0, 2.0]]) / 4 + 2 * np.array([[8.0, 0.0], [0.0, 8.0]]) * 2 / 16) / 6
    np.testing.assert_allclose(out["A"]["cov_N2"], unit * 4 / 1.0)
    np.testing.assert_allclose(out["B"]["cov_N2"], unit * 16 / 2.0)
    assert out["A"]["cov_N2_own"] == means["A"]["cov_N2"]
    assert out["A"]["Fc_std_N_of_mean"] == math.sqrt(out["A"]["cov_N2"][0][0])
    assert out["C"] == means["C"] and out["D"] == means["D"]
    assert means["A"]["cov_N2"] == [[4.0, 1.0], [1.0, 2.0]]                 # the input is not changed


def test_on_skewed_records_own_weights_read_low_and_pooled_ones_do_not():
    """Records of a force that is mostly low with rare large chips (a gamma-distributed event
    size on a Poisson count: right-skewed, nothing like the library's arms): a test's own
    error grows with its mean, so the inverse-variance mean of two tests of one condition sits
    below the true mean; with the pooled error (equal records: equal weights) it does not.
    Thresholds: the average over many campaigns is compared with its own standard error."""
    rng = np.random.default_rng(7)
    rate, size, n = 0.004, 25.0, 4000                  # events per sample, mean event size, samples
    truth = 1.0 + rate * size * 20                     # base 1 + events x size x 20-sample pulse
    tests = [_test("A", 0.03), _test("B", 0.03, order=2)]
    own, pooled = [], []
    for _ in range(300):
        means = {}
        for t in tests:
            x = np.ones(n)
            for k in np.flatnonzero(rng.random(n) < rate):
                x[k:k + 20] += rng.gamma(0.5, size / 0.5)
            e = uncertainty.mean_with_covariance(x, 0.5 * x)
            means[t["test_id"]] = {**e, "window_s": [0.0, n * 1e-6], "error_batches": e["batches"]}
        for rule, sink in (("own", own), ("pooled", pooled)):
            m = uncertainty.pooled_covariances(tests, means) if rule == "pooled" else means
            w = np.array([1 / m[t["test_id"]]["cov_N2"][0][0] for t in tests])
            sink.append(float(w @ [m[t["test_id"]]["Fc_N"] for t in tests] / w.sum()))
    for name, vals in (("own", own), ("pooled", pooled)):
        vals = np.array(vals)
        z = (vals.mean() - truth) / (vals.std(ddof=1) / math.sqrt(len(vals)))
        if name == "own":
            assert z < -3, (name, vals.mean(), truth, z)
        else:
            assert abs(z) < 3, (name, vals.mean(), truth, z)
