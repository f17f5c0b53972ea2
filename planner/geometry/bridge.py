"""The ground the CoM corridor follows (docs/spec.md, "Holes and the corridor").

The corridor's limits ``c_min .. c_max`` are leg-length limits measured from the stance foot,
and no foot ever stands inside a no-step zone: over one, the feet are on its rims. So over a
no-step zone the corridor follows the straight line between the rims' heights, or the real
ground where that is higher (a ridge inside a no-step band), never the floor of a hole:

.. math:: g(x) = \\max(\\mathrm{rim\\ line}(x), \\mathrm{terrain}(x)) \\text{ on a no-step zone,}
   \\quad g(x) = \\mathrm{terrain}(x) \\text{ elsewhere.}

``g >= terrain`` everywhere, so a CoM inside the corridor is at least ``c_min`` above the hole's
floor and walls. Elsewhere ``g`` is the terrain itself, so a terrain without holes keeps its
corridor exactly.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .terrain import Terrain, merge_intervals


def corridor_ground(terrain):
    """The ground :math:`g` of the CoM corridor of ``terrain`` (a :class:`Terrain` with the
    same ``no_step`` zones); ``terrain`` itself when no no-step zone dips below its rim line,
    or when it is another :class:`~planner.geometry.terrain.TerrainModel`."""
    if not isinstance(terrain, Terrain) or not terrain.no_step:
        return terrain
    bridged = _bridged(terrain)
    return terrain if bridged is None else bridged


@lru_cache(maxsize=64)
def _bridged(terrain: Terrain) -> Terrain | None:
    xs = terrain.points[:, 0]
    t_min, t_max = float(xs[0]), float(xs[-1])
    cuts, lines = [xs], []
    for a, b in merge_intervals(terrain.no_step):
        a, b = max(a, t_min), min(b, t_max)
        if not b > a:
            continue
        za, zb = float(terrain.height(a)), float(terrain.height(b))
        slope = (zb - za) / (b - a)
        lines.append((a, b, za, slope))
        # where the rim line crosses a terrain piece inside (a, b): a vertex of g
        inner = xs[(xs > a) & (xs < b)]
        knots = np.concatenate([[a], inner, [b]])
        d = np.asarray(terrain.height(knots), float) - (za + slope * (knots - a))
        k = np.flatnonzero(d[:-1] * d[1:] < 0)
        cross = knots[k] + (knots[k + 1] - knots[k]) * d[k] / (d[k] - d[k + 1])
        cuts += [np.array([a, b]), cross]
    grid = np.unique(np.concatenate(cuts))
    z = np.asarray(terrain.height(grid), float)
    for a, b, za, slope in lines:
        inside = (grid >= a) & (grid <= b)
        z[inside] = np.maximum(z[inside], za + slope * (grid[inside] - a))
    if np.array_equal(z, np.asarray(terrain.height(grid), float)):
        return None                 # (cached by value: the caller's own terrain is returned)
    pts = np.column_stack([grid, z])
    # drop vertices where g runs straight on (the floor's vertices under a rim line)
    keep = np.ones(len(pts), bool)
    s = np.diff(pts[:, 1]) / np.diff(pts[:, 0])
    keep[1:-1] = ~np.isclose(s[1:], s[:-1], rtol=0.0, atol=1e-12)
    return Terrain(pts[keep], terrain.no_step)
