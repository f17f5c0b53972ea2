"""The push-survival benchmark: the largest push survived each way, with and without
replanning; replanning never survives a smaller push than the fixed plan (to the bisection's
resolution)."""

from __future__ import annotations

import pytest

from planner.sim.push_recovery import apex_time, push_survival


@pytest.mark.slow
def test_replanning_survives_at_least_the_fixed_plans_push(shipped_plan):
    plan = shipped_plan("flat")
    tol = 0.2
    out = push_survival(plan.problem, plan=plan, most=1.0, tol=tol)
    for name, sign in (("forward", 1), ("backward", -1)):
        rows = out[name]
        for mode in ("replan", "fixed"):
            assert sign * rows[mode]["dvx"] >= 0 and rows[mode]["runs"] >= 1
        assert abs(rows["replan"]["dvx"]) >= abs(rows["fixed"]["dvx"]) - tol, out
        for mode in ("replan", "fixed"):
            error = rows[mode]["speed_error"]
            assert error is None or 0 <= error < abs(rows[mode]["dvx"]) + 0.05


def test_apex_times_are_the_plans_step_times(shipped_plan):
    plan = shipped_plan("flat")
    assert apex_time(plan, 0) == 0.0
    step = plan.steps[0].transition
    assert apex_time(plan, 1) == pytest.approx(step.t_back + step.t_front, rel=1e-12)
    assert apex_time(plan, 2) > apex_time(plan, 1)
