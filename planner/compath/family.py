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
import operator
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import InfeasibleError
from ..geometry.ogh import Curve, CurveBatch, hermite_curves
from .chain import Chain, curves_at, straight_heights
from .corridor import CORRIDOR_TOL, SegmentCheck, batch_check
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


@dataclass(frozen=True, eq=False)
class SegmentFamily:
    """The sampled candidates of one segment, as arrays (one entry per candidate, in the order
    of the members): heights ``z0``, ``z1`` [m], the curves, their checks and lengths [m]."""

    segment: int
    z0: np.ndarray
    z1: np.ndarray
    curves: CurveBatch
    check: SegmentCheck
    length: np.ndarray

    def __len__(self) -> int:
        return len(self.z0)

    def member(self, k: int) -> FamilyMember:
        check = self.check.at(k)
        return FamilyMember(self.segment, float(self.z0[k]), float(self.z1[k]),
                            self.curves.curve(k), float(self.length[k]), bool(check.ok),
                            check.reason)


class Family(Sequence):
    """Every sampled segment candidate of the family, segment by segment: a sequence of
    :class:`FamilyMember` kept as arrays (:class:`SegmentFamily`), each member made when read."""

    def __init__(self, segments=()):
        self.segments: tuple[SegmentFamily, ...] = tuple(segments)
        self._ends = np.cumsum([len(s) for s in self.segments], dtype=int)

    def __len__(self) -> int:
        return int(self._ends[-1]) if len(self._ends) else 0

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[k] for k in range(*index.indices(len(self)))]
        k = operator.index(index)
        k = k + len(self) if k < 0 else k
        if not 0 <= k < len(self):
            raise IndexError("family member index out of range")
        i = int(np.searchsorted(self._ends, k, side="right"))
        return self.segments[i].member(k - (int(self._ends[i - 1]) if i else 0))

    def __iter__(self):
        for seg in self.segments:
            for k in range(len(seg)):
                yield seg.member(k)


def family_optimum(chain: Chain, terrain, c_min, c_max, z_samples: int,
            max_d2z: float | None = None):
    """Exact DP over the sampled heights; returns (z, length, members).

    Every segment's candidates are built, checked and measured at once, as arrays
    (:func:`~planner.geometry.ogh.hermite_curves`, :func:`segment_family`); ``members`` is the
    :class:`Family` of all of them.
    """
    cands = [np.array([z]) if z is not None else np.union1d(np.linspace(lo, hi, z_samples), line)
             for z, lo, hi, line in zip(chain.z_fixed, chain.lo, chain.hi,
                                        straight_heights(chain))]
    segments: list[SegmentFamily] = []
    best = np.zeros(1)                       # the start height is fixed
    back = []
    for i in range(len(chain.x) - 1):
        n_b = len(cands[i + 1])
        reach = np.flatnonzero(np.isfinite(best))
        a, b = np.repeat(reach, n_b), np.tile(np.arange(n_b), len(reach))
        log.log(logging.INFO if len(a) >= LOG_CURVES else logging.DEBUG,
                "path family: segment %d of %d, %d curves", i + 1, len(chain.x) - 1, len(a))
        seg = segment_family(chain, i, cands[i][a], cands[i + 1][b], terrain, c_min, c_max,
                             max_d2z)
        segments.append(seg)
        cost = np.full((len(cands[i]), n_b), math.inf)
        cost[a, b] = np.where(seg.check.ok, seg.length, math.inf)
        total = best[:, None] + cost
        back.append(np.argmin(total, axis=0))
        best = total.min(axis=0)
        if not np.isfinite(best).any():
            raise _family_failure(chain, i, seg.check, max_d2z)
    j = int(np.argmin(best))
    idx = [j]
    for arg in reversed(back):
        idx.append(int(arg[idx[-1]]))
    idx.reverse()
    z = [float(c[k]) for c, k in zip(cands, idx)]
    return z, float(sum(c.arc_length() for c in curves_at(chain, z))), Family(segments)


def segment_family(chain: Chain, i: int, z0, z1, terrain, c_min, c_max,
                   max_d2z: float | None = None) -> SegmentFamily:
    """The candidates of segment ``i`` from heights ``z0[k]`` to ``z1[k]`` [m]: their curves,
    :func:`~planner.compath.corridor.batch_check` and arc lengths, each piece count at once."""
    z0, z1 = np.asarray(z0, dtype=float), np.asarray(z1, dtype=float)
    n = len(z0)
    curves = hermite_curves(np.column_stack([np.full(n, chain.x[i]), z0]),
                            np.column_stack([np.full(n, chain.x[i + 1]), z1]),
                            chain.heading[i], chain.heading[i + 1])
    fields = [np.zeros(n) for _ in SegmentCheck._fields]
    length = np.zeros(n)
    pieces = curves.n_pieces
    for count in np.unique(pieces).tolist():
        ks = np.flatnonzero(pieces == count)
        coeffs = curves.coefficients(ks)
        check = batch_check(coeffs, terrain, c_min, c_max, max_d2z)
        for field, value in zip(fields, check):
            field[ks] = value
        length[ks] = batch_length(coeffs)
    return SegmentFamily(i, z0, z1, curves, SegmentCheck(*fields), length)


def _family_failure(chain: Chain, i: int, checks: SegmentCheck,
                    max_d2z: float | None = None) -> InfeasibleError:
    monotone = checks.min_dx > 0.0
    inside = monotone & (checks.margin >= -CORRIDOR_TOL)
    count = len(checks.min_dx)
    name = chain.name(i + 1)
    head = (f"{name} (x={chain.x[i + 1]:g} m): no sampled CoM height reaches it from "
            f"{chain.name(i)} (x={chain.x[i]:g} m) inside the corridor")
    if max_d2z is not None and inside.any():
        flattest = float(checks.d2z[inside].min())
        message = (f"{head} with |d2z/dx2| <= com_path.max_d2z = {max_d2z:g} 1/m; the flattest "
                   f"candidate inside the corridor reaches {flattest:.3g} 1/m; raise "
                   f"com_path.max_d2z or change the headings or waypoints")
        return InfeasibleError(message, reasons={"waypoint": i, "x": chain.x[i + 1], "miss": 0.0,
                                                 "candidates": count, "d2z": flattest,
                                                 "max_d2z": max_d2z})
    if monotone.any():
        k = np.flatnonzero(monotone)[int(np.argmax(checks.margin[monotone]))]
        miss = -float(checks.margin[k])
        message = (f"{head}; the best candidate leaves the corridor by {miss:.3g} m at "
                   f"x={float(checks.where[k]):.4f} m; widen com_offset or change the headings "
                   f"or waypoints")
    else:
        miss = math.inf
        message = (f"{head}; every candidate folds back in x; make the headings point forward "
                   f"or move the waypoints apart")
    return InfeasibleError(message, reasons={"waypoint": i, "x": chain.x[i + 1], "miss": miss,
                                             "candidates": count})
