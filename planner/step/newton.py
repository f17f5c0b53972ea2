"""The numpy refinement of a step's foothold (``solver.foot_solver: newton``, the default):
safeguarded Newton steps on the step's score, per terrain piece in reach, from that piece's
best grid point (docs/math.md section 6).

The score is the one the grid minimises, evaluated by the same landscape
(:func:`~planner.step.landscape.cost_landscape`: the same cost, transition and limits): each
iteration evaluates a three-point stencil ``u - δ, u, u + δ`` on every piece still refined, all
pieces in one batch, and takes the Newton step of its central differences. The first ``u`` is
the minimum of a polynomial through the piece's grid scores around its best candidate; the
search stays inside the bracket of that candidate's neighbours (shrunk by the sign of each
derivative), falls back to bisection where the score is not convex or a stencil point is
infeasible, and keeps the best feasible point it evaluated, so it never ends worse than the
grid point it starts from. As with Ipopt (:func:`~planner.step.refine.nlp_search`), the refined
foot replaces the grid's only if it scores better by more than the step's tie tolerance.
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass

import numpy as np

from ..geometry.path import ComPath
from ..geometry.polynomial import (interpolating_polynomial, polynomial_derivative,
                                   polynomial_value, real_roots)
from ..geometry.terrain import Terrain
from .grid import GridResult
from .landscape import Landscape, cost_landscape
from .model import StepModel
from .refine import CandidateRows, NlpResult, curvature_margin, starting_points
from .select import score, tie_tolerance

#: Half-width of the difference stencil, as a fraction of the grid spacing around the start
#: (1e-5 m on a 5 mm grid): the score is exact to about 1e-11 relative, so the derivative's
#: rounding moves the Newton point by about 1e-9 m, and the stencil's truncation by about 1e-10 m.
STENCIL = 2e-3
#: Batched evaluations per step at most.
MAX_ITER = 10
#: [m] A Newton step shorter than this ends a piece's refinement.
XTOL = 1e-9
#: A piece's refinement also ends when the Newton model predicts a gain below this fraction
#: of the step's tie tolerance (a gain the selection could not use).
GAIN_FRACTION = 1e-3
#: The first batch also evaluates the bracket between the start's grid neighbours at this many
#: points per grid interval (the score can dip between grid points, e.g. where the transition
#: moves to another crossing of the phase curves).
SCAN = 8
#: Grid scores around the start the first polynomial goes through (its degree is one less).
START_SAMPLES = 5


@dataclass
class _Piece:
    """One terrain piece being refined."""

    xa: float            # the piece's x-range [m]
    xb: float
    slope: float
    intercept: float
    lo: float            # bracket of the optimum [m]
    hi: float
    u: float             # next stencil centre [m]
    delta: float         # stencil half-width [m]
    best_x: float        # best feasible point so far (the grid's at first)
    best_score: float
    best_at: tuple[Landscape, int] | None = None   # where it was evaluated (None: the grid)
    status: str = "Max_Iterations"
    done: bool = False


def _clamp(x: float, lo: float, hi: float) -> float:
    """``x`` clipped to ``[lo, hi]``, as a float (np.clip costs microseconds on scalars)."""
    return float(min(max(x, lo), hi))


def _median_of(values: list[float]) -> float:
    """``numpy.median`` of Python floats (no NaN among them), the same number: the middle of
    the sorted values, or the mean of the middle two, summed from 0 as numpy's mean sums."""
    a = sorted(values)
    m = len(a) // 2
    return 0.0 + a[m] if len(a) % 2 else (0.0 + a[m - 1] + a[m]) / 2


def start_point(xs: np.ndarray, scores: np.ndarray, j: int, lo: float, hi: float) -> float:
    """The first stencil centre: the minimum over ``[lo, hi]`` of the polynomial through the
    feasible grid scores nearest candidate ``j`` (up to :data:`START_SAMPLES`, consecutive, on
    the piece), or the candidate itself with fewer than three."""
    n = len(xs)
    finite = np.isfinite(scores).tolist()
    a = b = j
    while b - a + 1 < START_SAMPLES:
        grow = False
        if a > 0 and finite[a - 1]:
            a, grow = a - 1, True
        if b - a + 1 < START_SAMPLES and b < n - 1 and finite[b + 1]:
            b, grow = b + 1, True
        if not grow:
            break
    if b - a < 2:
        return float(xs[j])
    x, s = xs[a:b + 1].tolist(), scores[a:b + 1].tolist()
    x_j, s_j = float(xs[j]), float(scores[j])
    h = _median_of([v - u for u, v in zip(x[:-1], x[1:])])
    t = [(v - x_j) / h for v in x]
    f = [v - s_j for v in s]
    scale = max(abs(v) for v in f) or 1.0
    coef = interpolating_polynomial(t, [v / scale for v in f])
    t_lo, t_hi = (lo - x_j) / h, (hi - x_j) / h
    trial = [0.0, t_lo, t_hi] + real_roots(polynomial_derivative(coef), t_lo, t_hi)
    values = [polynomial_value(coef, u) for u in trial]
    return x_j + h * trial[values.index(min(values))]


def newton_search(path: ComPath, terrain: Terrain, back, v_back: float, v_front: float,
                  model: StepModel, grid: GridResult, progress_weight: float = 0.0,
                  prune: bool = True) -> NlpResult:
    """Safeguarded Newton steps per terrain piece in reach, from that piece's best grid point.

    The pieces searched and the pruning are Ipopt's (:func:`~planner.step.refine.nlp_search`);
    the best point found replaces the grid choice only if it is feasible and scores better by
    more than the step's tie tolerance. ``iterations`` counts the batched landscape
    evaluations, ``solves`` the pieces refined; each piece's status is ``Converged`` (the step
    fell below :data:`XTOL`, or the predicted gain below the tolerance), ``Bound`` (the optimum
    is an end of the piece) or ``Max_Iterations``.
    """
    started = time.perf_counter()
    back = np.asarray(back, float)
    land = grid.landscape
    xs_all = land.feet[:, 0]
    all_scores = score(land.cost, xs_all - back[0], progress_weight)
    grid_score = score(grid.cost, grid.foot[0] - back[0], progress_weight)
    margin = curvature_margin(all_scores) if prune else np.inf
    gain_needed = tie_tolerance(all_scores)
    back_slope = float(terrain.slope(back[0]))
    pieces: list[_Piece] = []
    rows_of = CandidateRows(xs_all)
    for xa, xb, slope, intercept, k in starting_points(terrain, back, land, model, all_scores,
                                                       grid_score + margin, rows_of):
        inside = rows_of(xa, xb)
        j = int(np.searchsorted(inside, k))
        xs = xs_all[inside]
        sc = np.where(land.feasible[inside], all_scores[inside], np.nan)
        listed = xs.tolist()
        lo = listed[j - 1] if j > 0 else xa
        hi = listed[j + 1] if j < len(listed) - 1 else xb
        spacing = _median_of([b - a for a, b in zip(listed, listed[1:])]) if len(listed) > 1 \
            else xb - xa
        delta = min(STENCIL * spacing, 0.25 * (xb - xa))
        u = start_point(xs, sc, j, lo, hi)
        # Even where the polynomial's minimum is the grid point on a bound, one stencil looks:
        # the score can dip between the bound and its grid neighbour.
        pieces.append(_Piece(xa, xb, slope, intercept, lo, hi, u, delta, float(xs[j]),
                             float(all_scores[k])))
    iterations = 0
    for it in range(MAX_ITER):
        active = [p for p in pieces if not p.done]
        if not active:
            break
        xs, feet, starts = [], [], []        # (a batch's few numbers: Python floats)
        for p in active:
            c = _clamp(p.u, p.xa + p.delta, p.xb - p.delta)
            pts = [c - p.delta, c, c + p.delta]
            if it == 0:     # the first batch also scans the bracket between the grid points
                pts += [x for x in _linspace(p.lo, p.hi, 2 * SCAN + 1)[1:-1]
                        if abs(x - p.best_x) > p.delta]
            starts.append(len(xs))
            xs += pts
            feet += [(x, p.slope * x + p.intercept) for x in pts]
        starts.append(len(xs))
        x_arr = np.array(xs)
        trial = cost_landscape(path, back, np.array(feet), v_back, v_front, model,
                               back_slope=back_slope,
                               front_slopes=np.asarray(terrain.slope(x_arr), float).reshape(-1))
        iterations += 1
        values = score(trial.cost, x_arr - back[0], progress_weight)
        values = np.where(trial.feasible & np.isfinite(values), values, np.inf).tolist()
        for p, a, b in zip(active, starts[:-1], starts[1:]):
            _step(p, xs[a:b], values[a:b], trial, a, gain_needed)
    best, best_at, improved, status = None, None, False, "Not_Run"
    for p in pieces:
        if p.best_at is not None and p.best_score < grid_score - gain_needed and \
                (best is None or p.best_score < best.best_score):
            best, improved = p, True
    if best is not None:
        row_land, row = best.best_at
        foot = row_land.feet[row]
        cost = float(row_land.cost[row])
        status, best_at = best.status, (row_land, row, None)
    else:
        foot, cost = grid.foot, float(grid.cost)
        statuses = [p.status for p in pieces]
        if statuses:
            status = next((s for s in statuses if s != "Max_Iterations"), statuses[0])
    return NlpResult(np.asarray(foot, float), cost, status, time.perf_counter() - started,
                     len(pieces), iterations, improved, tuple(p.status for p in pieces),
                     "newton", best_at)


def _linspace(lo: float, hi: float, num: int) -> list[float]:
    """``numpy.linspace(lo, hi, num)`` as Python floats (the same numbers: ``lo + i * step``,
    the last point ``hi``)."""
    step = (hi - lo) / (num - 1)
    return [lo + i * step for i in range(num - 1)] + [hi]


def _step(p: _Piece, xs: list[float], f: list[float], trial: Landscape, first_row: int,
          gain_needed: float) -> None:
    """One Newton step of piece ``p`` from its stencil (the first three of ``xs``: centre
    ``c - δ, c, c + δ``; then any scan points), scores ``f`` (infinite where infeasible or
    not finite) at the rows of ``trial`` from ``first_row`` on."""
    i = f.index(min(f))      # the first of the batch's best, as a scan in order finds
    if f[i] < p.best_score:
        p.best_x, p.best_score, p.best_at = xs[i], f[i], (trial, first_row + i)
    d, c = p.delta, xs[1]
    if len(xs) > 3:       # a scan: the bracket closes around the best point of the batch
        pts = sorted([p.lo, p.hi] + xs)
        m = bisect.bisect_left(pts, p.best_x)
        p.lo, p.hi = pts[max(m - 1, 0)], pts[min(m + 1, len(pts) - 1)]
        if abs(p.best_x - c) > d + XTOL:   # found away from the stencil: look there next
            p.u = p.best_x
            return
        f = f[:3]
    if not math.isfinite(f[1]):        # the centre is infeasible: back towards the best point
        if c > p.best_x:
            p.hi = min(p.hi, c)
        else:
            p.lo = max(p.lo, c)
        u = 0.5 * (c + p.best_x)
    elif not (math.isfinite(f[0]) and math.isfinite(f[2])):   # one side infeasible
        side = -1.0 if math.isfinite(f[0]) else 1.0          # towards the feasible side
        if side < 0:
            p.hi = min(p.hi, c + d)
        else:
            p.lo = max(p.lo, c - d)
        if side * (f[1 + int(side)] - f[1]) < 0:   # the score falls away from the limit
            u = _clamp(c + side * max(4 * d, 0.5 * abs(p.hi - p.lo)), p.lo, p.hi)
        else:         # it rises: the constrained optimum lies within δ, halve the stencil
            p.delta = 0.5 * d
            u = c
            if p.delta < XTOL:
                p.status, p.done = "Converged", True
        p.u = u
        return
    else:
        g = (f[2] - f[0]) / (2 * d)
        H = (f[2] - 2 * f[1] + f[0]) / (d * d)
        if g > 0:
            p.hi = min(p.hi, c)
        elif g < 0:
            p.lo = max(p.lo, c)
        if H > 0:
            u = c - g / H
            gain = 0.5 * g * g / H
        else:                          # not convex: bisect towards the lower side
            u = 0.5 * (c + (p.lo if g > 0 else p.hi))
            gain = math.inf
        if gain < GAIN_FRACTION * gain_needed:
            p.status, p.done = "Converged", True
    u = _clamp(u, p.lo, p.hi)
    nxt = _clamp(u, p.xa + d, p.xb - d)    # where the next stencil would sit
    if p.done:
        pass
    elif abs(nxt - c) < XTOL:        # no move left: an end of the piece, or converged
        near_end = min(abs(u - p.xa), abs(u - p.xb)) <= d
        p.status, p.done = ("Bound" if near_end and abs(u - c) >= XTOL else "Converged"), True
    p.u = u
