"""Where the spectral panels of a phase curve lie (docs/math.md section 3): the breaks of a span
in the path parameter, clipped to the path's pieces and graded geometrically towards a foot
where the apex is slow, and the pieces' geometry at the panels' nodes, in fixed-shape blocks.

Pure geometry of the path and the feet; :mod:`planner.phase.curves` integrates on these panels.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..arrays import every, some
from ..geometry.hermite import evaluate_power
from ..geometry.path import ComPath
from ..model.dynamics import G


#: Apex grading. Near a foot the time integrand 1/xd (and h = zd) varies over the apex length
#: ``v sqrt(D/G)``; when a span is more than ``2**GRADING_SLACK`` apex lengths long, panels are
#: graded geometrically (halving) towards both ends of the span, up to ``MAX_GRADING`` levels.
#: At 1 m/s over a 0.4 m step nothing is graded; at 0.05 m/s three levels are.
GRADING_SLACK = 2
MAX_GRADING = 12


def grading_levels(path: ComPath, foot, v, sig_f, sig_e) -> int:
    """Levels of apex grading a batch of curves needs (the largest over the batch)."""
    foot = np.atleast_2d(np.asarray(foot, dtype=float))
    sig_f = np.atleast_1d(sig_f)
    pts = points_at(path, np.concatenate([sig_f, np.atleast_1d(sig_e)]))
    return grading(foot, v, pts[:len(sig_f)], pts[len(sig_f):])


def pair_grading_levels(path: ComPath, foot, v, sig,
                        bounds: tuple[float, float] | None = None) -> int:
    """:func:`grading_levels` of the curves of step pairs: ``2B`` feet (the B back feet, then the
    B front feet) at σ ``sig``, each curve running to the σ of the other foot of its pair (the
    path evaluated once per foot; not at all where :func:`ungraded` tells). ``bounds``: the
    lowest and highest of ``sig``, when the caller has them."""
    foot = np.atleast_2d(np.asarray(foot, dtype=float))
    B = len(foot) // 2
    sig_lo, sig_hi = (float(sig.min()), float(sig.max())) if bounds is None else bounds
    if ungraded(path, float(foot[:, 1].max()), float(np.min(v)), sig_lo, sig_hi,
                float(np.abs(foot[B:, 0] - foot[:B, 0]).max())):
        return 0
    pts = points_at(path, sig)
    return grading(foot, v, pts, np.concatenate([pts[B:], pts[:B]]))


def ungraded(path: ComPath, top: float, slowest: float, sig_lo: float, sig_hi: float,
             span: float) -> bool:
    """True when no curve of a batch needs grading, from bounds alone (:func:`grading_levels`
    is then 0, without evaluating the path at each foot): the batch's highest foot ``top``
    [m], its slowest apex velocity [m/s], the σ range its feet lie in and ``span`` [m], a
    bound on each curve's x-extent.

    A curve is graded when its span exceeds ``2 ** GRADING_SLACK`` apex lengths
    ``v sqrt(h / G)``; its height h above its foot is at least the path's lowest point over
    the pieces of that σ range less ``top``. (The span is widened by 1e-9 m and the ratio kept
    1e-9 below the limit: the bound holds through rounding.)
    """
    if not (slowest > 0 and math.isfinite(top + sig_lo + sig_hi + span)):
        return False          # (the exact levels decide)
    n = path.n_segments
    k_lo = min(max(math.floor(sig_lo), 0), n - 1)
    k_hi = min(max(math.floor(sig_hi), k_lo), n - 1)
    height = max(float(path.lowest[k_lo:k_hi + 1].min()) - top, 1e-6)
    apex = max(slowest * math.sqrt(height / G), 1e-12)
    return (span + 1e-9) / apex <= 2.0 ** GRADING_SLACK * (1 - 1e-9)


def points_at(path: ComPath, sig: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Path points (..., 2) at σ (...), σ clipped to the path's pieces (or their
    ``derivative``-th s-derivative): ``path.point`` of the piece and parameter of each σ, with
    one piece's coefficients where every σ lies on it (the same numbers)."""
    idx = np.minimum(np.maximum(np.floor(sig), 0), path.n_segments - 1)   # np.clip
    s = sig - idx
    one = one_piece(idx)
    if one is not None:
        return evaluate_power(path.coeffs[one], s, derivative)
    return path.point(idx.astype(int), s, derivative)


def grading(foot: np.ndarray, v, at_foot: np.ndarray, at_end: np.ndarray) -> int:
    """:func:`grading_levels` from the path points at each curve's foot and end."""
    height = np.maximum(at_foot[:, 1] - foot[:, 1], 1e-6)
    apex = np.maximum(np.asarray(v, dtype=float) * np.sqrt(height / G), 1e-12)
    span = np.abs(at_end[:, 0] - at_foot[:, 0])
    levels = np.ceil(np.log2(np.maximum(span / apex, 1.0))) - GRADING_SLACK   # apex > 0
    return int(min(max(float(levels.max(initial=0.0)), 0), MAX_GRADING))


def panel_breaks(path: ComPath, sig_f: np.ndarray, sig_e: np.ndarray, subdivide: int,
                  grade: int = 0, bounds: tuple[float, float] | None = None):
    """Panel start/end σ (B, P) in outward order, the piece of each panel (B, P), and that
    piece when it is every panel's (else None).

    Breaks: the span's ends, the pieces' ``subdivide`` sub-panel edges clipped to the span (so
    no panel straddles a joint) and ``grade`` geometric levels towards both span ends. A panel a
    curve does not reach has zero width and sits on the piece holding its σ. ``bounds``: the
    lowest and highest σ of the spans, when the caller has them.
    """
    if bounds is None:
        bounds = span_bounds(sig_f, sig_e)
    lo_min, hi_max = bounds
    k_lo, k_hi = piece_range(path, lo_min, hi_max)
    if k_hi - k_lo == 1 and subdivide == 1 and not grade and lo_min >= k_lo and hi_max <= k_hi:
        # One panel, the span itself (the common case): the breaks below give these numbers.
        # Each panel's middle lies on piece k_lo, or is k_hi itself (a span of no width
        # there, on piece k_hi unless that is past the last): then each panel is placed.
        if hi_max < k_hi or k_hi == path.n_segments:
            piece = np.empty((len(sig_f), 1), int)
            piece.fill(k_lo)
            return sig_f[:, None], sig_e[:, None], piece, k_lo
        piece = _panel_piece(path, np.minimum(sig_f, sig_e), np.maximum(sig_f, sig_e))[:, None]
        return sig_f[:, None], sig_e[:, None], piece, one_piece(piece)
    lo, hi = np.minimum(sig_f, sig_e), np.maximum(sig_f, sig_e)
    lo_c, hi_c = lo[:, None], hi[:, None]
    # The outermost edges (k_lo <= lo, k_hi >= hi) clip to the span's ends (np.clip); clipped,
    # the ascending edges still ascend: only the graded breaks need sorting in.
    breaks = np.minimum(np.maximum(_piece_edges(k_lo, k_hi, subdivide), lo_c), hi_c)
    if grade:
        frac = _grading_fractions(grade)
        width = hi_c - lo_c
        breaks = np.sort(np.concatenate([breaks, lo_c + width * frac, hi_c - width * frac],
                                        axis=1), axis=1)
    a, b = breaks[:, :-1], breaks[:, 1:]
    piece = _panel_piece(path, a, b)
    one = one_piece(piece)
    forward = sig_e >= sig_f
    if every(forward):           # every curve runs forward (or every one backward, below)
        return a, b, piece, one
    if not some(forward):
        return b[:, ::-1], a[:, ::-1], piece[:, ::-1], one
    forward = forward[:, None]
    start = np.where(forward, a, b[:, ::-1])
    end = np.where(forward, b, a[:, ::-1])
    piece = np.where(forward, piece, piece[:, ::-1])
    return start, end, piece, one


def _panel_piece(path: ComPath, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The path piece of panels from σ ``a`` to ``b``: the piece holding their middle (np.clip
    of its floor to the pieces)."""
    return np.minimum(np.maximum(np.floor(0.5 * (a + b)), 0), path.n_segments - 1).astype(int)


@lru_cache(maxsize=256)
def _piece_edges(k_lo: int, k_hi: int, subdivide: int) -> np.ndarray:
    """The sub-panel edges (1, E) of pieces ``k_lo .. k_hi - 1`` (σ), ``subdivide`` per piece,
    and ``k_hi`` (cached, read-only)."""
    edges = (np.arange(k_lo, k_hi)[:, None] + np.arange(subdivide)[None, :] / subdivide).ravel()
    edges = np.append(edges, k_hi)[None, :]
    edges.flags.writeable = False
    return edges


@lru_cache(maxsize=MAX_GRADING + 1)
def _grading_fractions(grade: int) -> np.ndarray:
    """``0.5 ** (1 .. grade)``: the graded breaks' fractions of a span (cached, read-only)."""
    frac = 0.5 ** np.arange(1, grade + 1)
    frac.flags.writeable = False
    return frac


def span_bounds(sig_f: np.ndarray, sig_e: np.ndarray) -> tuple[float, float]:
    """The lowest and the highest σ of a batch of spans from ``sig_f`` to ``sig_e``."""
    return float(np.minimum(sig_f, sig_e).min()), float(np.maximum(sig_f, sig_e).max())


def piece_range(path: ComPath, lo: float, hi: float) -> tuple[int, int]:
    """The path pieces ``k_lo .. k_hi - 1`` a batch of spans meets, from the lowest σ ``lo``
    and the highest ``hi`` of its spans: its curves have ``(k_hi - k_lo) subdivide`` panels,
    plus the grading's."""
    n = path.n_segments
    k_lo = math.floor(min(max(lo, 0), n - 1))       # the floor of σ clipped to the pieces
    return k_lo, math.ceil(min(max(hi, k_lo + 1), n))   # (integer bounds)


def one_piece(piece: np.ndarray) -> int | None:
    """The path piece of every entry of ``piece`` when they are all the same one, else None."""
    flat = piece.reshape(-1)
    if flat.size and not some(flat != flat[0]):
        return int(flat[0])
    return None


#: Pieces a block of nodes evaluates the path geometry at every node for at most, keeping
#: each node's own (:func:`piece_geometry`); a block over more pieces goes piece by piece.
STACKED_PIECES = 3
#: Nodes per block of the path geometry at most: a few thousand columns keep each product on
#: one thread (OpenBLAS multiplies a few rows by more than about 4000 columns on several,
#: which on a shared machine costs more CPU than it saves) and its temporaries small.
PRODUCT_COLUMNS = 2048


def piece_geometry(path: ComPath, piece: np.ndarray, s: np.ndarray):
    """X, Z and their first two s-derivatives of the path's pieces ``piece`` at ``s``:
    ``(X, Z), (X', Z'), (X'', Z'')``, each shaped like ``s``.

    ``piece`` holds the piece of every node (the shape of ``s``) or of every panel (``s``
    without its last axis, the nodes of a panel), or is the one piece of them all. The six
    numbers of a node are one matrix product of its piece's
    :attr:`~planner.geometry.path.ComPath.derivative_rows` with the powers of its ``s`` (a
    fraction of the cost of six Horner forms), taken over blocks of at most
    :data:`PRODUCT_COLUMNS` nodes, each of at least two (see :func:`_powers`): in a block on
    one piece one product; over up to :data:`STACKED_PIECES` pieces one per piece over the
    whole block (a stacked product: each piece's the same bits as its own), each node taking
    its own piece's; over more, one per piece over its own nodes. A node's numbers are the
    same whatever else its batch holds.
    """
    pw = _powers(s)
    rows = path.derivative_rows
    m = pw.shape[1]
    one = piece if isinstance(piece, int) else one_piece(piece)
    node_piece = None
    if one is None:
        if piece.shape != s.shape:      # one piece per panel: at each of its nodes
            piece = np.repeat(piece, s.shape[-1], axis=-1).reshape(s.shape)
        node_piece = piece.reshape(-1)
        if m > node_piece.size:                     # (a single node, given twice)
            node_piece = np.concatenate([node_piece, node_piece])
    out = np.empty((6, m))
    starts = list(range(0, m, PRODUCT_COLUMNS))
    if m - starts[-1] == 1:
        starts.pop()
    for a, b in zip(starts, starts[1:] + [m]):
        block, dest = pw[:, a:b], out[:, a:b]
        if node_piece is None:
            np.matmul(rows[one], block, out=dest)
            continue
        mine = node_piece[a:b]
        k_lo, k_hi = int(mine.min()), int(mine.max())
        if k_hi - k_lo < STACKED_PIECES:
            stacked = rows[k_lo:k_hi + 1] @ block    # (pieces, 6, nodes): as each alone
            for k in range(1, k_hi - k_lo + 1):
                np.copyto(stacked[0], stacked[k], where=mine == k_lo + k)
            dest[...] = stacked[0]
        else:                                         # each piece's product of its own nodes
            for k in range(k_lo, k_hi + 1):
                cols = np.flatnonzero(mine == k)
                if cols.size:
                    both = np.concatenate([cols, cols]) if cols.size == 1 else cols
                    dest[:, cols] = (rows[k] @ block[:, both])[:, :cols.size]
    x, xs, xss, z, zs, zss = (r[:s.size].reshape(s.shape) for r in out)
    if m > PRODUCT_COLUMNS:   # X, Z and X' are kept by the curves: copied out of a large
        x, z, xs = x.copy(), z.copy(), xs.copy()     # block, so that its six rows are freed
    return (x, z), (xs, zs), (xss, zss)


def _powers(s: np.ndarray) -> np.ndarray:
    """The powers ``(1, s, s^2, s^3)`` of the samples ``s`` (any shape), as the rows of a
    (4, m) array (``s^2 = s s``, ``s^3 = s^2 s``). numpy's product of a matrix and two or more
    columns gives each column the same bits whatever the other columns are; one column alone
    takes another kernel, so a single sample is given twice (m = 2)."""
    flat = s.reshape(-1)
    if flat.size == 1:
        flat = np.concatenate([flat, flat])
    out = np.empty((4, flat.size))
    out[0] = 1.0
    out[1] = flat
    np.multiply(flat, flat, out=out[2])
    np.multiply(out[2], flat, out=out[3])
    return out
