"""Post-processing of a cut (pure numpy/scipy: no YADE needed).

* steady window: the part of the cut after the tool edge has travelled the
  entry taper (where the uncut chip thickness grows to h) plus
  ``STEADY_SKIP_FEEDS`` x h, or ``STEADY_SKIP_FRACTION`` of its in-material
  path if that is longer -- but never more than ``STEADY_MAX_SKIP_FRACTION``
  of the path, so every cut is averaged over at least the last 40 % of its
  path (a short cut is averaged over a shorter transient-free window rather
  than silently over everything; the skip is reported).
* chips: connected groups of still-bonded particles not connected (through
  intact bonds) to the held boundary particles, with >= ``CHIP_MIN_PARTICLES``.
* subsurface damage depth: deepest broken bond below the nominal machined
  surface (y_top - h) inside the cut region.
* top surface (the reference of h): the mean line of the specimen's top
  profile before the cut (:func:`surface_level`), not its highest particle.
* flank force: the faces behind the edge (wear land, clearance face) summed apart from the
  whole tool, and the share of the steady window in which they touch anything
  (:func:`flank_stats`).
* surface profile behind the tool: highest workpiece particle edge per bin of
  width 2 Rmax; Ra = mean |z - mean z|, Rz = max - min of the profile.
"""
from __future__ import annotations

import numpy as np

#: after the taper, one chip-thickness of travel for the first full-depth chip to form
STEADY_SKIP_FEEDS = 1.0
STEADY_SKIP_FRACTION = 0.25
#: the window keeps at least the last 1 - this of the path (see the module doc)
STEADY_MAX_SKIP_FRACTION = 0.6
CHIP_MIN_PARTICLES = 2


def steady_skip_wanted(total_travel, h, taper_length=0.0):
    """Travel (m) the cut needs before it is steady: the taper plus STEADY_SKIP_FEEDS h,
    or STEADY_SKIP_FRACTION of the path, before the cap of :func:`steady_skip`."""
    return max(taper_length + STEADY_SKIP_FEEDS * h, STEADY_SKIP_FRACTION * max(float(total_travel), 0.0))


def steady_skip(total_travel, h, taper_length=0.0):
    """Travel (m) past the entry edge after which the cut is averaged."""
    return min(steady_skip_wanted(total_travel, h, taper_length),
               STEADY_MAX_SKIP_FRACTION * max(float(total_travel), 0.0))


def flank_stats(fc_flank, ft_flank, mask):
    """The flank's share of the cut (the faces behind the edge: wear land and clearance face)
    over the steady window: its mean Fc and Ft and the fraction of the window's samples in
    which it touches anything at all (a face with no contact carries exactly zero force).  A
    wear land that floats above a surface the fracture left below the cut line bears nothing;
    NaN where the history has no flank force (a cut recorded before it was)."""
    fc, ft = np.asarray(fc_flank, dtype=float)[mask], np.asarray(ft_flank, dtype=float)[mask]
    if not fc.size or not np.isfinite(fc).all() or not np.isfinite(ft).all():
        nan = float("nan")
        return {"Fc_flank_mean_N_per_mm": nan, "Ft_flank_mean_N_per_mm": nan, "flank_contact_fraction": nan}
    return {"Fc_flank_mean_N_per_mm": float(fc.mean()), "Ft_flank_mean_N_per_mm": float(ft.mean()),
            "flank_contact_fraction": float(np.mean(np.hypot(fc, ft) > 0))}


def steady_mask(tool_x, x_entry, h, taper_length=0.0):
    tool_x = np.asarray(tool_x)
    travel = x_entry - tool_x            # tool moves in -x
    return travel >= steady_skip(travel.max(), h, taper_length)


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


def surface_level(pos, bin_w):
    """Mean line of a specimen's top: the mean over bins of width *bin_w* of the highest
    particle edge (the reference of the uncut chip thickness; the highest edge alone sits
    one outlier particle above it on a faced surface)."""
    pos = np.asarray(pos)
    _, zs = surface_profile(pos, np.ones(len(pos), bool), pos[:, 0].min(), pos[:, 0].max(), bin_w)
    return float(zs.mean())


def roughness(z):
    z = np.asarray(z)
    if len(z) < 2:
        return 0.0, 0.0
    return float(np.mean(np.abs(z - z.mean()))), float(z.max() - z.min())
