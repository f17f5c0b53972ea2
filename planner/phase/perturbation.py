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

__all__ = ["EulerNodes", "GraphTable", "InverseTable", "euler_loop", "euler_nodes", "euler_w",
           "euler_times", "graph_table", "inverse_table", "locate"]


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
    foot (B, 2) out to ``x_to`` (B,): from the path's :class:`GraphTable` (made once per path),
    or where it has none from ``s`` by the pieces' cubics."""
    frac = np.linspace(0.0, 1.0, steps + 1)
    px, pz = foot[:, 0:1], foot[:, 1:2]
    x = px + (x_to[:, None] - px) * frac
    table = graph_table(path)
    if table is not None:
        sigma, z, dz, d2z, xs = table.geometry(x)
    else:
        idx, s = locate(path, x)
        (_, z), (xs, zs), (xss, zss) = piece_geometry(path, idx, s)
        with np.errstate(divide="ignore", invalid="ignore"):
            dz, d2z = graph.derivatives(xs, zs, xss, zss)
        sigma = idx + s
    with np.errstate(invalid="ignore"):
        lever = contact_lever(x, z, dz, px, pz)
    return EulerNodes(x, z, dz, d2z, xs, lever, sigma, (x_to - foot[:, 0]) / steps)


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

    __slots__ = ("breaks", "start", "scale", "last", "first", "coeffs")

    #: Above this many pieces a piece is found by ``searchsorted``.
    COMPARED_PIECES = 12

    def __init__(self, breaks, start, scale, last, first, coeffs):
        self.breaks, self.start, self.scale = breaks, start, scale
        self.last, self.first, self.coeffs = last, first, coeffs

    def cells(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(piece, u, cell) at ``x`` (clipped to the path's x-range): each point's piece, its
        cell (a row of ``coeffs``) and its place ``u`` in [0, 1] in that cell."""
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
        # (mode "clip": the indices are in range; numpy's default checks them at a cost)
        u = x - np.take(self.start, idx, mode="clip")
        u *= np.take(self.scale, idx, mode="clip")
        j = np.minimum(u.astype(np.intp), np.take(self.last, idx, mode="clip"))   # (u >= 0)
        u -= j
        j += np.take(self.first, idx, mode="clip")
        return idx, u, j

    def s_at(self, u: np.ndarray, j: np.ndarray) -> np.ndarray:
        """s at the places ``u`` of the cells ``j`` (:meth:`cells`)."""
        c = np.take(self.coeffs, j, axis=0)
        s = c[..., 0] + u * (c[..., 1] + u * (c[..., 2] + u * c[..., 3]))
        return np.minimum(np.maximum(s, 0.0), 1.0)

    def __call__(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(piece, s) at ``x`` (clipped to the path's x-range), as ``ComPath.locate``."""
        idx, u, j = self.cells(x)
        return idx, self.s_at(u, j)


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


# -- the path's graph at x, from a table ---------------------------------------------------------
#: The graph table's largest error at the cells' quarter points, relative to each quantity's
#: largest magnitude on the piece (z, g' and g''), beside :data:`TABLE_TOLERANCE` on s.
GRAPH_TOLERANCE = 1e-13


class GraphTable:
    """``z = g(x)``, ``g'`` and ``g''`` of each piece of a path as cubic Hermite interpolants in
    x on uniform cells of the piece (``z`` with ``g'``, ``g'`` with ``g''``, ``g''`` with
    ``g'''`` at the cells' ends, from the pieces' cubics at ``ComPath.locate``'s s), on the
    cells of a :class:`InverseTable` (``table``): ``graph`` (16, cells) the cubics of s, z,
    g' and g'' of every cell in its own ``u``, ``x_coeffs`` (3, pieces) ``X'``'s. The
    Euler nodes' geometry (:func:`euler_nodes`) then costs one cell lookup and four Horner
    forms per node instead of the pieces' cubics at s and the graph's derivatives from them.
    """

    __slots__ = ("table", "graph", "x_coeffs")

    def __init__(self, table: InverseTable, graph_rows: np.ndarray, x_coeffs: np.ndarray):
        self.table, self.graph, self.x_coeffs = table, graph_rows, x_coeffs

    #: Nodes evaluated at once: a block's temporaries stay in the cache (a whole batch's
    #: would stream through memory once per product).
    BLOCK = 8192

    def geometry(self, x: np.ndarray):
        """``(σ, z, g', g'', X'(σ))`` at ``x`` (clipped to the path's x-range), σ the piece's
        index plus its s; rows of one (5, ...) array (one allocation: a batch's arrays are
        large, and the allocator serves the later ones from memory it has kept)."""
        flat = x.reshape(-1)
        out = np.empty((5, flat.size))
        sig, z, dz, d2z, xs = out
        cols, k = self.graph, self.x_coeffs
        buf = np.empty(min(self.BLOCK, flat.size))
        for a in range(0, flat.size, self.BLOCK):
            b = min(a + self.BLOCK, flat.size)
            piece, u, j = self.table.cells(flat[a:b])
            tmp = buf[:b - a]
            for first, row in ((0, sig[a:b]), (4, z[a:b]), (8, dz[a:b]), (12, d2z[a:b])):
                # c0 + u (c1 + u (c2 + u c3)), the coefficients taken column by column
                # (contiguous arrays: a fraction of the cost on strided views of rows)
                np.take(cols[first + 3], j, out=row, mode="clip")
                for i in (2, 1, 0):
                    row *= u
                    row += np.take(cols[first + i], j, out=tmp, mode="clip")
            s = sig[a:b]
            np.minimum(np.maximum(s, 0.0, out=s), 1.0, out=s)
            row = xs[a:b]                                    # X' = b + s (2 c + 3 s d)
            np.take(k[2], piece, out=row, mode="clip")
            row *= s
            row += np.take(k[1], piece, out=tmp, mode="clip")
            row *= s
            row += np.take(k[0], piece, out=tmp, mode="clip")
            s += piece
        return tuple(r.reshape(x.shape) for r in out)


_GRAPHS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def graph_table(path: ComPath) -> GraphTable | None:
    """The path's :class:`GraphTable` (made once per path); None where a piece needs more than
    :data:`MAX_CELLS` cells for the tolerances (the pieces' cubics are used there)."""
    try:
        return _GRAPHS[path]
    except KeyError:
        pass
    breaks = np.asarray(path.x_breaks, float)
    pieces = []
    for k in range(path.n_segments):
        a, b = float(breaks[k]), float(breaks[k + 1])
        if not b > a:
            pieces.append((np.zeros((4, 1)), np.zeros((12, 1)), 0.0))
            continue
        n, made = FIRST_CELLS, None
        while n <= MAX_CELLS:
            inverse = _piece_table(path, k, a, b, n)
            if inverse is not None:
                made = _graph_piece(path, k, a, b, n)
                if made is not None:
                    break
            n *= 2
        if made is None:
            _GRAPHS[path] = None
            return None
        pieces.append((inverse[0], made, inverse[1]))
    cells = np.array([c.shape[1] for c, _, _ in pieces], np.intp)
    first = np.concatenate([[0], np.cumsum(cells)[:-1]]).astype(np.intp)
    coeffs = np.ascontiguousarray(np.concatenate([c for c, _, _ in pieces], axis=1).T)
    graph_rows = np.concatenate([g for _, g, _ in pieces], axis=1)
    scale = np.array([1.0 / w if w > 0 else 0.0 for _, _, w in pieces])
    table = InverseTable(breaks, breaks[:-1].copy(), scale, cells - 1, first, coeffs)
    cx = path.planes[0]
    x_coeffs = np.stack([cx[1], 2.0 * cx[2], 3.0 * cx[3]])
    made = GraphTable(table, np.concatenate([coeffs.T, graph_rows]), x_coeffs)
    _GRAPHS[path] = made
    return made


def _graph_at(path: ComPath, k: int, s: np.ndarray):
    """``z, g', g'', g'''`` of piece ``k`` at ``s`` (g' and g'' as :func:`euler_nodes` takes
    them from the pieces' cubics)."""
    (_, z), (xs, zs), (xss, zss) = piece_geometry(path, k, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        dz, d2z = graph.derivatives(xs, zs, xss, zss)
        x3, z3 = (6.0 * path.planes[i][3, k] for i in (0, 1))
        cross = graph.cross(xs, zs, xss, zss)
        d2z_ds = (z3 * xs - zs * x3) / xs**3 - 3.0 * cross * xss / xs**4
        d3z = d2z_ds / xs
    return z, dz, d2z, d3z


def _graph_piece(path: ComPath, k: int, a: float, b: float, n: int):
    """The cells' three cubics (12, n) of piece ``k`` on [a, b] (:class:`GraphTable`), or None
    when their error at the quarter points exceeds :data:`GRAPH_TOLERANCE`."""
    width = (b - a) / n
    s = np.empty(n + 1)
    s[0], s[-1] = 0.0, 1.0
    s[1:-1] = _on_piece(path, k, a + width * np.arange(1, n))
    if not every(np.isfinite(s)):
        return None
    z, dz, d2z, d3z = _graph_at(path, k, s)
    rows = []
    for f, df in ((z, dz), (dz, d2z), (d2z, d3z)):
        if not (every(np.isfinite(f)) and every(np.isfinite(df))):
            return None
        f0, f1, d0, d1 = f[:-1], f[1:], width * df[:-1], width * df[1:]
        rows += [f0, d0, 3.0 * (f1 - f0) - 2.0 * d0 - d1, 2.0 * (f0 - f1) + d0 + d1]
    coeffs = np.array(rows)
    u = np.array([0.25, 0.5, 0.75])
    s_q = _on_piece(path, k, (a + width * (np.arange(n)[:, None] + u)).reshape(-1))
    if not every(np.isfinite(s_q)):
        return None
    exact = _graph_at(path, k, s_q)[:3]
    for i, f in enumerate(exact):
        c = coeffs[4 * i:4 * i + 4]
        got = c[0][:, None] + u * (c[1][:, None] + u * (c[2][:, None] + u * c[3][:, None]))
        scale = max(float(np.max(np.abs(f))), float(np.max(np.abs(c[0]))))
        if float(np.max(np.abs(got.reshape(-1) - f))) > GRAPH_TOLERANCE * max(scale, 1e-300):
            return None
    return coeffs
