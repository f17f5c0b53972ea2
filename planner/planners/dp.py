"""Whole-sequence footstep plans by dynamic programming (docs/math.md section 7).

The greedy loop (Algorithm 1) minimises each step's cost on its own. This planner minimises the
plan's total

    J = sum_k c(F_k, v_k, F_{k+1}, v_{k+1}) + gait.step_weight * N

over every foothold sequence from F0 to a foothold at or past ``goal_x``, exactly for the
candidate grid: a shortest path over the states (foothold, apex velocity).

States
    Footholds: the closure of F0 under the greedy grid's step windows (every candidate of the
    window of every reachable foothold, :func:`~planner.step.grid.candidate_feet` on the
    search terrain, merged within :data:`DEDUP_TOL`), so that every sequence the greedy grid
    search can take is a path of the graph and the optimum is never worse than it. With
    ``robot.step_length`` and the terrain's vertices on the grid anchored at F0 this is that
    grid; otherwise each window adds its own offsets. Velocities: the gait's constant apex
    velocity, or with a range the ``solver.velocity_levels`` levels, F0 pinned to
    ``gait.start_velocity`` and the footholds at or past the goal to ``gait.end_velocity``
    when given (exactly, on a level or not).
Edges
    A step from a reachable state to a candidate of its window at a velocity within
    ``gait.max_velocity_change``, feasible by the landscape (``ctx.model``: window, keep-out
    zones, stance limits, transition window, user limits), costing the landscape's cost plus
    ``step_weight``. Zero-length steps (``step_length[0] == 0``) are refused by the landscape
    (front foot not ahead), so every edge moves forward in x and the graph is acyclic.
Search
    States are visited in increasing x; all the states of a stretch shorter than the minimum
    step cannot reach each other, so their windows are enumerated together
    (:func:`~planner.geometry.terrain.window_candidates`, merged with the known footholds in
    one lookup) and their steps evaluated in batched landscapes
    (:func:`~planner.step.landscape.cost_landscape` with one back foot per candidate), each of
    steps spanning the same path pieces (:func:`~planner.planners.common.batches`: a batch's
    phase curves have a panel for every piece any of its steps meets). Then
    Bellman's recursion backward from the sinks; ties (within the landscape tie tolerance of
    :func:`~planner.step.select.tie_tolerance`) go to fewer steps, then to the longer step, from
    F0 on. When the optimum has more than ``gait.max_steps`` steps the recursion is repeated
    with the number of steps left in the state (exact under that bound too).

``gait.progress_weight`` (the greedy rule's per-step bonus) is not part of ``J``: the step weight
trades steps instead. Use :func:`plan_dp` (or ``DpPlanner().plan(ctx)``); the whole-sequence NLP
starts from it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..geometry.terrain import window_candidates
from ..model.reasons import Reason, describe
from ..results.plan import Plan
from ..results.records import LandscapeSummary, StepRecord
from ..step.contact import step_contact
from ..step.landscape import OK, SEARCH_TRANSITION_NODES, cost_landscape
from ..step.select import TIE_RTOL, TIE_TOL, tie_tolerance
from .base import Planner
from .common import Context, batches, double_support_state, evaluate_steps, first_foot, \
    pieces_at, transition_state, usable
from .ds_limit import double_support_note
from .velocities import VELOCITY_TOL, Velocities

#: The phase the progress is told of (:func:`planner.planners.common.notify`).
DP_PHASE = "landscapes and dp"
#: Footholds closer than this [m] are one state (the terrain's candidate merging tolerance).
DEDUP_TOL = 1e-12
#: A foothold at or past ``goal_x - GOAL_TOL`` [m] ends a plan (as in the greedy loop).
GOAL_TOL = 1e-12
#: Candidate steps enumerated at once (a stretch's, in passes of about this many; each pass in
#: landscape batches of at most BATCH_ROWS, see planner.planners.common.batches).
PASS_ROWS = 65536


@dataclass
class Graph:
    """The explored footholds and every evaluated step (feasible or not).

    A state is ``foothold * S + slot``; footholds are numbered in the order found.
    """

    velocities: Velocities
    goal_x: float
    breaks: np.ndarray = field(default_factory=lambda: np.zeros(0))   # the path's joints x
    x: list[float] = field(default_factory=list)         # foothold x [m], by number
    z: list[float] = field(default_factory=list)         # [m]
    slope: list[float] = field(default_factory=list)     # terrain slope under it
    reach: np.ndarray = field(default=None)              # (capacity, S) bool: states reached
    x_array: np.ndarray = field(default=None)            # (capacity,) ``x`` as an array
    z_array: np.ndarray = field(default=None)            # (capacity,) ``z`` as an array
    slope_array: np.ndarray = field(default=None)        # (capacity,) ``slope`` as an array
    piece: np.ndarray = field(default=None)              # (capacity,) path piece under it
    parts: list[tuple] = field(default_factory=list)     # per batch: (src, dst, cost, reason)
    evaluations: int = 0                                  # landscape calls
    _arrays: tuple | None = None

    def add(self, x, z, slope) -> np.ndarray:
        """Number new footholds (arrays of x, z [m] and slopes); their numbers."""
        x, z, slope = (np.atleast_1d(np.asarray(a, float)) for a in (x, z, slope))
        first = len(self.x)
        self.x.extend(x.tolist())
        self.z.extend(z.tolist())
        self.slope.extend(slope.tolist())
        S = len(self.velocities)
        if self.reach is None:
            self.reach = np.zeros((64, S), bool)
            self.x_array, self.z_array, self.slope_array = np.zeros(64), np.zeros(64), np.zeros(64)
            self.piece = np.zeros(64, int)
        while len(self.reach) < len(self.x):
            grow = lambda a: np.concatenate([a, np.zeros_like(a)])
            self.reach, self.x_array, self.z_array, self.slope_array, self.piece = map(
                grow, (self.reach, self.x_array, self.z_array, self.slope_array, self.piece))
        here = slice(first, len(self.x))
        self.x_array[here], self.z_array[here], self.slope_array[here] = x, z, slope
        if len(self.breaks) > 1:
            self.piece[here] = pieces_at(self.breaks, x)
        return np.arange(first, len(self.x))

    def sink(self, foot) -> np.ndarray | bool:
        return self.x_array[foot] >= self.goal_x - GOAL_TOL

    def arrays(self):
        """(src, dst, cost, reason) of every evaluated step, concatenated."""
        if self._arrays is None:
            kinds = (int, int, float, int)
            self._arrays = tuple(np.concatenate([p[k] for p in self.parts]) if self.parts
                                 else np.zeros(0, kind) for k, kind in enumerate(kinds))
        return self._arrays


def explore(ctx: Context, vel: Velocities) -> Graph:
    """The footholds reachable from F0 and every step from them, evaluated in batches."""
    problem, model = ctx.problem, ctx.model
    gait, spacing = problem.gait, problem.solver.grid_step
    terrain = ctx.terrain
    step_min, step_max = model.step_length
    S = len(vel)
    breaks = np.asarray(ctx.path.x_breaks, float)
    n_pieces = len(breaks) - 1
    graph = Graph(vel, float(gait.goal_x), breaks)
    f0 = first_foot(problem)
    graph.add(f0[0], f0[1], float(terrain.slope(f0[0])))
    graph.reach[0] = vel.start
    # near[s, t]: the change from velocity slot s to slot t is within the bound
    near = np.abs(vel.values[:, None] - vel.values[None, :]) <= vel.max_change + VELOCITY_TOL
    known = Known(np.array([f0[0]]), np.array([0]))      # sorted x of the known footholds
    per_foot = (math.floor((step_max - step_min) / spacing + 1e-9) + 2) * int(near.sum(1).max())
    pass_feet = max(1, PASS_ROWS // per_foot)

    def add(xs: np.ndarray) -> np.ndarray:
        """Number new footholds at ``xs`` (their heights and slopes looked up)."""
        return graph.add(xs, np.asarray(terrain.height(xs), float).reshape(-1),
                         np.asarray(terrain.slope(xs), float).reshape(-1))

    def evaluate(src: np.ndarray, dst: np.ndarray) -> None:
        """The landscape of the steps ``src`` -> ``dst`` (states), recorded in ``graph``."""
        xs, zs, sl = graph.x_array, graph.z_array, graph.slope_array
        bf, bs = src // S, src % S
        ff, fs = dst // S, dst % S
        land = cost_landscape(ctx.path, np.column_stack([xs[bf], zs[bf]]),
                              np.column_stack([xs[ff], zs[ff]]), vel.values[bs], vel.values[fs],
                              model, back_slope=sl[bf], front_slopes=sl[ff], curves=False,
                              transition_nodes=SEARCH_TRANSITION_NODES)
        graph.evaluations += 1
        graph.parts.append((src, dst, np.asarray(land.cost, float),
                            np.asarray(land.reason, int)))
        graph.reach[ff[land.feasible], fs[land.feasible]] = True

    pos = 0
    while pos < len(known.x):
        # A stretch shorter than the minimum step: none of its states reaches another.
        x_a = known.x[pos]
        end = int(np.searchsorted(known.x, x_a + step_min - DEDUP_TOL, side="left"))
        end = max(end, pos + 1)
        chunk = known.id[pos:end]
        pos = end
        ctx.notify(DP_PHASE, "advance", min(1.0, max(0.0, (x_a - f0[0]) / (gait.goal_x - f0[0]))))
        feet = chunk[graph.reach[chunk].any(axis=1) & ~graph.sink(chunk)]
        for part in np.array_split(feet, max(1, -(-len(feet) // pass_feet))):
            if not part.size:
                continue
            back_x = graph.x_array[part]
            xs, starts = window_candidates(terrain, spacing, back_x + step_min,
                                           back_x + step_max)
            ids = known.match(xs, starts, add)
            src, dst = steps_of(graph, part, ids, starts, near)
            if src.size:
                for rows in batches(graph.piece[src // S], graph.piece[dst // S], n_pieces):
                    evaluate(src[rows], dst[rows])
    return graph


@dataclass
class Known:
    """The known footholds in increasing x: their x [m] and numbers."""

    x: np.ndarray
    id: np.ndarray

    def nearest(self, xs: np.ndarray):
        """The number of the known foothold within :data:`DEDUP_TOL` of each of ``xs`` (the one
        below first), -1 for none; and where ``xs`` go in ``x``."""
        known_x, known_id = self.x, self.id
        i = np.searchsorted(known_x, xs)
        last = len(known_x) - 1
        below, above = np.maximum(i - 1, 0), np.minimum(i, last)
        ids = np.where((i > 0) & (np.abs(known_x[below] - xs) <= DEDUP_TOL), known_id[below], -1)
        ids = np.where((ids < 0) & (i <= last) & (np.abs(known_x[above] - xs) <= DEDUP_TOL),
                       known_id[above], ids)
        return ids, i

    def insert(self, xs: np.ndarray, ids: np.ndarray) -> None:
        """Add footholds ``xs`` (increasing, none within DEDUP_TOL of a known one)."""
        i = np.searchsorted(self.x, xs)
        self.x = np.insert(self.x, i, xs)
        self.id = np.insert(self.id, i, ids)

    def match(self, xs: np.ndarray, starts: np.ndarray, add) -> np.ndarray:
        """The footholds of the windows ``xs[starts[j]:starts[j + 1]]``, taken in turn: each
        candidate is the known foothold within DEDUP_TOL of it, else a new one numbered by
        ``add`` (arrays of x -> numbers), which the later windows then find.

        Where the candidates and the known footholds near them fall in clusters narrower than
        DEDUP_TOL, further apart than it, this is one lookup for all the windows: a cluster
        holds at most one known foothold (they are further apart), every candidate of the
        cluster is that one, else the first in turn of its candidates. Otherwise the windows
        are matched one after the other."""
        ids, _ = self.nearest(xs)
        new = np.flatnonzero(ids < 0)
        if not new.size:
            return ids
        if self.clustered(xs):
            order = new[np.argsort(xs[new], kind="stable")]
            x_sorted = xs[order]
            head = np.ones(len(order), bool)
            head[1:] = np.diff(x_sorted) > DEDUP_TOL
            heads = np.flatnonzero(head)
            first = np.minimum.reduceat(order, heads)        # each cluster's first candidate
            cluster = np.cumsum(head) - 1
            taken = np.argsort(first)                        # numbered in turn
            numbers = np.empty(len(first), int)
            numbers[taken] = add(xs[first[taken]])
            ids[order] = numbers[cluster]
            by_x = np.argsort(xs[first], kind="stable")
            self.insert(xs[first[by_x]], numbers[by_x])
            return ids
        for j in range(len(starts) - 1):
            a, b = starts[j], starts[j + 1]
            got, i = self.nearest(xs[a:b])
            fresh = got < 0
            if fresh.any():
                got[fresh] = add(xs[a:b][fresh])
                self.insert(xs[a:b][fresh], got[fresh])
            ids[a:b] = got
        return ids

    def clustered(self, xs: np.ndarray) -> bool:
        """Whether ``xs`` and the known footholds near them fall in clusters (runs spaced by at
        most DEDUP_TOL) each at most DEDUP_TOL wide."""
        if not xs.size:
            return True
        lo, hi = np.searchsorted(self.x, [xs.min() - 2 * DEDUP_TOL, xs.max() + 2 * DEDUP_TOL])
        pts = np.sort(np.concatenate([self.x[lo:hi + 1], xs]))
        gap = np.diff(pts) > DEDUP_TOL
        heads = np.flatnonzero(np.append(True, gap))
        tails = np.append(heads[1:] - 1, len(pts) - 1)
        return bool(np.all(pts[tails] - pts[heads] <= DEDUP_TOL))


def steps_of(graph: Graph, feet: np.ndarray, ids: np.ndarray, starts: np.ndarray,
             near: np.ndarray):
    """The candidate steps (src, dst states) from the reached states of ``feet`` to the
    footholds ``ids`` of their windows (``ids[starts[j]:starts[j + 1]]`` for ``feet[j]``), at
    the front velocities allowed there and within reach of the back one: foot by foot, back
    slot by back slot, front foothold by front foothold, front slot by front slot."""
    vel = graph.velocities
    S = len(vel)
    owner = np.repeat(np.arange(len(feet)), np.diff(starts))
    allowed = np.where(graph.sink(ids)[:, None], vel.end[None, :], vel.inner[None, :])
    if S == 1:
        keep = allowed[:, 0] & near[0, 0]
        return feet[owner[keep]], ids[keep]
    reach = graph.reach[feet]                                           # (m, S)
    mask = reach[owner][:, :, None] & near[None, :, :] & allowed[:, None, :]   # (M, S, S)
    c, s, t = np.nonzero(mask)
    order = np.argsort(owner[c] * S + s, kind="stable")
    c, s, t = c[order], s[order], t[order]
    return feet[owner[c]] * S + s, ids[c] * S + t


@dataclass
class Solution:
    """The best sequence of states from F0 (``states``), or None, and its total J."""

    states: list[int] | None
    total: float


def feasible_edges(graph: Graph, step_weight: float, by_source: bool):
    """The feasible steps ``(src, dst, cost + step_weight)``, sorted by source (or by
    destination) state, and ``first``: where each state's steps start in them (n + 1)."""
    src, dst, cost, reason = graph.arrays()
    ok = reason == OK
    src, dst, cost = src[ok], dst[ok], cost[ok] + step_weight
    key = src if by_source else dst
    order = np.argsort(key, kind="stable")
    src, dst, cost = src[order], dst[order], cost[order]
    n = len(graph.x) * len(graph.velocities)
    first = np.searchsorted(src if by_source else dst, np.arange(n + 1))
    return src, dst, cost, first


def best_to_go(graph: Graph, step_weight: float, max_steps: int) -> Solution:
    """Bellman's recursion backward from the sinks over the feasible steps; ties go to fewer
    steps, then to the longer step. Exact under ``max_steps`` (a second recursion with the steps
    left in the state when the unbounded optimum needs more)."""
    S = len(graph.velocities)
    src, dst, cost, _ = feasible_edges(graph, step_weight, by_source=True)
    xs = np.asarray(graph.x)
    h, steps, nxt = to_go(graph, src, dst, cost)
    sink = np.repeat(xs >= graph.goal_x - GOAL_TOL, S)
    starts = np.flatnonzero(graph.velocities.start)      # F0 is foothold 0
    fin = np.isfinite(h[starts])
    if not fin.any():
        return Solution(None, math.inf)
    first_x = np.where(nxt[starts] >= 0, xs[np.maximum(nxt[starts], 0) // S], -np.inf)
    k = pick(h[starts], steps[starts], first_x, fin)
    s0 = int(starts[k])
    if steps[s0] > max_steps:
        return bounded(graph, src, dst, cost, starts, max_steps)
    states = [s0]
    while not sink[states[-1]]:
        states.append(int(nxt[states[-1]]))
    return Solution(states, float(h[s0]))


def to_go(graph: Graph, src: np.ndarray, dst: np.ndarray, cost: np.ndarray):
    """Each state's least total to a sink ``h`` (inf where none), the steps it takes and the
    next state (-1 at a sink or where none), over the steps ``src -> dst`` of ``cost`` (sorted
    by source): every state's best step by :func:`pick`, ties to fewer steps, then to the
    longer step."""
    S = len(graph.velocities)
    n = len(graph.x) * S
    xs = np.asarray(graph.x)
    h = np.full(n, np.inf)
    steps = np.zeros(n, int)
    nxt = np.full(n, -1)
    sink = np.repeat(xs >= graph.goal_x - GOAL_TOL, S)
    h[sink] = 0.0
    keep = ~sink[src]
    src, dst, cost = src[keep], dst[keep], cost[keep]
    # Footholds in decreasing x, in layers whose steps all land beyond the layer: each layer's
    # states at once, once every layer before it is known.
    reach = np.full(len(graph.x), np.inf)           # the nearest foothold each one steps to
    np.minimum.at(reach, src // S, xs[dst // S])
    layer = np.empty(len(graph.x), int)
    current, top = -1, math.inf
    down = np.argsort(-xs, kind="stable")
    for foot, x, near in zip(down.tolist(), xs[down].tolist(), reach[down].tolist()):
        if current < 0 or not near > top:
            current, top = current + 1, x
        layer[foot] = current
    order = np.argsort(layer[src // S], kind="stable")       # by layer, then by state
    src, dst, cost = src[order], dst[order], cost[order]
    bounds = np.searchsorted(layer[src // S], np.arange(current + 2))
    for a, b in zip(bounds[:-1], bounds[1:]):
        if a == b:
            continue
        s, t = src[a:b], dst[a:b]
        total = cost[a:b] + h[t]
        k = pick_each(s, total, steps[t], xs[t // S])
        won = s[k]
        h[won], steps[won], nxt[won] = total[k], steps[t[k]] + 1, t[k]
    return h, steps, nxt


def pick_each(state: np.ndarray, total: np.ndarray, steps: np.ndarray,
              reach_x: np.ndarray) -> np.ndarray:
    """:func:`pick` of every state's steps at once (``state`` the source of each, runs of equal
    states): the index of each state's best step, for the states with a finite total."""
    finite = np.isfinite(total)
    heads = np.flatnonzero(np.append(True, state[1:] != state[:-1]))
    run = np.cumsum(np.append(True, state[1:] != state[:-1])) - 1
    best = np.minimum.reduceat(np.where(finite, total, np.inf), heads)
    scale = np.maximum.reduceat(np.where(finite, np.abs(total), 0.0), heads)
    tol = TIE_TOL + TIE_RTOL * scale                     # tie_tolerance of each state's totals
    ties = np.flatnonzero(finite & (total <= (best + tol)[run]))
    key = np.lexsort((ties, -reach_x[ties], steps[ties], run[ties]))
    chosen = ties[key]
    first = np.ones(len(chosen), bool)
    first[1:] = run[chosen][1:] != run[chosen][:-1]
    return chosen[first]


def pick(total: np.ndarray, steps: np.ndarray, reach_x: np.ndarray, finite: np.ndarray) -> int:
    """Index of the best of ``total`` (finite ones): within the tie tolerance of the least, the
    fewest ``steps``, then the farthest ``reach_x``."""
    best = np.min(total[finite])
    ties = np.flatnonzero(finite & (total <= best + tie_tolerance(total[finite])))
    key = np.lexsort((-reach_x[ties], steps[ties]))
    return int(ties[key[0]])


def bounded(graph: Graph, src, dst, cost, starts, max_steps: int) -> Solution:
    """The optimum with at most ``max_steps`` steps: the recursion over (state, steps left)."""
    S = len(graph.velocities)
    sink = np.repeat(np.asarray(graph.x) >= graph.goal_x - GOAL_TOL, S)
    layers = [np.where(sink, 0.0, np.inf)]
    for _ in range(max_steps):
        h = np.where(sink, 0.0, np.inf)
        np.minimum.at(h, src, cost + layers[-1][dst])
        layers.append(h)
    h = layers[-1][starts]
    if not np.isfinite(h).any():
        return Solution(None, math.inf)
    s = int(starts[int(np.argmin(h))])
    total, states = float(h.min()), [s]
    for left in range(max_steps, 0, -1):
        if sink[s]:
            break
        out = np.flatnonzero(src == s)
        val = cost[out] + layers[left - 1][dst[out]]
        s = int(dst[out[int(np.argmin(val))]])
        states.append(s)
    return Solution(states, total)


def best_to_reach(graph: Graph, step_weight: float, target: int) -> list[int]:
    """The cheapest states from F0 to foothold ``target`` (any slot), fewest steps on ties."""
    S = len(graph.velocities)
    src, dst, cost, first = feasible_edges(graph, step_weight, by_source=False)
    n = len(graph.x) * S
    xs = np.asarray(graph.x)
    g = np.full(n, np.inf)
    steps = np.zeros(n, int)
    prev = np.full(n, -1)
    g[np.flatnonzero(graph.velocities.start)] = 0.0
    for foot in np.argsort(xs, kind="stable"):
        for s in range(foot * S, foot * S + S):
            a, b = first[s], first[s + 1]
            if a == b:
                continue
            f = src[a:b]
            total = g[f] + cost[a:b]
            fin = np.isfinite(total)
            if fin.any():
                k = pick(total, steps[f], np.zeros(b - a), fin)
                g[s], steps[s], prev[s] = total[k], steps[f[k]] + 1, f[k]
    slots = np.arange(target * S, target * S + S)
    s = int(slots[int(np.argmin(g[slots]))])
    states = [s]
    while prev[states[-1]] >= 0:
        states.append(int(prev[states[-1]]))
    return states[::-1]


def landscape_of(graph: Graph, src_state: int, dst_slot: int) -> LandscapeSummary:
    """The candidates evaluated from ``src_state`` at the front velocity slot ``dst_slot``."""
    S = len(graph.velocities)
    src, dst, cost, reason = graph.arrays()
    rows = np.flatnonzero(src == src_state)
    rows = rows[dst[rows] % S == dst_slot]
    feet = dst[rows] // S
    order = np.argsort(np.asarray(graph.x)[feet], kind="stable")
    rows, feet = rows[order], feet[order]
    return LandscapeSummary(np.asarray(graph.x)[feet], np.asarray(graph.z)[feet], cost[rows],
                            reason[rows])


def record(ctx: Context, graph: Graph, states: list[int]) -> str | None:
    """Append the steps of ``states``, re-evaluated exactly (refined together), to
    ``ctx.steps``; the reason the first one that fails does (then the steps before it stay),
    else None."""
    S = len(graph.velocities)
    v = graph.velocities.values
    terrain = ctx.terrain
    feet = np.array([[graph.x[s // S], graph.z[s // S]] for s in states], float).reshape(-1, 2)
    vs = v[np.asarray(states, int) % S]
    # (the steps still refining in one landscape per resolution: the records to rounding)
    finals = evaluate_steps(ctx.path, terrain, feet[:-1], feet[1:], vs[:-1], vs[1:],
                            ctx.exact_model, together=True)
    for i, (a, b, final) in enumerate(zip(states[:-1], states[1:], finals), start=1):
        back, front = feet[i - 1].copy(), feet[i].copy()
        v1, v2 = float(vs[i - 1]), float(vs[i])
        if not usable(final):
            why = "non-finite cost or state" if final.feasible[0] else final.reasons()[0]
            return (f"step {i}: the foothold x={front[0]:.4f} m from x={back[0]:.4f} m is "
                    f"infeasible under the exact dynamics ({why})")
        rec = StepRecord(i, back, front, float(final.cost[0]), transition_state(final), v1, v2,
                         None, None, landscape_of(graph, a, b % S), (),
                         step_contact(final, terrain), double_support_state(final))
        ctx.steps.append(rec)
        if ctx.progress is not None:
            ctx.progress(i, rec)
    return None


def plan_dp(ctx: Context) -> Plan:
    """The plan of least total cost ``J`` over the candidate grid (module docstring); raises
    ``ctx.fail(...)`` when no foothold at or past ``goal_x`` is reachable (the partial plan
    holds the best path to the farthest foothold reached) or a chosen step fails its exact
    re-evaluation."""
    problem = ctx.problem
    gait = problem.gait
    started = time.perf_counter()
    vel = Velocities.of(problem)
    ctx.notify(DP_PHASE, "start")
    graph = explore(ctx, vel)
    S = len(vel)
    solution = best_to_go(graph, float(gait.step_weight), int(gait.max_steps))
    if solution.states is None:
        reached = np.flatnonzero(graph.reach[:len(graph.x)].any(axis=1))
        far = int(reached[np.argmax(np.asarray(graph.x)[reached])])
        src, _, _, reason = graph.arrays()
        codes = reason[np.isin(src // S, [far])]
        info = ctx.model.reason_codes()
        counts: dict[str, int] = {}
        hints: list[str] = []
        values, n = np.unique(codes, return_counts=True)
        for c in values[np.argsort(-n, kind="stable")]:
            d = describe(int(c), info)
            counts[d.message] = int(n[values == c][0])
            if d.hint and d.hint not in hints and c != OK:
                hints.append(d.hint)
        if codes.size:
            why = (f"whose {codes.size} candidate step{'' if codes.size == 1 else 's'} all fail ("
                   + "; ".join(f"{k} {m}" for m, k in counts.items()) + ")")
        else:
            lo, hi = (graph.x[far] + d for d in ctx.model.step_length)
            inside, _ = window_candidates(ctx.terrain, problem.solver.grid_step, lo, hi)
            if inside.size:    # footholds, but at no velocity within reach of the ones here
                reached = ", ".join(f"{v:g}" for v in vel.values[graph.reach[far]])
                counts = {"no front apex velocity within gait.max_velocity_change": 1}
                hints = ["raise gait.max_velocity_change, or bring gait.end_velocity (past "
                         "goal_x) nearer the velocities reached"]
                why = (f"reached at {reached} m/s, whose step window [{lo:.4f}, {hi:.4f}] m "
                       f"holds footholds, but none at an apex velocity allowed there (past "
                       f"goal_x: gait.end_velocity) within gait.max_velocity_change "
                       f"({vel.max_change:g} m/s)")
            else:    # the whole window is in keep-out zones or past the path's end
                keep_out = describe(int(Reason.NO_STEP), info)
                counts = {keep_out.message: 1}
                hints = [keep_out.hint]
                why = (f"whose step window [{lo:.4f}, {hi:.4f}] m holds no foothold outside "
                       f"the keep-out zones and inside the CoM path")
        hint = "; ".join(hints[:2]) or "widen robot.step_length or change the CoM path"
        failed = record(ctx, graph, best_to_reach(graph, float(gait.step_weight), far))
        ctx.timings["steps"] = time.perf_counter() - started
        ctx.notify(DP_PHASE, "end")
        more = f"; {failed}" if failed else ""
        more += double_support_note(ctx, (graph.x[far], graph.z[far]), None, None, counts)
        raise ctx.fail(f"no foothold at or past goal_x={gait.goal_x} m is reachable: the "
                       f"footholds reached go up to x={graph.x[far]:.4f} m, {why}{more}; "
                       f"{hint}", step=len(ctx.steps) + 1, reasons=counts)
    failed = record(ctx, graph, solution.states)
    ctx.timings["steps"] = time.perf_counter() - started
    ctx.notify(DP_PHASE, "end")
    if failed:
        fix = ("use a finer solver.grid_step, or relax the limit named"
               if (ctx.model.phase, ctx.model.transition) == ("exact", "root") else
               "use solver.phase: exact and solver.transition: root, or raise "
               "solver.perturbation_steps")
        raise ctx.fail(f"{failed}; {fix}", step=len(ctx.steps) + 1, reasons={failed: 1})
    return ctx.plan("ok")


class DpPlanner(Planner):
    """The footholds (and apex velocities) of least total cost over the candidate grid."""

    name = "dp"
    uses_foothold_nlp = False

    def plan(self, ctx: Context) -> Plan:
        return plan_dp(ctx)
