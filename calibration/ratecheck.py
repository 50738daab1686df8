"""Quasi-static check: halve the loading velocity, compare each test's peak strength."""
from .suite import LOADING, suite_specs
from slipcast import launcher
import json

PEAK_KEY = {"biaxial": "peak_deviatoric_MPa", "ucs": "UCS_MPa", "tension": "T_MPa", "bending": "MOR_MPa"}


def rate_check(preset, bond, seed=1, loading=None):
    ld = {**LOADING, **(loading or {})}
    half = {**ld, "velocity_m_s": ld["velocity_m_s"] / 2}
    a, b = suite_specs(preset, bond, seed, ld), suite_specs(preset, bond, seed, half)
    out = {}
    for name in a:
        pa = json.loads((launcher.run(a[name], quiet=True) / "summary.json").read_text())[PEAK_KEY[name]]
        pb = json.loads((launcher.run(b[name], quiet=True) / "summary.json").read_text())[PEAK_KEY[name]]
        out[name] = {"peak_v": pa, "peak_half_v": pb, "relative_change": (pb - pa) / pa,
                     "velocity_m_s": ld["velocity_m_s"], "density_scaling": ld["density_scaling"]}
    return out
