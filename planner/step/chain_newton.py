"""A chain of footholds refined by Newton steps on the exact total cost (the structured local
solver of the ``nlp`` planner, docs/chain_newton.md).

With the CoM path and the apex velocities fixed, step k's cost depends on its back and front
footholds only, so the total ``S(x) = sum_k c_k(x_k, x_{k+1})`` over the footholds after F0 has
a tridiagonal Hessian. Each iteration evaluates every step's cost on a six-point stencil
(central differences of the gradient, the two second derivatives and the mixed one: one
batched evaluation of the caller's), and solves the Newton system on the working set of the
linear constraints (each foothold's x-range on its terrain piece, the step window between
neighbours) with tridiagonal LDL^T solves (:func:`solve_tridiagonal`), O(n) per
right-hand side. A trial point is evaluated exactly (every limit of the caller's model);
one that is infeasible or not lower is halved back towards the current point. The answer is
never worse than the start: the start is the first point accepted.

The caller gives ``evaluate(k, xb, xf) -> cost`` (arrays (m,)): the cost of step ``k``
(0-based, from foothold k to k+1, foothold 0 being F0) with its back foot at ``xb`` and its
front foot at ``xf`` on their pieces' lines, NaN where infeasible. Pure numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

#: Half-width of the difference stencil [m]: the exact cost is resolved to about 1e-11
#: relative, so the gradient's rounding is about 1e-11 S / h and the truncation about
#: h^2 S''' / 6, both far below what moves a foothold by a micrometre.
STENCIL = 2e-5
#: Newton iterations (stencil evaluations) at most.
MAX_ITER = 12
#: Halvings of a trial step at most.
MAX_HALVINGS = 10
#: Armijo's sufficient-decrease fraction of the predicted decrease.
ARMIJO = 1e-4
#: A foothold move shorter than this [m] (the largest of a Newton step) is convergence.
XTOL = 1e-9
#: A constraint's multiplier below ``-LAMBDA_TOL * (1 + |g|)`` releases it.
LAMBDA_TOL = 1e-9
#: A constraint whose excess is below this [m] counts as active where the start lies on it.
ACTIVE_TOL = 1e-12

Evaluate = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Chain:
    """The linear constraints of a chain of ``n`` footholds after F0 (x [m]).

    ``first_x`` is F0's x (fixed); ``bounds`` (n, 2) each foothold's x-range (its terrain
    piece, the goal); ``step_length`` (lo, hi) the step window between neighbours.
    """

    first_x: float
    bounds: np.ndarray
    step_length: tuple[float, float]

    @property
    def n(self) -> int:
        return len(self.bounds)

    def rows(self) -> list[tuple[int, int, float, float]]:
        """Every constraint as ``(k, j, s, b)``: ``s (x_k - x_j) >= b`` (``j`` -1: ``s x_k >=
        b``), with foothold indices 0-based after F0."""
        lo, hi = (float(v) for v in self.step_length)
        out = []
        for k in range(self.n):
            a, b = (float(v) for v in self.bounds[k])
            if k == 0:     # the step from F0 is a bound on the first foothold
                a, b = max(a, self.first_x + lo), min(b, self.first_x + hi)
            out += [(k, -1, 1.0, a), (k, -1, -1.0, -b)]
            if k > 0:
                out += [(k, k - 1, 1.0, lo), (k, k - 1, -1.0, -hi)]
        return out


class Rows:
    """A chain's constraint rows (:meth:`Chain.rows`) as arrays, for the ratio test."""

    def __init__(self, rows):
        self.list = list(rows)
        self.k = np.array([r[0] for r in rows], int)
        self.j = np.array([r[1] for r in rows], int)
        self.s = np.array([r[2] for r in rows], float)
        self.b = np.array([r[3] for r in rows], float)
        self.of = {}                    # foothold -> the indices of its rows
        for i, r in enumerate(rows):
            self.of.setdefault(r[0], []).append(i)

    def rate(self, d: np.ndarray) -> np.ndarray:
        return self.s * (d[self.k] - np.where(self.j >= 0, d[np.maximum(self.j, 0)], 0.0))

    def excess(self, x: np.ndarray) -> np.ndarray:
        return self.rate(x) - self.b


@dataclass
class ChainResult:
    """The refined footholds (n,), their step costs (n,), and how the solve went."""

    x: np.ndarray
    costs: np.ndarray
    total: float
    start_total: float
    iterations: int
    evaluations: int
    status: str                     # Converged | Max_Iterations | Line_Search | Start_Infeasible
    active: list[tuple[int, int, float, float]] = field(default_factory=list)
    #: The feet frozen by each trial of the last iteration (see :func:`refine_chain`).
    freezes: list[frozenset] = field(default_factory=list)

    @property
    def improved(self) -> bool:
        return self.total < self.start_total


#: The stencil of a step, in units of the half-width: (back, front) offsets after the centre
#: (the step from F0 has a fixed back foot).
FIRST_STENCIL = ((0, 1), (0, -1))
STENCIL_POINTS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1))


def stencil(n: int):
    """Every stencil point of a chain of ``n`` steps as ``(step, db, df)`` arrays (the step's
    index and its feet's offsets in half-widths), the centres not included."""
    ks, db, df = [], [], []
    for k in range(n):
        for a, b in (FIRST_STENCIL if k == 0 else STENCIL_POINTS):
            ks.append(k), db.append(a), df.append(b)
    return np.array(ks, int), np.array(db, float), np.array(df, float)


def stencil_rows(first_x: float, x: np.ndarray, h: float = STENCIL, steps=None):
    """The stencil points :func:`derivatives` evaluates at ``x``, as ``(step, xb, xf)``
    arrays (only the ``steps`` (n,) bool given)."""
    ks, db, df = stencil(len(x))
    xe = np.concatenate([[first_x], x])
    if steps is not None:
        rows = np.asarray(steps, bool)[ks]
        ks, db, df = ks[rows], db[rows], df[rows]
    return ks, xe[ks] + h * db, xe[ks + 1] + h * df


def point_rows(first_x: float, x: np.ndarray):
    """Every step of the chain at ``x`` as ``(step, xb, xf)`` arrays."""
    xe = np.concatenate([[first_x], x])
    return np.arange(len(x)), xe[:-1], xe[1:]


def derivatives(evaluate: Evaluate, first_x: float, x: np.ndarray, center: np.ndarray,
                h: float = STENCIL, steps: np.ndarray | None = None):
    """The total's gradient (n,), the Hessian's diagonal (n,) and super-diagonal (n-1,) at
    ``x`` by central differences of the per-step costs, ``center`` (n,) being each step's cost
    at ``x`` (one evaluation of the other stencil points: 2 for the step from F0, 5 for every
    other). A second derivative whose stencil meets an infeasible point is NaN; a gradient
    entry takes the one-sided difference there (NaN without one). With ``steps`` (n,) bool only
    those steps are evaluated (the others add nothing: for footholds that do not move)."""
    n = len(x)
    ks = stencil(n)[0]
    c = np.full(len(ks), np.nan)
    rows = slice(None) if steps is None else np.asarray(steps, bool)[ks]
    c[rows] = np.asarray(evaluate(*stencil_rows(first_x, x, h, steps)), float)
    skip = np.zeros(n, bool) if steps is None else ~np.asarray(steps, bool)
    grad, diag = np.zeros(n), np.zeros(n)
    off = np.zeros(max(n - 1, 0))
    pos = 0
    for k in range(n):
        c0 = float(center[k])
        if k == 0:
            fp, fm = c[pos:pos + 2]
            pos += 2
        else:
            bp, bm, fp, fm, pp = c[pos:pos + 5]
            pos += 5
        if skip[k]:
            continue
        # the front foot of step k is foothold k (0-based after F0), its back foot k - 1
        grad[k] += _first(c0, fp, fm, h)
        diag[k] += (fp - 2 * c0 + fm) / (h * h)
        if k > 0:
            grad[k - 1] += _first(c0, bp, bm, h)
            diag[k - 1] += (bp - 2 * c0 + bm) / (h * h)
            # (one-sided: its error, about h times the third derivative, is a relative 1e-4
            # of the mixed derivative: it moves a Newton step by about as much)
            off[k - 1] = (pp - bp - fp + c0) / (h * h)
    return grad, diag, off


def _first(c0: float, cp: float, cm: float, h: float) -> float:
    """A central difference, one-sided where one side is not finite (NaN with neither)."""
    if math.isfinite(cp) and math.isfinite(cm):
        return (cp - cm) / (2 * h)
    if math.isfinite(cp):
        return (cp - c0) / h
    if math.isfinite(cm):
        return (c0 - cm) / h
    return math.nan


def filled(diag: np.ndarray, off: np.ndarray) -> np.ndarray:
    """The tridiagonal Hessian in upper banded form (2, n) with its NaN entries filled (a
    second derivative: the largest finite one in magnitude; a mixed one: 0)."""
    diag, off = np.array(diag, float), np.array(off, float)
    finite = np.abs(diag[np.isfinite(diag)])
    fill = float(finite.max()) if len(finite) and finite.max() > 0 else 1.0
    ab = np.zeros((2, len(diag)))
    ab[0, 1:] = np.where(np.isfinite(off), off, 0.0)
    ab[1] = np.where(np.isfinite(diag), diag, fill)
    return ab


def positive_definite(ab: np.ndarray, floor: float) -> np.ndarray:
    """A tridiagonal matrix (upper banded, (2, n)) made positive definite: each pivot of its
    LDL^T factorisation below ``floor`` replaced by its magnitude (at least ``floor``), the
    difference added to that diagonal entry (a modified Cholesky: where the matrix is positive
    definite with pivots above the floor it is unchanged)."""
    diag, off = ab[1], ab[0, 1:]
    out = np.array(ab, float)
    pivot = 1.0
    for i in range(len(diag)):
        d = diag[i] - (off[i - 1] ** 2 / pivot if i > 0 else 0.0)
        if not d >= floor:
            fixed = max(abs(d), floor)
            out[1, i] += fixed - d
            d = fixed
        pivot = d
    return out


def _groups(n: int, rows, frozen=()):
    """The working set's structure: the runs of footholds joined by its step-window rows (they
    move together), as ``(start, stop)`` pairs, and which runs a bound row (or a ``frozen``
    foothold) fixes."""
    joined = np.zeros(n, bool)          # joined[k]: foothold k moves with k - 1
    for k, j, _, _ in rows:
        if j >= 0:
            joined[k] = True
    starts = [k for k in range(n) if not joined[k]]
    runs = list(zip(starts, starts[1:] + [n]))
    run_of = np.repeat(np.arange(len(runs)), [b - a for a, b in runs])
    fixed = np.zeros(len(runs), bool)
    for k, j, _, _ in rows:
        if j < 0:
            fixed[run_of[k]] = True
    for k in frozen:
        fixed[run_of[k]] = True
    return runs, fixed


def equality_step(ab: np.ndarray, g: np.ndarray, rows,
                  frozen=()) -> tuple[np.ndarray, np.ndarray]:
    """The Newton step of ``min g.d + d.H.d / 2`` with every row of the working set kept
    (``A d = 0``), and its multipliers (one per row, ``g + H d = A^T lam``).

    The rows join footholds into runs that move as one (step windows) and fix runs (bounds):
    ``frozen`` footholds fix their runs too (no multiplier). The reduced Hessian over the free
    runs is tridiagonal again, made positive definite
    (:func:`positive_definite`, 1e-8 of its largest diagonal entry) and solved by its LDL^T
    factorisation (:func:`solve_tridiagonal`); the multipliers follow along each run."""
    n = len(g)
    runs, fixed = _groups(n, rows, frozen)
    free = [i for i in range(len(runs)) if not fixed[i]]
    d = np.zeros(n)
    if free:
        diag, off = ab[1], ab[0, 1:]
        m = len(free)
        red = np.zeros((2, m))
        gr = np.zeros(m)
        for q, i in enumerate(free):
            a, b = runs[i]
            red[1, q] = diag[a:b].sum() + 2.0 * off[a:b - 1].sum()
            gr[q] = g[a:b].sum()
            if q > 0 and free[q - 1] == i - 1:
                red[0, q] = off[a - 1]
        floor = 1e-8 * max(float(np.max(np.abs(red[1]))), 1e-300)
        step = solve_tridiagonal(positive_definite(red, floor), -gr)
        for q, i in enumerate(free):
            a, b = runs[i]
            d[a:b] = step[q]
    return d, multipliers(rows, g + _hess_dot(ab, d), n)


def solve_tridiagonal(ab: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``x`` with ``A x = rhs`` for a symmetric positive definite tridiagonal ``A`` in upper
    banded form (2, m) (``ab[1]`` the diagonal, ``ab[0, 1:]`` the super-diagonal), by its
    LDL^T factorisation (the Thomas algorithm, O(m); the pivots are those
    :func:`positive_definite` keeps above its floor, so no pivoting is needed)."""
    off, diag = ab[0, 1:].tolist(), ab[1].tolist()
    y = [float(v) for v in np.asarray(rhs, float)]
    m = len(diag)
    piv, mult = [diag[0]], []
    for i in range(1, m):                   # forward: L y = rhs, D's pivots
        li = off[i - 1] / piv[i - 1]
        mult.append(li)
        piv.append(diag[i] - li * off[i - 1])
        y[i] -= li * y[i - 1]
    x = [yi / di for yi, di in zip(y, piv)]
    for i in range(m - 2, -1, -1):          # back: L^T x = D^-1 y
        x[i] -= mult[i] * x[i + 1]
    return np.array(x, float)


def multipliers(rows, r: np.ndarray, n: int) -> np.ndarray:
    """The multipliers of the working set's rows from the residual ``r = g + H d`` (n,):
    ``r_k = s_k lam_k - s_{k+1} lam_{k+1} + (a bound at k)``, solved along each run from its
    ends towards its bound (from the left end where it has none)."""
    link = {k: (i, s) for i, (k, j, s, _) in enumerate(rows) if j >= 0}   # row joining k-1, k
    bound = {k: (i, s) for i, (k, j, s, _) in enumerate(rows) if j < 0}
    lam = np.zeros(len(rows))
    runs, _ = _groups(n, rows)
    for a, b in runs:
        at = next((k for k in range(a, b) if k in bound), None)
        left_end = b - 1 if at is None else at
        carry = 0.0                     # s_k lam_k of the link into k (0 at a)
        for k in range(a, left_end):    # r_k = carry - s_{k+1} lam_{k+1}
            i, s = link[k + 1]
            lam[i] = (carry - r[k]) / s
            carry = s * lam[i]
        if at is None:
            continue
        out = 0.0                       # s_{k+1} lam_{k+1} of the link out of k (0 at b-1)
        for k in range(b - 1, at, -1):  # r_k = s_k lam_k - out
            i, s = link[k]
            lam[i] = (r[k] + out) / s
            out = s * lam[i]
        i, s = bound[at]
        lam[i] = (r[at] - carry + out) / s
    return lam


def snap(rows: Rows, x: np.ndarray, active) -> np.ndarray:
    """``x`` with every row of ``active`` (indices) made to hold exactly and every other one
    pushed back inside where rounding left it out (in foothold order, so that a chain of active
    step windows is exact from F0 on)."""
    x = np.array(x, float)
    active = set(active)
    for k in range(len(x)):
        for i in rows.of.get(k, ()):
            _, j, s, b = rows.list[i]
            e = s * (x[k] - (x[j] if j >= 0 else 0.0)) - b
            if e < 0 or (i in active and e != 0):
                x[k] = b / s + (x[j] if j >= 0 else 0.0)
    return x


def refine_chain(evaluate: Evaluate, chain: Chain, x0, total: Callable[[np.ndarray], tuple],
                 h: float = STENCIL, max_iter: int = MAX_ITER, gain_tol: float = 0.0,
                 progress: Callable[[int, int], None] | None = None,
                 free: np.ndarray | None = None,
                 prefetch: Callable[[list[np.ndarray]], None] | None = None,
                 freezes: list[frozenset] = ()) -> ChainResult:
    """SQP from ``x0`` (n,) (which must satisfy the chain's constraints to
    :data:`ACTIVE_TOL`): each iteration solves the quadratic model's problem under the linear
    constraints (:func:`qp_step`, no evaluation) and searches along its step.

    ``total(x) -> (sum, costs (n,))`` evaluates a point exactly (NaN when infeasible);
    ``gain_tol`` is the predicted decrease below which the solve has converged;
    ``progress(iteration, max_iter)`` is told after each iteration; ``free`` (n,) bool: only
    those footholds move (the others' steps are not differenced).

    ``prefetch(rows)``, if given, evaluates a list of ``(step, xb, xf)`` arrays in one batch
    for ``total`` and ``evaluate`` to find later (a cache of the caller's: the same numbers in
    fewer evaluations, each of which has a fixed cost). What is likely asked next is asked
    ahead: with the start, its stencil; with each iteration's first trial, the trials the
    freezes of the last iteration led to (a full step that meets an infeasible step freezes
    that step's feet and is tried again, and the iteration after, the same feet are likely
    frozen again; ``freezes``: an earlier solve's, for the first iteration; the result's
    ``freezes`` are its last iteration's) and the stencil at the last of them, the likely
    next point.
    """
    x = np.array(x0, float)
    held = set() if free is None else {int(k) for k in np.flatnonzero(~np.asarray(free))}
    touched = None
    if free is not None:
        fr = np.asarray(free, bool)
        touched = fr | np.concatenate([[False], fr[:-1]])   # step k: footholds k - 1, k
    if prefetch is not None:
        prefetch([point_rows(chain.first_x, x), stencil_rows(chain.first_x, x, h, touched)])
    f, costs = total(x)
    evaluations = 1
    start = f
    if not math.isfinite(f):
        return ChainResult(x, costs, f, f, 0, evaluations, "Start_Infeasible")
    allr = Rows(chain.rows())
    n = chain.n
    status, W = "Max_Iterations", []
    it = 0
    freezes = list(freezes) or [frozenset()]   # the frozen sets of the last iteration's trials
    for it in range(1, max_iter + 1):
        g, diag, off = derivatives(evaluate, chain.first_x, x, costs, h, touched)
        g[list(held)] = 0.0
        evaluations += 1
        if not np.all(np.isfinite(g)):
            status = "Line_Search"      # a foothold with no feasible neighbour either way
            break
        ab = filled(diag, off)
        frozen: set[int] = set(held)
        solved: dict[frozenset, tuple] = {}

        def qp(fixed, ab=ab, g=g, x=x, solved=solved):
            key = frozenset(fixed)
            if key not in solved:
                solved[key] = qp_step(ab, g, allr, x, key)
            return solved[key]

        if prefetch is not None:
            guesses = [qp(set(fz) | held) for fz in freezes]
            ahead = [point_rows(chain.first_x, snap(allr, x + d, W)) for d, W in guesses]
            d, W = guesses[-1]
            if -(g @ d + 0.5 * d @ _hess_dot(ab, d)) > gain_tol:     # not the last iteration
                ahead.append(stencil_rows(chain.first_x, snap(allr, x + d, W), h, touched))
            prefetch(ahead)
        freezes = []
        for _ in range(n + 1):   # a full step onto an infeasible step freezes its feet
            freezes.append(frozenset(frozen))
            d, W = qp(frozen)
            pred = -(g @ d + 0.5 * d @ _hess_dot(ab, d))
            if np.max(np.abs(d), initial=0.0) <= XTOL:
                break
            trial = snap(allr, x + d, W)
            f_t, c_t = total(trial)
            evaluations += 1
            bad = np.flatnonzero(~np.isfinite(np.asarray(c_t, float)))
            more = {int(q) for k in bad for q in (k - 1, k) if 0 <= q < n} - frozen
            if not len(bad) or not more:
                break
            frozen |= more
        if np.max(np.abs(d), initial=0.0) <= XTOL:
            status = "Converged"
            break
        # A predicted gain below the tolerance ends the solve after this step (the next
        # Newton step would predict about its square).
        last = pred <= gain_tol
        step, slope, accepted = 1.0, float(g @ d), False
        for _ in range(1 if last else MAX_HALVINGS + 1):
            if step < 1.0:
                trial = snap(allr, x + step * d, [])
                f_t, c_t = total(trial)
                evaluations += 1
            if math.isfinite(f_t) and f_t < f and f_t <= f + ARMIJO * step * slope:
                accepted = True
                break
            step *= 0.5
        if accepted:
            x, f, costs = trial, f_t, c_t
        if progress is not None:
            progress(it, max_iter)
        if last:
            status = "Converged"
            break
        if not accepted:
            status = "Line_Search"
            break
    return ChainResult(x, np.asarray(costs, float), float(f), float(start), it, evaluations,
                       status, [allr.list[i] for i in W], freezes)


def qp_step(ab: np.ndarray, g: np.ndarray, rows: Rows, x: np.ndarray, frozen=()):
    """The step ``d`` minimising ``g.d + d.H.d / 2`` with ``x + d`` inside every constraint,
    by the primal active-set method from ``d = 0`` (the working set starts with the
    constraints active at ``x``), and the working set it ends with (row indices); the
    ``frozen`` footholds do not move."""
    n = len(g)
    d = np.zeros(n)
    W = _independent(rows, np.flatnonzero(rows.excess(x) <= ACTIVE_TOL), n)
    for _ in range(4 * n + 8):
        p, lam = equality_step(ab, g + _hess_dot(ab, d), [rows.list[i] for i in W], frozen)
        if np.max(np.abs(p), initial=0.0) <= 1e-3 * XTOL:
            release = _release(W, lam, g)
            if release is None:
                break
            W.pop(release)
            continue
        alpha, block = _ratio(rows, W, x + d, p)
        if alpha >= 1.0:
            d = d + p
            continue
        d = d + alpha * p
        W.append(block)
    return d, W


def _hess_dot(ab: np.ndarray, d: np.ndarray) -> np.ndarray:
    out = ab[1] * d
    out[:-1] += ab[0, 1:] * d[1:]
    out[1:] += ab[0, 1:] * d[:-1]
    return out


def _release(W, lam: np.ndarray, g: np.ndarray):
    """The working-set row whose multiplier is most negative (beyond the tolerance), or None."""
    if not W:
        return None
    i = int(np.argmin(lam))
    return i if lam[i] < -LAMBDA_TOL * (1.0 + float(np.max(np.abs(g)))) else None


def _ratio(rows: Rows, W, x: np.ndarray, d: np.ndarray):
    """The largest step along ``d`` keeping every constraint outside the working set, and the
    one that blocks it (None: none does)."""
    rate = rows.rate(d)
    falling = rate < -1e-15
    falling[list(W)] = False
    if not falling.any():
        return math.inf, None
    idx = np.flatnonzero(falling)
    a = np.maximum(rows.excess(x)[idx], 0.0) / -rate[idx]
    m = int(np.argmin(a))
    return float(a[m]), int(idx[m])


def _independent(rows: Rows, candidates, n: int) -> list[int]:
    """The candidate rows (in the rows' order: by foothold, its bounds before its step windows)
    kept while each is independent of the ones kept: at most one row per step window between
    neighbours and one bound per run of footholds they join (the rows of a chain are
    independent exactly then). One pass: a run grows only by its next foothold."""
    out: list[int] = []
    run_bound = False          # the run ending at the foothold before has a bound kept
    k_bound, k_now, linked = False, -1, False
    for i in candidates:
        k, j, _, _ = rows.list[int(i)]
        if k != k_now:          # a new foothold: its own run, until a window joins it
            if k_now >= 0:
                run_bound = k_bound or (run_bound and linked)
            if k != k_now + 1:
                run_bound = False
            k_now, k_bound, linked = k, False, False
        if j < 0:
            if not k_bound and not (linked and run_bound):
                out.append(int(i))
                k_bound = True
        elif not linked and not (run_bound and k_bound):
            out.append(int(i))
            linked = True
    return out
