"""The noise-aware test on a variance-stabilising scale, the same on both sides: no DEM cut.

A tiny cut's steady mean force is a few fracture events, right-skewed from packing to packing
(a jammed grain or a large chip lifts one cut to several times the median).  On the linear
scale of :mod:`cutting.gls` a mean is carried by that tail, on the model's side (the arm's mean
over its seeds) and on the measured side (a record's mean and its own error).  Here every
steady mean force F (N per mm of width) becomes

    z = asinh(F / F_ref),

F_ref the library baseline's median of that force (Fc or Ft) at that library feed: log-like
above F_ref (a tail ten times the median weighs ln 10, not 10), linear near zero, so the few
slightly negative thrust means of a sharp tool stay on the scale (a log would not take them).
The library's per-seed values and each measured record's mean are transformed alike; a
record's covariance is carried by the delta method, dz/dF = 1 / sqrt(F^2 + F_ref^2); the
strength direction is dz/d ln s (the strength arm transformed, or F dz/dF per seed without
one).  The transformed campaign is one of unit width (z is per mm already), and
:func:`cutting.gls.test_campaign` runs on it unchanged, its seed-split null included.

Only tests at library feeds are taken: between feeds a transformed value would mix two
references.  A record averaging K packings, transformed, is not the mean of K transformed
cuts (by Jensen its expectation is higher on a concave scale), so the scale matches the
model's estimand for records of one cut (K = 1); a record of K > 1 packings is modelled by
K-seed groups (:meth:`cutting.gls.LibraryModel.grouped`, :func:`record_packings`;
``docs/preregistered.md``, tests 4 and 8).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from slipcast.errors import SpecError

from .gls import record_windows, shrink_to_library

LINEAR = "linear"
ASINH = "asinh"
SCALES = (LINEAR, ASINH)
#: a test's feed is a library feed when one feed weight is 1 within this
FEED_WEIGHT_TOL = 1e-9
#: what a transformed record keeps besides its z means and covariance: what the pooled rule
#: reads (its other, N-valued, entries would be mislabelled on the scale)
CARRIED_KEYS = ("window_s", "error_batches")


def other_scale(test_scale, estimate_scale):
    """The scale a decision is valued on when it is not the test's own (None: valued where decided)."""
    return None if estimate_scale in (None, test_scale) else estimate_scale


def reference(model):
    """F_ref [f, k] (N/mm): the baseline's median over the model's baseline seeds (a baseline
    extension's counted, :attr:`cutting.gls.LibraryModel.baseline_seeds`), per feed and force."""
    ref = np.median(model.all_base, axis=0)
    if np.any(ref <= 0):
        f, k = np.argwhere(ref <= 0)[0]
        raise SpecError(f"effect library: the baseline's median {'Fc' if k == 0 else 'Ft'} at feed "
                        f"{model.feeds[f]:g} mm is {ref[f, k]:g} N/mm, not positive: no asinh scale")
    return ref


def to_scale(F, ref):
    """z = asinh(F / F_ref) (broadcast over the last two axes [f, k])."""
    return np.arcsinh(np.asarray(F, dtype=float) / ref)


def slope(F, ref):
    """dz/dF at F (per N/mm)."""
    F = np.asarray(F, dtype=float)
    return 1.0 / np.sqrt(F ** 2 + ref ** 2)


def transform_model(model, ref=None):
    """The library model on the asinh scale (values dimensionless), its strength slope set; a
    baseline extension transformed cut by cut with the same reference."""
    ref = reference(model) if ref is None else ref
    return dataclasses.replace(
        model, extension=None if model.extension is None else transform_model(model.extension, ref),
        base=to_scale(model.base, ref),
        arms={e: to_scale(a, ref) for e, a in model.arms.items()},
        strength_slope=model.base * slope(model.base, ref),
        base_se=None if model.base_se is None else model.base_se * slope(model.base, ref),   # delta method
        arms_se=None)                                   # the arms' own SEs are the linear model's only


def _library_feed(model, test):
    w = model.feed_weights(test)
    f = int(np.argmax(w))
    if abs(w[f] - 1.0) > FEED_WEIGHT_TOL:
        raise SpecError(f"test '{test['test_id']}': feed {float(test['feed_mm']):g} mm is not a library feed "
                        f"({', '.join(f'{x:g}' for x in model.feeds)} mm); the asinh scale takes tests at "
                        "library feeds only")
    return f


def transform_campaign(model, tests, measured, ref=None):
    """(tests of unit width, measured on the scale) from a campaign's tests and measured means
    ({test_id: {"Fc_N", "Ft_N", "cov_N2"}}, N); *model* is the LINEAR library model."""
    ref = reference(model) if ref is None else ref
    out_tests, out = [], {}
    for t in tests:
        f = _library_feed(model, t)
        b = float(t["width_mm"])
        m = measured[t["test_id"]]
        F = np.array([m["Fc_N"], m["Ft_N"]], dtype=float) / b            # N/mm
        J = np.diag(slope(F, ref[f]) / b)                                 # dz/dF_N
        cov = J @ np.asarray(m["cov_N2"], dtype=float) @ J
        z = to_scale(F, ref[f])
        out[t["test_id"]] = {**{k: m[k] for k in CARRIED_KEYS if k in m},
                             "Fc_N": float(z[0]), "Ft_N": float(z[1]), "cov_N2": cov.tolist()}
        out_tests.append({**t, "width_mm": 1.0})
    return out_tests, out


def campaign_on_scale(scale, model, tests, measured, ref=None, rule="own", window_um=None, packings=1):
    """(tests, measured) on *scale* (SCALES); *model* is the LINEAR library model.  *measured*
    holds each record's OWN covariance; *rule* "pooled" pools it per condition on the scale
    the test runs on (:func:`cutting.uncertainty.pooled_covariances`): in N on the linear scale,
    on z here (each record's covariance carried to z first, then one level per condition and
    unit record length -- pooled in N and then carried by each record's own slope, a low
    record would get the large error).  *rule* "shrunk" pools each record's covariance on the
    scale with the model's per-record scatter there (:func:`cutting.gls.shrink_to_library`; needs
    the library's cut windows *window_um* and the cuts each model seed averages, *packings*)."""
    from .uncertainty import COVARIANCE_RULES, pooled_covariances
    if scale not in SCALES:
        raise SpecError(f"scale '{scale}': expected one of {', '.join(SCALES)}")
    if rule not in COVARIANCE_RULES:
        raise SpecError(f"covariance rule '{rule}': expected one of {', '.join(COVARIANCE_RULES)}")
    scale_model = model
    if scale != LINEAR:
        ref = reference(model) if ref is None else ref
        tests, measured = transform_campaign(model, tests, measured, ref)
        scale_model = transform_model(model, ref) if rule == "shrunk" else None
    if rule == "pooled":
        return tests, pooled_covariances(tests, measured)
    if rule == "shrunk":
        return tests, shrink_to_library(scale_model, tests, measured, window_um, packings)
    return tests, measured


def on_scale(scale, model, tests, measured, ref=None, rule="own", window_um=None, packings=1):
    """(model, tests, measured) on *scale* (:func:`campaign_on_scale` and, off the linear scale,
    the model transformed with the same reference); LINEAR leaves the model unchanged."""
    ref = reference(model) if ref is None and scale == ASINH else ref
    tests, measured = campaign_on_scale(scale, model, tests, measured, ref, rule, window_um, packings)
    return (model if scale == LINEAR else transform_model(model, ref)), tests, measured


def back_to_newtons(model, tests, ref=None):
    """The map from a prediction on the scale (z [2n], the tests' Fc and Ft) back to forces in N:
    F = b F_ref sinh(z), the force whose transform the prediction is -- the model's location on
    this scale (for a skewed force near its median, not its mean).  *model* is the LINEAR one."""
    ref = reference(model) if ref is None else ref
    scale_N = np.concatenate([float(t["width_mm"]) * ref[_library_feed(model, t)] for t in tests])

    def to_newtons(z):
        return scale_N * np.sinh(np.asarray(z, dtype=float))
    return to_newtons


def seed_location(model, tests, ref=None):
    """f(i, V [seeds, 2] in N/mm) -> [2] N/mm: the location of test *i*'s cuts over seeds on this
    scale, F_ref sinh(mean asinh(V / F_ref)) (what a mean over seeds is on the linear scale)."""
    ref = reference(model) if ref is None else ref
    refs = [ref[_library_feed(model, t)] for t in tests]

    def location(i, V):
        return refs[i] * np.sinh(np.mean(np.arcsinh(np.asarray(V, dtype=float) / refs[i]), axis=0))
    return location


#: a record's length counts as a whole number of library cuts within this fraction of one cut
#: (by its stated cut length: exact; by its steady window: the windows of one feed agree to
#: < 0.1 um across seeds, but a record's window is found from its own history, so it can differ
#: by part of an entry taper)
RECORD_WINDOWS_TOL = 0.25


def record_packings(tests, measured, window_um, source="the campaign", cut_mm=None):
    """K, the number of library-length cuts each test's record joins.  A test that states the
    length of workpiece its record cut (tests.csv ``cut_length_mm``) is counted by it: that
    length over the library cut's tool travel (*cut_mm*, :func:`cutting.library_loop.library_cut_mm`).
    Otherwise from its steady window's length of travel (window_s x the cutting speed) over the
    library baseline's mean window at the test's feed (*window_um*: {feed_mm: um}) -- which an
    effect changes (a blunt edge lengthens the entry), so a record of an undeclared effect can
    miscount there.  The campaign states its record length, not its packings; on a non-linear
    scale a record of K packings is modelled by K-seed groups
    (:meth:`cutting.gls.LibraryModel.grouped`), so K must be a whole number and one for all tests."""
    ks = {}
    for t in tests:
        if cut_mm and t.get("cut_length_mm") is not None:
            ratio = float(t["cut_length_mm"]) / float(cut_mm)
            what = (f"its record's cut length ({float(t['cut_length_mm']):g} mm) is {ratio:.2f} library cuts "
                    f"({float(cut_mm):g} mm of tool travel each)")
        else:
            if not window_um:
                raise SpecError(f"{source}: the effect library records no cut windows (window_um) and test "
                                f"'{t['test_id']}' states no cut_length_mm: the packings a record averages cannot "
                                "be counted on the asinh scale")
            ratio = record_windows(t, measured[t["test_id"]], window_um)
            if ratio is None:
                raise SpecError(f"{source}: test '{t['test_id']}' has no force history (declared averages only) and "
                                "no cut_length_mm: its record length, and so the packings it averages, are unknown "
                                "on the asinh scale")
            feed = min(window_um, key=lambda f: abs(float(f) - float(t["feed_mm"])))
            what = (f"its steady record ({ratio * float(window_um[feed]):.0f} um of travel) is {ratio:.2f} library "
                    f"cut windows ({float(window_um[feed]):.0f} um at {feed:g} mm)")
        k = max(1, int(round(ratio)))
        if abs(ratio - k) > RECORD_WINDOWS_TOL:
            raise SpecError(f"{source}: test '{t['test_id']}': {what}, not a whole number: the record cannot be "
                            "modelled as whole cuts on the asinh scale")
        ks[t["test_id"]] = k
    if len(set(ks.values())) > 1:
        raise SpecError(f"{source}: the tests' records join different numbers of library-length cuts ({ks}); "
                        "the asinh scale models one record length per campaign")
    return next(iter(ks.values())) if ks else 1
