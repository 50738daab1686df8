"""Quasi-static check: halve the loading velocity, compare each test's peak strength."""
from .suite import suite_specs
from slipcast import launcher
import json

PEAK_KEY = {"biaxial": "peak_deviatoric_MPa", "ucs": "UCS_MPa", "tension": "T_MPa", "bending": "MOR_MPa"}


def rate_check(preset, bond, seed=1, loading=None):
    a = suite_specs(preset, bond, seed, loading)
    out = {}
    for name in a:
        b = a[name].replace(velocity_m_s=a[name].velocity_m_s / 2)
        pa = json.loads((launcher.run(a[name], quiet=True) / "summary.json").read_text())[PEAK_KEY[name]]
        pb = json.loads((launcher.run(b, quiet=True) / "summary.json").read_text())[PEAK_KEY[name]]
        out[name] = {"peak_v": pa, "peak_half_v": pb, "relative_change": (pb - pa) / pa,
                     "velocity_m_s": a[name].velocity_m_s, "density_scaling": a[name].density_scaling}
    return out
