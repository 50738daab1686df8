import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from slipcast import launcher, packing
from slipcast.results import read_summary
from tests.conftest import REPO

pytestmark = pytest.mark.smoke


def test_tiny_packing_properties(tmp_path):
    out = tmp_path / "p"
    r = subprocess.run([sys.executable, "-m", "slipcast", "pack", "--preset", "tiny", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = read_summary(out).summary
    for k in ("n_particles", "porosity", "width_m", "height_m", "r_min_m", "r_max_m", "mean_coordination"):
        assert k in s
    assert abs(s["porosity"] - 0.13) <= 0.005
    df = pd.read_csv(out / "packing.csv")
    assert list(df.columns) == ["x_m", "y_m", "r_m"] and len(df) == s["n_particles"]
    assert df.r_m.min() >= 5e-6 and df.r_m.max() <= 10e-6
    # particles stay inside the box: walls are as stiff as particles, so the
    # dense state overlaps them by a fraction of a radius at most
    tol = 0.25 * 5e-6
    assert (df.x_m - df.r_m).min() > -tol and (df.x_m + df.r_m).max() < s["width_m"] + tol
    assert (df.y_m - df.r_m).min() > -tol and (df.y_m + df.r_m).max() < s["height_m"] + tol
    # isotropy: coordination > 3 (a connected 2D network) and no hollow half
    assert s["mean_coordination"] > 3.0
    left = (df.x_m < s["width_m"] / 2).mean()
    assert 0.4 < left < 0.6


def test_same_seed_identical_packing_other_seed_differs(smoke_cut):
    """A forced re-run of a cached packing gives the same particles; another seed of the same
    shape (the smoke cuts' packings, seeds 1 and 2) does not."""
    from tests.conftest import smoke_cut_spec
    spec = smoke_cut_spec().packing
    a = pd.read_csv(launcher.run(spec, quiet=True) / packing.PACKING_CSV).to_numpy()
    b = pd.read_csv(launcher.run(spec, quiet=True, force=True) / packing.PACKING_CSV).to_numpy()
    assert np.array_equal(a, b)
    c = pd.read_csv(launcher.run(spec.replace(seed=2), quiet=True) / packing.PACKING_CSV).to_numpy()
    assert a.shape != c.shape or not np.array_equal(a, c)
