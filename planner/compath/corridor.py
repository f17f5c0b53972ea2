r"""Exact feasibility of CoM path candidates: x-monotone, inside the corridor, bending no more
than ``com_path.max_d2z`` (docs/math.md section 2).

The corridor is

.. math:: \mathrm{terrain}(x) + c_{min} \le z \le \mathrm{terrain}(x) + c_{max}.

Every check is exact rather than sampled: x-monotonicity because every piece of an OGH/COH
candidate is a quadratic (``X'`` is linear in ``s``), and the corridor margin because between two
terrain vertices the corridor bounds are linear in x, so the margin along a piece is a cubic in
``s`` whose minimum is at an end of the interval (every terrain vertex is one) or at a root of
its derivative. :func:`batch_margin` checks many candidates of one segment at once (the
family, the NLP re-check); :func:`corridor_margin` certifies a whole path, locating the
vertices with :meth:`~planner.geometry.path.ComPath.locate`. Heights and lengths are in metres.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..geometry import cubic, graph
from ..geometry.ogh import Curve
from ..geometry.path import ComPath

#: Corridor tolerance [m]: a margin above ``-CORRIDOR_TOL`` counts as inside.
CORRIDOR_TOL = 1e-9
#: :func:`batch_margin` takes its candidates in groups of at most this many (candidate, piece,
#: terrain interval) triples, so that its arrays stay small however many candidates it checks.
MARGIN_CHUNK = 1 << 18
#: Relative tolerance of the ``com_path.max_d2z`` check: ``|d2z/dx2| <= max_d2z (1 + D2Z_RTOL)``.
D2Z_RTOL = 1e-9


class SegmentCheck(NamedTuple):
    """Feasibility of one candidate segment (or, with arrays as fields, of many:
    :func:`batch_check`; :attr:`ok` and :attr:`bends_ok` are then arrays too).

    Attributes
    ----------
    min_dx
        Smallest ``X'(s)`` over the curve [m per unit s]; must be > 0 (x-monotone).
    margin
        Smallest vertical distance to the corridor's nearer bound [m], negative when outside;
        ``-inf`` when the curve folds back (the corridor is not a function of x then).
    where
        x [m] where ``margin`` is attained.
    d2z
        Largest ``|d2z/dx2|`` over the curve [1/m] (exact: the ends of its pieces); 0 when no
        bound was asked for.
    max_d2z
        The bound on ``d2z`` [1/m] (``inf`` when there is none).
    """

    min_dx: float
    margin: float
    where: float
    d2z: float = 0.0
    max_d2z: float = math.inf

    @property
    def bends_ok(self) -> bool:
        return self.d2z <= self.max_d2z * (1.0 + D2Z_RTOL)

    @property
    def ok(self) -> bool:
        return (self.min_dx > 0.0) & (self.margin >= -CORRIDOR_TOL) & self.bends_ok

    def at(self, k: int) -> "SegmentCheck":
        """Candidate ``k`` of a check of many, as numbers."""
        return SegmentCheck(*(float(v[k]) if np.ndim(v) else float(v) for v in self))

    @property
    def reason(self) -> str:
        if self.min_dx <= 0.0:
            return f"folds back in x (min X' = {self.min_dx:.3g})"
        if self.margin < -CORRIDOR_TOL:
            return f"leaves the corridor by {-self.margin:.3g} m at x={self.where:.4f}"
        if not self.bends_ok:
            return (f"bends too sharply (|d2z/dx2| = {self.d2z:.3g} 1/m > "
                    f"com_path.max_d2z = {self.max_d2z:g} 1/m)")
        return "ok"


def min_dx_ds(curve: Curve | ComPath) -> float:
    """Exact smallest ``X'(s)`` of a curve (or path) of quadratic pieces: ``X'`` is linear in
    ``s``, so its ends ``m0``, ``m1`` bound it."""
    return float(min(min(seg.m0[0], seg.m1[0]) for seg in curve.segments))


def end_d2z(coeffs: np.ndarray) -> np.ndarray:
    """Exact largest ``|d2z/dx2|`` [1/m] of x-monotone curves of quadratic pieces.

    ``coeffs`` are power coefficients ``(..., pieces, 4, 2)``. On a quadratic piece ``P''`` is
    constant and ``X'`` linear in ``s``, so ``g'' = cross(P', P'') / X'^3`` is monotone in ``s``
    and its extremes are at ``s = 0`` and ``s = 1``; both ends of every piece are evaluated
    (the ``s^3`` coefficient, rounding only, is kept). ``inf`` where ``X' <= 0`` at an end.
    """
    c = np.asarray(coeffs, dtype=float)
    worst = np.zeros(c.shape[:-3])
    for d1, d2 in cubic.end_derivatives(*np.moveaxis(c, -2, 0)):   # (P', P'') at s = 0, 1
        dx = d1[..., 0]
        cross = graph.cross(dx, d1[..., 1], d2[..., 0], d2[..., 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            g2 = np.where(dx > 0, np.abs(cross) / np.where(dx > 0, dx, 1.0) ** 3, np.inf)
        worst = np.maximum(worst, g2.max(axis=-1))
    return worst


def _quadratic_roots(a, b, c):
    """``(disc, r1, r2)``: the discriminant of ``a s^2 + b s + c`` and its two roots by the
    cancellation-free form ``q = -(b + sign(b) sqrt(disc)) / 2``, ``r1 = q / a``, ``r2 = c / q``
    (``a = 0`` leaves the linear root in ``r2``; a negative discriminant is clamped to 0)."""
    disc = b * b - 4 * a * c
    q = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))
    with np.errstate(divide="ignore", invalid="ignore"):
        return disc, q / a, c / q


def _solve_x(cx: np.ndarray, x) -> np.ndarray:
    """Parameters ``s`` in [0, 1] with ``X(s) = x`` on x-monotone pieces whose X power
    coefficients are ``cx`` (..., 4), broadcast against ``x``: the root of the quadratic part,
    then two Newton steps on the cubic (its ``s^3`` term is rounding only)."""
    x = np.asarray(x, dtype=float)
    c0, c1, c2, c3 = np.moveaxis(cx, -1, 0)
    _, r1, r2 = _quadratic_roots(c2, c1, c0 - x)
    with np.errstate(invalid="ignore"):
        s = np.where((r2 >= -1e-9) & (r2 <= 1 + 1e-9), r2, r1)
    s = np.clip(np.nan_to_num(s), 0.0, 1.0)
    for _ in range(2):
        fx = cubic.value(c0, c1, c2, c3, s) - x
        dfx = cubic.first(c0, c1, c2, c3, s)
        s = np.clip(s - fx / np.where(dfx > 0, dfx, 1.0), 0.0, 1.0)
    return s


def _cubic(c: np.ndarray, s):
    """:func:`planner.geometry.cubic.value` of coefficients on the last axis ``(..., 4)``."""
    return cubic.value(*np.moveaxis(c, -1, 0), s)


def _cubic_extremes(g: np.ndarray, sa, sb):
    """Where a cubic ``g(s)`` (coefficients ``(..., 4)``) can reach its extremes on
    ``[sa, sb]``: both ends and the stationary points inside (stable quadratic roots; a
    vanishing leading coefficient is allowed). Returns ``(s, g(s))``, each ``(4, ...)``."""
    disc, *roots = _quadratic_roots(3 * g[..., 3], 2 * g[..., 2], g[..., 1])   # g'(s) = 0
    cand = [sa, sb] + [np.where((disc >= 0) & (r > sa) & (r < sb), r, sa) for r in roots]
    s_all = np.stack(cand)
    return s_all, _cubic(g, s_all)


def terrain_lines(terrain, xa: float, xb: float):
    """The terrain's linear pieces over ``[xa, xb]`` [m], from ``terrain.pieces_in``.

    Beyond the terrain's ``x_range`` the end pieces continue linearly (as the height does).

    Returns
    -------
    edges, slopes, intercepts : np.ndarray
        Piece ``j`` is ``z = slopes[j] x + intercepts[j]`` on ``[edges[j], edges[j + 1]]``;
        ``edges`` runs from ``xa`` to ``xb`` through every vertex strictly inside.
    """
    t_min, t_max = terrain.x_range
    pieces = []
    if xa < t_min:
        pieces.append((xa, min(xb, t_min), *terrain.pieces_in(t_min, t_min)[0][2:]))
    if max(xa, t_min) < min(xb, t_max):
        pieces += terrain.pieces_in(max(xa, t_min), min(xb, t_max))
    if xb > t_max:
        pieces.append((max(xa, t_max), xb, *terrain.pieces_in(t_max, t_max)[0][2:]))
    edges = np.array([p[0] for p in pieces] + [pieces[-1][1]], dtype=float)
    return edges, np.array([p[2] for p in pieces], float), np.array([p[3] for p in pieces], float)


def batch_margin(coeffs: np.ndarray, terrain, c_min: float, c_max: float):
    """Exact corridor margins of many x-monotone candidates over the same x-range.

    Parameters
    ----------
    coeffs
        Power coefficients, shape ``(n, pieces, 4, 2)``: ``n`` candidates that all start and end
        at the same x (one segment's).
    terrain
        A :class:`~planner.geometry.terrain.TerrainModel` (its ``x_range`` and ``pieces_in``).
    c_min, c_max
        Corridor offsets above the terrain [m].

    Returns
    -------
    margin, where : np.ndarray
        Per candidate, ``min(z - terrain - c_min, terrain + c_max - z)`` over the curve [m]
        (negative when it leaves the corridor) and the x [m] where it is attained.

    Notes
    -----
    Between consecutive terrain vertices the bounds are linear in x, so along a piece the margin
    is a cubic in ``s`` (a quadratic up to rounding): its minimum over the sub-interval is at an
    end or at a root of its derivative. Every vertex is an interval end, so it is checked too.
    """
    coeffs = np.asarray(coeffs, dtype=float)
    n, n_pieces = coeffs.shape[:2]
    xa, xb = float(coeffs[0, 0, 0, 0]), float(_cubic(coeffs[0, -1, :, 0], 1.0))
    lines = terrain_lines(terrain, xa, xb)
    step = max(1, MARGIN_CHUNK // (n_pieces * (len(lines[0]) - 1)))
    if n <= step:
        return _margins(coeffs, xa, lines, c_min, c_max)
    parts = [_margins(coeffs[a:a + step], xa, lines, c_min, c_max) for a in range(0, n, step)]
    return tuple(np.concatenate(v) for v in zip(*parts))


def _margins(coeffs: np.ndarray, xa: float, lines, c_min: float, c_max: float):
    """:func:`batch_margin` of candidates starting at ``xa`` over the terrain lines ``lines``
    (:func:`terrain_lines`)."""
    n, n_pieces = coeffs.shape[:2]
    edges, slopes, icpts = lines
    best = np.full(n, np.inf)
    where = np.full(n, xa)
    # Every (candidate, piece, terrain interval) that overlaps, in that order: the intervals
    # of one candidate are consecutive, by piece and then by x.
    cx = coeffs[..., 0]                                            # (n, pieces, 4)
    x0 = cx[..., 0]
    x1 = np.stack([cx[:, p].sum(axis=1) for p in range(n_pieces)], axis=1)
    overlap = (np.minimum(edges[None, None, 1:], x1[..., None])
               >= np.maximum(edges[None, None, :-1], x0[..., None]))
    k, p, j = np.nonzero(overlap)
    if k.size == 0:
        return best, where
    piece = k * n_pieces + p
    # coefficient by coefficient, each a contiguous row over the overlaps: (4, m)
    rows = np.moveaxis(coeffs, (-2, -1), (0, 1)).reshape(4, 2, n * n_pieces)[..., piece]
    cxk = rows[:, 0].T                                             # (m, 4) views
    lo, hi = np.maximum(edges[j], x0[k, p]), np.minimum(edges[j + 1], x1[k, p])
    sb = _solve_x(cxk, hi)
    # Where the piece runs on from the interval before, that interval's end is this one's start
    # (the same vertex: the same x, the same s); only the first interval of a piece is solved.
    run_on = np.zeros(k.size, dtype=bool)
    run_on[1:] = (k[1:] == k[:-1]) & (p[1:] == p[:-1])
    sa = np.empty_like(sb)
    sa[run_on] = sb[:-1][run_on[1:]]
    sa[~run_on] = _solve_x(cxk[~run_on], lo[~run_on])
    g = rows[:, 1] - slopes[j] * rows[:, 0]
    g[0] -= icpts[j]
    g = g.T
    s_all, gv = _cubic_extremes(g, sa, sb)                         # (4, m)
    m = np.minimum(gv - c_min, c_max - gv).T.ravel()               # by interval, then point
    m = np.where(np.isnan(m), -np.inf, m)
    # Per candidate the first smallest value, as a loop over pieces, intervals and the four
    # points keeping only strict improvements would find it.
    count = np.bincount(k, minlength=n)
    has = np.flatnonzero(count)
    starts = 4 * (np.cumsum(count) - count)[has]
    smallest = np.minimum.reduceat(m, starts)
    pos = np.arange(m.size)
    first = np.minimum.reduceat(np.where(m == np.repeat(smallest, 4 * count[has]), pos, m.size),
                                starts)
    t, c = first // 4, first % 4
    best[has] = smallest
    where[has] = np.where(smallest < np.inf, _cubic(cxk[t], s_all[c, t]), xa)
    return best, where


def corridor_margin(path: ComPath, terrain, c_min: float, c_max: float) -> tuple[float, float]:
    """Exact smallest corridor margin [m] of an x-monotone path, and the x [m] where it occurs.

    The certificate of a whole path (any cubic pieces): terrain vertices are found with
    :meth:`ComPath.locate`; between them the margin is a cubic in ``s`` per piece, minimised
    exactly. :func:`batch_margin` is the same check for many candidates of one segment.

    Parameters
    ----------
    path
        The path (x-monotone).
    terrain
        A :class:`~planner.geometry.terrain.TerrainModel` (its ``vertices_x``, ``x_range`` and
        ``pieces_in``).
    c_min, c_max
        Corridor offsets above the terrain [m].

    Returns
    -------
    tuple[float, float]
        ``(margin, x)``: ``margin = min(z - terrain - c_min, terrain + c_max - z)`` over the whole
        path, negative when it leaves the corridor.
    """
    x0, x1 = path.x_range
    vx = np.asarray(terrain.vertices_x, dtype=float)
    vx = vx[(vx > x0) & (vx < x1)]
    v_idx, v_s = path.locate(vx)
    edges, slopes, icpts = terrain_lines(terrain, x0, x1)
    best, where = math.inf, x0
    for i, coeffs in enumerate(path.coeffs):
        s_cuts = np.concatenate([[0.0], np.sort(v_s[v_idx == i]), [1.0]])
        sa, sb = s_cuts[:-1], s_cuts[1:]
        keep = sb > sa
        sa, sb = sa[keep], sb[keep]
        if sa.size == 0:
            continue
        smid = 0.5 * (sa + sb)
        xmid = _cubic(coeffs[:, 0], smid)
        k = np.clip(np.searchsorted(edges, xmid, side="right") - 1, 0, len(slopes) - 1)
        slope, intercept = slopes[k], icpts[k]
        # g(s) = Z(s) - slope X(s) - intercept: a cubic per interval, coefficients (m, 4)
        g = coeffs[None, :, 1] - slope[:, None] * coeffs[None, :, 0]
        g[:, 0] -= intercept
        s_all, gv = _cubic_extremes(g, sa, sb)                            # (4, m)
        m = np.minimum(gv - c_min, c_max - gv)
        j = np.unravel_index(np.argmin(m), m.shape)
        if m[j] < best:
            best = float(m[j])
            where = float(_cubic(coeffs[:, 0], s_all[j]))
    return best, where


def batch_check(coeffs: np.ndarray, terrain, c_min: float, c_max: float,
                max_d2z: float | None = None) -> SegmentCheck:
    """:func:`segment_check` of many candidates of one segment at once, from their power
    coefficients ``(n, pieces, 4, 2)``: a :class:`SegmentCheck` whose fields are ``(n,)`` arrays
    (``d2z`` and ``max_d2z`` stay ``0`` and ``inf`` when no bound is asked for).

    ``min_dx`` is ``X'`` at both ends of every piece as sums of coefficients
    (:func:`~planner.geometry.cubic.end_derivatives`); the margin is :func:`batch_margin`'s,
    ``-inf`` where the candidate folds back; ``d2z`` is :func:`end_d2z`'s.
    """
    coeffs = np.asarray(coeffs, dtype=float)
    (dx0, _), (dx1, _) = cubic.end_derivatives(*np.moveaxis(coeffs[..., 0], -1, 0))
    dx = np.minimum(dx0, dx1).min(axis=1)                       # X' at both piece ends
    margin, where = batch_margin(coeffs, terrain, c_min, c_max)
    margin = np.where(dx > 0, margin, -math.inf)
    if max_d2z is None:
        return SegmentCheck(dx, margin, where)
    return SegmentCheck(dx, margin, where, end_d2z(coeffs), float(max_d2z))


def segment_check(curve: Curve, terrain, c_min: float, c_max: float,
                  max_d2z: float | None = None) -> SegmentCheck:
    """Whether a candidate segment is x-monotone, inside the corridor and, when ``max_d2z``
    [1/m] is given, bends no more than it (exact checks)."""
    dx = min_dx_ds(curve)
    if dx <= 0.0:
        return SegmentCheck(dx, -math.inf, float(curve.segments[0].p0[0]))
    coeffs = np.stack([seg.coefficients() for seg in curve.segments])[None]
    margin, where = batch_margin(coeffs, terrain, c_min, c_max)
    if max_d2z is None:
        return SegmentCheck(dx, float(margin[0]), float(where[0]))
    return SegmentCheck(dx, float(margin[0]), float(where[0]), float(end_d2z(coeffs)[0]),
                        float(max_d2z))
