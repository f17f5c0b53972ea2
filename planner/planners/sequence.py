"""The ``nlp`` planner: the dp plan's footholds refined over the whole sequence, by Newton on
the chain of footholds (``solver.foot_solver: newton``, the default: :mod:`.chain`,
docs/chain_newton.md), or by one Ipopt NLP over the whole sequence (``foot_solver: ipopt``,
with the instant switch only; docs/math.md section 7).

For the Ipopt NLP, the warm start fixes the number of steps N and the terrain piece each foothold stands on; the
NLP then moves every foothold after F0 along its piece, every free apex velocity and every
transition at once, to minimise the total step cost (+ ``gait.step_weight`` N, a constant here).
Its answer is re-evaluated step by step with the exact numpy methods and replaces the warm
start's only if Ipopt converged, every step is feasible and the total is not worse.
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..geometry.terrain import window_candidates
from ..results.plan import Plan
from ..results.records import LandscapeSummary, StepRecord
from ..step.contact import step_contact
from ..step.costs import NoSymbolicForm, StrainEnergy
from ..step.landscape import cost_landscape
from ..step.refine import SUCCESS
from ..step.select import TIE_TOL, tie_tolerance
from .base import Planner
from .common import Context, batches, double_support_state, evaluate_steps, first_foot, \
    path_pieces, transition_state, usable
from .chain import chain_of, optimise_chain
from .dp import plan_dp

if TYPE_CHECKING:     # casadi loads only when the whole-sequence NLP runs
    from ..step.sequence_nlp import SequenceSetup, SequenceSolution

#: A foothold at or past ``goal_x - GOAL_TOL`` [m] ends a plan (as in the dp and greedy loops).
GOAL_TOL = 1e-12
#: After a solve, every foothold is moved this far [m] both ways along the terrain; if one move
#: lowers the total, the NLP is solved again from there (the score can have minima closer than
#: the grid spacing, and a solve started on a piece's end can stop at a first-order point there).
PROBE_STEP = 1e-3
#: Solves started again from such a move, at most.
RESTARTS = 3


def window_landscape(ctx: Context, back, v_back: float, v_front: float) -> LandscapeSummary:
    """The cost landscape over the grid candidates of the window of ``back`` at the step's
    velocities: what the plan shows of each step (the NLP's foot lies between them)."""
    return window_landscapes(ctx, np.asarray(back, float)[None], [v_back], [v_front])[0]


def window_landscapes(ctx: Context, backs, v_back, v_front) -> list[LandscapeSummary]:
    """:func:`window_landscape` of several steps (back feet (n, 2), velocities (n,)), their
    candidates evaluated in batches of equal path pieces spanned (the same costs and reasons
    to rounding)."""
    terrain, model = ctx.terrain, ctx.model
    backs = np.atleast_2d(np.asarray(backs, float))
    n = len(backs)
    v_back, v_front = (np.broadcast_to(np.asarray(v, float), (n,)) for v in (v_back, v_front))
    lo, hi = model.step_length
    xs, starts = window_candidates(terrain, ctx.problem.solver.grid_step, backs[:, 0] + lo,
                                   backs[:, 0] + hi)
    owner = np.repeat(np.arange(n), np.diff(starts))
    cost, reason = np.full(len(xs), np.nan), np.zeros(len(xs), int)
    if len(xs):
        zs = np.asarray(terrain.height(xs), float).reshape(-1)
        slopes = np.asarray(terrain.slope(xs), float).reshape(-1)
        back_slopes = np.asarray(terrain.slope(backs[:, 0]), float).reshape(-1)
        pieces = path_pieces(ctx.path, np.concatenate([backs[:, 0], xs]))
        for rows in batches(pieces[:n][owner], pieces[n:], ctx.path.n_segments):
            o = owner[rows]
            land = cost_landscape(ctx.path, backs[o], np.column_stack([xs[rows], zs[rows]]),
                                  v_back[o], v_front[o], model, back_slope=back_slopes[o],
                                  front_slopes=slopes[rows], curves=False)
            cost[rows], reason[rows] = land.cost, land.reason
    out = []
    for j in range(n):
        a, b = starts[j], starts[j + 1]
        if a == b:
            out.append(LandscapeSummary(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, int)))
        else:
            out.append(LandscapeSummary(xs[a:b], zs[a:b], cost[a:b], reason[a:b]))
    return out


def warm_start(ctx: Context) -> Plan:
    """The plan the NLP starts from, the dp plan (its steps are left in ``ctx.steps``; it raises
    ``ctx.fail(...)`` when the grid holds no plan)."""
    return plan_dp(ctx)


def sequence_setup(ctx: Context, feet_x, transitions, velocities,
                   objective_scale: float) -> SequenceSetup | None:
    """The NLP's data from a start: the footholds after F0 (N,), the transitions (N,) [m] and
    the apex velocities (N+1,); None when a foothold stands on no piece of the keep-out-free
    terrain."""
    from ..step.sequence_nlp import SequenceSetup   # casadi: the whole-sequence NLP only
    problem, gait = ctx.problem, ctx.problem.gait
    found = chain_of(ctx, feet_x)       # each foothold's piece and x-range, as Newton's
    if found is None:
        return None
    chain, lines = found
    bounds, warm_x = chain.bounds, np.asarray(feet_x, float)
    warm_v = np.asarray(velocities, float)
    if gait.velocity_range is None:
        v_bounds = np.column_stack([warm_v, warm_v])
        max_dv = None
    else:
        v_bounds = np.tile(np.asarray(gait.velocity_range, float), (len(warm_x) + 1, 1))
        if gait.start_velocity is not None:
            v_bounds[0] = gait.start_velocity
        if gait.end_velocity is not None:
            v_bounds[-1] = gait.end_velocity
        max_dv = gait.max_velocity_change
    f0 = first_foot(problem)
    return SequenceSetup(f0, float(ctx.terrain.slope(f0[0])), lines, bounds, v_bounds, max_dv,
                         tuple(float(v) for v in ctx.model.step_length), warm_x,
                         np.asarray(transitions, float), warm_v, objective_scale)


def _arrays(steps):
    """Footholds after F0, transitions and apex velocities of a plan's steps."""
    return (np.array([s.front[0] for s in steps], float),
            np.array([s.transition.x for s in steps], float),
            np.array([steps[0].v_back] + [s.v_front for s in steps], float))


def probe_moves(ctx: Context, steps, gain: float):
    """The best move of one foothold by +-:data:`PROBE_STEP` along the terrain (feasible, the
    others and the velocities kept) that lowers the total by more than ``gain``, as a new start
    ``(feet_x, transitions, velocities)``; None when there is none. One batched landscape
    evaluates the two steps each move changes."""
    terrain, goal = ctx.terrain, float(ctx.problem.gait.goal_x)
    feet_x, tps, v = _arrays(steps)
    feet = np.vstack([first_foot(ctx.problem)] + [s.front for s in steps])
    n = len(steps)
    moves, backs, fronts, v1, v2, owner = [], [], [], [], [], []
    for k in range(1, n + 1):
        for d in (-PROBE_STEP, PROBE_STEP):
            x = float(feet[k, 0] + d)
            if (k == n) != (x >= goal - GOAL_TOL) or not bool(terrain.allowed(x)):
                continue
            moved = np.array([x, float(terrain.height(x))])
            m = len(moves)
            moves.append((k, moved))
            backs.append(feet[k - 1]), fronts.append(moved), v1.append(v[k - 1]), v2.append(v[k])
            owner.append(m)
            if k < n:
                backs.append(moved), fronts.append(feet[k + 1]), v1.append(v[k])
                v2.append(v[k + 1]), owner.append(m)
    if not moves:
        return None
    backs, fronts = np.array(backs), np.array(fronts)
    land = cost_landscape(ctx.path, backs, fronts, np.array(v1), np.array(v2), ctx.exact_model,
                          back_slope=np.asarray(terrain.slope(backs[:, 0]), float),
                          front_slopes=np.asarray(terrain.slope(fronts[:, 0]), float),
                          allowed=np.asarray(terrain.allowed(fronts[:, 0]), bool))
    owner = np.array(owner)
    costs = np.array([s.cost for s in steps], float)
    best, best_gain = None, gain
    for m, (k, moved) in enumerate(moves):
        rows = np.flatnonzero(owner == m)
        if not np.all(land.feasible[rows]) or not np.all(np.isfinite(land.cost[rows])):
            continue
        old = costs[k - 1] + (costs[k] if k < n else 0.0)
        if old - float(np.sum(land.cost[rows])) > best_gain:
            best, best_gain = (m, k, moved, rows), old - float(np.sum(land.cost[rows]))
    if best is None:
        return None
    m, k, moved, rows = best
    feet_x, tps = feet_x.copy(), tps.copy()
    feet_x[k - 1] = moved[0]
    tps[k - 1:k - 1 + len(rows)] = land.transitions.x[rows]
    return feet_x, tps, v


#: A Newton solve on the chain has converged when it predicts a gain below this fraction of
#: the total's tie tolerance.
GAIN_FRACTION = 1.0
#: How the plan's message names the default local solver.
CHAIN_HEAD = "Newton on dp's footholds"

#: The phase the progress is told of (:func:`planner.planners.common.notify`).
NLP_PHASE = "whole-sequence NLP"


class SequencePlanner(Planner):
    """The whole footstep sequence refined by one NLP from the dp plan."""

    name = "nlp"
    uses_foothold_nlp = False     # the dp warm start searches the grid
    #: Ipopt's iteration limit for the sequence NLP (None: ``solver.ipopt_max_iter``).
    max_iter: ClassVar[int | None] = None
    #: Further Ipopt options (``"ipopt.<name>"``) for the sequence NLP.
    ipopt_options: ClassVar[dict] = {}

    def plan(self, ctx: Context) -> Plan:
        warm = warm_start(ctx)
        warm_steps = list(ctx.steps)
        n = len(warm_steps)
        weight = float(ctx.problem.gait.step_weight) * n
        warm_total = warm.total_cost + weight
        chain = ctx.problem.solver.foot_solver != "ipopt" or ctx.model.double_support > 0
        head, name = CHAIN_HEAD if chain else "whole-sequence NLP", ctx.model.cost.name
        if n == 0:
            return ctx.plan("ok", warm.message)
        if isinstance(ctx.model.cost, StrainEnergy) and warm.total_cost <= TIE_TOL:
            # S >= 0 (a quadratic form of a positive semidefinite matrix): nothing to gain
            return ctx.plan("ok", f"{head}: not run, the warm start's total S "
                                  f"{warm.total_cost:.3g} is 0 to the tie tolerance")
        if chain:
            note = ("" if ctx.problem.solver.foot_solver != "ipopt" else
                    " (solver.foot_solver: ipopt's whole-sequence NLP knows the instant switch "
                    "only: Newton on the chain with gait.double_support > 0)")
            return self._plan_chain(ctx, warm, warm_steps, warm_total, weight, note)
        started = time.perf_counter()
        ctx.notify(NLP_PHASE, "start")
        scale = 1.0 / max(abs(warm_total), TIE_TOL)
        gain = tie_tolerance(np.array([warm_total]))
        best, best_total, start = None, warm_total, _arrays(warm_steps)
        solves: list[SequenceSolution] = []
        failure = ""
        converged_no_better = False
        for solve_index in range(1 + RESTARTS):
            if solve_index:      # (Ipopt reports nothing while it runs: a share per solve)
                ctx.notify(NLP_PHASE, "advance", solve_index / (1 + RESTARTS))
            solution, why = self._solve(ctx, start, scale)
            if solution is None:
                failure = why
                break
            solves.append(solution)
            if solution.status not in SUCCESS:
                failure = f"{solution.status} after {solution.iterations} iterations"
                break
            records, why = self._records(ctx, solution)
            if records is None:
                failure = f"{solution.status}, but {why}"
                break
            total = float(sum(r.cost for r in records)) + weight
            if not total <= best_total:
                if best is None:
                    failure = (f"{solution.status}, but its total {name} {total:.6g} is not "
                               f"below the warm start's {warm_total:.6g}")
                    converged_no_better = True
                break
            best, best_total = records, total
            t_probe = time.perf_counter()
            start = probe_moves(ctx, best, gain)
            ctx.timings["nlp_probe"] = (ctx.timings.get("nlp_probe", 0.0)
                                        + time.perf_counter() - t_probe)
            if start is None:
                break
        ctx.timings["nlp"] = time.perf_counter() - started
        ctx.notify(NLP_PHASE, "end")
        iterations = sum(s.iterations for s in solves)
        runs = f"{len(solves)} solve{'' if len(solves) == 1 else 's'}, {iterations} iterations"
        if best is None:
            message = f"{head}: {failure}; kept the warm start's plan"
            if not converged_no_better:     # a solve that converged to no better plan: information
                ctx.warn(message)
            return ctx.plan("ok", message)
        ctx.steps = best
        status = solves[0].status
        note = f" (a restart then stopped: {failure})" if failure else ""
        return ctx.plan("ok", f"{head}: {status} ({runs}){note}; total {name} "
                              f"{warm_total:.6g} -> {best_total:.6g} over {n} steps",
                        fallback=warm)

    def _plan_chain(self, ctx: Context, warm: Plan, warm_steps, warm_total: float,
                    weight: float, note: str) -> Plan:
        """Newton on the chain of dp's footholds with the +-1 mm probe and restarts
        (:func:`planner.planners.chain.optimise_chain`); its plan replaces dp's (``warm``,
        kept as its fallback) if every step passes the exact record and the total is not
        worse."""
        started = time.perf_counter()
        head, name, n = CHAIN_HEAD, ctx.model.cost.name, len(warm_steps)
        ctx.notify(NLP_PHASE, "start")
        gain = tie_tolerance(np.array([warm_total]))
        feet_x, _, v = _arrays(warm_steps)
        shown = [0.0]

        def progress(fraction: float) -> None:     # (monotone: a restart may not come)
            shown[0] = max(shown[0], min(fraction, 1.0))
            ctx.notify(NLP_PHASE, "advance", shown[0])

        feet, done = optimise_chain(ctx, feet_x, v, GAIN_FRACTION * gain, progress)
        ctx.timings["nlp_probe"] = done["probe"]
        failure = "a foothold stands on no terrain piece" if feet is None else ""
        best = best_total = None
        if feet is not None:
            records, why = self._feet_records(ctx, feet, v)
            if records is None:
                failure = f"{done['status']}, but {why}"
            else:
                best_total = float(sum(r.cost for r in records)) + weight
                if best_total <= warm_total:
                    best = records
                else:
                    failure = (f"{done['status']}, but its total {name} {best_total:.6g} is "
                               f"not below the warm start's {warm_total:.6g}")
        progress(1.0)
        ctx.timings["nlp"] = time.perf_counter() - started
        ctx.notify(NLP_PHASE, "end")
        if best is None:
            message = f"{head}: {failure}; kept the warm start's plan{note}"
            if "not below" not in failure:
                ctx.warn(message)
            return ctx.plan("ok", message)
        ctx.steps = best
        solves = done["solves"]
        runs = f"{solves} solve{'' if solves == 1 else 's'}, {done['iterations']} iterations"
        if done["descent"]:
            runs += f", {done['descent']} rounds of {PROBE_STEP * 1e3:g} mm moves"
        left = (f"; the +-{PROBE_STEP * 1e3:g} mm probe still lowers the total by moving "
                f"{done['probe_left']} foothold(s)" if done["probe_left"] else "")
        return ctx.plan("ok", f"{head}: {done['status']} ({runs}); total {name} "
                              f"{warm_total:.6g} -> {best_total:.6g} over {n} steps{left}{note}",
                        fallback=warm)

    def _feet_records(self, ctx: Context, feet: np.ndarray, v: np.ndarray):
        """The exact records of the chain's footholds (n, 2) at the velocities (n+1,)."""
        solution = SimpleNamespace(feet=feet, velocities=v, transitions=np.zeros(len(feet)))
        return self._records(ctx, solution)

    def _solve(self, ctx: Context, start, scale: float) -> tuple[SequenceSolution | None, str]:
        """Ipopt's answer from ``start`` (footholds, transitions, velocities), or None and why
        it could not run."""
        from ..step.sequence_nlp import fixed_within, sequence_nlp, setup_windows  # casadi
        setup = sequence_setup(ctx, *start, scale)
        if setup is None:
            return None, "a foothold stands on no terrain piece"
        model, solver = ctx.model, ctx.problem.solver
        max_iter = solver.ipopt_max_iter if self.max_iter is None else self.max_iter
        t0 = time.perf_counter()
        try:
            pieces = tuple(int(q) for q in setup_windows(ctx.path, setup)[3])
            nlp = sequence_nlp(pieces, model.nodes, model.nlp_limits, model.cost, int(max_iter),
                               tuple(sorted(self.ipopt_options.items())),
                               not fixed_within(setup))
        except NoSymbolicForm as exc:
            return None, str(exc)
        ctx.timings["nlp_sequence_build"] = (ctx.timings.get("nlp_sequence_build", 0.0)
                                             + time.perf_counter() - t0)
        try:
            return nlp.solve(ctx.path, setup), ""
        except RuntimeError as exc:     # CasADi reports an evaluation error this way
            return None, f"Ipopt failed ({str(exc).splitlines()[0]})"

    @staticmethod
    def _records(ctx: Context, solution: SequenceSolution):
        """The exact record of every step of the NLP's answer, or None and why one fails."""
        path, terrain, model = ctx.path, ctx.terrain, ctx.exact_model
        feet = np.vstack([first_foot(ctx.problem)[None]]
                         + [np.asarray(f, float)[None] for f in solution.feet])
        v = np.asarray(solution.velocities, float)
        finals = evaluate_steps(path, terrain, feet[:-1], feet[1:], v[:-1], v[1:], model,
                                together=True)
        for i, final in enumerate(finals, start=1):
            if not usable(final):
                why = "non-finite cost or state" if final.feasible[0] else final.reasons()[0]
                return None, (f"step {i} (x={feet[i, 0]:.4f} m) fails the exact evaluation "
                              f"({why})")
        lands = window_landscapes(ctx, feet[:-1], v[:-1], v[1:])
        records = [StepRecord(i, feet[i - 1].copy(), feet[i].copy(), float(final.cost[0]),
                              transition_state(final), float(v[i - 1]), float(v[i]),
                              landscape=land, contact=step_contact(final, terrain),
                              double_support=double_support_state(final))
                   for i, (final, land) in enumerate(zip(finals, lands), start=1)]
        if not math.isfinite(sum(r.cost for r in records)):
            return None, "a non-finite total"
        return records, None
