"""The packing run: genesis in YADE, stored as packing.csv + packing.json."""
from .packing import PackingSpec, generate, save

__all__ = ["PackingSpec", "task"]


def task(spec: PackingSpec, h):
    res = generate(spec, h.O, report=h.progress)
    save(h.run_dir, res, spec)
    h.meta(seed=spec.seed, particles=res["meta"]["n_particles"], steps=int(h.O.iter))
    return res["meta"]
