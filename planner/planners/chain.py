"""The ``nlp`` planner's default local solver: Newton on the exact total cost of dp's chain of
footholds (:mod:`planner.step.chain_newton`), each foothold moving along its terrain piece,
the CoM path and the apex velocities kept (docs/chain_newton.md).

The steps are evaluated by the landscape the planners record with (``Context.exact_model``:
exact phase, root transition, the double support solved inside every evaluation when
``gait.double_support`` > 0), batched by the path pieces they span. The step window is the
chain's linear constraint, not the evaluation's (the stencil reaches past it by micrometres).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from ..step.chain_newton import Chain, ChainResult, point_rows, refine_chain
from ..step.landscape import cost_landscape
from .common import Context, batches, first_foot, path_pieces

#: The last-but-one footholds stay this far before ``gait.goal_x`` [m].
GOAL_GAP = 1e-9
#: A foothold closer than this to a terrain piece's end [m] stands on that piece.
PIECE_TOL = 1e-12


def piece_of(pieces, x: float, slope_here: float):
    """The keep-out-free terrain piece ``(x_a, x_b, slope, intercept)`` a foothold at ``x``
    stands on (at a vertex, the one of the terrain's slope there: the right-hand piece)."""
    holding = [p for p in pieces if p[0] - PIECE_TOL <= x <= p[1] + PIECE_TOL]
    if not holding:
        return None
    same = [p for p in holding if p[2] == slope_here]
    return (same or holding)[-1]


def chain_of(ctx: Context, feet_x) -> tuple[Chain, np.ndarray] | None:
    """The chain's constraints from footholds after F0 (n,) and each foothold's terrain line
    ``(slope, intercept)`` (n, 2); None when a foothold stands on no keep-out-free piece."""
    terrain, gait = ctx.terrain, ctx.problem.gait
    x_lo, x_hi = terrain.x_range
    pieces = terrain.pieces_in(x_lo, x_hi, exclude_no_step=True)
    x = np.asarray(feet_x, float)
    n = len(x)
    lines, bounds = np.empty((n, 2)), np.empty((n, 2))
    for k, xk in enumerate(x):
        piece = piece_of(pieces, float(xk), float(terrain.slope(xk)))
        if piece is None:
            return None
        lines[k] = piece[2], piece[3]
        bounds[k] = piece[0], piece[1]
    goal = float(gait.goal_x)
    bounds[-1, 0] = max(bounds[-1, 0], goal)
    bounds[:-1, 1] = np.minimum(bounds[:-1, 1], goal - GOAL_GAP)
    bounds[:, 0] = np.minimum(bounds[:, 0], x)
    bounds[:, 1] = np.maximum(bounds[:, 1], x)
    first = first_foot(ctx.problem)
    return Chain(float(first[0]), bounds, tuple(float(v) for v in ctx.model.step_length)), lines


def step_evaluator(ctx: Context, lines: np.ndarray, v: np.ndarray):
    """``evaluate(k, xb, xf) -> cost`` of steps ``k`` (0-based: from foothold k, F0 being 0,
    to k + 1) with the feet at ``xb``, ``xf`` on their pieces' lines (F0 where k is 0), at the
    apex velocities ``v`` (n+1,); NaN where a step is infeasible."""
    path = ctx.path
    model = replace(ctx.exact_model, step_length=(-math.inf, math.inf))
    first = first_foot(ctx.problem)
    first_slope = float(ctx.terrain.slope(first[0]))
    slopes = np.concatenate([[first_slope], lines[:, 0]])
    intercepts = np.concatenate([[first[1] - first_slope * first[0]], lines[:, 1]])
    n_seg = path.n_segments

    def evaluate(ks, xb, xf) -> np.ndarray:
        ks = np.asarray(ks, int)
        zb = np.where(ks == 0, first[1], slopes[ks] * xb + intercepts[ks])
        zf = slopes[ks + 1] * xf + intercepts[ks + 1]
        backs, feet = np.column_stack([xb, zb]), np.column_stack([xf, zf])
        cost = np.full(len(ks), np.nan)
        pieces = path_pieces(path, np.concatenate([xb, xf]))
        m = len(ks)
        for rows in batches(pieces[:m], pieces[m:], n_seg):
            land = cost_landscape(path, backs[rows], feet[rows], v[ks[rows]], v[ks[rows] + 1],
                                  model, back_slope=slopes[ks[rows]],
                                  front_slopes=slopes[ks[rows] + 1], curves=False)
            ok = land.feasible
            cost[rows] = np.where(ok, land.cost, np.nan)
        return cost

    return evaluate


def refine_footholds(ctx: Context, feet_x, v, gain_tol: float, progress=None, free=None,
                     known: dict | None = None, freezes=()
                     ) -> tuple[ChainResult, np.ndarray] | None:
    """Newton on the chain from footholds ``feet_x`` (n,) at apex velocities ``v`` (n+1,),
    and the footholds (n, 2) it ends at; None when a foothold stands on no terrain piece.

    ``known`` maps ``(step, back x, front x, back line, front line)`` to the step's cost as
    evaluated here for the same ``v`` (the lines: the pieces' ``(slope,
    intercept)`` the feet are held on, which a restart from a foothold at a piece's end may
    choose otherwise): kept by the caller across solves, a restart does not evaluate again the
    steps an earlier solve had;
    ``freezes`` an earlier solve's (:func:`planner.step.chain_newton.refine_chain`)."""
    made = chain_of(ctx, feet_x)
    if made is None:
        return None
    chain, lines = made
    evaluate = step_evaluator(ctx, lines, np.asarray(v, float))
    known = {} if known is None else known     # a step's cost at its feet' x on their lines
    held = [tuple(line) for line in lines.tolist()]
    step_lines = [(None, held[0])] + list(zip(held[:-1], held[1:]))   # (back, front) of step k

    def cached(ks, xb, xf) -> np.ndarray:
        """``evaluate`` of the steps not known yet; the others as they were."""
        ks = np.asarray(ks, int)
        keys = [(k, b, f) + step_lines[k] for k, b, f in
                zip(ks.tolist(), np.asarray(xb, float).tolist(), np.asarray(xf, float).tolist())]
        new = list(dict.fromkeys(key for key in keys if key not in known))
        if new:
            nk, nb, nf = (np.array([key[i] for key in new]) for i in range(3))
            known.update(zip(new, np.asarray(evaluate(nk.astype(int), nb.astype(float),
                                                      nf.astype(float)), float).tolist()))
        return np.array([known[key] for key in keys], float)

    def total(x):
        """The total at ``x`` and each step's cost: the steps whose two feet are where an
        earlier evaluation had them are not evaluated again (a local step moves a few)."""
        costs = cached(*point_rows(chain.first_x, x))
        return float(np.sum(costs)), costs

    def prefetch(rows):
        """Every step of ``rows`` (a list of ``(step, xb, xf)``) not known yet, in one batch."""
        cached(*(np.concatenate(col) for col in zip(*rows)))

    result = refine_chain(cached, chain, feet_x, total, gain_tol=gain_tol, progress=progress,
                          free=free, prefetch=prefetch, freezes=freezes)
    x = result.x
    return result, np.column_stack([x, lines[:, 0] * x + lines[:, 1]])


#: Footholds are probed this far [m] both ways along the terrain after a solve (across a
#: terrain vertex onto the next piece too: the solve keeps each foothold on its piece).
PROBE_STEP = 1e-3
#: Solves started again from probed moves, at most.
RESTARTS = 3
#: A restart moves the footholds up to this many places from a probed move (the others were
#: converged and stay; the probe then looks at all of them again).
RESTART_REACH = 3
#: Rounds of probe moves after the last restart, at most.
DESCENT_ROUNDS = 40


def probe(ctx: Context, feet: np.ndarray, v: np.ndarray, costs: np.ndarray,
          gain: float, seen: dict | None = None) -> list[tuple[int, np.ndarray]]:
    """The moves of single footholds by +-:data:`PROBE_STEP` along the terrain (feasible, the
    others kept) that lower the total by more than ``gain``, as ``(k, foot)`` (k 0-based after
    F0), best first, no two of neighbouring footholds (their steps are disjoint: they can all
    be made at once). ``feet`` (n, 2) after F0, ``costs`` (n,) their steps' costs.

    ``seen`` maps ``(step, back x, back z, front x, front z)`` to the probed step's cost (NaN:
    infeasible) for the same ``v``: the steps of an earlier probe whose feet
    are where they were are not evaluated again (between the rounds of a descent only the
    moved footholds' neighbours change); it is filled with the steps evaluated now."""
    terrain, goal = ctx.terrain, float(ctx.problem.gait.goal_x)
    allf = np.vstack([first_foot(ctx.problem), feet])
    n = len(feet)
    moves, backs, fronts, v1, v2, owner, step = [], [], [], [], [], [], []
    for k in range(1, n + 1):
        for d in (-PROBE_STEP, PROBE_STEP):
            x = float(allf[k, 0] + d)
            if (k == n) != (x >= goal - 1e-12) or not bool(terrain.allowed(x)):
                continue
            moved = np.array([x, float(terrain.height(x))])
            m = len(moves)
            moves.append((k, moved))
            backs.append(allf[k - 1]), fronts.append(moved), v1.append(v[k - 1])
            v2.append(v[k]), owner.append(m), step.append(k - 1)
            if k < n:
                backs.append(moved), fronts.append(allf[k + 1]), v1.append(v[k])
                v2.append(v[k + 1]), owner.append(m), step.append(k)
    if not moves:
        return []
    backs, fronts, owner = np.array(backs), np.array(fronts), np.array(owner)
    v1, v2 = np.array(v1), np.array(v2)
    cost = np.full(len(owner), np.nan)
    keys = list(zip(step, *backs.T.tolist(), *fronts.T.tolist()))
    seen = {} if seen is None else seen
    todo = np.array([key not in seen for key in keys], bool)
    for i in np.flatnonzero(~todo):
        cost[i] = seen[keys[i]]
    cost[todo] = _probe_costs(ctx, backs[todo], fronts[todo], v1[todo], v2[todo])
    seen.update((keys[i], float(cost[i])) for i in np.flatnonzero(todo))
    gains = []
    for m, (k, moved) in enumerate(moves):
        c = cost[owner == m]
        if not np.all(np.isfinite(c)):
            continue
        old = costs[k - 1] + (costs[k] if k < n else 0.0)
        if old - float(np.sum(c)) > gain:
            gains.append((old - float(np.sum(c)), k, moved, c))
    chosen: list[tuple[int, np.ndarray, np.ndarray]] = []
    for _, k, moved, c in sorted(gains, key=lambda t: -t[0]):
        if all(abs(k - 1 - q) >= 2 for q, _, _ in chosen):
            chosen.append((k - 1, moved, c))
    return chosen


def _probe_costs(ctx: Context, backs, fronts, v1, v2) -> np.ndarray:
    """The probe's step costs (NaN where infeasible)."""
    terrain = ctx.terrain
    cost = np.full(len(backs), np.nan)
    if not len(backs):
        return cost
    pieces = path_pieces(ctx.path, np.concatenate([backs[:, 0], fronts[:, 0]]))
    for rows in batches(pieces[:len(backs)], pieces[len(backs):], ctx.path.n_segments):
        land = cost_landscape(ctx.path, backs[rows], fronts[rows], v1[rows], v2[rows],
                              ctx.exact_model,
                              back_slope=np.asarray(terrain.slope(backs[rows, 0]), float),
                              front_slopes=np.asarray(terrain.slope(fronts[rows, 0]), float),
                              allowed=np.asarray(terrain.allowed(fronts[rows, 0]), bool),
                              curves=False)
        ok = land.feasible
        cost[rows] = np.where(ok, land.cost, np.nan)
    return cost


def optimise_chain(ctx: Context, feet_x, v, gain: float, progress=None):
    """Newton on the chain from ``feet_x`` (n,), then the :func:`probe` of every foothold and
    Newton again from its moves (at most :data:`RESTARTS` times). Returns ``(feet (n, 2),
    summary)`` with the summary's ``solves``, ``iterations``, ``status``, ``probe_left``
    (moves the probe still found when the restarts and :data:`DESCENT_ROUNDS` rounds of probe
    moves ran out), or None when a foothold of the start stands on no terrain piece.
    ``progress(fraction)`` is told as it goes: after every Newton iteration, every solve (one
    that converges at its first iteration tells none) and every round of the descent.

    After the last restart the probe's moves themselves are made, round after round, while
    one lowers the total (a descent by 1 mm moves, where Newton's steps stop short of a limit
    that its line search sees only as infeasible points)."""
    x = np.asarray(feet_x, float)
    v = np.asarray(v, float)
    done = {"solves": 0, "iterations": 0, "status": "", "probe_left": 0, "probe": 0.0,
            "descent": 0}
    feet, free = None, None
    seen: dict = {}             # the probe's step costs so far (same v throughout)
    known: dict = {}            # and the solves' (those of the chain's own evaluation)
    for restart in range(1 + RESTARTS):
        share = 1.0 / (1 + RESTARTS)
        tell = None if progress is None else \
            (lambda it, most, b=restart * share: progress(b + share * it / most))
        made = refine_footholds(ctx, x, v, gain, tell, free, known,
                                () if feet is None else result.freezes)
        if made is None:
            return (None, done) if feet is None else (feet, done)
        result, feet = made
        if progress is not None:
            progress(restart * share + 0.5 * share)
        done["solves"] += 1
        done["iterations"] += result.iterations
        done["status"] = done["status"] or result.status
        t0 = time.perf_counter()
        moves = probe(ctx, feet, v, result.costs, gain, seen)
        done["probe"] += time.perf_counter() - t0
        if not moves:
            break
        if restart == RESTARTS:
            costs = np.array(result.costs, float)
            for r in range(DESCENT_ROUNDS):
                feet = feet.copy()
                for k, moved, c in moves:
                    feet[k] = moved
                    costs[k] = c[0]
                    if k + 1 < len(costs):
                        costs[k + 1] = c[1]
                t0 = time.perf_counter()
                moves = probe(ctx, feet, v, costs, gain, seen)
                done["probe"] += time.perf_counter() - t0
                done["descent"] += 1
                if progress is not None:
                    progress(restart * share + share * (0.5 + 0.5 * (r + 1) / DESCENT_ROUNDS))
                if not moves:
                    break
            done["probe_left"] = len(moves)
            break
        x = feet[:, 0].copy()
        free = np.zeros(len(x), bool)     # a restart moves the footholds near the moves only
        for k, moved, _ in moves:
            x[k] = moved[0]
            free[max(k - RESTART_REACH, 0):k + RESTART_REACH + 1] = True
    return feet, done
