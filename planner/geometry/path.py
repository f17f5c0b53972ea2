"""The CoM path: a G1 chain of cubic Hermite pieces that is a function of x.

The dynamics (docs/math.md section 3) need the path as ``z = g(x)`` with ``g'`` and ``g''``; the
pieces are parametric, so :meth:`ComPath.locate` inverts ``X(s) = x`` on the right piece.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arrays import some
from . import cubic, graph
from .hermite import HermiteSegment, evaluate_power
from .polynomial import real_roots

_JOINT_TOL = 1e-9  # [m] two consecutive pieces must share their joint point to this tolerance
#: Newton steps :meth:`ComPath.locate` takes on the whole batch before it solves the rows not
#: yet converged again, bracketed.
LOCATE_STEPS = 8


@dataclass(frozen=True, eq=False)
class ComPath:
    """A CoM path made of Hermite pieces, consecutive pieces sharing their joint point.

    Parameters
    ----------
    segments
        The pieces in order of increasing x (COH pieces listed individually).
    """

    segments: tuple[HermiteSegment, ...]
    coeffs: np.ndarray = field(init=False, repr=False)      # (n, 4, 2) power basis
    x_breaks: np.ndarray = field(init=False, repr=False)    # (n + 1,) joint x [m]
    #: (2, 4, n): coefficient c_k of X (``[0, k]``) and of Z (``[1, k]``) of every piece
    planes: np.ndarray = field(init=False, repr=False)
    #: (n,) the lowest Z of every piece [m] (a bound the phase curves' grading uses)
    lowest: np.ndarray = field(init=False, repr=False)
    #: (n, 6, 4): the rows taking the powers (1, s, s^2, s^3) to X, X', X'', Z, Z', Z'' of
    #: every piece (:func:`planner.geometry.cubic.derivative_rows`)
    derivative_rows: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        segs = tuple(HermiteSegment.make(*seg) for seg in self.segments)
        if not segs:
            raise ValueError("a CoM path needs at least one segment")
        for i in range(len(segs) - 1):
            gap = float(np.linalg.norm(segs[i].p1 - segs[i + 1].p0))
            if gap > _JOINT_TOL:
                raise ValueError(f"segments {i} and {i + 1} do not share their joint (gap {gap:.3g} m)")
        coeffs = np.stack([seg.coefficients() for seg in segs])
        breaks = np.array([segs[0].p0[0]] + [seg.p1[0] for seg in segs])
        planes = np.ascontiguousarray(coeffs.transpose(2, 1, 0))
        lowest = np.array([lowest_value(*planes[1, :, k]) for k in range(len(segs))])
        rows = np.array([cubic.derivative_rows(*planes[0, :, k]) + cubic.derivative_rows(
            *planes[1, :, k]) for k in range(len(segs))], dtype=float)
        for arr in (coeffs, breaks, planes, lowest, rows):
            arr.flags.writeable = False
        object.__setattr__(self, "segments", segs)
        object.__setattr__(self, "coeffs", coeffs)
        object.__setattr__(self, "x_breaks", breaks)
        object.__setattr__(self, "planes", planes)
        object.__setattr__(self, "lowest", lowest)
        object.__setattr__(self, "derivative_rows", rows)

    # -- geometry ------------------------------------------------------------------------
    @property
    def n_segments(self) -> int:
        return len(self.segments)

    @property
    def x_range(self) -> tuple[float, float]:
        return float(self.x_breaks[0]), float(self.x_breaks[-1])

    @property
    def length(self) -> float:
        """Total arc length [m]."""
        return float(sum(seg.arc_length() for seg in self.segments))

    def point(self, index, s, derivative: int = 0) -> np.ndarray:
        """Point (or s-derivative) of piece ``index`` at parameter ``s``, shape (..., 2)."""
        index = np.asarray(index, dtype=int)
        return evaluate_power(self.coeffs[index], s, derivative)

    def sample(self, per_segment: int = 50) -> np.ndarray:
        """Points along the whole path, ``per_segment`` per piece plus the end, shape (m, 2)."""
        s = np.linspace(0.0, 1.0, per_segment, endpoint=False)
        pts = [evaluate_power(c, s) for c in self.coeffs]
        pts.append(self.segments[-1].p1[None, :])
        return np.concatenate(pts)

    def min_dx_ds(self, per_segment: int = 200) -> float:
        """Smallest X'(s) over dense samples: positive iff the path is x-monotone there."""
        s = np.linspace(0.0, 1.0, per_segment + 1)
        return float(min(evaluate_power(c, s, 1)[:, 0].min() for c in self.coeffs))

    def is_x_monotone(self, per_segment: int = 200) -> bool:
        return self.min_dx_ds(per_segment) > 0.0

    # -- the path as a function of x -----------------------------------------------------
    def locate(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Piece index and parameter s with X(s) = x, vectorised over ``x`` [m].

        Requires an x-monotone path; x is clipped to the path's x-range. Newton from the chord
        guess on the whole batch (X' > 0 converges in 2-4 steps); a row it leaves unconverged
        is solved again with its steps kept inside a bracket (:meth:`_locate_bracketed`).
        """
        breaks, n = self.x_breaks, self.n_segments
        # (np.clip as minimum(maximum()): the same numbers, at less cost on small arrays)
        x = np.minimum(np.maximum(np.asarray(x, dtype=float), breaks[0]), breaks[-1])
        idx = np.minimum(np.maximum(np.searchsorted(breaks, x, side="right") - 1, 0), n - 1)
        cx = self.planes[0][:, idx]                         # X coefficients c0..c3, each (...)
        x0, x1 = breaks[idx], breaks[idx + 1]
        width = np.where(x1 > x0, x1 - x0, 1.0)
        s = start = np.minimum(np.maximum((x - x0) / width, 0.0), 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):   # (such rows are solved again)
            for _ in range(LOCATE_STEPS):
                dfx = cubic.first(*cx, s)
                # a rounding-level root beyond the piece's end stays on it
                s_new = np.minimum(np.maximum(s - (cubic.value(*cx, s) - x) / dfx, 0.0), 1.0)
                move, s = np.abs(s_new - s), s_new
                if not some(move >= 1e-13):                 # (NaN does not hold the batch)
                    break
        # A Newton step below 1e-13 leaves an error of order (X''/X') 1e-26: converged.
        again = ~((move < 1e-13) & (dfx > 0))
        if some(again):
            s = np.array(s)                                  # (a copy, 0-d or not)
            s[again] = self._locate_bracketed(tuple(c[again] for c in cx), x[again],
                                              start[again])
        return idx, s

    @staticmethod
    def _locate_bracketed(cx, x, s) -> np.ndarray:
        """:meth:`locate`'s parameters of the points ``x`` on the pieces of X coefficients
        ``cx``, from the chord guesses ``s``, by Newton kept inside the bracket [lo, hi]
        (bisecting when a step leaves it). A closed bracket accepts the root itself."""
        lo, hi = np.zeros_like(s), np.ones_like(s)
        for _ in range(60):
            fx = cubic.value(*cx, s) - x
            lo = np.where(fx < 0, s, lo)
            hi = np.where(fx > 0, s, hi)
            dfx = cubic.first(*cx, s)
            moved = fx != 0
            rising = dfx > 0
            step = np.divide(fx, dfx, out=np.zeros_like(s), where=rising & moved)
            s_new = np.minimum(np.maximum(s - step, 0.0), 1.0)
            bad = (s_new < lo) | (s_new > hi) | ((dfx <= 0) & moved)
            s_new = np.where(bad, 0.5 * (lo + hi), s_new)
            # a bracket narrower than 1e-15 pins the root
            converged = (~bad & (np.abs(s_new - s) < 1e-13)) | (hi - lo < 1e-15)
            s = s_new
            if converged.all():
                break
        return s

    def height(self, x) -> np.ndarray:
        """g(x): CoM height [m] at horizontal position x."""
        idx, s = self.locate(x)
        return self.point(idx, s)[..., 1]

    def derivatives(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(g, g', g'') at x: height [m], slope [-], and d2z/dx2 [1/m]."""
        idx, s = self.locate(x)
        return graph_derivatives(self.coeffs[idx], s)


def lowest_value(c0: float, c1: float, c2: float, c3: float) -> float:
    """The smallest value of the cubic ``c0 + c1 s + c2 s^2 + c3 s^3`` on [0, 1]: at an end or
    where its derivative changes sign."""
    c0, c1, c2, c3 = (float(c) for c in (c0, c1, c2, c3))
    s = [0.0, 1.0] + real_roots([3 * c3, 2 * c2, c1], 0.0, 1.0)
    return min(cubic.value(c0, c1, c2, c3, u) for u in s)


def graph_derivatives(coeffs: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(g, g', g'') of the graph z = g(x) of pieces ``coeffs`` (..., 4, 2) at parameters ``s``.

    .. math:: g' = Z'/X', \\qquad g'' = (Z''X' - Z'X'')/X'^3

    (:mod:`planner.geometry.graph`).
    """
    p = evaluate_power(coeffs, s)
    d1 = evaluate_power(coeffs, s, 1)
    d2 = evaluate_power(coeffs, s, 2)
    dz, d2z = graph.derivatives(d1[..., 0], d1[..., 1], d2[..., 0], d2[..., 1])
    return p[..., 1], dz, d2z
