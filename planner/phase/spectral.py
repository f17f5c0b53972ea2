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


@dataclass(frozen=True, eq=False)
class Panel:
    """Nodes, cumulative-integration matrix and quadrature weights on [-1, 1].

    ``t`` ascends from -1 to 1 (``unit`` is ``0.5 (t + 1)``, the same nodes on [0, 1]);
    ``(Q @ f)[i]`` approximates the integral of f from -1 to
    ``t[i]``; ``weights @ f`` the integral over [-1, 1] (Clenshaw-Curtis); ``to_cheb @ f`` the
    Chebyshev coefficients of the interpolant.
    """

    n: int
    t: np.ndarray = field(repr=False)
    Q: np.ndarray = field(repr=False)
    weights: np.ndarray = field(repr=False)
    bary: np.ndarray = field(repr=False)
    to_cheb: np.ndarray = field(repr=False)
    unit: np.ndarray = field(repr=False)    # the nodes on [0, 1]: 0.5 (t + 1)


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
    for arr in (weights, unit):
        arr.flags.writeable = False
    return Panel(n=n, t=t, Q=integ, weights=weights, bary=bary, to_cheb=to_coef, unit=unit)


#: Rows per matrix product in :func:`row_products`: OpenBLAS runs a product of more than about
#: 650 rows by a 20 x 20 matrix on several threads, which on a shared machine costs more than
#: it saves; 512 rows keep it on one thread at full speed.
PRODUCT_ROWS = 512


def row_products(rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``rows @ matrix`` for rows (m, n) and a small matrix (n, k), in blocks of at most
    :data:`PRODUCT_ROWS` rows of at least 2 (a stacked product (..., P, n) @ (n, k) runs one
    small product per leading index, several times slower; one row alone takes another
    kernel, whose rounding differs)."""
    m = len(rows)
    if m <= PRODUCT_ROWS + 1:
        return rows @ matrix
    out = np.empty((m, matrix.shape[1]))
    starts = list(range(0, m, PRODUCT_ROWS))
    if m - starts[-1] == 1:
        starts.pop()
    for a, b in zip(starts, starts[1:] + [m]):
        np.matmul(rows[a:b], matrix, out=out[a:b])
    return out


def cumulative(values: np.ndarray, widths: np.ndarray, pan: Panel) -> np.ndarray:
    """Cumulative integral over consecutive panels.

    Parameters
    ----------
    values
        Integrand at the nodes, shape (..., P, n): P panels in order of integration.
    widths
        Signed width of each panel in the integration variable, shape (..., P).

    Returns
    -------
    The integral from the start of the first panel to every node, shape (..., P, n).
    """
    n = values.shape[-1]
    # (in place on the fresh product: the same numbers as 0.5 w * (Q f) + offsets)
    local = row_products(values.reshape(-1, n), pan.Q.T).reshape(values.shape)
    local *= 0.5 * widths[..., None]
    totals = local[..., -1]
    offsets = np.cumsum(totals, axis=-1) - totals
    local += offsets[..., None]
    return local


def interpolate(values: np.ndarray, t: np.ndarray, pan: Panel) -> np.ndarray:
    """Barycentric interpolation of node ``values`` (..., n) at local ``t`` (...) in [-1, 1]."""
    diff = t[..., None] - pan.t
    exact = np.abs(diff) < 1e-14
    hit = bool(exact.any())            # t on a node: its value there (rare)
    if hit:
        diff = np.where(exact, 1.0, diff)
    ratio = pan.bary / diff
    result = (ratio * values).sum(-1) / ratio.sum(-1)
    if hit:
        result = np.where(exact.any(-1), (values * exact).sum(-1), result)
    return result


def chebyshev_derivative(coef: np.ndarray) -> np.ndarray:
    """The Chebyshev series (n - 1, ...) of the derivative of series ``coef`` (n, ...):
    ``numpy.polynomial.chebyshev.chebder``'s recurrence, operation for operation (the same
    numbers, bit for bit), with its two independent chains (odd and even degrees) stepped
    together, one pair of rows per step."""
    c = np.array(coef, dtype=float, order="C")      # a copy: the recurrence updates it
    n = len(c) - 1
    der = np.empty((n,) + c.shape[1:])
    for a, j, twice, degree, less_two in _derivative_steps(n, c.ndim):
        der[a - 1:j] = twice * c[a:j + 1]                   # der[k - 1] = (2 k) c[k]
        c[a - 2:j - 1] += (degree * c[a:j + 1]) / less_two  # c[k - 2] += (k c[k]) / (k - 2)
    if n > 1:
        der[1] = 4 * c[2]
    der[0] = c[1]
    return der


@lru_cache(maxsize=32)
def _derivative_steps(n: int, ndim: int) -> tuple:
    """chebder's steps ``k = n .. 3`` in pairs ``(k, k - 1)`` (or ``k = 3`` alone) as
    ``(a, j, 2 k, k, k - 2)``: the rows ``a .. j`` and their factors, shaped to broadcast over
    coefficients of ``ndim`` dimensions."""
    steps, j = [], n
    while j >= 3:
        a = j - 1 if j >= 4 else j
        k = np.arange(a, j + 1, dtype=float).reshape((-1,) + (1,) * (ndim - 1))
        factors = (2 * k, k, k - 2)
        for f in factors:
            f.flags.writeable = False
        steps.append((a, j) + factors)
        j = a - 1
    return tuple(steps)


def clenshaw(rows, x):
    """The Chebyshev series with coefficient rows ``rows`` (a sequence of at least two arrays,
    each broadcasting with ``x``) at ``x``: ``numpy.polynomial.chebyshev.chebval(x, c,
    tensor=False)``'s Clenshaw recursion, operation for operation (the same numbers, bit for
    bit), on rows split once (a series evaluated many times, as in :func:`root`)."""
    x2 = 2 * x
    c0, c1 = rows[-2], rows[-1]
    for row in rows[-3::-1]:
        c0, c1 = row - c1, c0 + c1 * x2
    return c0 + c1 * x


def root(values: np.ndarray, lo: np.ndarray, hi: np.ndarray, pan: Panel,
         max_iter: int = 30) -> np.ndarray:
    """The root in [lo, hi] of the interpolant of node ``values`` (B, n), one per row.

    The interpolant must change sign on the bracket (``f(lo) < 0 <= f(hi)`` or the reverse).
    Newton on its Chebyshev series from the secant guess, each step kept inside the shrinking
    bracket (bisection otherwise): quadratic convergence to rounding in a few steps, where
    plain bisection needs about 50 evaluations.
    """
    coef = row_products(values, pan.to_cheb.T).T              # (n, B) Chebyshev coefficients
    B = coef.shape[1]
    # f and f' in one Clenshaw pass: the derivative's series with a zero leading coefficient
    # (a zero adds nothing to Clenshaw's sums, so each value is its own series' to the bit).
    both = np.empty((len(coef), 2 * B))
    both[:, :B] = coef
    both[:-1, B:] = chebyshev_derivative(coef)
    both[-1, B:] = 0.0
    both = list(both)                                           # n rows (2B,)
    f_ends = clenshaw(list(np.hstack([coef, coef])), np.concatenate([lo, hi]))
    f_lo, f_hi = f_ends[:B], f_ends[B:]
    rising = f_hi >= f_lo
    denom = f_hi - f_lo
    t = np.where(denom != 0, lo - f_lo * (hi - lo) / np.where(denom != 0, denom, 1.0),
                 0.5 * (lo + hi))
    t = np.minimum(np.maximum(t, lo), hi)                       # np.clip(t, lo, hi)
    for _ in range(max_iter):
        fd = clenshaw(both, np.concatenate([t, t]))
        f, df = fd[:B], fd[B:]
        below = (f < 0) == rising                               # the root lies above t
        lo = np.where(below, t, lo)
        hi = np.where(below, hi, t)
        step = np.divide(f, df, out=np.zeros(B), where=(df != 0) & (f != 0))
        t_new = t - step
        bad = ~((t_new >= lo) & (t_new <= hi))
        t_new = np.where(bad, 0.5 * (lo + hi), t_new)
        converged = (~bad & (np.abs(t_new - t) < 1e-14)) | (hi - lo < 1e-15)
        t = t_new
        if converged.all():
            break
    return t
