"""A residual test that knows the noise: measured - model, fitted by generalised least squares.

The model's forces come from the effect library (``cutting.library``): for each
model packing seed s and library feed f, the baseline cut's mean forces and,
for every arm (one candidate effect at one level), the same seed's cut with the
effect added.  A test of the campaign at feed h, width b, with the candidate at
value x is predicted seed by seed as

    P_s = b * sum_f w_f(h) * V_s,f(x),

V_s,f(x) interpolating piecewise-linearly over the effect's library levels
(level 0 = the baseline; beyond the last level linearly extrapolated) and w_f(h)
the linear interpolation weights of h between library feeds.  The prediction is
the mean over seeds; its covariance is the seed-to-seed covariance of P_s over
the seeds, divided by their number, taken feed by feed (cuts on one packing at
different feeds fracture independently, so cross-feed terms are set to zero) --
an effect's signature is therefore a *paired* difference on common seeds and
its own uncertainty is part of C.

For measured forces y (Fc and Ft of every test, N) with covariance C_meas (from
each test's own history or its K packings, ``uncertainty``), and a change a of
ln(strength) along the direction g = dF/d ln s (the library's strength arm, or
F itself without one), the deviance of a candidate at value x is

    D(x) = min_a  r^T C^-1 r + ln det C,   r = y - mu(x) - a g,  C = C_meas + C_model(x),

and its evidence is D(0) - min_x D(x) >= 0: the fit gained by the candidate
beside a strength change (which an Ft/Fc split unlike the strength's cannot be
mimicked by).  Evidence grows with signal-to-noise and falls when either noise
grows.  The threshold is the larger of two (1 - alpha) quantiles of the largest
evidence over all candidates under the null: Gaussian campaigns drawn from the
model's own covariance (scaled by the inflation lambda the seed splits measure),
and the seed splits of the library themselves (:func:`split_null`: a model half and
a pseudo-measured half, no effect in either) -- so alpha is a false-alarm rate per
campaign.  With few seeds the split quantile is itself noisy and usually the larger:
the test is then conservative (on the toy of tests/test_gls.py, 8 seeds and 35 splits,
the threshold ranged 3.6-19 over 20 libraries, with 1 false alarm in 20 campaigns:
tests/test_gls.py::test_over_fresh_libraries_the_false_alarm_rate_holds_too, pytest -s).
"""
from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from slipcast.errors import SpecError

#: paired seeds the test needs: from two, every interpolation between an arm and its
#: baseline finds a value where the two seeds' lines cross and the model's scatter there
#: reads as zero (measured on the pilot library: Ft's model SD fell from 0.95 to 0.06 N at
#: a 7.5 um edge); three seeds rarely cross at one value
MIN_MODEL_SEEDS = 3
#: false alarms per campaign, over all candidates together
ALPHA = 0.05
#: power the detection limit is quoted at
POWER = 0.8
#: one-sided standard normal quantile of POWER (scipy-free: Phi^-1(0.8))
Z_POWER = 0.8416212335729143
#: draws of the Gaussian null (the 95 % quantile of the max over candidates to ~1 % of itself)
NULL_DRAWS = 4000
#: Gaussian campaigns per estimate-spread figure (a quantile of the estimates to ~2 % of its range)
ESTIMATE_DRAWS = 1000
#: points of the value scan per candidate (then refined around the minimum)
SCAN_POINTS = 61
#: the scan reaches this multiple of the largest library level (linear extrapolation
#: beyond the library is only trusted this far)
EXTRAPOLATE = 1.5
#: the chi2/dof of the final model is flagged outside this two-sided range of chi2_dof
CHI2_FLAG_PROB = 0.01
#: the library arm that gives the strength direction
STRENGTH_EFFECT = "strength_scale"
#: a 2 x 2 (Fc, Ft) covariance estimated from fewer seeds than this is singular (2 seeds: rank
#: 1); below it the Fc-Ft correlation is dropped and the two variances kept
MIN_SEEDS_FOR_CORRELATION = 3
#: the call of a candidate over the threshold beside a stronger one that was found: the test
#: fits one candidate at a time, so its evidence may be the found effect's signature seen
#: through its own (a shared Ft rise), not a second effect
OVERLAP_CALL = "over the threshold alone; not tested beside {best}"
#: reference value each effect's library level is counted from (friction: the tool's 0.2;
#: the strength scale: 1, the baseline's)
LEVEL_ORIGIN = {"edge_radius": 0.0, "wear_land": 0.0, "friction": 0.2, "strength_scale": 1.0}
#: the candidates whose library level grows with the test's cut order: the value is per cut
#: (a wear land of value x cut order on the test's tool)
GROWS_PER_CUT = frozenset({"wear_land"})


def level_of(effect, value, test):
    """The library level a candidate at *value* puts on *test* (wear land grows with cut order)."""
    if effect in GROWS_PER_CUT:
        return value * float(test.get("cut_order", 1))
    return LEVEL_ORIGIN.get(effect, 0.0) + value


@dataclasses.dataclass
class LibraryModel:
    """The library as arrays: base[s, f, k] (k = 0 Fc, 1 Ft; N/mm) and, per effect, its levels
    and arm values on the same seeds."""
    feeds: np.ndarray
    seeds: tuple
    base: np.ndarray
    levels: dict           # effect -> sorted array of levels (excluding the origin)
    arms: dict             # effect -> array [level, s, f, k]
    #: [s, f, k] d(value)/d ln(strength) per seed, used without a strength arm; None: the
    #: value itself (a force proportional to the strength).  A model on another scale
    #: (cutting.scale) sets it to that scale's derivative.
    strength_slope: np.ndarray = None
    #: [s, f, k] each baseline cut's own batch-means standard error of its mean force (N/mm, as
    #: the library rows store it); None when the rows carry none.  What the null at the
    #: campaign's design (:func:`split_null`, NULL_RECORDS) gives its pseudo-measured records.
    base_se: np.ndarray = None
    #: effect -> [level, s, f, k]: each effect-arm cut's own batch-means standard error (N/mm),
    #: as *base_se* is the baseline's; None when the rows carry none.  What a record made of that
    #: arm's cuts reports as its own variance (the loop's gate under the own rule;
    #: :func:`cutting.library_report.keep_rate` with RECORD_OWN).  Linear scale only.
    arms_se: dict = None
    #: the baseline on more seeds than the paired ones (docs/preregistered.md, test 17): a model
    #: of the baseline arm alone, on its own seeds (disjoint from *seeds*) at the same feeds.  Its
    #: cuts join the paired seeds' baseline cuts in the baseline's level and scatter: an arm's mean
    #: is its paired difference to the baseline over *seeds* plus the baseline's mean over all
    #: the baseline seeds (:func:`predict`), and a cut's seed-to-seed scatter is the baseline's over
    #: all of them (:func:`per_cut_variance`, :func:`record_covariance`).  None: the paired seeds alone.
    extension: "LibraryModel" = None

    @classmethod
    def from_rows(cls, rows, seeds=None):
        """From library rows; only seeds holding every arm at every feed are used (paired)."""
        feeds = np.array(sorted({float(r["feed_mm"]) for r in rows}))
        arm_names = sorted({r["arm"] for r in rows})
        cell = {(r["arm"], float(r["feed_mm"]), int(r["seed"])): r for r in rows}
        complete = [s for s in sorted({int(r["seed"]) for r in rows})
                    if all((a, f, s) in cell for a in arm_names for f in feeds)]
        if seeds is not None:
            complete = [s for s in complete if s in set(seeds)]
        if len(complete) < MIN_MODEL_SEEDS:
            raise SpecError(f"effect library: {len(complete)} seed(s) hold every arm at every feed; "
                            f"the paired test needs at least {MIN_MODEL_SEEDS}")

        def grid(arm):
            return np.array([[[cell[(arm, f, s)]["Fc_N_per_mm"], cell[(arm, f, s)]["Ft_N_per_mm"]]
                              for f in feeds] for s in complete], dtype=float)

        def se_grid(arm):
            try:
                v = np.array([[[float(cell[(arm, f, s)]["Fc_se_N_per_mm"]),
                                float(cell[(arm, f, s)]["Ft_se_N_per_mm"])] for f in feeds] for s in complete])
            except (KeyError, TypeError, ValueError):
                return None
            return v if np.all(np.isfinite(v)) else None
        levels, arms, ses = {}, {}, {}
        for a in arm_names:
            if a == "baseline":
                continue
            r0 = next(r for r in rows if r["arm"] == a)
            levels.setdefault(r0["effect"], []).append((float(r0["level"]), grid(a), se_grid(a)))
        for eff, lv in levels.items():
            lv.sort(key=lambda x: x[0])
            arms[eff] = np.array([g for _, g, _ in lv])
            ses[eff] = None if any(e is None for _, _, e in lv) else np.array([e for _, _, e in lv])
            levels[eff] = np.array([l for l, _, _ in lv])
        return cls(feeds=feeds, seeds=tuple(complete), base=grid("baseline"), levels=levels, arms=arms,
                   base_se=se_grid("baseline"),
                   arms_se=None if any(v is None for v in ses.values()) else ses)

    @classmethod
    def from_library(cls, rows, extension_rows=None, seeds=None):
        """:meth:`from_rows` of a library's *rows* (on *seeds* only, if given), extended by the
        baseline rows of a baseline extension (*extension_rows*; :meth:`extended`) when given."""
        model = cls.from_rows(rows, seeds=seeds)
        if extension_rows is None:
            return model
        try:
            extension = cls.from_rows(extension_rows)
        except SpecError as exc:
            raise SpecError(f"baseline extension: {exc}") from None
        return model.extended(extension)

    def extended(self, extension):
        """This model with *extension* (a baseline-only :class:`LibraryModel` on other seeds at the
        same feeds) as its baseline's extra seeds; one line naming what does not fit."""
        if extension.levels:
            raise SpecError(f"baseline extension: it holds arms beside the baseline ({', '.join(extension.levels)}); "
                            "it extends the baseline only")
        if extension.extension is not None:
            raise SpecError("baseline extension: it is itself extended; give its seeds in one library")
        if extension.feeds.shape != self.feeds.shape or not np.allclose(extension.feeds, self.feeds):
            raise SpecError(f"baseline extension: feeds {list(extension.feeds)} mm, the library's are "
                            f"{list(self.feeds)} mm")
        shared = sorted(set(extension.seeds) & set(self.seeds))
        if shared:
            raise SpecError(f"baseline extension: seed(s) {shared[:5]} are the library's paired seeds too; "
                            "the extension's seeds must be others")
        return dataclasses.replace(self, extension=extension)

    @property
    def baseline_seeds(self):
        """Every seed the baseline was cut on: the paired seeds, then the extension's."""
        return self.seeds + (self.extension.seeds if self.extension is not None else ())

    @property
    def all_base(self):
        """[s, f, k] the baseline on :attr:`baseline_seeds` (N/mm, or the model's scale)."""
        return self.base if self.extension is None else np.concatenate([self.base, self.extension.base])

    @property
    def all_base_se(self):
        """[s, f, k] the baseline cuts' own SEs on :attr:`baseline_seeds`; None when any lacks one."""
        if self.extension is None:
            return self.base_se
        if self.base_se is None or self.extension.base_se is None:
            return None
        return np.concatenate([self.base_se, self.extension.base_se])

    @property
    def all_strength_slope(self):
        """[s, f, k] the strength slope on :attr:`baseline_seeds` (None: the force itself)."""
        if self.extension is None or self.strength_slope is None:
            return self.strength_slope
        if self.extension.strength_slope is None:
            raise SpecError("baseline extension: the library carries a strength slope and its extension none "
                            "(transform both alike)")
        return np.concatenate([self.strength_slope, self.extension.strength_slope])

    def baseline_only(self):
        """The baseline on :attr:`baseline_seeds` as one model without arms or extension."""
        return LibraryModel(feeds=self.feeds, seeds=self.baseline_seeds, base=self.all_base, levels={}, arms={},
                            strength_slope=self.all_strength_slope, base_se=self.all_base_se)

    def cut_values(self, effect, level):
        """V[s, f, k] of the cuts whose seed-to-seed scatter a cut at *level* of *effect* has: the
        baseline's over every baseline seed at the origin (or without an effect), else the paired
        seeds' values interpolated (:meth:`values_at`)."""
        if effect is None or np.isclose(level, LEVEL_ORIGIN.get(effect, 0.0)):
            return self.all_base
        return self.values_at(effect, level)

    def subset(self, seeds):
        """The model on the paired *seeds* only (the extension, if any, kept whole)."""
        idx = [self.seeds.index(s) for s in seeds]
        return dataclasses.replace(self, seeds=tuple(seeds), base=self.base[idx],
                                   arms={e: a[:, idx] for e, a in self.arms.items()},
                                   strength_slope=None if self.strength_slope is None
                                   else self.strength_slope[idx],
                                   base_se=None if self.base_se is None else self.base_se[idx],
                                   arms_se=None if self.arms_se is None
                                   else {e: a[:, idx] for e, a in self.arms_se.items()})

    def grouped(self, k):
        """The model of a record that averages *k* packings: the seeds in disjoint groups of k
        (seed order; the last S mod k seeds left out), each group one pseudo-seed named by its
        first seed, its value at every arm and feed the mean of its k seeds' forces -- paired
        across arms as the seeds are.  On the linear scale the mean is unchanged and only the
        scatter is a record's; on a non-linear scale (:mod:`cutting.scale`) the group is what a
        record of k packings is, where the mean of single cuts is not."""
        k = int(k)
        if k < 1:
            raise SpecError(f"record packings {k}: must be >= 1")
        n = len(self.seeds) // k
        if n < MIN_MODEL_SEEDS:
            raise SpecError(f"effect library: {len(self.seeds)} paired seeds make {n} group(s) of {k}; "
                            f"the paired test needs at least {MIN_MODEL_SEEDS}")

        def mean_of_groups(a, axis):
            a = np.moveaxis(a, axis, 0)[:n * k]
            return np.moveaxis(a.reshape((n, k) + a.shape[1:]).mean(axis=1), 0, axis)
        return dataclasses.replace(
            self, extension=None if self.extension is None else self.extension.grouped(k),
            seeds=tuple(self.seeds[j * k] for j in range(n)), base=mean_of_groups(self.base, 0),
            arms={e: mean_of_groups(a, 1) for e, a in self.arms.items()},
            strength_slope=None if self.strength_slope is None else mean_of_groups(self.strength_slope, 0),
            base_se=None if self.base_se is None else np.sqrt(mean_of_groups(self.base_se ** 2, 0) / k),
            arms_se=None if self.arms_se is None
            else {e: np.sqrt(mean_of_groups(a ** 2, 1) / k) for e, a in self.arms_se.items()})

    @property
    def candidates(self):
        return [e for e in self.levels if e != STRENGTH_EFFECT]

    def feed_weights(self, test):
        """Linear interpolation weights of the test's feed between library feeds."""
        h = float(test["feed_mm"])
        f = self.feeds
        tol = 1e-9
        if h < f[0] - tol or h > f[-1] + tol:
            raise SpecError(f"test '{test['test_id']}': feed {h} mm lies outside the effect library's feeds "
                            f"({f[0]:g} to {f[-1]:g} mm); extend the library or drop the test")
        w = np.zeros(len(f))
        if len(f) == 1 or h <= f[0]:
            w[0] = 1.0
            return w
        k = min(int(np.searchsorted(f, h, side="right")) - 1, len(f) - 2)
        t = (h - f[k]) / (f[k + 1] - f[k])
        w[k], w[k + 1] = 1 - t, t
        return w

    def _segment(self, effect, level):
        """(levels with the origin first, k, t): *level* lies a fraction t of the way from
        levels[k] to levels[k + 1] (t outside [0, 1] past either end)."""
        lv = np.concatenate([[LEVEL_ORIGIN.get(effect, 0.0)], self.levels[effect]])
        k = int(np.clip(np.searchsorted(lv, level, side="right") - 1, 0, len(lv) - 2))
        return lv, k, (level - lv[k]) / (lv[k + 1] - lv[k])

    def se_at(self, effect, level):
        """[s, f, k] each cut's own batch-means SE (N/mm) at library *level* of *effect* (0: the
        baseline's); None when the rows carry none.  Only at a level the library cut: an SE is
        one cut's, not interpolated between two."""
        if not level:
            return self.base_se
        if self.arms_se is None:
            return None
        hit = np.flatnonzero(np.isclose(self.levels[effect], level))
        if not hit.size:
            raise SpecError(f"{effect}={level:g}: not a level of the library ({list(self.levels[effect])}); "
                            "a cut's own SE is known at the library's levels only")
        return self.arms_se[effect][hit[0]]

    def values_at(self, effect, level):
        """V[s, f, k] of the library interpolated to *level* of *effect* (per seed, paired)."""
        _, k, t = self._segment(effect, level)
        vals = np.concatenate([self.base[None], self.arms[effect]])
        return (1 - t) * vals[k] + t * vals[k + 1]

    def bracket(self, effect, level):
        """[(weight, level)] of the two library levels (the origin counted) either side of
        *level*, weights in [0, 1] (beyond the last level: that level's, all of it).  What a
        cut's SCATTER at an interpolated level is taken as: the bracketing levels' variances
        interpolated, not the variance of the interpolated per-seed values, which mixes two
        weakly correlated cuts and so halves the scatter half-way between levels."""
        lv, k, t = self._segment(effect, level)
        t = float(np.clip(t, 0.0, 1.0))
        return [(1.0 - t, float(lv[k])), (t, float(lv[k + 1]))]

    @staticmethod
    def per_cut(effect, tests):
        """The divisor from a library level to the candidate's value: a wear land's level is
        value x cut order, so per cut of the campaign's largest cut order; 1 otherwise."""
        return max(float(t.get("cut_order", 1)) for t in tests) if effect in GROWS_PER_CUT else 1.0

    def scan_range(self, effect, tests):
        """(lo, hi) of the candidate's value scan: to EXTRAPOLATE x the largest library level."""
        top = self.levels[effect][-1] - LEVEL_ORIGIN.get(effect, 0.0)
        hi = EXTRAPOLATE * top / self.per_cut(effect, tests)
        lo = -hi if effect == "friction" else 0.0
        return lo, hi


def contributions(model: LibraryModel, tests, effect=None, value=0.0, level=None):
    """Q[f, s, j]: feed f's share of seed s's prediction of force j (Fc, Ft of each test, N);
    *level* (instead of *value*) puts that library level of *effect* on every test."""
    S, F = len(model.seeds), len(model.feeds)
    Q = np.zeros((F, S, 2 * len(tests)))
    for i, t in enumerate(tests):
        w = model.feed_weights(t)
        lev = level if level is not None else level_of(effect, value, t) if effect else None
        V = model.values_at(effect, lev) if effect else model.base
        Q[:, :, 2 * i:2 * i + 2] = float(t["width_mm"]) * w[:, None, None] * np.transpose(V, (1, 0, 2))
    return Q


def variance_at_tests(model: LibraryModel, tests, var_f):
    """[..., 2n] N^2: per-feed variances *var_f* [..., f, k] ((N/mm)^2, k = Fc, Ft) taken to each
    test's Fc and Ft at the test's own feed: interpolated with the feed weights, times the
    test's width squared.  A cut at a feed between two library feeds is one cut, which scatters
    as its neighbours do, not as the weighted mean of two independent cuts (whose variance,
    sum w_f^2 var_f, is up to half as large).  Leading axes (seeds, say) are kept."""
    var_f = np.asarray(var_f, dtype=float)
    out = np.zeros(var_f.shape[:-2] + (2 * len(tests),))
    for i, t in enumerate(tests):
        out[..., 2 * i:2 * i + 2] = float(t["width_mm"]) ** 2 * np.einsum(
            "f,...fk->...k", model.feed_weights(t), var_f)
    return out


def per_cut_variance(model: LibraryModel, tests, V=None):
    """[2n] one cut's seed-to-seed variance (N^2, ddof 1) of each test's Fc and Ft, at the
    test's own feed (:func:`variance_at_tests`).  *V* [s, f, k] (N/mm): an arm's values
    (default the baseline, on every baseline seed: its extension's too)."""
    V = model.all_base if V is None else V
    return variance_at_tests(model, tests, np.var(V, axis=0, ddof=1))


def _feed_block(Qf):
    """The covariance over seeds of one feed's contributions [seeds, 2n] (ddof 1).  A sample
    covariance of more forces than seeds-1 is singular, and a generalised least-squares fit
    would read its null space as noise-free; then only its variances are kept (each force's
    own seed-to-seed scatter, the pairing of an arm with its baseline included)."""
    active = np.flatnonzero(np.any(Qf != 0, axis=0))
    n = Qf.shape[1]
    C = np.zeros((n, n))
    if len(active) == 0:
        return C
    sub = np.cov(Qf[:, active], rowvar=False, ddof=1).reshape(len(active), len(active))
    if Qf.shape[0] <= len(active):
        sub = np.diag(np.diag(sub))
    C[np.ix_(active, active)] = sub
    return C


def _cross_block(Df, Bf):
    """The symmetrised cross-covariance over seeds (ddof 1) of two feeds' contributions [seeds, 2n]
    on the same seeds, Cov(D, B) + Cov(B, D); only its diagonal when the seeds are too few for a
    full sample covariance (as :func:`_feed_block`)."""
    active = np.flatnonzero(np.any(Df != 0, axis=0) | np.any(Bf != 0, axis=0))
    n = Df.shape[1]
    C = np.zeros((n, n))
    if len(active) == 0 or Df.shape[0] < 2:
        return C
    d = Df[:, active] - Df[:, active].mean(axis=0)
    b = Bf[:, active] - Bf[:, active].mean(axis=0)
    X = d.T @ b / (Df.shape[0] - 1)
    X = X + X.T
    if Df.shape[0] <= len(active):
        X = np.diag(np.diag(X))
    C[np.ix_(active, active)] = X
    return C


def predict(model, tests, effect=None, value=0.0):
    """(mean forces mu [2n], model covariance [2n, 2n]) of the campaign's tests (N).

    With a baseline extension (:attr:`LibraryModel.extension`; docs/preregistered.md, test 17)
    the mean is the paired difference D = arm - baseline over the n paired seeds plus the
    baseline B over all m baseline seeds, and its covariance

        Cov(D)/n + Cov(B)/m + (Cov(D, B) + Cov(B, D))/m,

    the last from the paired seeds, which are in both means (Cov(mean D, mean B) = Cov(D, B)/m).
    Without an effect it is the baseline's over m seeds alone.  Its three terms are estimated
    from different seed sets, so their sum need not be positive semi-definite on few seeds (a toy
    of 3 paired seeds made a negative variance); it is projected onto the nearest one
    (:func:`_nearest_psd`), which leaves a PSD estimate as it is."""
    Q = contributions(model, tests, effect, value)
    S = Q.shape[1]
    if model.extension is None:
        mu = Q.sum(axis=0).mean(axis=0)
        C = sum(_feed_block(Q[f]) for f in range(Q.shape[0])) / S
        return mu, C
    Q0 = contributions(model, tests)
    D = Q - Q0
    B = contributions(model.baseline_only(), tests)                     # [f, m, 2n], paired seeds first
    M = B.shape[1]
    mu = D.sum(axis=0).mean(axis=0) + B.sum(axis=0).mean(axis=0)
    C = sum(_feed_block(D[f]) / S + _feed_block(B[f]) / M + _cross_block(D[f], Q0[f]) / M
            for f in range(Q.shape[0]))
    return mu, _nearest_psd(C)


def _nearest_psd(C):
    """The symmetric matrix nearest *C* (Frobenius) with no negative eigenvalue: C itself when it
    has none."""
    C = (C + C.T) / 2
    w, v = np.linalg.eigh(C)
    if w.min() >= 0:
        return C
    return (v * np.clip(w, 0.0, None)) @ v.T


def strength_direction(model, tests):
    """g = dF/d ln s of every force (N): the strength arm's paired mean difference / ln(level)
    per library strength level, or without one the model's *strength_slope* (default the
    baseline force itself: F proportional to s)."""
    if STRENGTH_EFFECT in model.levels:
        lv = model.levels[STRENGTH_EFFECT][-1]
        Q1 = contributions(model, tests, STRENGTH_EFFECT, lv - LEVEL_ORIGIN.get(STRENGTH_EFFECT, 0.0))
        Q0 = contributions(model, tests)
        return (Q1.sum(axis=0).mean(axis=0) - Q0.sum(axis=0).mean(axis=0)) / math.log(lv)
    if model.strength_slope is None:
        return predict(model, tests)[0]
    slope = model.all_strength_slope.mean(axis=0)              # [f, k], every baseline seed
    g = np.zeros(2 * len(tests))
    for i, t in enumerate(tests):
        g[2 * i:2 * i + 2] = float(t["width_mm"]) * (model.feed_weights(t) @ slope)
    return g


def measured_vector(tests, measured):
    """(y [2n], C_meas [2n, 2n]) from {test_id: {"Fc_N", "Ft_N", "cov_N2": 2x2}}."""
    y = np.array([[measured[t["test_id"]]["Fc_N"], measured[t["test_id"]]["Ft_N"]] for t in tests]).ravel()
    C = np.zeros((len(y), len(y)))
    for i, t in enumerate(tests):
        c = np.asarray(measured[t["test_id"]]["cov_N2"], dtype=float)
        if c.shape != (2, 2) or not np.all(np.isfinite(c)) or c[0, 0] <= 0 or np.linalg.det(c) <= 0:
            raise SpecError(f"test '{t['test_id']}': the covariance of its measured mean forces is not "
                            f"positive definite ({c.tolist()}): its record is too short to estimate it")
        C[2 * i:2 * i + 2, 2 * i:2 * i + 2] = c
    return y, C


def _inverse(C):
    """(C^-1, ln det C) of a covariance."""
    sign, logdet = np.linalg.slogdet(C)
    if sign <= 0:
        raise np.linalg.LinAlgError("covariance not positive definite")
    return np.linalg.inv(C), logdet


def _deviance(Y, mu, Ci, logdet, g):
    """Deviance of each row of Y (draws x 2n) with the strength change profiled out; (D, a)."""
    R = np.atleast_2d(Y) - mu
    Cig = Ci @ g
    gCg = float(g @ Cig)
    a = (R @ Cig) / gCg if gCg > 0 else np.zeros(len(R))
    R = R - a[:, None] * g
    return np.einsum("ij,jk,ik->i", R, Ci, R) + logdet, a


@dataclasses.dataclass
class Fixed:
    """What the scan of one campaign design needs, computed once: per candidate the grid of
    values with the mean, covariance and its inverse at each, and the baseline's."""
    tests: list
    C_meas: np.ndarray
    g: np.ndarray
    mu0: np.ndarray
    C0: np.ndarray
    inv0: tuple
    grids: dict            # effect -> (values, [mu], [C], [(C^-1, ln det C)])

    @classmethod
    def build(cls, model, tests, C_meas, points=SCAN_POINTS, model_scale=1.0):
        """*model_scale* multiplies the model's covariance: S / S' projects a library of S
        seeds onto S' seeds with the same per-seed scatter (a design question only)."""
        mu0, Cm0 = predict(model, tests)
        Cm0 = Cm0 * model_scale
        grids = {}
        for e in model.candidates:
            lo, hi = model.scan_range(e, tests)
            xs = np.linspace(lo, hi, points)
            pr = [predict(model, tests, e, x) for x in xs]
            Cs = [C_meas + model_scale * p[1] for p in pr]
            grids[e] = (xs, [p[0] for p in pr], Cs, [_inverse(C) for C in Cs])
        return cls(tests=tests, C_meas=C_meas, g=strength_direction(model, tests), mu0=mu0,
                   C0=C_meas + Cm0, inv0=_inverse(C_meas + Cm0), grids=grids)

    def evidence(self, Y):
        """{effect: (evidence [draws], best value [draws], deviance [grid, draws])} and the
        baseline deviance [draws]."""
        D0, _ = _deviance(Y, self.mu0, *self.inv0, self.g)
        out = {}
        for e, (xs, mus, Cs, invs) in self.grids.items():
            Ds = np.array([_deviance(Y, m, Ci, ld, self.g)[0] for m, (Ci, ld) in zip(mus, invs)])
            k = np.argmin(Ds, axis=0)
            out[e] = (np.maximum(D0 - Ds[k, np.arange(Ds.shape[1])], 0.0), xs[k], Ds)
        return out, D0


def gaussian_null(fx: Fixed, n_draws=NULL_DRAWS, rng=None):
    """Largest evidence over the candidates for campaigns drawn from the model's own
    covariance with no effect (the strength direction free): [n_draws]."""
    rng = rng or np.random.default_rng(0)
    Y = rng.multivariate_normal(fx.mu0, fx.C0, size=n_draws)
    ev, _ = fx.evidence(Y)
    return np.max(np.array([v[0] for v in ev.values()]), axis=0)


def _pseudo_measured(model, tests, seeds):
    """A pseudo-measured campaign from the library's *seeds*: each test the mean of its own
    disjoint share of them (tests at one feed never share a cut, as real tests do not),
    its covariance the seeds' pooled per-feed 2x2 covariance / the share's size."""
    per_feed = {}
    for t in tests:
        per_feed.setdefault(float(t["feed_mm"]), []).append(t["test_id"])
    k = max(1, len(seeds) // max(len(v) for v in per_feed.values()))
    sub = model.subset(list(seeds))
    out = {}
    for t in tests:
        j = per_feed[float(t["feed_mm"])].index(t["test_id"])
        share = [seeds[(j * k + m) % len(seeds)] for m in range(k)]
        Q = contributions(sub.subset(share), [t])
        cuts = Q.sum(axis=0)                                   # [share, 2]
        Qall = contributions(sub, [t]).sum(axis=0)             # [seeds, 2]
        cov = np.cov(Qall, rowvar=False) / k
        if len(seeds) < MIN_SEEDS_FOR_CORRELATION:             # 2 seeds: a rank-1 2 x 2 covariance
            cov = np.diag(np.diag(cov))
        out[t["test_id"]] = {"Fc_N": float(cuts[:, 0].mean()), "Ft_N": float(cuts[:, 1].mean()), "cov_N2": cov}
    return out


def _pseudo_records(model, tests, seeds):
    """A pseudo-measured campaign at the design of one made of single records: test i is the
    library cut of seed *seeds[i]* alone, its covariance that cut's own batch-means error as the
    library row stores it (Fc and Ft; no cross term, the rows hold none) -- what a campaign's
    own rule gives a record of one cut (or, on a grouped model, of one group)."""
    if model.base_se is None:
        raise SpecError("effect library: its rows carry no per-cut standard errors (Fc_se_N_per_mm, "
                        "Ft_se_N_per_mm); the null at the campaign's design needs them")
    if model.extension is not None:
        raise SpecError("the records null with a baseline extension: not defined (docs/preregistered.md, "
                        "test 17, fixes the halves null for it); use --null halves")
    out = {}
    for t, s in zip(tests, seeds):
        j = model.seeds.index(s)
        F = contributions(model.subset([s]), [t]).sum(axis=0)[0]                 # [2] N
        se2 = variance_at_tests(model, [t], model.base_se[j] ** 2)
        out[t["test_id"]] = {"Fc_N": float(F[0]), "Ft_N": float(F[1]), "cov_N2": np.diag(se2)}
    return out


#: the seed-split nulls: model half / pseudo-measured half of the seeds (:func:`_pseudo_measured`),
#: or the library less one seed per test / those seeds as single-cut records with their own
#: errors, the design of the campaign judged (:func:`_pseudo_records`; docs/preregistered.md, test 11)
NULL_HALVES = "halves"
NULL_RECORDS = "records"
#: the halves null with its halves drawn at random, without repetition (fixed seed): the first
#: combinations in lexicographic order (NULL_HALVES) share most seeds -- for 24 seeds all of the
#: first 70 model halves hold the same 10 of their 12 (docs/preregistered.md, test 18)
NULL_RANDOM_HALVES = "random_halves"
NULL_DESIGNS = (NULL_HALVES, NULL_RECORDS, NULL_RANDOM_HALVES)
#: the seed-split null the loop and its checks use unless told otherwise: the random halves
#: (docs/preregistered.md, test 18 passed; the lexicographic halves, the default before it, stay
#: available as NULL_HALVES to reproduce the tables made with them)
DEFAULT_NULL = NULL_RANDOM_HALVES
#: the seed combinations of the records null are drawn by this seed, without repetition (in
#: lexicographic order the first ones would all hold the first seed)
RECORDS_NULL_RNG_SEED = 0
#: ... and a baseline extension's halves by this one (a stream of its own, not the paired seeds')
EXTENSION_HALVES_RNG_SEED = 1


def _record_splits(seeds, n, max_splits, rng_seed=RECORDS_NULL_RNG_SEED):
    """Up to *max_splits* distinct n-seed combinations of *seeds*, drawn at random (fixed *rng_seed*)."""
    total = math.comb(len(seeds), n)
    rng = np.random.default_rng(rng_seed)
    if total <= max_splits:
        return [list(c) for c in itertools.combinations(seeds, n)]
    picked, out = set(), []
    while len(out) < max_splits:
        c = tuple(sorted(rng.choice(len(seeds), size=n, replace=False)))
        if c not in picked:
            picked.add(c)
            out.append([seeds[i] for i in c])
    return out


def split_null(model: LibraryModel, tests, max_splits=70, points=41, design=DEFAULT_NULL):
    """The measured null: the library's seeds split into a model part and a pseudo-measured
    part with no effect in either -- *design* NULL_HALVES: halves, every way (up to
    *max_splits*, the first in lexicographic order; :func:`_pseudo_measured`); NULL_RANDOM_HALVES:
    the same with *max_splits* distinct halves drawn at random; NULL_RECORDS: one seed per test as a single-cut
    record with its own error, the model on the rest (:func:`_pseudo_records`).  Returns
    (chi2/dof of the baseline fit, largest evidence over candidates) per split; with the
    covariances right chi2/dof scatters about 1.  With a baseline extension the halves null
    splits its seeds in halves too (:func:`_extension_halves`): the model half is extended by one,
    the pseudo-measured half is the baseline cuts of the other paired half and the other extension
    half (docs/preregistered.md, test 17).  With too few seeds the halves give no splits
    (empty arrays: the Gaussian null alone sets the threshold); the records null refuses, since
    it is asked for by name."""
    if design not in NULL_DESIGNS:
        raise SpecError(f"null design '{design}': expected one of {', '.join(NULL_DESIGNS)}")
    S = len(model.seeds)
    if design == NULL_RECORDS:
        n = len(tests)
        if S - n < MIN_MODEL_SEEDS:
            raise SpecError(f"effect library: {S} paired seeds (or groups) leave {S - n} for the model beside a "
                            f"campaign of {n} single-seed records; the null at the campaign's design needs "
                            f"{n + MIN_MODEL_SEEDS}")
        splits = [([s for s in model.seeds if s not in meas], meas) for meas in _record_splits(model.seeds, n, max_splits)]
    else:
        k = S // 2
        if k < 2 or S - k < 2:
            return np.array([]), np.array([])
        halves = (_record_splits(list(model.seeds), k, max_splits) if design == NULL_RANDOM_HALVES
                  else itertools.islice(itertools.combinations(model.seeds, k), max_splits))
        splits = [(list(m), [s for s in model.seeds if s not in m]) for m in halves]
    ext_splits = _extension_halves(model.extension, len(splits)) if design != NULL_RECORDS else None
    chi, T = [], []
    for i, (mod_seeds, rest) in enumerate(splits):
        half = model.subset(list(mod_seeds))
        if ext_splits:                      # each half's baseline level from its own seeds of both sets
            ext_mod, ext_rest = ext_splits[i]
            half = dataclasses.replace(half, extension=model.extension.subset(ext_mod))
            pm = dataclasses.replace(model.subset(rest), extension=model.extension.subset(ext_rest)).baseline_only()
            meas = _pseudo_measured(pm, tests, _interleaved(list(rest), list(ext_rest)))
        elif design == NULL_RECORDS:
            meas = _pseudo_records(model, tests, rest)
        else:
            meas = _pseudo_measured(model, tests, rest)
        y, C_meas = measured_vector(tests, meas)
        fx = Fixed.build(half, tests, C_meas, points=points)
        ev, D0 = fx.evidence(y[None])
        chi.append(float((D0[0] - fx.inv0[1]) / (len(y) - 1)))
        T.append(float(max(v[0][0] for v in ev.values())))
    return np.array(chi), np.array(T)


#: how a split's pseudo-measured seeds of the two sets are shared among its tests (part of a loop
#: result's identity with an extension: results before the shares were interleaved are stale)
EXTENSION_SHARES = "interleaved"


def _interleaved(first, second):
    """*first* and *second* merged so that every contiguous run holds the two in about their
    overall ratio (each seed placed at its list's fractional position): the disjoint shares
    :func:`_pseudo_measured` cuts from the front then each mix the paired and the extension
    seeds alike.  Taken one list after the other, the first test at a feed drew from the paired
    seeds and the second from the extension alone, so a level difference between the two sets
    (tiny24's low paired baseline) became a difference between tests in every split, and the
    null's threshold rose with it (7.1 against 4.3 interleaved on tiny24 + tiny_baseline72)."""
    keyed = [((i + 0.5) / len(first), 0, s) for i, s in enumerate(first)] + \
            [((i + 0.5) / len(second), 1, s) for i, s in enumerate(second)]
    return [s for _, _, s in sorted(keyed)]


def _extension_halves(extension, n_splits):
    """[(model half, pseudo-measured half)] of a baseline extension's seeds, one per split of the
    paired seeds: distinct halves drawn at random (fixed seed, :func:`_record_splits`; in
    lexicographic order the first would all hold the first seeds), repeated in turn when the
    extension has fewer halves than there are splits.  None without an extension."""
    if extension is None or not n_splits:
        return None
    seeds = list(extension.seeds)
    k = len(seeds) // 2
    if k < 1:
        raise SpecError(f"baseline extension: {len(seeds)} seed(s) cannot be split in halves")
    halves = _record_splits(seeds, k, n_splits, EXTENSION_HALVES_RNG_SEED)
    return [(h, [s for s in seeds if s not in h]) for h in itertools.islice(itertools.cycle(halves), n_splits)]


def inflation(chi2_splits):
    """The covariance inflation lambda the seed splits measure: their mean chi2/dof, never
    below 1 (a null fitting better than its noise does not make the test bolder)."""
    return float(max(1.0, np.mean(chi2_splits))) if len(chi2_splits) else 1.0


@dataclasses.dataclass(frozen=True)
class NullCalibration:
    """The measured null of one library and campaign design (:func:`split_null`)."""
    chi2_per_dof: tuple
    max_evidence: tuple

    @property
    def inflation(self):
        return inflation(np.array(self.chi2_per_dof))

    def quantile(self, alpha=ALPHA):
        # "higher": the fraction of splits above the threshold is at most alpha, never just over it
        return float(np.quantile(self.max_evidence, 1 - alpha, method="higher")) if self.max_evidence else 0.0

    def to_json(self):
        return {"splits": len(self.max_evidence), "inflation": self.inflation,
                "chi2_per_dof_mean": float(np.mean(self.chi2_per_dof)) if self.chi2_per_dof else None,
                "max_evidence_quantile": self.quantile()}


def calibrate(model, tests, max_splits=70, design=DEFAULT_NULL):
    chi, T = split_null(model, tests, max_splits, design=design)
    return NullCalibration(tuple(float(c) for c in chi), tuple(float(t) for t in T))


def _noncentrality(d, Ci, g):
    """sqrt of the chi2 a signal *d* keeps beside a strength change along *g* (metric Ci)."""
    gCg = float(g @ Ci @ g)
    r = d - (float(g @ Ci @ d) / gCg if gCg > 0 else 0.0) * g
    return math.sqrt(max(float(r @ Ci @ r), 0.0))


def band_limit(margins, top, power_z=Z_POWER):
    """The detection limit from a scan: [(value, margin)], margin = sqrt(noncentrality) -
    sqrt(threshold), and *top* the largest library level.  The smallest |value| from which every
    scanned value of its sign up to *top* has margin >= *power_z*; when the value at *top* falls
    short, the first value of the extrapolated stretch beyond it that passes (a promise for
    itself only: nothing larger was measured); inf when none.

    The first passing value alone would do if power grew with the value, and it need not: the
    scatter of an edge's cuts grows with the edge (an edge that ploughs on some packings), and a
    scan can cross the line more than once.  (The tiny library's power once looked sharply
    non-monotone -- 0.93 at an interpolated 6 um, 0.69-0.73 at 15-21 um at K = 4 -- but that
    was mostly an artefact, the records' scatter between levels taken from the per-seed
    average of the two levels, since fixed in :func:`record_covariance`.)  A limit promises every larger value."""
    best = math.inf
    for sign in (1, -1):
        pts = sorted((abs(x), m) for x, m in margins if x * sign > 0)
        inside = [p for p in pts if p[0] <= top * (1 + 1e-9)]
        lim = math.inf
        for v, m in reversed(inside):
            if m < power_z:
                break
            lim = v
        if not math.isfinite(lim):
            lim = min((v for v, m in pts[len(inside):] if m >= power_z), default=math.inf)
        best = min(best, lim)
    return float(best)


def detection_limit(fx: Fixed, effect, threshold, power_z=Z_POWER):
    """The campaign's detection limit of *effect* (:func:`band_limit` of its scan): expected
    evidence sqrt(noncentrality) >= sqrt(threshold) + z_power, the noncentrality being the
    signal's chi2 beside a strength change, for every value from the limit to the largest
    library level (past it, the first extrapolated value that passes); inf when none."""
    xs, mus, Cs, invs = fx.grids[effect]
    root = math.sqrt(threshold)
    margins = [(float(x), _noncentrality(m - fx.mu0, Ci, fx.g) - root)
               for x, m, (Ci, _) in zip(xs, mus, invs) if x != 0]
    return band_limit(margins, max(abs(float(x)) for x in xs) / EXTRAPOLATE, power_z)


def _cut_covariance(model, test, V):
    """One cut's 2 x 2 seed-to-seed covariance (N^2) of *test*'s Fc and Ft from the library
    values *V* [s, f, k] (N/mm): the library feeds' covariances interpolated with the test's
    feed weights, as :func:`per_cut_variance` does its variances (a cut between two feeds is
    one cut, not the average of two)."""
    b2 = float(test["width_mm"]) ** 2
    c = np.zeros((2, 2))
    for f, wf in enumerate(model.feed_weights(test)):
        if wf > 0:
            c = c + wf * b2 * np.cov(V[:, f, :], rowvar=False, ddof=1).reshape(2, 2)
    return c


def record_covariance(model, tests, packings, effect=None, value=0.0, diagonal=False):
    """The measured covariance [2n, 2n] of a campaign whose every record joins *packings* cuts
    made with *effect* at *value* (None: baseline): the library's per-cut covariance of each
    test at that value (its seeds' scatter, at the test's own feed: :func:`_cut_covariance`)
    over K, one 2 x 2 block per test; *diagonal* drops the Fc-Ft correlation (too few seeds
    to estimate it).  Between library levels the cuts' covariance is the bracketing levels'
    interpolated (:meth:`LibraryModel.bracket`): a cut at 15 um scatters as the 10 and 20 um
    cuts do, not as their per-seed average, whose scatter is up to half theirs (that once gave
    the tiny library a power spike of 0.90 at 15 um for K = 1, between 0.06 at 10 um and 0.25
    at 21 um)."""
    C = np.zeros((2 * len(tests), 2 * len(tests)))
    for i, t in enumerate(tests):
        if effect is None:
            c = _cut_covariance(model, t, model.all_base)
        else:
            c = 0.0
            for wgt, lev in model.bracket(effect, level_of(effect, value, t)):
                if wgt > 0:
                    c = c + wgt * _cut_covariance(model, t, model.cut_values(effect, lev))
        c = c / packings
        drop = diagonal or len(model.seeds) < MIN_SEEDS_FOR_CORRELATION      # 2 seeds: a rank-1 2 x 2
        C[2 * i:2 * i + 2, 2 * i:2 * i + 2] = np.diag(np.diag(c)) if drop else c
    return C


def record_windows(test, measured, window_um):
    """How many library cut windows long *test*'s steady record is: its steady window's length of
    travel (window_s x the cutting speed) over the library baseline's mean window at the nearest
    library feed (*window_um*: {feed_mm: um}).  None when the test has no force history."""
    if "window_s" not in measured:
        return None
    feed = min(window_um, key=lambda f: abs(float(f) - float(test["feed_mm"])))
    length_um = (float(measured["window_s"][1]) - float(measured["window_s"][0])) * float(test["speed_m_min"]) / 60.0 * 1e6
    return length_um / float(window_um[feed])


def library_record_covariances(model, tests, measured, window_um):
    """{test_id: 2 x 2 (N^2)}: what the library says each test's mean force scatters by under the
    null -- its baseline's per-cut covariance at the test's feed (:func:`record_covariance`) over
    the record's length in library cut windows (:func:`record_windows`; the variance of a mean
    falls as the record grows).  Tests without a history are left out."""
    out = {}
    for t in tests:
        k = record_windows(t, measured[t["test_id"]], window_um) if window_um else None
        if k is not None and k > 0:
            out[t["test_id"]] = record_covariance(model, [t], k)
    return out


def shrink_to_library(model, tests, measured, window_um, packings=1):
    """*measured* under the covariance rule "shrunk" (:func:`cutting.uncertainty.shrunk_covariances`):
    each record's own covariance pooled with what *model* says a record of its length scatters by,
    with the model's baseline seeds - 1 degrees of freedom (its extension's counted).  *model*, *tests* and *measured* on one scale
    (on a non-linear one the transformed model and campaign: pooled in N and carried to z by each
    record's own slope, a low record would get a large error -- docs/preregistered.md, test 9);
    *packings*: the cuts each of the model's seeds averages (a grouped model's K), so a record
    of W cut windows is W / K of its seeds."""
    from .uncertainty import shrunk_covariances
    if not window_um:
        raise SpecError("effect library: its rows record no cut windows (window_um); the covariance rule "
                        "'shrunk' cannot scale its per-cut scatter to a record")
    windows = {f: w * packings for f, w in window_um.items()}
    prior = library_record_covariances(model, tests, measured, windows)
    if not prior:
        raise SpecError("the campaign's tests have no force history (declared averages only): the covariance "
                        "rule 'shrunk' pools a record's own batch-means error, and there is none")
    return shrunk_covariances(tests, measured, prior, len(model.baseline_seeds) - 1)


def design_detection_limit(model, tests, effect, packings, diagonal=False, points=SCAN_POINTS // 2,
                           null_draws=NULL_DRAWS, power_z=Z_POWER, model_seeds=None, calibration=None):
    """Smallest |value| of *effect* from which a campaign of *tests* with K = *packings* joined
    cuts per record detects every value up to the library's largest level with POWER
    (:func:`band_limit`), the campaign made WITH the effect: its records scatter as the
    library's cuts at that value do (an edge that ploughs on some packings scatters more than a
    sharp tool), and its threshold is the one its own noise gives.  Scans *points* values of
    the candidate's range; (value, threshold at it), value inf when none.
    *model_seeds* S' projects the model's covariance from the library's S seeds to S' (the
    same per-seed scatter, S / S' of the variance): what more model seeds would buy.
    *calibration* (:func:`calibrate` of the library and *tests*): the threshold as the loop
    sets it on a campaign (:func:`threshold_of`: the seed splits' inflation and quantile), so
    that the design's limit and the loop's are one number."""
    curve = design_power_curve(model, tests, effect, packings, diagonal, points, null_draws, model_seeds,
                               calibration)
    return design_limit_of(curve, model.scan_range(effect, tests)[1] / EXTRAPOLATE, power_z)


def design_limit_and_curve(model, tests, effect, packings, diagonal=False, null_draws=NULL_DRAWS, model_seeds=None,
                           calibration=None):
    """(limit, curve): the :func:`design_power_curve` of *effect* and the band rule's limit of
    it (:func:`design_detection_limit`), the curve scanned once for both."""
    curve = design_power_curve(model, tests, effect, packings, diagonal, null_draws=null_draws,
                               model_seeds=model_seeds, calibration=calibration)
    return design_limit_of(curve, model.scan_range(effect, tests)[1] / EXTRAPOLATE)[0], curve


def design_limit_of(curve, top, power_z=Z_POWER):
    """(limit, threshold at it) of a :func:`design_power_curve` (:func:`band_limit`)."""
    lim = band_limit([(x, m) for x, m, _ in curve], top, power_z)
    thr = next((t for x, _, t in curve if abs(x) == lim), None)
    return lim, thr


def design_power(margin):
    """The power a design margin (sqrt(noncentrality) - sqrt(threshold)) gives: the evidence's
    square root ~ normal with that mean shift and unit SD (the rule of the limits)."""
    from statistics import NormalDist
    return NormalDist().cdf(margin)


def design_power_curve(model, tests, effect, packings, diagonal=False, points=SCAN_POINTS // 2,
                       null_draws=NULL_DRAWS, model_seeds=None, calibration=None):
    """[(value, margin, threshold)] over the candidate's scan (to EXTRAPOLATE x its largest level):
    margin = sqrt(noncentrality) - sqrt(threshold) of a campaign made with the effect at that
    value (:func:`design_detection_limit`); :func:`design_power` turns a margin into a power."""
    lo, hi = model.scan_range(effect, tests)
    xs = [x for x in np.linspace(lo, hi, 2 * points + 1 if lo < 0 else points + 1) if x != 0]
    return [design_margin(model, tests, effect, float(x), packings, diagonal, null_draws, model_seeds, calibration)
            for x in sorted(xs, key=abs)]


def design_margin(model, tests, effect, value, packings, diagonal=False, null_draws=NULL_DRAWS, model_seeds=None,
                  calibration=None):
    """(value, margin, threshold) of one point of :func:`design_power_curve`: a campaign of
    *tests* with K = *packings* joined cuts per record, made with *effect* at *value*."""
    scale = len(model.seeds) / model_seeds if model_seeds else 1.0
    C_meas = record_covariance(model, tests, packings, effect, value, diagonal)
    fx = Fixed.build(model, tests, C_meas, model_scale=scale)
    thr, _ = threshold_of(fx, calibration=calibration, null_draws=null_draws, rng=np.random.default_rng(0))
    mu, Cm = predict(model, tests, effect, value)
    Ci, _ = _inverse(C_meas + scale * Cm)
    return float(value), _noncentrality(mu - fx.mu0, Ci, fx.g) - math.sqrt(thr), thr


def estimate_draws(model, tests, effect, value, packings, draws=ESTIMATE_DRAWS, rng=None):
    """The loop's estimates of *effect* [draws] for campaigns drawn from the model's own
    Gaussian with the effect at *value*: y = mu(value) + noise of the records' covariance at
    that value (K = *packings*, :func:`record_covariance`) plus the model's; each fitted as
    :func:`test_campaign` fits (the deviance minimum over the scan, the record covariance taken
    as known).  What the estimator gives where its own assumptions hold: its bias and spread."""
    rng = rng or np.random.default_rng(0)
    C_meas = record_covariance(model, tests, packings, effect, value)
    fx = Fixed.build(model, tests, C_meas)
    mu, C_model = predict(model, tests, effect, value)
    Y = rng.multivariate_normal(mu, C_meas + C_model, size=draws)
    ev, _ = fx.evidence(Y)
    return ev[effect][1]


def _chi2_quantiles(dof, p):
    """(low, high) two-sided quantiles of chi2_dof (Wilson-Hilferty; scipy-free)."""
    from statistics import NormalDist
    z = NormalDist().inv_cdf(1 - p / 2)
    q = [dof * (1 - 2 / (9 * dof) + s * z * math.sqrt(2 / (9 * dof))) ** 3 for s in (-1, 1)]
    return max(q[0], 0.0), q[1]


def threshold_of(fx: Fixed, alpha=ALPHA, calibration=None, null_draws=NULL_DRAWS, rng=None):
    """(threshold, the Gaussian null's draws x lambda): the larger of that null's and the seed
    splits' (1 - alpha) quantiles of the largest evidence over all candidates ("higher": the
    fraction of the null above it is at most alpha)."""
    lam = calibration.inflation if calibration else 1.0
    null = gaussian_null(fx, null_draws, rng) * lam
    threshold = float(np.quantile(null, 1 - alpha, method="higher"))
    return max(threshold, calibration.quantile(alpha) if calibration else 0.0), null


def test_campaign(model: LibraryModel, tests, measured, alpha=ALPHA, calibration=None, rng=None,
                  null_draws=NULL_DRAWS):
    """The noise-aware test of one campaign: per candidate its value, 95 % interval,
    evidence, per-campaign p-value, detection limit and call; the threshold; chi2/dof.

    The threshold is the larger of the Gaussian null's (1 - alpha) quantile of the largest
    evidence, scaled by the seed splits' inflation, and the seed splits' own quantile
    (*calibration*, :func:`calibrate`; without it the Gaussian null alone).  The split null
    runs its model on half the seeds, so it is the more pessimistic of the two."""
    lam = calibration.inflation if calibration else 1.0
    y, C_meas = measured_vector(tests, measured)
    fx = Fixed.build(model, tests, C_meas)
    threshold, null = threshold_of(fx, alpha, calibration, null_draws, rng)
    ev, D0 = fx.evidence(y[None])
    out = []
    for e, (E, xbest, Ds) in ev.items():
        xs = fx.grids[e][0]
        prof = Ds[:, 0]
        inside = xs[prof - prof.min() <= 3.841458820694124 * lam]      # chi2_1 95 %
        limit = detection_limit(fx, e, threshold)
        val = float(xbest[0])
        evidence = float(E[0])
        found = evidence > threshold
        call = ("found" if found else "below the detection limit" if abs(val) < limit
                else "not significant")
        out.append({"name": e, "value": val, "ci_low": float(inside.min()), "ci_high": float(inside.max()),
                    "evidence": evidence, "p_value": float(np.mean(null >= evidence)),
                    "detection_limit": limit, "call": call})
    out.sort(key=lambda d: -d["evidence"])
    best = out[0] if out and out[0]["call"] == "found" else None
    for c in out[1:]:                  # each candidate was fitted alone: see OVERLAP_CALL
        if best and c["call"] == "found":
            c["call"] = OVERLAP_CALL.format(best=best["name"])
    if best:
        xs, mus, Cs, invs = fx.grids[best["name"]]
        k = int(np.argmin(np.abs(xs - best["value"])))
        mu, (Ci, ld) = mus[k], invs[k]
    else:
        mu, (Ci, ld) = fx.mu0, fx.inv0
    D, a = _deviance(y[None], mu, Ci, ld, fx.g)
    r = y - mu - a[0] * fx.g
    dof = len(y) - 1 - (1 if best else 0)
    chi2 = float(r @ Ci @ r)
    lo, hi = _chi2_quantiles(dof, CHI2_FLAG_PROB) if dof > 0 else (0.0, math.inf)
    flag = ("fit far better than its noise (covariance overstated?)" if chi2 < lo else
            "fit far worse than its noise (structure no candidate explains, or covariance understated)"
            if chi2 > hi else "")
    fa = (float(np.mean(np.array(calibration.max_evidence) > threshold))
          if calibration and calibration.max_evidence else float(np.mean(null > threshold)))
    return {"candidates": out, "effect_found": best, "threshold": threshold, "alpha": alpha,
            "inflation": lam, "false_alarm_rate": fa,
            "null": calibration.to_json() if calibration else {"splits": 0}, "chi2_per_dof": chi2 / dof if dof > 0 else float("nan"), "dof": dof,
            "chi2_flag": flag, "strength_log_change": float(a[0]), "fixed": fx}
