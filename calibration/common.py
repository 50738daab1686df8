"""What the quasi-static laboratory tests share outside YADE.

Each test file (ucs.py, biaxial.py, tension.py, bending.py) holds its spec and says what
the test measures; its YADE side (boundaries, loading) is slipcast/yade/lab/<test>.py,
which shares the loading loop with the crack monitor (slipcast/yade/lab/common.py).  This
module holds the spec fields of a quasi-static test, the step estimate, the peak/post-peak
logic and the figures.

Quasi-static loading: a test is run with a loading velocity and an optional
density-scaling factor (masses x f, so the stable step grows by sqrt(f)); the
rate check (``python3 -m calibration ratecheck``) halves the velocity and
reports the change of peak strength, which must stay below 2 %.
The factor used is recorded in summary.json and provenance.
"""
from __future__ import annotations

import dataclasses
from slipcast.bond import BondSpec, DEFAULT_TIMESTEP_SAFETY
from slipcast.packing import PackingSpec
from slipcast.spec import Spec, require



#: a platen faster than 1 % of the (density-scaled) P-wave speed is an impact: its stress
#: rho c v is then 1 % of Ec (280 MPa for the shipped set), above every bond strength.  (The
#: suite loads at ~1e-4 c; the rate check, not this bound, says whether that is quasi-static)
PLATEN_MAX_SPEED_OVER_WAVE_SPEED = 0.01
#: step budget of one laboratory test (CLI --max-steps): loading to max_strain over the longer
#: side takes at most ~2.4e6 steps in a paper-scale suite (UCS); 20e6 is ~8 x that
DEFAULT_MAX_STEPS = 20_000_000


def estimated_max_steps(spec) -> int:
    """Steps to load *spec* to its max_strain over the specimen's longer side, at the step the
    scene will use (slipcast.bond.estimated_timestep: no shorter than the real one).  Tests
    stop earlier, after the peak: this is an upper estimate."""
    import math
    from slipcast.bond import estimated_timestep
    dt = estimated_timestep(spec.packing, spec.bond, spec.timestep_safety, spec.density_scaling)
    length = max(spec.packing.width_m, spec.packing.height_m)
    return int(math.ceil(spec.max_strain * length / spec.velocity_m_s / dt))


@dataclasses.dataclass(frozen=True)
class QuasiStaticSpec(Spec):
    #: 2: the default step moved from 0.5 to 1.0 of the stable bound (one rule with the cuts);
    #: 3: the bound takes the rotational mode into account (slipcast.bond.rotational_cap):
    #: shorter steps for kn/ks < 3, unchanged for the shipped set
    KIND_VERSION = 3
    packing: PackingSpec = PackingSpec()
    bond: BondSpec = BondSpec()
    velocity_m_s: float = 0.05
    density_scaling: float = 1.0
    damping: float = 0.7
    max_strain: float = 0.05
    stop_fraction: float = 0.6
    monitor_period: int = 50
    #: explicit step as a fraction of the bond law's stable step
    #: (slipcast.bond.DEFAULT_TIMESTEP_SAFETY, the cuts' rule too)
    timestep_safety: float = DEFAULT_TIMESTEP_SAFETY

    def check(self):
        import math
        require(self.velocity_m_s > 0, "velocity_m_s", f"must be > 0 (got {self.velocity_m_s})")
        c = math.sqrt(self.bond.Ec_Pa / (self.packing.density_kg_m3 * max(self.density_scaling, 1.0)))
        vmax = PLATEN_MAX_SPEED_OVER_WAVE_SPEED * c
        require(self.velocity_m_s <= vmax, "velocity_m_s",
                f"= {self.velocity_m_s:g} m/s must be at most {PLATEN_MAX_SPEED_OVER_WAVE_SPEED:g} x the P-wave speed "
                f"sqrt(Ec/(rho f)) = {c:.0f} m/s, i.e. {vmax:.3g} m/s: faster, the platen is an impact, "
                "not a quasi-static test")
        require(self.density_scaling >= 1.0, "density_scaling", f"must be >= 1 (got {self.density_scaling})")
        require(0 <= self.damping < 1, "damping", f"must be within [0, 1) (got {self.damping})")
        require(0 < self.max_strain <= 0.5, "max_strain", f"must be within (0, 0.5] (got {self.max_strain})")
        require(0 < self.stop_fraction < 1, "stop_fraction", "must be within (0, 1)")
        require(self.monitor_period >= 1, "monitor_period", "must be >= 1")
        require(0 < self.timestep_safety <= 1.5, "timestep_safety", f"must be within (0, 1.5] (got {self.timestep_safety})")


def peak_info(rows, stress_key, strain_key):
    import numpy as np
    s = np.array([r[stress_key] for r in rows])
    e = np.array([r[strain_key] for r in rows])
    ip = int(np.argmax(s))
    peak = float(s[ip])
    post = s[ip:]
    return {"peak": peak, "peak_index": ip, "strain_at_peak": float(e[ip]),
            "post_peak_min_fraction": float(post.min() / peak) if peak > 0 else float("nan")}


def secant_modulus(rows, stress_key, strain_key, fraction=0.5):
    """Secant modulus at *fraction* of the peak on the pre-peak branch (Pa)."""
    info = peak_info(rows, stress_key, strain_key)
    for r in rows[: info["peak_index"] + 1]:
        if r[stress_key] >= fraction * info["peak"] and r[strain_key] > 0:
            return r[stress_key] / r[strain_key]
    return float("nan")


def plot_curve(path, x, y, ct, cs, title, xlabel, ylabel):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from slipcast.io import atomic_save_figure
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x, y, "k-", lw=1.2)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax2 = ax.twinx()
    ax2.plot(x, ct, "r-", lw=0.8, label="tensile cracks")
    ax2.plot(x, cs, "b-", lw=0.8, label="shear cracks")
    ax2.set_ylabel("micro-cracks")
    ax2.legend(loc="center right", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    atomic_save_figure(fig, path, dpi=110)
    plt.close(fig)


def plot_specimen(path, pos, cracks, title, colour=None, ax=None):
    """Particles as disks, broken bonds as short segments (tensile red, shear blue)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection
    from slipcast.io import atomic_save_figure
    own = ax is None
    if own:
        w = pos[:, 0].max() - pos[:, 0].min()
        hgt = pos[:, 1].max() - pos[:, 1].min()
        fig, ax = plt.subplots(figsize=(6, max(2.5, min(9, 6 * hgt / max(w, 1e-12)))))
    d = 2 * pos[:, 2] * 1e3
    ec = EllipseCollection(d, d, 0, units="xy", offsets=pos[:, :2] * 1e3, offset_transform=ax.transData,
                           facecolors=colour if colour is not None else "0.8", edgecolors="0.5", linewidths=0.2)
    ax.add_collection(ec)
    for kind, c in (("tensile", "red"), ("shear", "blue")):
        pts = [(r[2], r[3]) for r in cracks if r[6] == kind]
        if pts:
            xs, ys = zip(*pts)
            ax.plot([x * 1e3 for x in xs], [y * 1e3 for y in ys], ".", color=c, ms=3,
                    label=f"{kind} ({len(pts)})")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if cracks:
        ax.legend(loc="upper right", fontsize=7)
    ax.set_title(title)
    if own:
        fig.tight_layout()
        atomic_save_figure(fig, path, dpi=110)
        plt.close(fig)
