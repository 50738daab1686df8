"""Figures of a cut: forces and cracks vs time (reference Fig. 14), snapshots (Fig. 13)."""
import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def forces_figure(path, arr, mask):
    from slipcast.io import atomic_save_figure
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    t = arr[:, 0] * 1e3
    ax.plot(t, arr[:, 1], "k-", lw=0.8, label="Fc")
    ax.plot(t, arr[:, 2], "g-", lw=0.8, label="Ft")
    if mask.any():
        ax.axvspan(t[mask].min(), t[mask].max(), color="0.9", zorder=0, label="steady window")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("force per unit width (N/mm)")
    ax2 = ax.twinx()
    ax2.plot(t, arr[:, 3] + arr[:, 4], "r-", lw=0.8, label="micro-cracks")
    ax2.set_ylabel("micro-cracks")
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    atomic_save_figure(fig, path, dpi=110)
    plt.close(fig)


def snapshot_figure(path, pos, cracks, labels, work, tool_pts, t, bounds):
    """*bounds* = (xmin, xmax, ymin, ymax) of the specimen: the view is cropped
    around it (fragments flying far away would otherwise shrink the picture)."""
    from matplotlib.collections import EllipseCollection
    from slipcast.io import atomic_save_figure
    plt = _plt()
    x0, x1, y0, y1 = bounds
    w, hgt = x1 - x0, y1 - y0
    lim = (x0 - 0.1 * w, x1 + 0.25 * w, y0 - 0.05 * hgt, y1 + 0.6 * hgt)
    fig, ax = plt.subplots(figsize=(8, max(3, 8 * (lim[3] - lim[2]) / (lim[1] - lim[0]))))
    cmap = plt.get_cmap("tab20")
    colours = np.array([(0.82, 0.82, 0.82, 1.0) if work[k] else cmap(labels[k] % 20) for k in range(len(pos))])
    d = 2 * pos[:, 2] * 1e3
    ax.add_collection(EllipseCollection(d, d, 0, units="xy", offsets=pos[:, :2] * 1e3,
                                        offset_transform=ax.transData, facecolors=colours,
                                        edgecolors="0.5", linewidths=0.1))
    for kind, c in (("tensile", "red"), ("shear", "blue")):
        pts = [(r[2], r[3]) for r in cracks if r[6] == kind]
        if pts:
            xs, ys = zip(*pts)
            ax.plot(np.array(xs) * 1e3, np.array(ys) * 1e3, ".", color=c, ms=2, label=f"{kind} ({len(pts)})")
    tp = np.array(tool_pts + [tool_pts[0]]) * 1e3
    ax.fill(tp[:, 0], tp[:, 1], color="steelblue", alpha=0.6)
    ax.set_aspect("equal")
    ax.set_xlim(lim[0] * 1e3, lim[1] * 1e3)
    ax.set_ylim(lim[2] * 1e3, lim[3] * 1e3)
    ax.set_title(f"t = {t * 1e3:.3f} ms (grey: workpiece, colours: chips)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if cracks:
        ax.legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    atomic_save_figure(fig, path, dpi=100)
    plt.close(fig)
