"""The chain of CoM path points: the start and the waypoints, their headings and the corridor
interval of every free height (docs/math.md section 2).

Point 0 is ``com_path.start``, point ``k`` the waypoint ``k - 1``; segment ``i`` joins points
``i`` and ``i + 1`` with the OGH/COH curve :func:`~planner.geometry.ogh.hermite_curve`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InfeasibleError
from ..geometry.ogh import Curve, hermite_curve
from .corridor import CORRIDOR_TOL


@dataclass(frozen=True)
class Chain:
    """The points of the path: x [m], heading [rad], the fixed height [m] (None when free) and
    the corridor interval ``[lo, hi]`` [m] of every point. Hashable: it keys the NLP cache."""

    x: tuple[float, ...]
    heading: tuple[float, ...]
    z_fixed: tuple[float | None, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]

    @property
    def free(self) -> tuple[int, ...]:
        """Indices of the points whose height is free."""
        return tuple(i for i, z in enumerate(self.z_fixed) if z is None)

    def name(self, i: int) -> str:
        """The spec field of point ``i``, for messages."""
        return "com_path.start" if i == 0 else f"com_path.waypoints[{i - 1}]"


def build_chain(terrain, robot, spec) -> Chain:
    """The chain of ``spec`` (``com_path``) over ``terrain`` for ``robot.com_offset``.

    Raises
    ------
    InfeasibleError
        The start has no height, or a fixed height lies outside its corridor interval.
    """
    c_min, c_max = (float(v) for v in robot.com_offset)
    points = (spec.start, *spec.waypoints)
    xs = tuple(float(p.x) for p in points)
    ground = [float(terrain.height(x)) for x in xs]
    chain = Chain(xs, tuple(float(p.heading) for p in points),
                  tuple(None if p.z is None else float(p.z) for p in points),
                  tuple(g + c_min for g in ground), tuple(g + c_max for g in ground))
    if points[0].z is None:
        raise InfeasibleError("com_path.start needs a height z")
    for i, z in enumerate(chain.z_fixed):
        if z is not None and not chain.lo[i] - CORRIDOR_TOL <= z <= chain.hi[i] + CORRIDOR_TOL:
            miss = chain.lo[i] - z if z < chain.lo[i] else z - chain.hi[i]
            raise InfeasibleError(
                f"{chain.name(i)} (x={xs[i]:g} m): z={z:g} m is outside the CoM corridor "
                f"[{chain.lo[i]:g}, {chain.hi[i]:g}] m by {miss:.3g} m", reasons={"miss": miss})
    return chain


def curves_at(chain: Chain, z) -> list[Curve]:
    """The OGH/COH curve of every segment with the points at heights ``z`` [m]."""
    return [hermite_curve((chain.x[i], z[i]), (chain.x[i + 1], z[i + 1]),
                          chain.heading[i], chain.heading[i + 1]) for i in range(len(chain.x) - 1)]


def heights(chain: Chain, free_z) -> list[float]:
    """All point heights [m]: the fixed ones and ``free_z`` in the order of :attr:`Chain.free`."""
    z = list(chain.z_fixed)
    for k, i in enumerate(chain.free):
        z[i] = float(free_z[k])
    return z


def straight_heights(chain: Chain, tol: float = 1e-12) -> list[tuple[float, ...]]:
    """Per point, the free heights [m] that make a segment next to it a straight line.

    A segment is straight when both its end headings equal the chord's direction; so where
    two consecutive points share a heading, the height continuing the line from the one
    before (or from the one after) is the only one that can make that segment a line.
    Propagated from the fixed heights forwards and backwards along the chain and kept inside
    each corridor interval. The path family samples these besides its uniform grid, so that a
    straight path is found exactly (not within a sampling step) whenever it fits.
    """
    n = len(chain.x)
    extra: list[set[float]] = [set() for _ in range(n)]

    def reach(i: int, j: int) -> None:      # from point i's heights to neighbour j's
        if abs(chain.heading[i] - chain.heading[j]) > tol or chain.z_fixed[j] is not None:
            return
        sources = {chain.z_fixed[i]} if chain.z_fixed[i] is not None else extra[i]
        slope = math.tan(chain.heading[i])
        for z in sources:
            zj = z + slope * (chain.x[j] - chain.x[i])
            if chain.lo[j] <= zj <= chain.hi[j]:
                extra[j].add(zj)

    for i in range(n - 1):
        reach(i, i + 1)
    for i in range(n - 1, 0, -1):
        reach(i, i - 1)
    return [tuple(sorted(e)) for e in extra]
