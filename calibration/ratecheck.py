"""Quasi-static check: halve the loading velocity, compare each test's peak strength."""
from .suite import suite_specs
from slipcast import launcher
from slipcast.results import read_summary

PEAK_KEY = {"biaxial": "peak_deviatoric_MPa", "ucs": "UCS_MPa", "tension": "T_MPa", "bending": "MOR_MPa"}


def rate_check(preset, bond, seed=1, loading=None):
    a = suite_specs(preset, bond, seed, loading)
    out = {}
    for name in a:
        b = a[name].replace(velocity_m_s=a[name].velocity_m_s / 2)
        pa = read_summary(launcher.run(a[name], quiet=True))[PEAK_KEY[name]]
        pb = read_summary(launcher.run(b, quiet=True))[PEAK_KEY[name]]
        out[name] = {"peak_v": pa, "peak_half_v": pb, "relative_change": (pb - pa) / pa,
                     "velocity_m_s": a[name].velocity_m_s, "density_scaling": a[name].density_scaling}
    return out
