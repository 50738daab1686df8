"""Registry of run kinds: spec class and task function, by kind name.

The launcher runs a task in another process, so it is named there; here each
name maps to a module and the function ``task(spec, harness) -> summary``
inside it, imported only when that kind runs.
"""
import importlib

#: kind -> (module, spec class name, task function name)
TASKS = {
    "packing": ("slipcast.packing_task", "PackingSpec", "task"),
    "ucs": ("calibration.ucs", "UCSSpec", "task"),
    "biaxial": ("calibration.biaxial", "BiaxialSpec", "task"),
    "tension": ("calibration.tension", "TensionSpec", "task"),
    "bending": ("calibration.bending", "BendingSpec", "task"),
    "cut": ("cutting.run", "CutSpec", "task"),
    "pair": ("slipcast.pair_task", "PairSpec", "task"),
    "bench": ("slipcast.bench_task", "BenchSpec", "task"),
    "selftest": ("slipcast.selftest_task", "SelfTestSpec", "task"),
    "rest": ("validation.rest_task", "RestSpec", "task"),
}


def resolve(kind):
    if kind not in TASKS:
        raise KeyError(f"unknown run kind '{kind}'")
    mod, spec_name, fn = TASKS[kind]
    m = importlib.import_module(mod)
    return getattr(m, spec_name), getattr(m, fn)
