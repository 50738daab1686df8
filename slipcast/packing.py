"""2D-equivalent packings: one layer of spheres in the x-y plane.

Genesis follows PFC's material genesis (Potyondy & Cundall 2004) in spirit:

1. Radii are drawn uniform in [Rmin, Rmax] (seeded) until the disks' total
   area reaches (1 - porosity) * width * height; porosity is thus hit by
   construction to within one particle's area (< 0.5 % even for ``tiny``).
2. Centres are placed at random in the box and the radii shrunk by
   ``GROWTH_START``; the radii are then expanded in ``GROWTH_STAGES`` stages to
   their drawn values inside four fixed frictionless walls (radius expansion:
   the fast genesis in 2D, see docs/yade.md), with heavy numerical
   damping so that the expansion is isotropic and quasi-static.
3. The packing is relaxed (frictionless, damped) until the unbalanced force
   falls below ``RELAX_UNBALANCED``: the locked-in contact forces that remain
   are the ones the porosity forces on the packing; they are reported as the
   mean contact stress Ec * delta / L (the flat-joint contact's elastic law)
   relative to the SCFS tensile-strength scale.  Bonds are later installed
   stress-free on this geometry (see :mod:`slipcast.bond`), which is what
   PFC's "reduction of locked-in forces before bonding" aims at.

The genesis itself runs in YADE (:mod:`slipcast.yade.genesis`); this module is the spec,
the presets, the radii draw and the stored form, all without YADE.

Stored form (pandas-readable): ``packing.csv`` with columns ``x_m, y_m, r_m``
and ``packing.json`` with the spec and measured metadata.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from .spec import Spec, require
from .tasks import register
from .units import MM, UM, out_of_plane_thickness

#: paper-scale specimen shapes (width, height) in m; presets scale both lengths
SHAPES = {
    "compression": (1.0 * MM, 2.0 * MM),   # biaxial / UCS / tension, as in the reference study
    "cutting": (2.0 * MM, 1.0 * MM),       # orthogonal cutting specimen
    "beam": (3.0 * MM, 0.75 * MM),         # four-point bending (height not given: span/height 4)
}
#: length scale of each preset relative to paper; particle radii are never scaled
PRESET_SCALE = {"tiny": 0.2, "tiny_long": 0.2, "quick": 0.5, "paper": 1.0}
#: the preset names, smallest first (every --preset choice)
PRESETS = tuple(PRESET_SCALE)
#: exceptions to the proportional rule: the tiny cutting specimen is 1.5 x taller
#: (0.4 x 0.3 mm) so that a chip of 1-2 particle diameters forms before the
#: block fails globally at its held corner (measured: at 0.4 x 0.2 mm one seed
#: broke at the corner on first contact)
#: tiny_long is tiny but for a cutting specimen twice as long (0.8 x 0.3 mm): a longer path
#: behind the entry fracture, on which a flank wear land comes to bear on the machined surface
#: (measured, docs/loop.md section 2: the land touches in 27-37 % of the steady window against
#: 7-24 % at 0.4 mm, and its detection limit is finite there and infinite at tiny)
PRESET_SIZE_OVERRIDE = {("tiny", "cutting"): (0.4 * MM, 0.3 * MM), ("tiny_long", "cutting"): (0.8 * MM, 0.3 * MM)}


@dataclasses.dataclass(frozen=True)
class PackingSpec(Spec):
    KIND = "packing"
    width_m: float = 1.0 * MM
    height_m: float = 2.0 * MM
    r_min_m: float = 5.0 * UM
    r_max_m: float = 10.0 * UM
    porosity: float = 0.13
    seed: int = 1
    density_kg_m3: float = 2200.0

    def check(self):
        require(self.width_m > 0, "width_m", f"must be > 0 (got {self.width_m})")
        require(self.height_m > 0, "height_m", f"must be > 0 (got {self.height_m})")
        require(self.r_min_m > 0, "r_min_m", f"must be > 0 (got {self.r_min_m})")
        require(self.r_max_m >= self.r_min_m, "r_max_m",
                f"must be >= r_min_m (got {self.r_max_m} < {self.r_min_m})")
        require(0.08 <= self.porosity <= 0.5, "porosity",
                f"must be within [0.08, 0.5] (got {self.porosity})")
        require(self.density_kg_m3 > 0, "density_kg_m3", "must be > 0")
        require(self.seed >= 0, "seed", "must be >= 0")
        require(min(self.width_m, self.height_m) >= 6 * self.r_max_m, "width_m",
                "and height_m must be at least 6 r_max_m")
        require(self.expected_count() <= 200000, "width_m",
                f"gives {self.expected_count()} particles (> 200000)")

    @property
    def thickness_m(self) -> float:
        return out_of_plane_thickness(self.r_min_m, self.r_max_m)

    def expected_count(self) -> int:
        mean_r2 = (self.r_min_m ** 2 + self.r_min_m * self.r_max_m + self.r_max_m ** 2) / 3.0
        return int(round((1 - self.porosity) * self.width_m * self.height_m / (math.pi * mean_r2)))


def preset(name: str, shape: str = "compression", seed: int = 1) -> PackingSpec:
    from .errors import SpecError
    if name not in PRESET_SCALE:
        raise SpecError(f"unknown preset '{name}' (choose from {', '.join(PRESET_SCALE)})")
    if shape not in SHAPES:
        raise SpecError(f"unknown specimen shape '{shape}' (choose from {', '.join(SHAPES)})")
    width, height = SHAPES[shape]
    s = PRESET_SCALE[name]
    width, height = PRESET_SIZE_OVERRIDE.get((name, shape), (width * s, height * s))
    return PackingSpec(width_m=width, height_m=height, seed=seed)


def draw_radii(spec: PackingSpec):
    """Radii uniform in [Rmin, Rmax] until the solid area reaches the target."""
    import numpy as np
    rng = np.random.default_rng(spec.seed)
    target = (1 - spec.porosity) * spec.width_m * spec.height_m
    radii, area = [], 0.0
    while area < target:
        r = rng.uniform(spec.r_min_m, spec.r_max_m)
        if area + math.pi * r * r > target and (target - area) < 0.5 * math.pi * r * r:
            break  # stop at the count closest to the target
        radii.append(r)
        area += math.pi * r * r
    radii = np.array(radii)
    x = rng.uniform(radii, spec.width_m - radii)
    y = rng.uniform(radii, spec.height_m - radii)
    return x, y, radii


# --------------------------------------------------------------------------- storage
PACKING_CSV = "packing.csv"
PACKING_JSON = "packing.json"


def save(run_dir, result: dict, spec: PackingSpec):
    from .io import atomic_write_csv, atomic_write_json
    run_dir = Path(run_dir)
    atomic_write_csv(run_dir / PACKING_CSV, ["x_m", "y_m", "r_m"],
                     zip(map(float, result["x_m"]), map(float, result["y_m"]), map(float, result["r_m"])))
    atomic_write_json(run_dir / PACKING_JSON, {"spec": spec.to_dict(), "hash": spec.hash, **result["meta"]})


@dataclasses.dataclass
class Packing:
    """A packing loaded from disk (pure numpy; no YADE needed)."""
    spec: PackingSpec
    x: "object"
    y: "object"
    r: "object"
    meta: dict

    @property
    def n(self):
        return len(self.r)


def load(run_dir) -> Packing:
    import json
    import pandas as pd
    run_dir = Path(run_dir)
    meta = json.loads((run_dir / PACKING_JSON).read_text())
    df = pd.read_csv(run_dir / PACKING_CSV)
    spec = PackingSpec.from_dict(meta["spec"], source=str(run_dir / PACKING_JSON))
    return Packing(spec, df["x_m"].to_numpy(), df["y_m"].to_numpy(), df["r_m"].to_numpy(), meta)


register(PackingSpec, "slipcast.yade.genesis:task")
