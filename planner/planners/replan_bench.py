"""The replan benchmark (docs/replanning.md): :func:`replan_median_seconds`, for ``planner
bench``.

A problem is planned once; then, from a warm process (one untimed replan first, so that the
plan's :class:`~planner.planners.replan.Replanner` is built), every state of
:func:`bench_states` is replanned and timed: the plan's own CoM state at :data:`BENCH_FRACTION`
of the way from each of the first :data:`BENCH_STANCES` stance feet to their transition, with
the velocity scaled by each of :data:`BENCH_SCALES` (pushes of about -20 % to +20 %).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InfeasibleError
from ..phase.curves import propagate_exact
from ..results.plan import Plan
from . import solve
from .replan import replan

#: Stance feet (from the first) the benchmark replans over.
BENCH_STANCES = 4
#: Where on the stance the measured state is: this fraction of the way to the transition.
BENCH_FRACTION = 0.3
#: The measured velocity: the plan's there times each of these.
BENCH_SCALES = (0.8, 0.9, 1.1, 1.2)


def bench_states(plan: Plan) -> list[tuple[int, float, float]]:
    """(stance, x [m], xd [m/s]) of the benchmark's measured states on ``plan``."""
    states = []
    for stance in range(min(BENCH_STANCES, len(plan.steps) - 1)):
        step = plan.steps[stance]
        x = float(step.back[0] + BENCH_FRACTION * (step.transition.x - step.back[0]))
        curve = propagate_exact(plan.path, step.back[None], np.array([step.v_back]), x)
        xd = math.sqrt(float(curve.w[0, -1]))
        states.extend((stance, x, xd * s) for s in BENCH_SCALES)
    return states


def replan_times(problem, plan: Plan | None = None) -> dict:
    """Wall-clock seconds of each warm replan of :func:`bench_states` (``plan``: the problem's
    plan when already made): ``{"seconds": [...], "median_s", "min_s", "states", "steps"}``."""
    plan = solve(problem) if plan is None else plan
    states = bench_states(plan)
    if not states:
        raise ValueError(f"{plan.name}: a replan benchmark needs a plan of at least 2 steps")
    try:
        replan(plan, *states[0])        # warm: the plan's Replanner is built here
    except InfeasibleError:
        pass
    seconds, steps, refused = [], [], 0
    for state in states:
        started = time.perf_counter()
        try:
            new = replan(plan, *state)
        except InfeasibleError:      # a state no step of the spec's limits carries
            refused += 1
            continue
        seconds.append(time.perf_counter() - started)
        steps.append(len(new.steps))
    if not seconds:
        raise ValueError(f"{plan.name}: no benchmark state of the plan can be replanned")
    return {"seconds": seconds, "median_s": float(np.median(seconds)),
            "min_s": float(np.min(seconds)), "states": len(states), "steps": steps,
            "refused": refused}


def replan_median_seconds(problem, plan: Plan | None = None) -> float:
    """The median wall-clock seconds of a warm replan of ``problem``'s plan
    (:func:`replan_times`)."""
    return replan_times(problem, plan)["median_s"]
