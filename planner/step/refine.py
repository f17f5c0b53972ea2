"""Continuous refinement of a step's foothold, per terrain piece in reach from that piece's best
grid point (docs/math.md section 6): what both refinements share (the pieces searched, the
pruning, the result) and the Ipopt one, the reference (:func:`nlp_search`); the numpy one is
:func:`planner.step.newton.newton_search`."""

from __future__ import annotations

import bisect
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from ..geometry.path import ComPath
from ..geometry.terrain import Terrain
from ..model.limits import CandidateLimit, Candidates
from .grid import GridResult
from .landscape import Landscape, cost_landscape
from .model import StepModel
from .select import TIE_TOL, score, tie_tolerance

if TYPE_CHECKING:     # casadi loads only with the Ipopt refinement
    from .foot_nlp import FootholdNLP


#: Ipopt statuses of a converged solve. "Search_Direction_Becomes_Too_Small" is Ipopt's report
#: of a point it cannot improve at machine precision (here: an optimum on a bound of the
#: foot's piece, the window's minimum step); every optimum is re-evaluated by the numpy
#: landscape before it is used, whatever its status.
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Search_Direction_Becomes_Too_Small")
#: Statuses of a converged Newton refinement (:mod:`planner.step.newton`): the step fell below
#: the resolution, or the optimum is a bound of the piece.
NEWTON_SUCCESS = ("Converged", "Bound")


@dataclass(frozen=True)
class NlpResult:
    """The continuous refinement of one step: the best of the per-terrain-piece solves."""

    foot: np.ndarray
    cost: float
    status: str
    seconds: float
    solves: int
    iterations: int
    improved: bool       # the refined foot is used (better than the grid's, verified)
    statuses: tuple[str, ...] = ()   # the status of every per-piece solve
    solver: str = "ipopt"            # which refinement (FOOT_SOLVERS)
    #: Where the numpy landscape evaluated the chosen foot, with the step's model:
    #: ``(landscape, row, slope used)`` (slope None: the terrain's), or None when the grid's
    #: foot stands (its row of the grid's). :meth:`chosen_landscape` takes that row, for the
    #: step's exact record to reuse.
    evaluated: tuple[Landscape, int, float | None] | None = field(default=None, repr=False,
                                                                    compare=False)

    @property
    def succeeded(self) -> bool:
        """At least one per-piece solve converged."""
        ok = SUCCESS if self.solver == "ipopt" else NEWTON_SUCCESS
        return any(s in ok for s in self.statuses)

    def chosen_landscape(self, terrain: Terrain, grid: GridResult) -> Landscape | None:
        """The chosen foot's one-candidate landscape (:func:`chosen_row` of
        :attr:`evaluated`; ``grid``: the grid search this refinement started from)."""
        return chosen_row(terrain, grid, self.evaluated)


def searched_pieces(terrain: Terrain, back, land, model: StepModel, lo: float, hi: float):
    """The linear terrain pieces the NLP searches, as ``(x_a, x_b, slope, intercept)``.

    The step window and no-step zones bound the terrain pieces themselves. A user's candidate
    limits (``model.extra_limits``) can reject parts of a piece the NLP cannot see: each piece
    is then cut into the runs of consecutive grid candidates they all accept, and a run's
    extent bounds the search (a rejected band narrower than the grid spacing can still catch an
    NLP optimum: the landscape check that follows rejects it then, and the grid choice stands).
    """
    pieces = terrain.pieces_in(lo, hi, exclude_no_step=True)
    extra = [lim for lim in model.extra_limits if isinstance(lim, CandidateLimit)]
    if not extra:
        return pieces
    xs = land.feet[:, 0]
    ok = np.ones(len(xs), bool)
    for lim in extra:
        ok &= lim.candidate_ok(Candidates(np.asarray(back, float), land.feet))
    runs = []
    for xa, xb, slope, intercept in pieces:
        inside = np.flatnonzero((xs >= xa - 1e-12) & (xs <= xb + 1e-12))
        start = None
        for k in list(inside) + [None]:
            if k is not None and ok[k]:
                start = k if start is None else start
                last = k
                continue
            if start is not None:
                runs.append((float(xs[start]), float(xs[last]), slope, intercept))
                start = None
    return runs


def curvature_margin(scores: np.ndarray) -> float:
    """How far below its best sample a smooth score can dip between grid samples.

    Between samples h apart a function with :math:`|f''| \\le K` lies at most
    :math:`K h^2 / 8` below the smaller neighbour; ``K h^2`` is estimated by the largest second
    difference of consecutive finite scores (kinks at terrain vertices only enlarge it), and a
    safety factor of 4 gives ``max |Δ² score| / 2``. Infinite when fewer than 3 samples.
    """
    d2 = np.abs(np.diff(np.asarray(scores, float), 2))
    d2 = d2[np.isfinite(d2)]
    return 0.5 * float(d2.max()) if len(d2) else np.inf


def nlp_search(nlp: FootholdNLP, path: ComPath, terrain: Terrain, back, v_back: float,
               v_front: float, model: StepModel, grid: GridResult,
               progress_weight: float = 0.0, prune: bool = True) -> NlpResult:
    """Ipopt per terrain piece in reach, warm-started at that piece's best grid point.

    With ``prune``, a piece is skipped when its best grid score exceeds the grid's best by more
    than :func:`curvature_margin` of the step's scores: its continuous optimum cannot beat the
    grid then (under that curvature bound), so a solve would only confirm the grid choice.
    Each NLP optimum is re-evaluated by the numpy landscape (an independent implementation);
    it replaces the grid choice only if it is feasible there and scores better by more than
    the step's tie tolerance (:func:`~planner.step.select.tie_tolerance`).
    """
    started = time.perf_counter()
    back = np.asarray(back, float)
    land = grid.landscape
    steps = land.feet[:, 0] - back[0]
    best_score = score(grid.cost, grid.foot[0] - back[0], progress_weight)
    best = (grid.foot, grid.cost, best_score)
    statuses, iterations, solves, improved = [], 0, 0, False
    best_status = "Not_Run"
    back_slope = float(terrain.slope(back[0]))
    all_scores = score(land.cost, steps, progress_weight)
    margin = curvature_margin(all_scores) if prune else np.inf
    # Ipopt converges relative to the best score's magnitude; an NLP foothold must beat the
    # grid's by more than the tie tolerance (a smaller gain is not resolved by the method).
    objective_scale = 1.0 / max(abs(best_score), TIE_TOL)
    gain_needed = tie_tolerance(all_scores)
    solutions, slopes = [], []
    for xa, xb, slope, intercept, k in starting_points(terrain, back, land, model, all_scores,
                                                       best_score + margin):
        sol = nlp.solve(path, back, v_back, v_front, (slope, intercept), (xa, xb),
                        warm_x=float(land.feet[k, 0]), warm_tp=float(land.transitions.x[k]),
                        back_slope=back_slope, progress_weight=progress_weight,
                        limits=model.limits, objective_scale=objective_scale)
        solves += 1
        iterations += sol.iterations
        statuses.append(sol.status)
        if np.all(np.isfinite(sol.foot)):
            # the foot's path coordinate is bounded exactly; its x can round past the piece
            x = float(np.clip(sol.foot[0], xa, xb))
            sol = replace(sol, foot=np.array([x, slope * x + intercept]))
            solutions.append(sol)
            slopes.append(slope)
    chosen = None
    if solutions:   # one batched landscape checks every per-piece optimum
        feet = np.array([sol.foot for sol in solutions])
        check = cost_landscape(path, back, feet, v_back, v_front, model,
                               back_slope=back_slope, front_slopes=np.array(slopes))
        for i, sol in enumerate(solutions):
            if not check.feasible[i]:
                continue
            new_score = score(check.cost[i], sol.foot[0] - back[0], progress_weight)
            if new_score < best[2] - gain_needed:
                best = (sol.foot, float(check.cost[i]), new_score)
                improved = True
                best_status = sol.status
                chosen = (check, i, slopes[i])
    if improved:
        status = best_status
    elif not statuses:
        status = "Not_Run"
    else:   # the grid point stands: report the best any solve achieved
        status = next((s for s in statuses if s in SUCCESS), statuses[0])
    return NlpResult(np.asarray(best[0], float), float(best[1]), status,
                     time.perf_counter() - started, solves, iterations, improved, tuple(statuses),
                     "ipopt", chosen)


def starting_points(terrain: Terrain, back, land: Landscape, model: StepModel, scores,
                    worst: float, rows_of: CandidateRows | None = None):
    """The pieces a refinement searches, each with its best grid candidate, as
    ``(x_a, x_b, slope, intercept, k)``: the :func:`searched_pieces` of the step window longer
    than 1e-9 m holding a feasible candidate whose score (``scores``, per candidate) is at most
    ``worst`` (the pruning: the grid's best plus the :func:`curvature_margin`); ``k`` is the
    first of the piece's feasible candidates of least score. ``rows_of``: the landscape's
    :class:`CandidateRows`, when the caller has them."""
    back = np.asarray(back, float)
    lo, hi = back[0] + model.step_length[0], back[0] + model.step_length[1]
    pieces = [p for p in searched_pieces(terrain, back, land, model, lo, hi)
              if p[1] - p[0] >= 1e-9]
    if not pieces:
        return []
    rows_of = CandidateRows(land.feet[:, 0]) if rows_of is None else rows_of
    masked = np.where(land.feasible, scores, np.inf)
    out = []
    for piece in pieces:
        rows = rows_of(piece[0], piece[1])
        if len(rows) and land.feasible[rows].any():
            k = int(rows[int(np.argmin(masked[rows]))])
            if not masked[k] > worst:
                out.append(piece + (k,))
    return out


class CandidateRows:
    """The rows of a landscape's candidates on a terrain piece, from their x [m]: the
    candidates within 1e-12 m of the piece ``[x_a, x_b]``, in order (a grid's candidates
    ascend: found by bisection; any other order by comparing each)."""

    def __init__(self, x: np.ndarray):
        self.x = x
        self.listed = x.tolist()
        self.ascending = all(a < b for a, b in zip(self.listed, self.listed[1:]))

    def __call__(self, xa: float, xb: float) -> np.ndarray:
        if self.ascending:
            return np.arange(bisect.bisect_left(self.listed, xa - 1e-12),
                             bisect.bisect_right(self.listed, xb + 1e-12))
        return np.flatnonzero((self.x >= xa - 1e-12) & (self.x <= xb + 1e-12))


def chosen_row(terrain: Terrain, grid: GridResult, chosen) -> Landscape | None:
    """The chosen foot's one-candidate landscape: the refined foot's row of the landscape that
    checked it (``chosen``: ``(landscape, row, slope used)``, or None when the grid's foot
    stands: its row of the grid's). None when the terrain would give the foot another slope
    than the one it was evaluated with (a foot on a vertex) or rejects it: the record then
    evaluates it afresh."""
    land, row, slope = (grid.landscape, grid.index, None) if chosen is None else chosen
    if row is None:
        return None
    x = float(land.feet[row, 0])
    if slope is not None and float(terrain.slope(x)) != float(slope):
        return None
    if not bool(np.all(terrain.allowed(x))):
        return None
    return land.take(slice(row, row + 1))
