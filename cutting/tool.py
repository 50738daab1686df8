"""The rigid tool: rake face, (optional) rounded edge, (optional) flank wear land, clearance face, top.

Geometry in the x-y plane; the tool moves in -x (cutting direction) along the
specimen's top; its cutting edge (the lowest point of the edge) sits at
depth h below the top surface.  Angles follow the usual convention for
orthogonal cutting:

* rake angle alpha: between the rake face and the normal to the cutting
  direction (the y axis); positive alpha leans the rake face back (+x);
* clearance angle gamma: between the clearance face and the cutting
  direction (the x axis), rising behind the edge;
* edge radius r_e: an arc tangent to rake and clearance faces (N facets);
* flank wear land VB: a flat at zero clearance, length VB, behind the edge.

Each face is ONE facet whose cross-section with z = 0 is exactly the face
segment (a triangle with its apex above and its base below the particle
plane, see :func:`face_triangle`; slipcast.yade.cut builds them): coplanar facets sharing an edge would
give a particle two contacts (docs/yade.md).
"""
from __future__ import annotations

import dataclasses
import math

from slipcast.spec import Spec, require

#: facets approximating a rounded edge
EDGE_ARC_SEGMENTS = 8
#: half-height (z) of the facet triangles, in units of the face length
FACET_Z_HALF = 1.0


@dataclasses.dataclass(frozen=True)
class ToolSpec(Spec):
    KIND = "tool"
    rake_deg: float = 5.0
    clearance_deg: float = 7.0
    edge_radius_m: float = 0.0
    wear_land_m: float = 0.0
    #: tool-workpiece friction: the reference study's 0.2 (DEFAULT_FRICTION)
    friction: float = 0.2

    def check(self):
        require(-45.0 < self.rake_deg < 90.0, "rake_deg", f"must be within (-45, 90) (got {self.rake_deg})")
        require(0.0 <= self.clearance_deg < 45.0, "clearance_deg", f"must be within [0, 45) (got {self.clearance_deg})")
        require(self.edge_radius_m >= 0, "edge_radius_m", f"must be >= 0 (got {self.edge_radius_m})")
        require(self.wear_land_m >= 0, "wear_land_m", f"must be >= 0 (got {self.wear_land_m})")
        require(0 <= self.friction <= 2, "friction", f"must be within [0, 2] (got {self.friction})")


#: the tool friction of every cut unless given (campaign rows, the paper cut, and the baseline
#: the friction and wear-land effects are measured from)
DEFAULT_FRICTION = ToolSpec.friction


def profile(tool: ToolSpec, rake_len: float, clearance_len: float):
    """Polyline of the tool's working profile (x, y), the edge's lowest point at (0, 0).

    Order: top of the rake face -> rake face -> edge arc -> wear land ->
    clearance face end.  The top face closes the polygon (last -> first).
    """
    a = math.radians(tool.rake_deg)
    g = math.radians(tool.clearance_deg)
    d_rake = (math.sin(a), math.cos(a))          # up the rake face
    d_clear = (math.cos(g), math.sin(g))         # back along the clearance face
    pts = []
    re = tool.edge_radius_m
    if re > 0:
        # arc tangent to the rake line (normal pointing -x side) and the flank line
        # the flank (wear land if any, else clearance) direction at the edge:
        d_flank = (1.0, 0.0) if tool.wear_land_m > 0 else d_clear
        n_rake = (-d_rake[1], d_rake[0])          # outward normal of the rake face (towards the chip, -x)
        n_flank = (d_flank[1], -d_flank[0])      # outward normal of the flank (downwards)
        # centre at distance re inside both faces; angles of the arc ends
        th0 = math.atan2(n_rake[1], n_rake[0])
        th1 = math.atan2(n_flank[1], n_flank[0])
        if th1 < th0:                              # sweep counter-clockwise, through the bottom
            th1 += 2 * math.pi
        arc = [(re * math.cos(th0 + (th1 - th0) * k / EDGE_ARC_SEGMENTS),
                re * math.sin(th0 + (th1 - th0) * k / EDGE_ARC_SEGMENTS)) for k in range(EDGE_ARC_SEGMENTS + 1)]
        ymin = min(p[1] for p in arc)
        arc = [(x, y - ymin) for x, y in arc]     # lowest point of the edge at y = 0
        start, end = arc[0], arc[-1]
        pts.append((start[0] + rake_len * d_rake[0], start[1] + rake_len * d_rake[1]))
        pts.extend(arc)
        last = end
    else:
        pts.append((rake_len * d_rake[0], rake_len * d_rake[1]))
        pts.append((0.0, 0.0))
        last = (0.0, 0.0)
    if tool.wear_land_m > 0:
        last = (last[0] + tool.wear_land_m, last[1])
        pts.append(last)
    pts.append((last[0] + clearance_len * d_clear[0], last[1] + clearance_len * d_clear[1]))
    return pts


#: the faces behind the cutting edge: what rubs on the machined surface (the flank force)
FLANK_FACES = ("wear_land", "clearance")


def face_names(tool: ToolSpec):
    """The name of each face :func:`profile`'s polygon has, in its order (the last, "top",
    closes it): the rake face, the edge arc's segments, the wear land, the clearance face."""
    return (["rake"] + ["edge"] * (EDGE_ARC_SEGMENTS if tool.edge_radius_m > 0 else 0)
            + (["wear_land"] if tool.wear_land_m > 0 else []) + ["clearance", "top"])


def flank_indices(tool: ToolSpec):
    """The positions, in :func:`face_names`' order, of the faces behind the edge (FLANK_FACES)."""
    return [k for k, n in enumerate(face_names(tool)) if n in FLANK_FACES]


def face_triangle(p1, p2):
    """Triangle (3 vertices, 3D) whose section with z = 0 is exactly p1 -> p2."""
    mx, my = 0.5 * (p1[0] + p2[0]), 0.5 * (p1[1] + p2[1])
    L = math.hypot(p2[0] - p1[0], p2[1] - p1[1])
    z = FACET_Z_HALF * max(L, 1e-12)
    a = (2 * p1[0] - mx, 2 * p1[1] - my, -z)
    b = (2 * p2[0] - mx, 2 * p2[1] - my, -z)
    c = (mx, my, z)
    return a, b, c
