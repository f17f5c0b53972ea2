"""The paper's perturbation method, eqs. (7)-(9), vectorised over the candidates and the steps
(docs/math.md section 3; :func:`planner.phase.curves.phase_curve` dispatches here).

Explicit Euler on ``w = xd^2`` over ``N`` uniform steps in x from each foot,

.. math:: w_{k+1} = w_k + 2 \\ddot x(x_k, w_k) \\, \\Delta x, \\qquad
          \\ddot x = \\frac{x - p_x}{D} (g'' w + G),

is, since eq. (6) is linear in ``w``, the linear recurrence ``w_{k+1} = m_k w_k + c_k`` with
``m_k = 1 + 2 \\Delta x q_k g''_k``, ``c_k = 2 \\Delta x G q_k`` and ``q_k = (x_k - p_x) / D_k``.
Its solution is, with the products ``P_k = m_0 \\cdots m_{k-1}``,

.. math:: w_k = P_k \\Big(w_0 + \\sum_{j<k} \\frac{c_j}{P_{j+1}}\\Big),

two cumulative operations over the (candidates, nodes) array instead of ``N`` steps of a Python
loop over the batch, as the exact method takes its integrals. Its rounding differs from the
loop's by a few ulps per step (tests/phase/test_perturbation.py checks it against the loop to
1e-12 of each curve's ``w`` scale). A row where the products vanish or overflow before the
curve turns invalid (``m_k <= 0``: a step longer than the curve's own scale) is stepped by the
loop, :func:`euler_loop`.

Pure maths: the path's geometry at the nodes and the recurrence; the curves' validity and the
:class:`~planner.phase.curves.PhaseCurves` they make are :mod:`planner.phase.curves`'s.
"""

from __future__ import annotations

import weakref

import numpy as np

from ..arrays import every
from ..geometry import cubic, graph
from ..geometry.path import ComPath
from ..model.dynamics import G, contact_lever, sagittal_acceleration_w
from .panels import piece_geometry

__all__ = ["EulerNodes", "InverseTable", "euler_loop", "euler_nodes", "euler_w", "euler_times",
           "inverse_table", "locate"]


class EulerNodes:
    """The nodes of a batch of perturbation curves (B feet, ``steps + 1`` nodes each, outward
    from the foot): ``x``, ``z``, ``dz`` (g'), ``d2z`` (g''), ``xs`` (X'(σ)), ``lever`` (D),
    ``sigma`` and the step ``dx`` (B,) [m, signed], each (B, steps + 1) but ``dx``."""

    __slots__ = ("x", "z", "dz", "d2z", "xs", "lever", "sigma", "dx")

    def __init__(self, x, z, dz, d2z, xs, lever, sigma, dx):
        self.x, self.z, self.dz, self.d2z, self.xs = x, z, dz, d2z, xs
        self.lever, self.sigma, self.dx = lever, sigma, dx


def euler_nodes(path: ComPath, foot: np.ndarray, x_to: np.ndarray, steps: int) -> EulerNodes:
    """The path's geometry at the Euler nodes ``x_k = p_x + k (x_to - p_x) / steps`` of each
    foot (B, 2) out to ``x_to`` (B,)."""
    frac = np.linspace(0.0, 1.0, steps + 1)
    px, pz = foot[:, 0:1], foot[:, 1:2]
    x = px + (x_to[:, None] - px) * frac
    idx, s = locate(path, x)
    (_, z), (xs, zs), (xss, zss) = piece_geometry(path, idx, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        dz, d2z = graph.derivatives(xs, zs, xss, zss)
        lever = contact_lever(x, z, dz, px, pz)
    return EulerNodes(x, z, dz, d2z, xs, lever, idx + s, (x_to - foot[:, 0]) / steps)


def euler_w(nodes: EulerNodes, px: np.ndarray, w0: np.ndarray) -> np.ndarray:
    """``w`` (B, steps + 1) at the nodes from ``w0`` (B,) at the foot (x = ``px`` (B,)): the
    linear recurrence solved by cumulative products and sums; rows where that is not finite
    while the curve is still valid are stepped by :func:`euler_loop`."""
    B, M = nodes.x.shape
    w = np.empty((B, M))
    w[:, 0] = w0
    if M == 1:
        return w
    two_dx = (2.0 * nodes.dx)[:, None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = (nodes.x[:, :-1] - px[:, None]) / nodes.lever[:, :-1]
        prod = np.cumprod(1.0 + two_dx * q * nodes.d2z[:, :-1], axis=1)      # P_1 .. P_N
        total = np.cumsum(two_dx * G * q / prod, axis=1)
        np.multiply(prod, w0[:, None] + total, out=w[:, 1:])
    if not every(np.isfinite(w)):
        # Not finite: past a singular node (the curve is invalid from there on, as the
        # loop's would be) or where a product vanished or overflowed (stepped again).
        ok = nodes.lever > 0
        before = np.arange(M) < np.where(ok.all(axis=1), M, np.argmin(ok, axis=1))[:, None]
        again = np.flatnonzero(np.any(~np.isfinite(w) & before, axis=1))
        if again.size:
            w[again] = euler_loop(nodes.x[again], nodes.d2z[again], nodes.lever[again],
                                  px[again], w0[again], nodes.dx[again])
    return w


def euler_loop(x, d2z, lever, px, w0, dx) -> np.ndarray:
    """``w`` by the explicit Euler steps one after the other (the paper's loop over the batch):
    ``w_{k+1} = w_k + 2 xdd(x_k, w_k) dx``."""
    w = np.empty_like(x)
    w[:, 0] = w0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k in range(x.shape[1] - 1):
            accel = sagittal_acceleration_w(x[:, k], w[:, k], d2z[:, k], px, lever[:, k])
            w[:, k + 1] = w[:, k] + 2.0 * accel * dx
    return w


def euler_times(w: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Time [s] from the foot at each node (B, M): the trapezoid law of ``dt = dx / xd`` on the
    Euler grid (NaN from the first invalid node, where ``w`` is NaN)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / np.sqrt(w)
    t = np.empty_like(w)
    t[:, 0] = 0.0
    np.cumsum(0.5 * (inv[:, 1:] + inv[:, :-1]) * dx[:, None], axis=1, out=t[:, 1:])
    return t


# -- the path's parameter at x, from a table ----------------------------------------------------
#: Cells of the first table of a piece; doubled (up to :data:`MAX_CELLS`) until the table's
#: error at the cells' quarter points is at most :data:`TABLE_TOLERANCE` of s.
FIRST_CELLS, MAX_CELLS = 256, 65536
TABLE_TOLERANCE = 1e-14


class InverseTable:
    """The parameter ``s(x)`` of each piece of a path as a cubic Hermite interpolant on
    uniform cells of the piece's x-range (its values and slopes ``1/X'(s)`` at the cells'
    ends from :meth:`~planner.geometry.path.ComPath.locate`): per piece ``start``,
    ``scale`` (cells per metre), ``last`` (its last cell) and ``first`` (the index of its first
    cell); ``coeffs`` (cells, 4) the cells' cubics in the cell's own ``u`` in [0, 1].

    Evaluated with ``numpy.take`` (a fraction of the cost of fancy indexing on large batches)
    and the piece found by comparisons with the few breaks (``searchsorted`` costs more).
    """

    __slots__ = ("breaks", "start", "scale", "last", "first", "coeffs", "_columns")

    #: Above this many pieces a piece is found by ``searchsorted``.
    COMPARED_PIECES = 12

    def __init__(self, breaks, start, scale, last, first, coeffs):
        self.breaks, self.start, self.scale = breaks, start, scale
        self.last, self.first, self.coeffs = last, first, coeffs
        self._columns = None

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(piece, s) at ``x`` (clipped to the path's x-range), as ``ComPath.locate``."""
        breaks = self.breaks
        n = len(self.start)
        x = np.minimum(np.maximum(x, breaks[0]), breaks[-1])
        if n == 1:
            idx = np.zeros(x.shape, np.intp)
        elif n <= self.COMPARED_PIECES:           # searchsorted(breaks, x, "right") - 1
            idx = (x >= breaks[1]).astype(np.intp)
            for b in breaks[2:-1]:
                idx += x >= b
        else:
            idx = np.minimum(np.searchsorted(breaks, x, side="right") - 1, n - 1)
        # (mode "clip": the indices are in range, which numpy's default checks at a cost)
        u = x - np.take(self.start, idx, mode="clip")
        u *= np.take(self.scale, idx, mode="clip")
        j = np.minimum(u.astype(np.intp), np.take(self.last, idx, mode="clip"))   # (u >= 0)
        u -= j
        j += np.take(self.first, idx, mode="clip")
        # c0 + u (c1 + u (c2 + u c3)), each coefficient taken from its own column: products
        # of contiguous arrays (on strided views of the cells' rows they cost several times
        # more), the same operations in the same order
        cols = self.columns
        s = np.take(cols[3], j, mode="clip")
        term = np.empty_like(s)
        for k in (2, 1, 0):
            s *= u
            s += np.take(cols[k], j, out=term, mode="clip")
        return idx, np.minimum(np.maximum(s, 0.0, out=s), 1.0, out=s)

    @property
    def columns(self) -> np.ndarray:
        """(4, cells): ``coeffs`` by coefficient, contiguous (made once)."""
        cols = self._columns
        if cols is None:
            cols = self._columns = np.ascontiguousarray(self.coeffs.T)
        return cols


_TABLES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def inverse_table(path: ComPath) -> InverseTable | None:
    """The path's :class:`InverseTable` (made once per path); None where a piece needs more
    than :data:`MAX_CELLS` cells for :data:`TABLE_TOLERANCE` (a piece almost vertical
    somewhere: ``ComPath.locate`` is used there)."""
    try:
        return _TABLES[path]
    except KeyError:
        pass
    breaks = np.asarray(path.x_breaks, float)
    pieces = []
    for k in range(path.n_segments):
        a, b = float(breaks[k]), float(breaks[k + 1])
        n = FIRST_CELLS
        while True:
            made = _piece_table(path, k, a, b, n) if b > a else (np.zeros((4, 1)), 0.0)
            if made is not None or n >= MAX_CELLS:
                break
            n *= 2
        if made is None:
            _TABLES[path] = None
            return None
        pieces.append(made)
    cells = np.array([c.shape[1] for c, _ in pieces], np.intp)
    first = np.concatenate([[0], np.cumsum(cells)[:-1]]).astype(np.intp)
    coeffs = np.ascontiguousarray(np.concatenate([c for c, _ in pieces], axis=1).T)
    scale = np.array([1.0 / w if w > 0 else 0.0 for _, w in pieces])
    table = InverseTable(breaks, breaks[:-1].copy(), scale, cells - 1, first, coeffs)
    _TABLES[path] = table
    return table


def _piece_table(path: ComPath, k: int, a: float, b: float, n: int):
    """The cells' cubics (4, n) of piece ``k`` on [a, b] and their width, or None when their
    error at the quarter points exceeds :data:`TABLE_TOLERANCE`."""
    cx = path.planes[0][:, k]
    width = (b - a) / n
    s = np.empty(n + 1)
    s[0], s[-1] = 0.0, 1.0
    s[1:-1] = _on_piece(path, k, a + width * np.arange(1, n))
    slope = width / cubic.first(*cx, s)                 # ds/du = (dx/du) / X'(s)
    if not every(np.isfinite(slope)) or not every(slope > 0):
        return None
    s0, s1, d0, d1 = s[:-1], s[1:], slope[:-1], slope[1:]
    coeffs = np.array([s0, d0, 3.0 * (s1 - s0) - 2.0 * d0 - d1, 2.0 * (s0 - s1) + d0 + d1])
    u = np.array([0.25, 0.5, 0.75])
    got = coeffs[0][:, None] + u * (coeffs[1][:, None] + u * (coeffs[2][:, None]
                                                             + u * coeffs[3][:, None]))
    exact = _on_piece(path, k, (a + width * (np.arange(n)[:, None] + u)).reshape(-1))
    err = np.abs(got.reshape(-1) - exact)
    return (coeffs, width) if float(err.max()) <= TABLE_TOLERANCE else None


def _on_piece(path: ComPath, k: int, x: np.ndarray) -> np.ndarray:
    """``ComPath.locate``'s s at points ``x`` inside piece ``k``'s x-range (NaN if another
    piece holds one: the table is then refused)."""
    idx, s = path.locate(x)
    return np.where(idx == k, s, np.nan)


def locate(path: ComPath, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(piece, s) with X(s) = x: from the path's :class:`InverseTable` (s to 1e-14), or
    ``ComPath.locate`` where it has none."""
    table = inverse_table(path)
    return path.locate(x) if table is None else table(x)
