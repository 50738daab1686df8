"""Synthetic measured campaigns from the project's own DEM cuts, with an undeclared effect.

    python3 -m cutting synth --campaign FILE.csv --preset tiny --hidden edge_radius=30 \
        --out DIR --answer FILE.json [--strength-scale S --noise 0.02 --ringing-hz F ...]

Each test of the campaign is cut in YADE with the *hidden* effects applied
through the effect modules' ``cut_change`` (an edge radius, a wear land
growing with cut order, a strength factor ...), exactly as the loop would
re-simulate them.  The DEM history (forces per mm) is turned into what a
dynamometer would give:

* forces in N for the declared width of cut;
* resampled at ``sample_rate_Hz`` on a uniform time base;
* optionally passed through a second-order sensor (natural frequency
  ``ringing_hz``, damping ratio ``ringing_damping``): ringing that changes the
  histories and the peaks, not the means;
* optionally a linear charge-amplifier drift (``drift_fraction`` of the mean
  Fc over the cut);
* white noise of ``noise`` x the mean force, from ``rng_seed``.

The campaign folder holds what a laboratory would hand over: ``campaign.json``
(marked synthetic), ``tests.csv`` with the *declared* conditions only (a sharp,
unworn tool; the record's cut length, ``cut_length_mm``, as a laboratory states the workpiece
length it cut -- the K cuts' tool travel, not their packings) and ``forces/<test_id>.csv``.  What was hidden is written only to
the separate ``answer`` file, which the loop never reads; the answer file must
lie outside the campaign folder.

Time base: a DEM cut lasts 0.1-1 ms, so a synthetic "dynamometer" samples at
MHz rates to give the histories enough samples; real campaigns sample at kHz
over seconds.  campaign.json says so.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from slipcast.errors import SpecError
from slipcast.results import read_summary
from slipcast.units import MM

from .cut import steady_mask

#: default sample rate: 100 samples per 0.05 ms of DEM time
DEFAULT_SAMPLE_RATE_HZ = 2.0e6
#: default relative noise (dynamometer + amplifier), as a fraction of the mean force
DEFAULT_NOISE = 0.02
ANSWER_COMMENT = ("What cutting.synthetic hid in the campaign (run_dirs: the cut spec hashes). "
                  "The loop and the demo never read this file.")
DECLARED_COLUMNS = ["test_id", "feed_mm", "speed_m_min", "width_mm", "rake_deg", "clearance_deg", "cut_order",
                    "cut_length_mm"]


def parse_hidden(items, option="--hidden"):
    """['edge_radius=30', 'wear_land=2'] -> {'edge_radius': 30.0, ...}, checked against the effect library."""
    from .effects import all_effects
    known = {e.name: e for e in all_effects()}
    out = {}
    for it in items or []:
        name, sep, val = it.partition("=")
        name = name.strip()
        if not sep or name not in known:
            raise SpecError(f"{option}: '{it}' must be NAME=VALUE with NAME one of {sorted(known)}")
        if known[name].cut_change is None:
            raise SpecError(f"{option}: '{name}' lives on the measurement side; use its own option "
                            "(--ringing-hz, --drift-fraction)")
        try:
            v = float(val)
        except ValueError:
            raise SpecError(f"{option}: value of '{name}' is not a number ({val!r})") from None
        if name in out:
            raise SpecError(f"{option}: '{name}' given twice")
        lo, hi = known[name].bounds
        if not lo <= v <= hi:
            raise SpecError(f"{option}: '{name}' = {v} outside its bounds [{lo}, {hi}]")
        out[name] = v
    return out


def sensor(signal, dt, f_n, zeta):
    """Second-order sensor response (unit static gain) by exact discretisation of
    x'' + 2 zeta w x' + w^2 x = w^2 u with u held over each sample."""
    from scipy.signal import cont2discrete, lfilter
    w = 2 * np.pi * f_n
    num, den, _ = cont2discrete(([w * w], [1.0, 2 * zeta * w, w * w]), dt, method="zoh")
    y0 = signal[0]
    return lfilter(np.ravel(num), den, signal - y0) + y0


def dynamometer_history(time_s, fc_n, ft_n, sample_rate_hz, noise, rng, ringing_hz=None, ringing_damping=0.05,
                        drift_fraction=0.0):
    """What a dynamometer would record of a DEM force history (all in N, s)."""
    t = np.arange(time_s[0], time_s[-1], 1.0 / sample_rate_hz)
    fc = np.interp(t, time_s, fc_n)
    ft = np.interp(t, time_s, ft_n)
    if ringing_hz:
        fc = sensor(fc, 1.0 / sample_rate_hz, ringing_hz, ringing_damping)
        ft = sensor(ft, 1.0 / sample_rate_hz, ringing_hz, ringing_damping)
    scale_c, scale_t = float(np.mean(np.abs(fc))), float(np.mean(np.abs(ft)))
    if drift_fraction:
        fc = fc + drift_fraction * scale_c * (t - t[0]) / (t[-1] - t[0])
    fc = fc + rng.normal(0.0, noise * scale_c, len(t))
    ft = ft + rng.normal(0.0, noise * scale_t, len(t))
    return t, fc, ft


#: white noise above the mean force would bury the mean the loop compares
MAX_NOISE = 1.0
#: a linear drift of more than the mean force over one cut is no charge amplifier's
MAX_DRIFT_FRACTION = 1.0
#: samples a synthetic history must have: twice the loader's minimum (cutting.measured), so that
#: its engaged part (after the tool's start gap) still has what the steady average needs
MIN_SAMPLES_PER_CUT_FACTOR = 2


def plan(rows, preset, hidden, strength_scale=1.0, seed=1, duration_ms=None, noise=DEFAULT_NOISE,
         sample_rate_hz=DEFAULT_SAMPLE_RATE_HZ, ringing_hz=None, ringing_damping=0.05, drift_fraction=0.0,
         rng_seed=0, params=None, timestep_safety=None, source="synthetic", max_steps=None, packings=1):
    """(rows with their cut order, per row the hidden-effect cut specs on its own *packings*
    packing seeds, :func:`test_seeds`), every setting and every cut checked before anything
    runs; each error is one line naming the option (or the file, test and column)."""
    import math
    from slipcast.bond import load_params, estimated_timestep
    from .campaign import spec_for_row
    from .effects import apply as apply_effects
    from .measured import MIN_SAMPLES
    from .spec_build import default_params

    def finite(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
    if not (finite(strength_scale) and strength_scale > 0):
        raise SpecError(f"--strength-scale must be > 0 (got {strength_scale})")
    if not (finite(noise) and 0 <= noise <= MAX_NOISE):
        raise SpecError(f"--noise must be within [0, {MAX_NOISE:g}] x the mean force (got {noise})")
    if not (finite(sample_rate_hz) and sample_rate_hz > 0):
        raise SpecError(f"--sample-rate-hz must be > 0 (got {sample_rate_hz})")
    if ringing_hz is not None and not (finite(ringing_hz) and 0 < ringing_hz < sample_rate_hz / 2):
        raise SpecError(f"--ringing-hz must be within (0, {sample_rate_hz / 2:g}), below the Nyquist frequency "
                        f"of --sample-rate-hz {sample_rate_hz:g} (got {ringing_hz})")
    if not (finite(ringing_damping) and ringing_damping > 0):
        raise SpecError(f"ringing damping must be > 0 (got {ringing_damping})")
    if not (finite(drift_fraction) and abs(drift_fraction) <= MAX_DRIFT_FRACTION):
        raise SpecError(f"--drift-fraction must be within [-{MAX_DRIFT_FRACTION:g}, {MAX_DRIFT_FRACTION:g}] "
                        f"(got {drift_fraction})")
    if isinstance(rng_seed, bool) or not isinstance(rng_seed, int) or rng_seed < 0:
        raise SpecError(f"--rng-seed must be an integer >= 0 (got {rng_seed})")
    if isinstance(packings, bool) or not isinstance(packings, int) or packings < 1:
        raise SpecError(f"--packings must be an integer >= 1 (got {packings})")
    bond0 = load_params(params or default_params())
    bond0 = bond0.with_strength_scale(strength_scale)
    rows = [dict(r, cut_order=r.get("cut_order", k + 1)) for k, r in enumerate(rows)]
    specs = []
    for i, r in enumerate(rows):       # every spec built (and validated) before any run
        row, bond = apply_effects(r, bond0, hidden)
        seeds = test_seeds(seed, i, packings)
        spec = spec_for_row(row, preset, seed=seeds[0], duration_ms=duration_ms, bond=bond, source=source,
                            timestep_safety=timestep_safety, max_steps=max_steps)
        n = spec.duration_s * sample_rate_hz
        if n < MIN_SAMPLES_PER_CUT_FACTOR * MIN_SAMPLES:
            raise SpecError(f"--sample-rate-hz {sample_rate_hz:g} gives {n:.0f} samples over the "
                            f"{spec.duration_s * 1e3:g} ms cut of test '{r['test_id']}': at least "
                            f"{MIN_SAMPLES_PER_CUT_FACTOR * MIN_SAMPLES} are needed (the loader refuses fewer than "
                            f"{MIN_SAMPLES})")
        record_hz = 1.0 / (spec.monitor_period * estimated_timestep(spec.packing, spec.bond, spec.timestep_safety,
                                                                    spec.mass_scaling))
        if sample_rate_hz > record_hz:
            raise SpecError(f"--sample-rate-hz {sample_rate_hz:g} is above the rate the DEM records forces "
                            f"(~{record_hz:.3g} Hz): a faster dynamometer would only interpolate")
        specs.append([spec] + [spec_for_row(row, preset, seed=k, duration_ms=duration_ms, bond=bond,
                                            source=source, timestep_safety=timestep_safety, max_steps=max_steps)
                               for k in seeds[1:]])
        # the record's length as a laboratory states it: the workpiece its K cuts cut (not the packings)
        rows[i]["cut_length_mm"] = sum(sp.speed_m_s * sp.duration_s for sp in specs[-1]) / MM
    return rows, specs


def test_seeds(first_seed, test_index, packings):
    """The packing seeds of the *test_index*-th test (row order): its own K = *packings*
    consecutive seeds from first_seed + test_index x K.  Every test cuts fresh material, as in
    a laboratory: two tests at the same conditions are two records, not one record twice."""
    start = first_seed + test_index * packings
    return list(range(start, start + packings))


#: how a test's record is made from its K cuts (stated in the answer file)
RECORD_RULE = ("joined: the steady window of each cut, end to end on one time base (entry transients "
               "left out, as they are a negligible share of a record millimetres long)")


def join_segments(parts):
    """One record from K cut histories [(time_s, Fc_N, Ft_N, steady mask)] (the mask:
    :func:`cutting.cut.steady_mask`): each one's steady window only, placed end to end at the
    first history's sample spacing
    (RECORD_RULE).  Why no entry: a dynamometer record of a long cut holds its entry
    transient as a small share, but a joined record of tiny cuts held the first cut's entry
    as a quarter to a third of its length, and the measured rule
    (:func:`cutting.measured.steady_average`) kept part of it: the record's mean then differed
    from its cuts' steady means, which the library holds, by -29 / -33 % (Fc / Ft, h 0.06 mm,
    54 um edge, K = 3; +21 / +26 % at h 0.03 mm)."""
    T, C, H = [], [], []
    dt = float(np.median(np.diff(parts[0][0])))
    start = 0.0
    for t_k, fc_k, ft_k, sel in parts:
        T.append(start + (t_k[sel] - t_k[sel][0]))
        C.append(fc_k[sel])
        H.append(ft_k[sel])
        start = T[-1][-1] + dt
    return np.concatenate(T), np.concatenate(C), np.concatenate(H)


def tests_csv_text(rows):
    """tests.csv of a synthetic campaign: the declared columns of *rows* (cut_order whole)."""
    lines = [",".join(DECLARED_COLUMNS)]
    for r in rows:
        lines.append(",".join("" if c not in r else str(int(r[c])) if c == "cut_order"
                              else f"{r[c]:.9g}" if c == "cut_length_mm" else str(r[c]) for c in DECLARED_COLUMNS))
    return "\n".join(lines) + "\n"


def generate(rows, preset, hidden, out, answer, strength_scale=1.0, seed=1, duration_ms=None, noise=DEFAULT_NOISE,
             sample_rate_hz=DEFAULT_SAMPLE_RATE_HZ, ringing_hz=None, ringing_damping=0.05, drift_fraction=0.0,
             rng_seed=0, params=None, timestep_safety=None, quiet=True, log=print, source="synthetic",
             max_steps=None, packings=1):
    """Run the hidden-effect cuts and write the *answer* file and the campaign folder *out*.
    With *packings* K each test's record joins its K cuts (RECORD_RULE)."""
    from slipcast import launcher
    from slipcast.io import atomic_write_json, atomic_write_text
    out, answer = Path(out), Path(answer)
    if answer.resolve().is_relative_to(out.resolve()):
        raise SpecError(f"--answer {answer}: the answer file must lie outside the campaign folder {out}")
    rows, specs = plan(rows, preset, hidden, strength_scale, seed, duration_ms, noise, sample_rate_hz, ringing_hz,
                       ringing_damping, drift_fraction, rng_seed, params, timestep_safety, source, max_steps,
                       packings)
    rng = np.random.default_rng(rng_seed)
    histories, run_dirs = {}, {}
    log(f"[synth] {len(rows)} tests x {packings} packing(s): {sum(map(len, specs))} cuts")
    flat = launcher.run_many([sp for cuts in specs for sp in cuts], quiet=quiet)    # side by side
    for k, (r, cuts) in enumerate(zip(rows, specs)):
        log(f"[synth] {k + 1}/{len(rows)} {r['test_id']} (h {r['feed_mm']} mm, cut {r['cut_order']}, "
            f"{len(cuts)} packing(s))")
        b = r["width_mm"]
        parts = []
        for d in flat[k * packings:(k + 1) * packings]:
            res = read_summary(d)
            hist = res.history()
            parts.append((hist["time_s"].to_numpy(), hist["Fc_N_per_mm"].to_numpy() * b,
                          hist["Ft_N_per_mm"].to_numpy() * b, steady_mask(hist["time_s"].to_numpy(), res.summary)))
        histories[r["test_id"]] = dynamometer_history(*join_segments(parts), sample_rate_hz, noise, rng,
                                                      ringing_hz, ringing_damping, drift_fraction)
        run_dirs[r["test_id"]] = [Path(launcher.run_dir_for(sp)).name for sp in cuts]
    # everything computed: the answer first, then the folder (each file atomically), so that a
    # campaign folder never stands without its answer
    atomic_write_json(answer, {"_comment": ANSWER_COMMENT, "campaign": str(out), "hidden_effects": hidden,
                               "strength_scale": strength_scale,
                               "packing_seed": seed,
                               "packing_seeds": {r["test_id"]: test_seeds(seed, i, packings) for i, r in enumerate(rows)},
                               "record": RECORD_RULE, "preset": preset, "noise": noise, "rng_seed": rng_seed,
                               "ringing_Hz": ringing_hz, "ringing_damping": ringing_damping,
                               "drift_fraction": drift_fraction, "sample_rate_Hz": sample_rate_hz,
                               "timestep_safety": timestep_safety, "duration_ms": duration_ms,
                               "run_dirs": run_dirs})
    (out / "forces").mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "campaign.json", {
        "material": "synthetic SCFS (slipcast DEM)", "units": {"force": "N", "time": "s"},
        "sample_rate_Hz": sample_rate_hz,
        "synthetic": True,
        "steady_only": True,                         # RECORD_RULE: the cuts' steady windows, joined
        "record_length_s": {tid: float(h[0][-1] - h[0][0]) for tid, h in histories.items()},
        "notes": (f"SYNTHETIC campaign made by cutting.synthetic from slipcast DEM cuts (preset {preset}); "
                  f"the time base is the DEM's (sub-ms cuts sampled at MHz rates). "
                  "Conditions in tests.csv are as declared to the user; anything else is not stated here.")})
    atomic_write_text(out / "tests.csv", tests_csv_text(rows))
    for tid, (t, fc, ft) in histories.items():
        atomic_write_text(out / "forces" / f"{tid}.csv", "time_s,Fc_N,Ft_N\n" + "".join(
            f"{a:.9e},{c:.6e},{e:.6e}\n" for a, c, e in zip(t, fc, ft)))
    return out
