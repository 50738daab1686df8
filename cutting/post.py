"""Post-processing of a cut (pure numpy/scipy: no YADE needed).

* steady window: the part of the cut after the tool edge has travelled
  ``STEADY_SKIP_FEEDS`` x h or ``STEADY_SKIP_FRACTION`` of its in-material path
  (the larger) past the specimen's entry edge, to the end.  Means and
  standard deviations of Fc, Ft are taken there.
* chips: connected groups of still-bonded particles not connected (through
  intact bonds) to the held boundary particles, with >= ``CHIP_MIN_PARTICLES``.
* subsurface damage depth: deepest broken bond below the nominal machined
  surface (y_top - h) inside the cut region.
* surface profile behind the tool: highest workpiece particle edge per bin of
  width 2 Rmax; Ra = mean |z - mean z|, Rz = max - min of the profile.
"""
from __future__ import annotations

import numpy as np

STEADY_SKIP_FEEDS = 3.0
STEADY_SKIP_FRACTION = 0.25
CHIP_MIN_PARTICLES = 2


def steady_mask(tool_x, x_entry, h):
    tool_x = np.asarray(tool_x)
    travel = x_entry - tool_x            # tool moves in -x
    total = travel.max()
    skip = max(STEADY_SKIP_FEEDS * h, STEADY_SKIP_FRACTION * max(total, 0.0))
    m = travel >= skip
    return m if m.sum() >= 3 else travel >= 0


def force_stats(values, mask):
    v = np.asarray(values)[mask]
    return float(v.mean()), float(v.std())


def components(n, pairs):
    """Labels of connected components of n particles linked by *pairs* (index pairs)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    if len(pairs) == 0:
        return np.arange(n)
    p = np.asarray(pairs)
    g = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1]


def chips(n, pairs, held):
    """(labels, workpiece mask, list of chip sizes) from intact bonds and held particle indices."""
    lab = components(n, pairs)
    wp_labels = set(lab[list(held)])
    work = np.isin(lab, list(wp_labels))
    sizes = np.bincount(lab)
    chip_sizes = sorted((int(sizes[l]) for l in set(lab) - wp_labels if sizes[l] >= CHIP_MIN_PARTICLES),
                        reverse=True)
    return lab, work, chip_sizes


def damage_depth(crack_xy, y_surface, x_lo, x_hi):
    """Deepest broken bond below the nominal machined surface in [x_lo, x_hi] (m, >= 0)."""
    if len(crack_xy) == 0:
        return 0.0
    c = np.asarray(crack_xy)
    sel = (c[:, 0] >= x_lo) & (c[:, 0] <= x_hi)
    if not sel.any():
        return 0.0
    return float(max(0.0, (y_surface - c[sel, 1]).max()))


def surface_profile(pos, work, x_lo, x_hi, bin_w):
    """(bin centres, surface height) of the workpiece between x_lo and x_hi."""
    pos = np.asarray(pos)
    w = pos[work]
    edges = np.arange(x_lo, x_hi + bin_w, bin_w)
    xs, zs = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        s = (w[:, 0] >= a) & (w[:, 0] < b)
        if s.any():
            xs.append(0.5 * (a + b))
            zs.append(float((w[s, 1] + w[s, 2]).max()))
    return np.array(xs), np.array(zs)


def roughness(z):
    z = np.asarray(z)
    if len(z) < 2:
        return 0.0, 0.0
    return float(np.mean(np.abs(z - z.mean()))), float(z.max() - z.min())
