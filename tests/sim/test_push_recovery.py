"""The push-survival benchmark: the largest push survived each way, with and without
replanning; replanning never survives a smaller push than the fixed plan (to the bisection's
resolution)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import planner
from planner.results.trajectory import plan_trajectory
from planner.sim.push_recovery import AFTER_APEX, STANCE, apex_time, push_survival


def energy_speed_error(plan, dvx: float) -> float:
    """The apex speed error a push of ``dvx`` [m/s] leaves on a level CoM path (closed form): the
    push at speed v_p changes the orbital energy by ((v_p + dvx)^2 - v_p^2) / 2, which the
    fixed plan's symmetric steps carry from apex to apex: |sqrt(v_a^2 + 2 v_p dvx + dvx^2) - v_a|
    (v_p the plan's own speed at the push)."""
    traj = plan_trajectory(plan)
    v_p = float(np.interp(apex_time(plan, STANCE) + AFTER_APEX, traj.t, traj.xd))
    v_a = plan.apex_velocity
    return abs(math.sqrt(max(0.0, v_a ** 2 + 2 * v_p * dvx + dvx ** 2)) - v_a)


@pytest.mark.slow
@pytest.mark.parametrize("double_support", [0.1, 0.0])
def test_replanning_survives_at_least_the_fixed_plans_push(shipped_plan, double_support):
    plan = shipped_plan("flat")
    assert plan.problem.gait.double_support == 0.1 and np.ptp(plan.footholds[:, 1]) == 0
    if double_support != 0.1:
        problem = plan.problem
        plan = planner.solve(replace(problem, gait=replace(problem.gait,
                                                             double_support=double_support)))
    tol = 0.2
    out = push_survival(plan.problem, plan=plan, most=1.0, tol=tol)
    for name, sign in (("forward", 1), ("backward", -1)):
        rows = out[name]
        for mode in ("replan", "fixed"):
            assert sign * rows[mode]["dvx"] >= 0 and rows[mode]["runs"] >= 1
        assert abs(rows["replan"]["dvx"]) >= abs(rows["fixed"]["dvx"]) - tol, out
        # the error can exceed the push (pushed faster than the apex speed): the energy's
        # closed form is what the fixed plan keeps, replanning keeps no more
        for mode in ("replan", "fixed"):
            error = rows[mode]["speed_error"]
            if error is None:
                continue
            expected = energy_speed_error(plan, rows[mode]["dvx"])
            assert 0 <= error <= expected + 0.05, (mode, name, error, expected)
            if mode == "fixed":
                assert abs(error - expected) <= 0.05, (name, error, expected)


def test_apex_times_are_the_plans_step_times(shipped_plan):
    plan = shipped_plan("flat")
    assert apex_time(plan, 0) == 0.0
    step = plan.steps[0].transition
    assert apex_time(plan, 1) == pytest.approx(step.t_back + step.t_front, rel=1e-12)
    assert apex_time(plan, 2) > apex_time(plan, 1)
