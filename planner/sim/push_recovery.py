"""The largest push a plan survives, with and without replanning (docs/replanning.md), for
``planner bench``: :func:`push_survival`.

A push ``dvx`` [m/s] comes :data:`AFTER_APEX` seconds after the plan's apex over foothold
:data:`STANCE`; the run survives when it completes (reaches the goal, every foothold touched,
no fall). The largest survived magnitude in each direction is found by bisection between 0 and
``most`` to ``tol`` (survival taken to be monotonic in the magnitude), and the speed error it
leaves: |mean measured apex speed - the plan's| over the last three apexes.
"""

from __future__ import annotations

import numpy as np

from ..planners import solve
from .run import simulate

#: The push comes this long [s] after the apex over foothold :data:`STANCE`.
AFTER_APEX = 0.05
#: The stance foot whose apex the push follows (early in the walk).
STANCE = 1


def apex_time(plan, stance: int) -> float:
    """[s] of the plan's apex over foothold ``stance`` (F0's apex at 0)."""
    return float(sum(s.transition.t_back + s.transition.t_front for s in plan.steps[:stance]))


def speed_error(result, plan) -> float | None:
    """|mean measured apex speed - the plan's| over the run's last three apexes [m/s] (None
    with fewer than three)."""
    apexes = result.to_dict()["apexes"][-3:]
    if len(apexes) < 3:
        return None
    planned = [plan.apex_velocity] + [s.v_front for s in plan.steps]
    return float(abs(np.mean([a["xd"] for a in apexes])
                     - np.mean([planned[min(a["stance"], len(planned) - 1)] for a in apexes])))


def pushed_run(plan, dvx: float, *, replan: bool = True, robot: str = "point",
               stance: int = STANCE, after: float = AFTER_APEX):
    """The run of ``plan`` pushed by ``dvx`` [m/s] ``after`` seconds past its apex over
    ``stance``."""
    push = f"{apex_time(plan, stance) + after}:{dvx}"
    return simulate(plan, robot, pushes=[push], replan=replan)


def largest_push(plan, sign: int, *, replan: bool = True, robot: str = "point",
                 most: float = 1.5, tol: float = 0.05) -> dict:
    """The largest push magnitude [m/s] in direction ``sign`` (+1 forward, -1 backward) that
    ``plan`` survives (bisection to ``tol`` in [0, ``most``]): ``{"dvx", "speed_error",
    "runs"}`` (``dvx`` 0 and its error when even the smallest push tried falls)."""
    runs = 0

    def survives(magnitude):
        nonlocal runs
        runs += 1
        result = pushed_run(plan, sign * magnitude, replan=replan, robot=robot)
        return result.to_dict()["completed"], result

    ok, best = survives(most)
    lo, hi = (most, most) if ok else (0.0, most)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        ok, result = survives(mid)
        if ok:
            lo, best = mid, result
        else:
            hi = mid
    if lo == 0.0:
        best = simulate(plan, robot, replan=replan)
    return {"dvx": sign * lo, "speed_error": speed_error(best, plan), "runs": runs}


def push_survival(problem, robot: str = "point", plan=None, **options) -> dict:
    """For each direction and with and without replanning, the largest push survived and the
    speed error it leaves (:func:`largest_push`; ``options`` go to it):
    ``{"forward": {"replan": {...}, "fixed": {...}}, "backward": {...}}``."""
    plan = solve(problem) if plan is None else plan
    return {name: {mode: largest_push(plan, sign, replan=(mode == "replan"), robot=robot,
                                      **options)
                   for mode in ("replan", "fixed")}
            for name, sign in (("forward", 1), ("backward", -1))}
