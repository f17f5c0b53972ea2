"""Chebyshev-Lobatto panels: spectral cumulative integration, quadrature and interpolation.

The exact phase method integrates smooth functions of the path parameter on panels that never
straddle a joint of the path; on each panel a function sampled at ``n`` Chebyshev-Lobatto
nodes is integrated (cumulatively) and interpolated with spectral accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as C

from ..arrays import every, some


@dataclass(frozen=True, eq=False)
class Panel:
    """Nodes, cumulative-integration matrix and quadrature weights on [-1, 1].

    ``t`` ascends from -1 to 1 (``unit`` is ``0.5 (t + 1)``, the same nodes on [0, 1]);
    ``(Q @ f)[i]`` approximates the integral of f from -1 to
    ``t[i]``; ``weights @ f`` the integral over [-1, 1] (Clenshaw-Curtis); ``to_cheb @ f`` the
    Chebyshev coefficients of the interpolant; ``(D @ f)[i]`` the interpolant's derivative at
    ``t[i]``.
    """

    n: int
    t: np.ndarray = field(repr=False)
    Q: np.ndarray = field(repr=False)
    weights: np.ndarray = field(repr=False)
    bary: np.ndarray = field(repr=False)
    to_cheb: np.ndarray = field(repr=False)
    unit: np.ndarray = field(repr=False)    # the nodes on [0, 1]: 0.5 (t + 1)
    D: np.ndarray = field(repr=False)       # differentiation matrix (n, n)


@lru_cache(maxsize=16)
def panel(n: int = 20) -> Panel:
    """The ``n``-node Chebyshev-Lobatto panel (cached)."""
    if n < 3:
        raise ValueError("a panel needs at least 3 nodes")
    t = -np.cos(np.pi * np.arange(n) / (n - 1))
    t[np.abs(t) < 1e-16] = 0.0
    vander = C.chebvander(t, n - 1)                  # values = vander @ coefficients
    to_coef = np.linalg.inv(vander)
    integ = np.zeros((n, n))
    for j in range(n):
        coef_int = C.chebint(to_coef[:, j], lbnd=-1.0)
        integ[:, j] = C.chebval(t, coef_int)
    bary = np.ones(n)
    bary[1::2] = -1.0
    bary[0] *= 0.5
    bary[-1] *= 0.5
    for arr in (t, integ, bary, to_coef):
        arr.flags.writeable = False
    weights = integ[-1].copy()
    unit = 0.5 * (t + 1.0)
    D = differentiation_matrix(t, bary)
    for arr in (weights, unit, D):
        arr.flags.writeable = False
    return Panel(n=n, t=t, Q=integ, weights=weights, bary=bary, to_cheb=to_coef, unit=unit, D=D)


def differentiation_matrix(t: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """The matrix (n, n) taking values at the nodes ``t`` to the derivative of their
    interpolant there, from the barycentric weights ``bary``:
    :math:`D_{ij} = (b_j / b_i) / (t_i - t_j)` for :math:`i \\ne j`, and each row summing to
    zero (a constant's derivative is zero; the diagonal so taken is the more accurate)."""
    gap = t[:, None] - t[None, :]
    np.fill_diagonal(gap, 1.0)
    D = (bary[None, :] / bary[:, None]) / gap
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    return D


#: Rows of every matrix product :func:`row_products` makes. BLAS kernels take another
#: code path (another order of the multiply-adds) for the rows left over from their tiles, for
#: one row alone and for large products split over threads, and which one depends on the CPU
#: and the shape; a product of always the same shape (these rows, the last block padded with
#: zeros) gives a row the same bits whatever batch it is in and wherever it sits in it.
PRODUCT_ROWS = 64


def row_products(rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``rows @ matrix`` for rows (m, n) and a small matrix (n, k), in products of exactly
    :data:`PRODUCT_ROWS` rows each (one stacked product over the blocks, the last padded with
    zeros): each row's result depends only on the row and the matrix, bit for bit, on every
    BLAS kernel."""
    m, n = rows.shape
    blocks = -(-m // PRODUCT_ROWS)
    if m % PRODUCT_ROWS or not rows.flags.c_contiguous:
        padded = np.zeros((blocks * PRODUCT_ROWS, n))
        padded[:m] = rows
    else:
        padded = rows
    # (a contiguous matrix: a transposed view sends numpy's stacked product to a slower loop)
    out = np.matmul(padded.reshape(blocks, PRODUCT_ROWS, n), np.ascontiguousarray(matrix))
    return out.reshape(-1, matrix.shape[1])[:m]


def cumulative(values: np.ndarray, widths: np.ndarray, pan: Panel,
               half: np.ndarray | None = None) -> np.ndarray:
    """Cumulative integral over consecutive panels.

    Parameters
    ----------
    values
        Integrand at the nodes, shape (..., P, n): P panels in order of integration.
    widths
        Signed width of each panel in the integration variable, shape (..., P).
    half
        ``0.5 * widths[..., None]``, where the caller integrates several functions over the
        same panels (the same numbers, computed once).

    Returns
    -------
    The integral from the start of the first panel to every node, shape (..., P, n).
    """
    n = values.shape[-1]
    # (in place on the fresh product: the same numbers as 0.5 w * (Q f) + offsets)
    local = row_products(values.reshape(-1, n), pan.Q.T).reshape(values.shape)
    local *= 0.5 * widths[..., None] if half is None else half
    totals = local[..., -1]
    offsets = np.cumsum(totals, axis=-1) - totals
    local += offsets[..., None]
    return local


def interpolate(values: np.ndarray, t: np.ndarray, pan: Panel) -> np.ndarray:
    """Barycentric interpolation of node ``values`` (..., n) at local ``t`` (...) in [-1, 1]."""
    diff = t[..., None] - pan.t
    exact = np.abs(diff) < 1e-14
    hit = some(exact)                  # t on a node: its value there (rare)
    if hit:
        diff = np.where(exact, 1.0, diff)
    ratio = pan.bary / diff
    # (each row's dot product by einsum: a product array summed along its short last axis
    # costs several times more on large batches)
    result = np.einsum("...n,...n->...", ratio, values) / ratio.sum(-1)
    if hit:
        result = np.where(exact.any(-1), (values * exact).sum(-1), result)
    return result


#: Newton steps :func:`root` takes on the whole batch (two or three converge on a bracket of
#: one node interval) before it solves the rows not yet converged again, safeguarded.
NEWTON_STEPS = 8


def root(values: np.ndarray, lo: np.ndarray, hi: np.ndarray, pan: Panel,
         max_iter: int = 30, ends: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The root in [lo, hi] of the interpolant of node ``values`` (B, n), one per row
    (``ends``: the interpolant's values at ``lo`` and ``hi`` when known, as at a bracket of
    nodes).

    The interpolant must change sign on the bracket (``f(lo) < 0 <= f(hi)`` or the reverse); a
    row where it does not gets the middle of its bracket. Newton from the secant guess, f and
    f' barycentric (f' the interpolant of the node derivatives ``D f``, exact for a polynomial
    of degree n - 1), on the whole batch at once: quadratic convergence to rounding in a few
    steps. A row whose steps leave the bracket or do not converge within
    :data:`NEWTON_STEPS` is solved again with each step kept inside the shrinking bracket
    (bisection otherwise, :func:`bracketed_newton`).
    """
    both = np.empty((len(values), 2, pan.n))        # f and f' at the nodes
    both[:, 0] = values
    both[:, 1] = row_products(values, pan.D.T)
    if ends is None:
        at = interpolate(values[:, None, :], np.column_stack([lo, hi]), pan)
        ends = at[:, 0], at[:, 1]
    f_lo, f_hi = ends
    with np.errstate(divide="ignore", invalid="ignore"):   # (NaN rows are solved again)
        t = lo - f_lo * (hi - lo) / (f_hi - f_lo)
        for _ in range(NEWTON_STEPS):
            fd = interpolate(both, t[:, None], pan)
            step = fd[:, 0] / fd[:, 1]
            t = t - step
            if not some(np.abs(step) >= 1e-14):      # (a NaN row does not hold the batch)
                break
        converged = (np.abs(step) < 1e-14) & (t >= lo) & (t <= hi)
    if every(converged):
        return t
    bracketed = (f_lo < 0) != (f_hi < 0)
    t = np.where(bracketed, t, 0.5 * (lo + hi))
    again = np.flatnonzero(bracketed & ~converged)
    if again.size:
        t[again] = bracketed_newton(both[again], lo[again], hi[again], f_lo[again],
                                    f_hi[again], pan, max_iter)
    return t


def bracketed_newton(both: np.ndarray, lo: np.ndarray, hi: np.ndarray, f_lo: np.ndarray,
                     f_hi: np.ndarray, pan: Panel, max_iter: int = 30) -> np.ndarray:
    """:func:`root` with every step kept inside the shrinking bracket [lo, hi]: Newton from the
    secant guess, bisection where a step would leave it. ``both`` (B, 2, n) holds the
    interpolant's values and derivatives at the nodes, ``f_lo`` and ``f_hi`` its values at the
    bracket's ends."""
    rising = f_hi >= f_lo
    denom = f_hi - f_lo
    t = np.where(denom != 0, lo - f_lo * (hi - lo) / np.where(denom != 0, denom, 1.0),
                 0.5 * (lo + hi))
    t = np.minimum(np.maximum(t, lo), hi)                       # np.clip(t, lo, hi)
    for _ in range(max_iter):
        fd = interpolate(both, t[:, None], pan)
        f, df = fd[:, 0], fd[:, 1]
        below = (f < 0) == rising                               # the root lies above t
        lo = np.where(below, t, lo)
        hi = np.where(below, hi, t)
        step = np.divide(f, df, out=np.zeros(len(t)), where=(df != 0) & (f != 0))
        t_new = t - step
        bad = ~((t_new >= lo) & (t_new <= hi))
        t_new = np.where(bad, 0.5 * (lo + hi), t_new)
        converged = (~bad & (np.abs(t_new - t) < 1e-14)) | (hi - lo < 1e-15)
        t = t_new
        if converged.all():
            break
    return t
