"""The family: every free waypoint height sampled across its corridor interval (plus the
heights that continue a straight line, :func:`~planner.compath.chain.straight_heights`), and
the shortest feasible combination by dynamic programming (docs/math.md section 2).

A segment candidate is rejected if it folds back in x, leaves the corridor or, when
``com_path.max_d2z`` is set, bends more than it (``|d2z/dx2|`` at its pieces' ends, exact for
quadratic pieces). Segment ``i`` depends on ``z_i`` and ``z_{i+1}`` only, so the minimum total
length over the sampled grid is found exactly along the chain.
"""

from __future__ import annotations

import logging
import math
from typing import NamedTuple

import numpy as np

from ..errors import InfeasibleError
from ..geometry import cubic
from ..geometry.ogh import Curve, hermite_curve
from .chain import Chain, curves_at, straight_heights
from .corridor import CORRIDOR_TOL, SegmentCheck, batch_margin, end_d2z
from .length import batch_length

log = logging.getLogger(__name__)

#: Segments with at least this many sampled curves report their progress at INFO level.
LOG_CURVES = 10_000


class FamilyMember(NamedTuple):
    """One sampled segment candidate of the family.

    ``segment`` joins point ``segment`` and ``segment + 1`` (point 0 is the start, point ``k``
    the waypoint ``k - 1``), at heights ``z0``, ``z1`` [m]; ``length`` [m] is its arc length.
    """

    segment: int
    z0: float
    z1: float
    curve: Curve
    length: float
    accepted: bool
    reason: str


def family_optimum(chain: Chain, terrain, c_min, c_max, z_samples: int,
            max_d2z: float | None = None):
    """Exact DP over the sampled heights; returns (z, length, members)."""
    cands = [np.array([z]) if z is not None else np.union1d(np.linspace(lo, hi, z_samples), line)
             for z, lo, hi, line in zip(chain.z_fixed, chain.lo, chain.hi,
                                        straight_heights(chain))]
    members: list[FamilyMember] = []
    best = np.zeros(1)                       # the start height is fixed
    back = []
    for i in range(len(chain.x) - 1):
        pairs = [(a, b) for a in range(len(cands[i])) if math.isfinite(best[a])
                 for b in range(len(cands[i + 1]))]
        log.log(logging.INFO if len(pairs) >= LOG_CURVES else logging.DEBUG,
                "path family: segment %d of %d, %d curves", i + 1, len(chain.x) - 1, len(pairs))
        curves = [hermite_curve((chain.x[i], cands[i][a]), (chain.x[i + 1], cands[i + 1][b]),
                                chain.heading[i], chain.heading[i + 1]) for a, b in pairs]
        checks = check_candidates(curves, terrain, c_min, c_max, max_d2z)
        cost = np.full((len(cands[i]), len(cands[i + 1])), math.inf)
        for (a, b), curve, (check, length) in zip(pairs, curves, checks):
            members.append(FamilyMember(i, float(cands[i][a]), float(cands[i + 1][b]), curve,
                                        length, check.ok, check.reason))
            if check.ok:
                cost[a, b] = length
        total = best[:, None] + cost
        back.append(np.argmin(total, axis=0))
        best = total.min(axis=0)
        if not np.isfinite(best).any():
            raise _family_failure(chain, i, [c for c, _ in checks], max_d2z)
    j = int(np.argmin(best))
    idx = [j]
    for arg in reversed(back):
        idx.append(int(arg[idx[-1]]))
    idx.reverse()
    z = [float(c[k]) for c, k in zip(cands, idx)]
    return z, float(sum(c.arc_length() for c in curves_at(chain, z))), members


def check_candidates(curves: list[Curve], terrain, c_min, c_max,
                 max_d2z: float | None = None) -> list[tuple[SegmentCheck, float]]:
    """:func:`segment_check` and arc length of many candidates of one segment, vectorised."""
    out: list = [None] * len(curves)
    groups: dict[int, list[int]] = {}
    for k, curve in enumerate(curves):
        groups.setdefault(curve.n_pieces, []).append(k)
    for ks in groups.values():
        coeffs = np.stack([np.stack([seg.coefficients() for seg in curves[k].segments])
                           for k in ks])
        (dx0, _), (dx1, _) = cubic.end_derivatives(*np.moveaxis(coeffs[..., 0], -1, 0))
        dx = np.minimum(dx0, dx1).min(axis=1)                       # X' at both piece ends
        margin, where = batch_margin(coeffs, terrain, c_min, c_max)
        lengths = batch_length(coeffs)
        bend = None if max_d2z is None else end_d2z(coeffs)
        for j, k in enumerate(ks):
            m = float(margin[j]) if dx[j] > 0 else -math.inf
            check = SegmentCheck(float(dx[j]), m, float(where[j]))
            if bend is not None:
                check = check._replace(d2z=float(bend[j]), max_d2z=float(max_d2z))
            out[k] = (check, float(lengths[j]))
    return out


def _family_failure(chain: Chain, i: int, checks: list[SegmentCheck],
                    max_d2z: float | None = None) -> InfeasibleError:
    monotone = [c for c in checks if c.min_dx > 0.0]
    inside = [c for c in monotone if c.margin >= -CORRIDOR_TOL]
    name = chain.name(i + 1)
    head = (f"{name} (x={chain.x[i + 1]:g} m): no sampled CoM height reaches it from "
            f"{chain.name(i)} (x={chain.x[i]:g} m) inside the corridor")
    if max_d2z is not None and inside:
        flattest = min(c.d2z for c in inside)
        message = (f"{head} with |d2z/dx2| <= com_path.max_d2z = {max_d2z:g} 1/m; the flattest "
                   f"candidate inside the corridor reaches {flattest:.3g} 1/m; raise "
                   f"com_path.max_d2z or change the headings or waypoints")
        return InfeasibleError(message, reasons={"waypoint": i, "x": chain.x[i + 1], "miss": 0.0,
                                                 "candidates": len(checks), "d2z": flattest,
                                                 "max_d2z": max_d2z})
    if monotone:
        worst = max(monotone, key=lambda c: c.margin)
        miss = -worst.margin
        message = (f"{head}; the best candidate leaves the corridor by {miss:.3g} m at "
                   f"x={worst.where:.4f} m; widen com_offset or change the headings or waypoints")
    else:
        miss = math.inf
        message = (f"{head}; every candidate folds back in x; make the headings point forward "
                   f"or move the waypoints apart")
    return InfeasibleError(message, reasons={"waypoint": i, "x": chain.x[i + 1], "miss": miss,
                                             "candidates": len(checks)})
