"""Biaxial compression with servo-controlled confinement -> E, nu, peak deviatoric stress.

Four frictionless rigid walls touch the specimen (W x H).  Phase 1: all four
walls are servo-controlled to the confining stress sigma_0 (isotropic
consolidation) until every wall is within ``CONSOLIDATION_TOL``.  Phase 2: the
top platen moves down at constant velocity; the lateral walls stay under
servo control.

Servo (PFC's gain plus an integral term): every ``SERVO_EVERY`` steps (several
times per monitor period) each lateral wall gets the velocity
    v = G e + I,   I <- I + SERVO_INTEGRAL G e,   e = sigma_wall - sigma_0,
    G = alpha * A / (k_w * S * dt),   S = SERVO_EVERY
with A = H t its area, k_w the sum of the normal stiffnesses of its contacts,
alpha = ``SERVO_ALPHA``.  PFC's purely proportional servo lags a dilating
specimen by (dilation rate / G); the integral term removes that lag.  Clamped to |v| <= ``SERVO_VMAX_FACTOR`` x the platen
velocity (the servo must be allowed to outrun the platen or confinement
drifts once dilation starts: docs/yade.md).  Running it every S
steps instead of every step keeps its cost small (a Python servo every step
cost ~35 %; every 10 steps it reads 4 forces and ~80 contacts).

Definitions (compression and shortening positive):
  axial strain    eps_a = (H0 - H) / H0;  lateral strain eps_l = (W - W0) / W0
  volumetric (2D) eps_v = eps_a - eps_l
  q = sigma_axial - sigma_lateral;  E = secant of q(eps_a) at 50 % of peak q
  nu = slope of eps_l vs eps_a (least squares) between 10 % and 50 % of peak q
Servo quality is reported as the largest relative confinement error over the
linear range (q <= 50 % of peak) of the wall stress averaged over
SERVO_REPORT_WINDOW records (and, instantaneous, over the whole pre-peak
branch, where crack bursts near the peak jolt the walls).
"""
from __future__ import annotations

import dataclasses

from slipcast.spec import require
from slipcast.tasks import register
from .common import QuasiStaticSpec, peak_info, secant_modulus

#: history.csv's columns
COLUMNS = ["step", "time_s", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_Pa",
           "lateral_stress_Pa", "deviatoric_stress_Pa", "cracks_tensile", "cracks_shear"]


@dataclasses.dataclass(frozen=True)
class BiaxialSpec(QuasiStaticSpec):
    KIND = "biaxial"
    confining_stress_Pa: float = 1e6

    def check(self):
        super().check()
        require(self.confining_stress_Pa > 0, "confining_stress_Pa",
                f"must be > 0 (got {self.confining_stress_Pa})")


def analyse(rows, s0, report_window):
    """E, nu, the peak and the servo's confinement errors from the loading rows (module doc);
    the wall stress averaged over *report_window* rows for the linear-range error."""
    import numpy as np
    info = peak_info(rows, "deviatoric_stress_Pa", "axial_strain")
    E = secant_modulus(rows, "deviatoric_stress_Pa", "axial_strain")
    pre = rows[: info["peak_index"] + 1]
    q = np.array([r["deviatoric_stress_Pa"] for r in pre])
    ea = np.array([r["axial_strain"] for r in pre])
    el = np.array([r["lateral_strain"] for r in pre])
    lin = (q >= 0.1 * info["peak"]) & (q <= 0.5 * info["peak"])
    nu = float(np.polyfit(ea[lin], el[lin], 1)[0]) if lin.sum() >= 3 else float("nan")
    sl_pre = np.array([r["lateral_stress_Pa"] for r in pre])
    err_pre = np.abs(sl_pre - s0) / s0
    w = min(report_window, len(sl_pre))
    sl_avg = np.array([sl_pre[max(0, k - w // 2): k + w // 2 + 1].mean() for k in range(len(sl_pre))])
    err_avg = np.abs(sl_avg - s0) / s0
    linear_range = q <= 0.5 * info["peak"]
    return {"E_GPa": E / 1e9, "nu": nu, "peak_deviatoric_MPa": info["peak"] / 1e6,
            "confining_stress_MPa": s0 / 1e6,
            "confinement_max_rel_error_pre_peak": float(err_pre.max()),
            "confinement_mean_rel_error_pre_peak": float(err_pre.mean()),
            "confinement_max_rel_error_linear_range": float(err_avg[linear_range].max()),
            "confinement_max_rel_error_linear_range_instantaneous": float(err_pre[linear_range].max()),
            "initial_slope_Pa": float(np.polyfit(ea[:5], q[:5], 1)[0]) if len(q) >= 5 else float("nan"),
            "strain_at_peak": info["strain_at_peak"], "post_peak_min_fraction": info["post_peak_min_fraction"]}


register(BiaxialSpec, "slipcast.yade.lab.biaxial:task")
