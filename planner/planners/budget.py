"""The work and memory a problem will take, estimated from its spec before anything is solved,
and the refusal of specs past the budgets ``solver.memory_budget`` and ``solver.work_budget``
(docs/spec.md, "Limits on input").

The estimate follows the pipeline's array shapes stage by stage:

path family (:mod:`planner.compath.family`)
    ``n_a * n_b`` OGH/COH curves per pair of consecutive path points (``n = z_samples`` plus
    at most 2 straight-line heights for a free waypoint, 1 for a given height); every curve is kept (``PathPlan.family``).
path NLP (:mod:`planner.compath.nlp`)
    one Ipopt problem over the free heights (time only; its memory is CasADi's, untraced).
candidate grid (``Terrain.candidates``)
    the step window's grid points and the terrain vertices in it, merged and deduplicated
    (sorted arrays, linear in their number).
landscapes (:mod:`planner.step.landscape`)
    per step, every candidate's phase curves, (candidates x nodes) arrays: ``nodes`` = 20
    Chebyshev nodes per panel (the StepModel's) times the panels (1 to 3 pieces per path
    segment in the window, 2 assumed, plus 2 per level of apex grading), or ``perturbation_steps + 1``.
whole-sequence search (:mod:`planner.planners.dp`)
    every (foothold, velocity) state's steps (the footholds: the grid's over the walk and every
    terrain vertex and no-step edge on it), in batches: the nodes are paid per step, the
    Euler loop of ``phase: perturbation`` and a landscape's fixed cost per batch.
steps (:mod:`planner.planners.greedy`)
    at most ``max_steps``, and at most ``(goal_x - first_foot) / step_length[0]``; each keeps
    its candidates' summary, and adds a fixed cost (the exact record, the foothold NLP).

Calibration (this module's constants, 2-core x86-64, numpy, Python 3; memory is tracemalloc's
peak, time without it; step_up/flat shipped problems unless said):

========================  =======================================  ===========================
stage                     sizes measured                           per unit
========================  =======================================  ===========================
path family               615 / 3,535 / 28,536 / 30,401 curves     2.9-4.3 kB, 55-64 us a curve
path NLP                  20 and 80 free waypoints                 0.5 s, 1.25 s (16 ms each)
candidate grid            17,500 / 107,500 points (grid+vertices)  55-82 B, 0.2-0.35 us a point
landscape, exact          31 / 301 / 3,001 / 30,001 cand. x 20     390-434 B, 1.2 us a node
landscape, perturbation   31 x 101 / 1,001 / 10,001; 301 x 1,001   430-442 B a node;
                                                                   1.2 us a node + 16 us a step
transition: polyfit       1,024 candidates, exact and Euler        2.2-3.2x / 0.8-1.1x the
                                                                   root's time a node
whole-sequence search     220 states x 36 steps, Euler 1,000       0.51 ms a step (priced 0.36
                          (polyfit; the estimate: 303 x 45)        ms a counted row, x SAFETY)
  on rough terrain        1,000 / 3,000 vertices on a 3.5 m walk   14.7 / 60 s (estimates 15 /
                          (each vertex a state of its own)         71 s; greedy 0.4 s)
foothold refinement       2,600 / 8,500 pieces in a window         0.5-1.1 ms a piece a step
steps                     6-22 steps of flat, step_up, rough,      8 ms (grid), 20-44 ms (NLP)
                          stairs                                    a step; RSS 93-144 MB
========================  =======================================  ===========================

A whole run (flat terrain, 301 / 601 / 1,501 candidates a step, grid search, family path)
peaked at 4.4 / 8.6 / 21.1 MB (tracemalloc) against estimates of 8.3 / 16.5 / 41.2 MB above
:data:`BASE_BYTES` (a factor 1.9), in 0.22-0.27 s against 0.8-2.6 s estimated (the step count
is an upper bound: 21 against 6 taken). The estimate multiplies the costs by :data:`SAFETY`; ``tests/spec/test_budget.py`` checks it stays
within a factor :data:`ACCURACY` above a measured landscape. The module is pure: no solve, no
large allocation (the densest windows are counted with ``searchsorted`` on the vertices).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..spec import loader as spec_loader
from ..yaml_io import line_of

GIB = float(1 << 30)

#: Factor applied to every calibrated cost (memory and time) [-].
SAFETY = 1.5
#: The estimate is at most this factor above a measured peak (tested) [-].
ACCURACY = 4.0

#: Interpreter, numpy, CasADi and the problem itself [bytes] (RSS of small runs: 93-144 MB).
BASE_BYTES = 150e6
#: Path family: heights a free waypoint adds to its samples (those continuing a straight line,
#: planner.compath.chain.straight_heights), at most.
STRAIGHT_HEIGHTS = 2
#: Path family: bytes kept and seconds taken per sampled segment curve.
FAMILY_BYTES_PER_CURVE = 4300.0
FAMILY_SECONDS_PER_CURVE = 65e-6
#: Path NLP: seconds per free waypoint, plus building it.
PATH_NLP_SECONDS_PER_FREE = 0.02
PATH_NLP_SECONDS_FIXED = 0.3
#: Candidate grid: bytes and seconds per point (grid point or vertex in the window); measured
#: 55-82 B and 0.2-0.35 us per point at 17,500 and 107,500 points.
CANDIDATE_BYTES_PER_POINT = 100.0
CANDIDATE_SECONDS_PER_POINT = 0.4e-6
#: Landscape: bytes and seconds per (candidate, node); seconds per Euler step; per landscape.
LANDSCAPE_BYTES_PER_NODE = 440.0
LANDSCAPE_SECONDS_PER_NODE = 1.2e-6
EULER_SECONDS_PER_STEP = 4e-6      # the batched recurrence (planner.phase.perturbation)
LANDSCAPE_SECONDS_FIXED = 5e-3
#: The transition method's factor on a landscape's time per node: the paper's degree-6 fits
#: (``transition: polyfit``, planner.phase.transition) on both curves of every candidate; measured
#: 2.2-3.2x the root's on the exact phase's nodes, 0.8-1.1x beside the Euler method's.
TRANSITION_FACTOR = {("exact", "root"): 1.0, ("exact", "polyfit"): 3.0,
                     ("perturbation", "root"): 1.0, ("perturbation", "polyfit"): 1.2}
#: The whole-sequence search with ``phase: perturbation``: seconds per node of a row the
#: estimate counts (every state up to ``goal_x + step_length[1]`` times its window). Measured
#: on the bench's paper-methods spec (planner.bench.PAPER_METHODS_SPEC, polyfit, quiet 2-core
#: x86-64): 7,831 steps evaluated, 1,001 nodes a curve, four curves a step, in 4.0 s of
#: landscapes: 0.51 us a node of an evaluated step; the estimate counts 13,635 rows (the
#: sinks' windows and the unreachable states' too), 0.29 us a node of those with polyfit,
#: 0.24 us with root (5.2 s against 5.7 s measured side by side under load). The price is the
#: root's with a margin (0.3 against 0.24 us); polyfit's TRANSITION_FACTOR of 1.2 makes it 0.36.
SEARCH_EULER_NODE = 0.3e-6
#: Steps: bytes kept per candidate of every step (x, z, cost, reason); seconds per step.
RECORD_BYTES_PER_CANDIDATE = 32.0
STEP_SECONDS = {"grid": 5e-3, "nlp": 40e-3}
#: The foothold refinement (``foot_search: nlp``, planner.step.newton) refines every terrain
#: piece of a step's window: seconds per piece (vertex in the window) per step; measured 0.5-1.1
#: ms on rough terrain of 30,000 and 99,000 vertices (2,600 and 8,500 in a window; two runs
#: sharing the cores). Ipopt's (``foot_solver: ipopt``) is priced the same, at least.
REFINE_SECONDS_PER_PIECE = 0.4e-3

#: What the landscapes use (planner.step.model.StepModel.nodes, planner.phase.curves grading,
#: planner.model.dynamics.G). A path segment's OGH/COH curve has 1 to 3 pieces
#: (planner.geometry.ogh); 2 are assumed.
NODES = 20
#: The planners that search every (foothold, velocity) state of the walk (planner.planners.dp),
#: in batches of at most this many candidate steps (planner.planners.common.BATCH_ROWS, the
#: same number: tests/spec/test_budget.py ties them).
WHOLE_SEQUENCE = ("dp", "nlp")
BATCH_ROWS = 1024
#: Batches per BATCH_ROWS rows of the whole-sequence search (its batches are grouped by the
#: path pieces their steps meet, and cut per pass over the footholds: rarely full).
BATCHES_PER_FULL = 2
#: Bytes the whole-sequence search keeps per candidate step (its cost, reason and the two
#: states: measured 294 MB peak for 3.0M steps on flat ground, 100 bytes a step with the base).
EDGE_BYTES = 64.0
MAX_GRADING = 12
GRADING_SLACK = 2
G = 9.81
PIECES_PER_SEGMENT = 2

#: Spec defaults the messages compare with (planner.spec.model).
_DEFAULT_Z_SAMPLES = 41
_DEFAULT_PERTURBATION_STEPS = 1000


@dataclass(frozen=True)
class Stage:
    """One stage of a run: its size, peak memory and expected time.

    ``field`` is the spec field that drives it, ``fix`` what to change to make it smaller.
    """

    name: str
    field: str
    size: str          # e.g. "1002001 curves"
    bytes: float       # [bytes] held by this stage at its peak
    seconds: float     # [s] expected wall time, all steps included
    fix: str
    step_seconds: float | None = None   # [s] of one step, for the stages repeated every step


@dataclass(frozen=True)
class Estimate:
    """The estimated peak memory and wall time of a problem's run, stage by stage."""

    stages: tuple[Stage, ...]
    steps: int          # steps planned at most
    capped: bool        # whether gait.max_steps, not the distance, bounds ``steps``
    candidates: int     # candidates of the largest landscape
    nodes: int          # nodes per candidate curve

    @property
    def peak_bytes(self) -> float:
        """Peak memory [bytes]: the base plus every stage (family members stay held)."""
        return BASE_BYTES + sum(s.bytes for s in self.stages)

    @property
    def seconds(self) -> float:
        """Expected wall time [s]."""
        return sum(s.seconds for s in self.stages)

    def summary(self) -> str:
        return (f"about {self.peak_bytes / GIB:.3g} GiB and {self.seconds:.3g} s ("
                + "; ".join(f"{s.name}: {s.size}" for s in self.stages) + ")")


def _densest(xs: np.ndarray, width: float) -> int:
    """Most of the sorted ``xs`` inside any closed interval of length ``width``."""
    if xs.size == 0:
        return 0
    return int(np.max(np.searchsorted(xs, xs + width, side="right") - np.arange(xs.size)))


def _grading(step_max: float, v_min: float, c_min: float) -> int:
    """Apex grading levels of a span ``step_max`` at ``v_min`` (planner.phase.curves)."""
    apex = max(v_min * math.sqrt(c_min / G), 1e-12)
    levels = math.ceil(math.log2(max(step_max / apex, 1.0))) - GRADING_SLACK
    return int(min(max(levels, 0), MAX_GRADING))


def steps_needed(problem) -> int:
    """Most steps the run can take: ``max_steps``, or fewer when every step is at least
    ``step_length[0]`` long."""
    gait, s_min = problem.gait, problem.robot.step_length[0]
    if s_min > 0:
        return int(min(gait.max_steps, math.ceil((gait.goal_x - gait.first_foot) / s_min)))
    return int(gait.max_steps)


def estimate(problem) -> Estimate:
    """The work and memory of solving ``problem`` (a :class:`planner.Problem`), from its
    spec only."""
    terrain, robot, path, gait, solver = (problem.terrain, problem.robot, problem.com_path,
                                          problem.gait, problem.solver)
    s_min, s_max = robot.step_length
    stages = []

    # The CoM path: the family, then the NLP over the free heights.
    points = (path.start,) + tuple(path.waypoints)
    n_z = [1 if w.z is not None else path.z_samples + STRAIGHT_HEIGHTS for w in points]
    curves = sum(a * b for a, b in pairwise(n_z))
    n_free = sum(w.z is None for w in points)
    drive = "com_path.z_samples" if path.z_samples > _DEFAULT_Z_SAMPLES else "com_path.waypoints"
    stages.append(Stage("path family", drive, f"{curves} curves",
                        SAFETY * FAMILY_BYTES_PER_CURVE * curves,
                        SAFETY * FAMILY_SECONDS_PER_CURVE * curves,
                        "lower com_path.z_samples, give some waypoints a z, or use fewer "
                        "free waypoints"))
    if solver.path_search == "nlp" and n_free:
        stages.append(Stage("path NLP", "com_path.waypoints", f"{n_free} free heights", 0.0,
                            SAFETY * (PATH_NLP_SECONDS_FIXED + PATH_NLP_SECONDS_PER_FREE
                                      * n_free),
                            "use fewer free waypoints or give some a z"))

    # One step's candidates: the grid over the window, plus the vertices and no-step edges in
    # the densest window of the walk.
    width = s_max - s_min
    n_grid = math.floor(width / solver.grid_step + 1e-9) + 2
    walk = (gait.first_foot + s_min, gait.goal_x + s_max)
    special = np.concatenate([np.asarray(terrain.vertices_x, float),
                              np.ravel(np.asarray(getattr(terrain, "no_step", ()), float))])
    special = np.unique(special[(special >= walk[0]) & (special <= walk[1])])
    n_verts = _densest(special, width)
    n_cand = n_grid + n_verts
    n_steps = steps_needed(problem)
    capped = n_steps == gait.max_steps and (
        s_min == 0 or gait.max_steps < (gait.goal_x - gait.first_foot) / s_min)
    per_step = CANDIDATE_SECONDS_PER_POINT * n_cand
    grid_field = "solver.grid_step" if n_grid >= n_verts else "terrain"
    stages.append(Stage("candidate grid", grid_field,
                        f"{n_grid} grid points + {n_verts} vertices",
                        SAFETY * CANDIDATE_BYTES_PER_POINT * n_cand, SAFETY * per_step * n_steps,
                        "raise solver.grid_step or use a terrain with fewer vertices",
                        SAFETY * per_step))

    # The landscapes: (candidates x nodes) arrays.
    if solver.phase == "perturbation":
        nodes = solver.perturbation_steps + 1
        euler = EULER_SECONDS_PER_STEP * solver.perturbation_steps
        land_field = ("solver.perturbation_steps"
                      if solver.perturbation_steps > _DEFAULT_PERTURBATION_STEPS
                      else "solver.grid_step")
        land_fix = "lower solver.perturbation_steps, raise solver.grid_step or use phase: exact"
    else:
        xs = np.array([w.x for w in points])
        joints = _densest(xs[(xs > gait.first_foot) & (xs < gait.goal_x + s_max)], s_max)
        pieces = PIECES_PER_SEGMENT * (joints + 1)
        v_min = (gait.velocity_range[0] if gait.velocity_range is not None else
                 min((gait.apex_velocity,) + tuple(gait.apex_velocities or ())))
        panels = pieces + 2 * _grading(s_max, v_min, robot.com_offset[0])
        nodes, euler = NODES * panels, 0.0
        land_field = "solver.grid_step" if joints <= 1 else "com_path.waypoints"
        land_fix = "raise solver.grid_step or space the waypoints wider than step_length[1]"
    # With a velocity range each step tries the levels within reach of the back foot's.
    levels, reach = 1, 1
    if gait.velocity_range is not None:
        levels = solver.velocity_levels
        v_min, v_max = gait.velocity_range
        dv = gait.max_velocity_change
        spacing = (v_max - v_min) / (levels - 1)
        reach = levels if dv is None else min(levels, math.floor(2 * dv / spacing + 1e-9) + 1)
    per_node = LANDSCAPE_SECONDS_PER_NODE * TRANSITION_FACTOR.get(
        (solver.phase, solver.transition), 1.0)
    if solver.transition == "polyfit" and solver.phase == "exact" and land_field == "solver.grid_step":
        land_field = "solver.transition"
        land_fix = "use solver.transition: root, " + land_fix
    one = LANDSCAPE_SECONDS_FIXED + per_node * n_cand * nodes + euler
    stages.append(Stage("landscapes", land_field, f"{n_cand} candidates x {nodes} nodes",
                        SAFETY * LANDSCAPE_BYTES_PER_NODE * n_cand * nodes,
                        SAFETY * one * n_steps * reach, land_fix, SAFETY * one * reach))
    if solver.planner in WHOLE_SEQUENCE:
        # every (foothold, velocity) state's window, batched in rows of BATCH_ROWS steps: the
        # footholds are the grid's over the walk and every terrain vertex and no-step edge in
        # it (each window's candidates become states of their own)
        feet = math.ceil((gait.goal_x + s_max - gait.first_foot) / solver.grid_step)
        states = (feet + int(special.size)) * levels
        # (the Euler loop and a landscape's fixed cost are paid per batch of rows, the nodes
        # per row)
        rows = states * n_cand * reach
        n_batches = math.ceil(rows / BATCH_ROWS) * BATCHES_PER_FULL
        # (the Euler method's search node has its own price: its batches are large and its
        # steps' four curves cheaper a node than a greedy landscape's, see SEARCH_EULER_NODE)
        search_node = per_node if solver.phase != "perturbation" else \
            SEARCH_EULER_NODE * TRANSITION_FACTOR.get((solver.phase, solver.transition), 1.0)
        search_s = SAFETY * (search_node * nodes * rows
                             + (euler + LANDSCAPE_SECONDS_FIXED) * n_batches)
        field_, fix = whole_sequence_option(solver, land_field, levels, nodes,
                                            vertices=special.size > feet)
        stages.append(Stage("whole-sequence search", field_,
                            f"{states} states x {n_cand * reach} steps each",
                            SAFETY * (LANDSCAPE_BYTES_PER_NODE * min(rows, BATCH_ROWS) * nodes
                                      + EDGE_BYTES * rows),
                            search_s, fix, None))
    if solver.foot_search == "nlp" and solver.planner not in WHOLE_SEQUENCE and n_verts:
        # greedy's foothold refinement: Newton steps on every terrain piece of the window
        one = REFINE_SECONDS_PER_PIECE * n_verts
        stages.append(Stage("foothold refinement", "solver.foot_search", f"{n_verts} pieces",
                            0.0, SAFETY * one * n_steps,
                            "use solver.foot_search: grid or a terrain with fewer vertices",
                            SAFETY * one))
    fixed = STEP_SECONDS.get(solver.foot_search, STEP_SECONDS["nlp"])
    stages.append(Stage("step records", "gait.max_steps" if capped else "solver.grid_step",
                        f"{n_steps} steps", SAFETY * RECORD_BYTES_PER_CANDIDATE * n_cand * n_steps,
                        SAFETY * fixed * n_steps,
                        "lower gait.max_steps or give robot.step_length a larger minimum",
                        SAFETY * fixed))
    return Estimate(tuple(stages), n_steps, capped, n_cand, nodes)


def whole_sequence_option(solver, land_field: str, levels: int, nodes: int,
                          vertices: bool = False) -> tuple[str, str]:
    """The spec option that drives the whole-sequence search's work, and how to make it less:
    the paper's methods (``phase: perturbation``, ``transition: polyfit``) price every step of
    every state, so they are named first when they are chosen; then a terrain with more
    vertices than grid points on the walk (``vertices``), each vertex a state whose window holds
    the vertices near it: ``solver.planner`` (greedy meets only each step's window)."""
    general = "raise solver.grid_step, lower solver.velocity_levels or use solver.planner: greedy"
    if land_field == "solver.perturbation_steps":
        return land_field, f"lower solver.perturbation_steps, {general}"
    if solver.phase == "perturbation":
        ratio = nodes / NODES / 2
        return ("solver.phase", f"use solver.phase: exact (about {ratio:.0f}x fewer nodes a "
                f"curve) or lower solver.perturbation_steps, {general}")
    if solver.transition == "polyfit":
        return "solver.transition", f"use solver.transition: root, {general}"
    if vertices and levels == 1:
        return ("solver.planner", "use solver.planner: greedy (it meets only each step's "
                "window, not every vertex's), or a terrain with fewer vertices")
    return ("solver.velocity_levels" if levels > 1 else "solver.grid_step"), general


def _error(problem, field: str, message: str) -> SpecError:
    return SpecError(message, source=problem.source or "<mapping>", field=field)


def load_problem(spec, *, source=None, budget: bool = True):
    """:func:`planner.spec.loader.load_problem`, the problem then held to the solve budget
    (:func:`check_budget`) unless ``budget`` is False (a problem only read back, such as the
    spec a plan.json carries when it is verified). The error of a spec file names the line
    of the field that drives the work."""
    problem = spec_loader.load_problem(spec, source=source)
    if budget:
        try:
            check_budget(problem)
        except SpecError as exc:
            line = None
            if isinstance(spec, (str, os.PathLike)) and source is None:
                line = line_of(Path(spec), exc.field)
            if line is None:
                raise
            raise SpecError(exc.message, source=f"{problem.source}:{line}",
                            field=exc.field) from None
    return problem


def check_reach(problem) -> None:
    """Refuse a goal farther than ``max_steps`` steps of ``step_length[1]`` from the first
    foot."""
    gait, s_max = problem.gait, problem.robot.step_length[1]
    distance, reach = gait.goal_x - gait.first_foot, gait.max_steps * s_max
    if distance > reach * (1 + 1e-12) + 1e-12:
        need = math.ceil(distance / s_max * (1 - 1e-12))
        raise _error(problem, "gait.max_steps", f"{gait.max_steps} step(s) of at most {s_max:g} m "
                      f"(robot.step_length[1]) reach x={gait.first_foot + reach:g} m, short of "
                      f"goal_x ({gait.goal_x:g} m); raise gait.max_steps to at least {need} or "
                      "move gait.goal_x back")


def check_budget(problem) -> Estimate:
    """Refuse a problem whose estimated peak memory or wall time is over ``solver.memory_budget``
    [GiB] or ``solver.work_budget`` [s] (None: no limit), naming the field that drives the
    largest stage (:class:`SpecError`); returns the estimate."""
    check_reach(problem)
    est = estimate(problem)
    solver = problem.solver
    memory, work = solver.memory_budget, solver.work_budget
    if memory is not None and est.peak_bytes > memory * GIB:
        stage = max(est.stages, key=lambda s: s.bytes)
        raise _error(problem, stage.field, f"{stage.name} ({stage.size}): an estimated "
                      f"{stage.bytes / GIB:.3g} GiB ({est.peak_bytes / GIB:.3g} GiB in all) is "
                      f"over solver.memory_budget = {memory:g} GiB; {stage.fix}, or raise "
                      "solver.memory_budget (null: no limit)")
    if work is not None and est.seconds > work:
        stage = max(est.stages, key=lambda s: s.seconds)
        where, fix = stage.field, stage.fix
        if est.capped and stage.step_seconds is not None and stage.step_seconds <= work:
            where = "gait.max_steps"
            fix = fix if "gait.max_steps" in fix else f"lower gait.max_steps, or {fix}"
        raise _error(problem, where, f"{stage.name} ({stage.size}, {est.steps} step(s)): an estimated "
                      f"{stage.seconds:.3g} s ({est.seconds:.3g} s in all) is over "
                      f"solver.work_budget = {work:g} s; {fix}, or raise solver.work_budget "
                      "(null: no limit)")
    return est
