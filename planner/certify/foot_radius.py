"""The certificate's check of ``robot.foot_radius``: no foothold after F0 within the foot's
radius of a terrain vertex where the terrain's direction turns by more than 10 degrees.

The planner keeps such footholds out with extra keep-out bands
(:func:`planner.geometry.terrain.vertex_bands`); this is the certificate's own copy of the
rule, written out here from the spec's vertices on purpose, so that a plan.json whose foothold
was moved into a band fails the check named ``foot_radius`` with the foothold's field.
"""

from __future__ import annotations

import math

import numpy as np

from .checks import Worst, check, rounding

#: The turn [degrees] above which a vertex keeps footholds ``robot.foot_radius`` away.
TURN_DEG = 10.0


def turning_vertices(points, min_turn_deg: float = TURN_DEG) -> list[float]:
    """x [m] of every inner vertex of the polyline ``points`` (N, 2) where the direction of
    the pieces turns by more than ``min_turn_deg``."""
    pts = np.asarray(points, float)
    out = []
    for k in range(1, len(pts) - 1):
        (xa, za), (xb, zb), (xc, zc) = pts[k - 1], pts[k], pts[k + 1]
        left = math.degrees(math.atan2(zb - za, xb - xa))
        right = math.degrees(math.atan2(zc - zb, xc - xb))
        if abs(right - left) > min_turn_deg:
            out.append(float(xb))
    return out


def foot_radius_check(fh: np.ndarray, terrain, robot, steps, scale: float, field_of) -> dict:
    """``foot_radius``: the deepest intrusion [m] of a foothold after F0 into a band
    ``(x_v - r, x_v + r)`` around a turning vertex (``r = robot.foot_radius``); 0 when none
    intrudes; not enforced when the radius is 0 or the terrain is not a polyline of
    vertices. ``field_of(i, steps)`` names foothold ``i``'s field in plan.json."""
    radius = float(getattr(robot, "foot_radius", 0.0) or 0.0)
    points = getattr(terrain, "points", None)
    if radius <= 0.0 or points is None:
        return check(0.0, 0.0, "<=", False, None, radius=radius)
    vertices = turning_vertices(points)
    w = Worst()
    for i in range(1, len(fh)):
        x = float(fh[i, 0])
        for xv in vertices:
            depth = radius - abs(x - xv)
            if depth > 0.0:
                w.see(depth, field_of(i, steps), "spec.robot.foot_radius")
    return w.entry(rounding(1e-12, scale), radius=radius, min_turn_deg=TURN_DEG,
                   vertices=len(vertices))
