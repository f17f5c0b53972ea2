"""How close a chosen step comes to its contact limits, whether or not they are enforced:
the largest friction ratio, the smallest normal force and the smallest leg clearance over
both stances (docs/math.md section 6).

Measured at the nodes of the step's phase curves (the exact record of the step), with the
contact force of :func:`planner.model.limits.contact_force_components`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.dynamics import G
from ..model.limits import contact_force_components
from .landscape import Landscape


@dataclass(frozen=True)
class ContactMeasures:
    """A step's (or a plan's) margins to its contact limits.

    ``max_friction_ratio`` [-]: largest |tangential| / normal contact force (infinite where
    the foot would pull); ``min_normal_force`` [G]: smallest normal contact force, in units of
    the body weight; ``min_leg_clearance`` [m]: smallest height of the leg (the foot-to-CoM
    segment) above the terrain, at the terrain vertices under it and at the CoM (negative
    where the leg would pass through the ground).
    """

    max_friction_ratio: float
    min_normal_force: float
    min_leg_clearance: float

    @staticmethod
    def worst(measures) -> "ContactMeasures | None":
        """The worst of several (a plan's over its steps), or None when there are none."""
        measures = [m for m in measures if m is not None]
        if not measures:
            return None
        return ContactMeasures(max(m.max_friction_ratio for m in measures),
                               min(m.min_normal_force for m in measures),
                               min(m.min_leg_clearance for m in measures))


#: A terrain vertex closer than this to the foot or the CoM [m] is not "under the leg" (a foot
#: placed on a vertex, rounded by an ulp, would otherwise divide rounding by rounding).
VERTEX_TOL = 1e-9


def leg_clearance(x, z, px: float, pz: float, terrain) -> float:
    """Smallest height [m] of the segments foot ``(px, pz)`` -> CoM ``(x, z)`` above the
    terrain. Leg and terrain are linear between the terrain's vertices, so the smallest gap of
    each leg is at a vertex strictly between foot and CoM (by more than :data:`VERTEX_TOL`),
    or at the CoM."""
    x, z = np.asarray(x, float).ravel(), np.asarray(z, float).ravel()
    gap = float(np.min(z - np.asarray(terrain.height(x), float)))
    vx = np.asarray(terrain.vertices_x, float)
    lo, hi = min(px, float(x.min())), max(px, float(x.max()))
    vx = vx[(vx > lo) & (vx < hi)]
    if vx.size:
        dx = x[:, None] - px
        frac = np.divide(vx[None, :] - px, dx, out=np.full((x.size, vx.size), np.nan),
                         where=dx != 0)
        between = ((frac > 0) & (frac < 1) & (np.abs(vx[None, :] - px) > VERTEX_TOL)
                   & (np.abs(x[:, None] - vx[None, :]) > VERTEX_TOL))
        leg_z = pz + frac * (z[:, None] - pz)
        ground = np.asarray(terrain.height(vx), float)[None, :]
        gaps = np.where(between, leg_z - ground, np.inf)
        gap = min(gap, float(gaps.min()))
    return gap


def step_contact(land: Landscape, terrain) -> ContactMeasures:
    """The contact measures of the single step of ``land`` (one candidate) over ``terrain``."""
    ratio, normal_min, clearance = 0.0, math.inf, math.inf
    for curves in (land.back_stance, land.front_stance):
        keep = curves.valid[0]
        x, z, zdd = curves.x[0][keep], curves.z[0][keep], curves.zdd[0][keep]
        px, pz = (float(v) for v in curves.foot[0])
        if not x.size:
            continue
        normal, tangential = contact_force_components(x, z, px, pz, zdd,
                                                      float(terrain.slope(px)))
        normal_min = min(normal_min, float(normal.min()) / G)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(normal > 0, np.abs(tangential) / normal, np.inf)
        ratio = max(ratio, float(r.max()))
        clearance = min(clearance, leg_clearance(x, z, px, pz, terrain))
    return ContactMeasures(ratio, normal_min, clearance)
