"""The loading loop of the quasi-static laboratory tests in YADE, shared by the tests of
this package: the specimen, loading to failure with the crack monitor, the outputs."""
from __future__ import annotations

from calibration.common import QuasiStaticSpec, peak_info, plot_curve, plot_specimen, secant_modulus
from slipcast import results
from ..specimen import BondedSpecimen, built_packing

__all__ = ["make_specimen", "load_until_failure", "finish", "write_outputs", "peak_info", "secant_modulus"]

#: checks for NaN / runaway every this many monitor periods
STATE_CHECK_EVERY = 20
#: progress line every this many monitor periods
PROGRESS_EVERY = 40


def make_specimen(spec: QuasiStaticSpec, h):
    """The bonded specimen of a test, bonds installed: boundaries are then placed on the
    bonded contact geometry (``sc.extent()``)."""
    pk = built_packing(spec.packing)
    sc = BondedSpecimen(h.O, pk, spec.bond, damping=spec.damping, density_scaling=spec.density_scaling,
                        monitor_period=spec.monitor_period, timestep_safety=spec.timestep_safety)
    sc.install_bonds()
    return pk, sc


def load_until_failure(sc, h, spec, measure, strain_of, stress_key, max_steps=None, every=None, hook=None):
    """Load (one O.run, see BondedSpecimen.run_periods), recording ``measure()`` rows
    every monitor period, until the post-peak drop.

    Stops when the stress has fallen below ``stop_fraction`` x peak after the
    peak, or when the strain reaches ``max_strain``.  Returns the rows.
    """
    rows = []
    st = {"peak": 0.0, "k": 0}

    def on_period():
        st["k"] += 1
        k = st["k"]
        row = measure()
        row["cracks_tensile"] = sc.monitor.n_tensile
        row["cracks_shear"] = sc.monitor.n_shear
        rows.append(row)
        s = row[stress_key]
        st["peak"] = max(st["peak"], s)
        eps = strain_of(row)
        if k % STATE_CHECK_EVERY == 0:
            h.check_state(sc.ids, sc.v_max)
        if k % PROGRESS_EVERY == 0:
            h.progress(sc.O.iter, sc.O.time, stress_key, s, min(1.0, eps / spec.max_strain))
        if st["peak"] > 0 and s < spec.stop_fraction * st["peak"] and sc.monitor.n_total > 0:
            return True
        return eps >= spec.max_strain or bool(max_steps and sc.O.iter >= max_steps)

    sc.run_periods(on_period, every=every, hook=hook)
    return rows


def finish(h, spec, sc):
    """Provenance of a finished test and the summary keys every test shares."""
    O, mon = sc.O, sc.monitor
    h.meta(seed=spec.packing.seed, particles=len(sc.ids), steps=int(O.iter),
           density_scaling=spec.density_scaling, dt_s=O.dt)
    return {"cracks_tensile": mon.n_tensile, "cracks_shear": mon.n_shear,
            "tensile_crack_fraction": mon.n_tensile / mon.n_total if mon.n_total else float("nan"),
            "cracks_bending": mon.n_bending,
            "n_particles": len(sc.ids), "steps": int(O.iter), "dt_s": O.dt,
            "density_scaling": spec.density_scaling, "velocity_m_s": spec.velocity_m_s}


def write_outputs(h, rows, columns, sc, title, strain_key, stress_key, xlabel, ylabel, stress_scale=1e-6):
    """history.csv, the curve figure (cracks on a second axis) and the failed specimen."""
    h.write_history(columns, [[r[c] for c in columns] for r in rows])
    sc.monitor.write(h.run_dir / results.CRACKS_FILE)
    plot_curve(h.run_dir / "curve.png", [r[strain_key] for r in rows],
               [r[stress_key] * stress_scale for r in rows],
               [r["cracks_tensile"] for r in rows], [r["cracks_shear"] for r in rows], title, xlabel, ylabel)
    plot_specimen(h.run_dir / "specimen.png", sc.positions(), sc.monitor.records, title)
