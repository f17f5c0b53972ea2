"""Planning with a double support (docs/double_support.md): dp stays exact on its grid, every
step's double support lies inside its step and lasts gait.double_support, and 0 is the instant
switch."""

from __future__ import annotations

import numpy as np
import pytest

import planner
from planner.phase.double_support import propagate_double
from planner.phase.curves import OK, interpolate_exact
from planner.phase.transition import step_transitions

from .test_dp import BUMP, bump_path, enumerate_best, problem_of, total

T = 0.1


def test_dp_equals_exhaustive_enumeration_with_double_support():
    problem = problem_of(BUMP, gait={"double_support": T})
    plan = planner.solve(problem, path_plan=bump_path(), planner="dp")
    assert plan.status == "ok"
    best = enumerate_best(problem, bump_path().path)
    assert total(plan) == pytest.approx(best, rel=1e-7, abs=1e-12)
    # and it is another optimum than the instant switch's
    plain = planner.solve(problem_of(BUMP, gait={"double_support": 0.0}), path_plan=bump_path(),
                          planner="dp")
    assert total(plain) != pytest.approx(total(plan), rel=1e-6)


@pytest.mark.parametrize("name", ["greedy", "dp"])
def test_each_step_holds_its_double_support(name):
    problem = problem_of(BUMP, gait={"double_support": T, "goal_x": 0.8},
                         solver={"grid_step": 0.02})
    plan = planner.solve(problem, path_plan=bump_path(), planner=name)
    assert plan.status == "ok" and plan.steps
    path = bump_path().path
    for s in plan.steps:
        ds = s.double_support
        assert ds is not None
        assert s.back[0] <= ds.x_td < s.transition.x < s.front[0] + 1e-12
        assert ds.x_lo == pytest.approx(s.transition.x, abs=1e-12)
        assert ds.t_lo - ds.t_td == pytest.approx(T, abs=1e-9)
        assert 0 < ds.t_td < ds.t_lo == pytest.approx(s.transition.t_back, abs=1e-12)
        # the recorded state at the lift-off: the sliding pivot's curve re-propagated there
        sig = [float(sum(path.locate(np.array([x]))[k][0] for k in (0, 1)))
               for x in (ds.x_td, ds.x_lo)]
        tr = step_transitions(path, s.back, s.front[None], s.v_back, s.v_front)
        w_td = interpolate_exact(tr.back, tr.back.w, np.array([sig[0]]))
        curve = propagate_double(path, s.back, s.front, w_td, sig[0], sig[1])
        assert curve.curve.reason[0] == OK
        assert np.sqrt(curve.curve.w[0, -1]) == pytest.approx(s.transition.xdot, rel=1e-9)


def test_zero_is_the_instant_switch():
    """T = 0 takes the instant switch's code path: no double support in the records; a tiny T
    moves no foothold (1e-12 m) and the lift-off and touchdown by about T xd."""
    zero = planner.solve(problem_of(BUMP, gait={"double_support": 0.0}), path_plan=bump_path(),
                         planner="dp")
    assert all(s.double_support is None for s in zero.steps)
    assert "double_support" not in zero.to_dict()["steps"][0]
    tiny = planner.solve(problem_of(BUMP, gait={"double_support": 1e-6}),
                         path_plan=bump_path(), planner="dp")
    np.testing.assert_allclose([s.front for s in tiny.steps], [s.front for s in zero.steps],
                               rtol=0, atol=1e-12)
    for a, b in zip(tiny.steps, zero.steps):
        assert a.double_support.x_td < b.transition.x < a.double_support.x_lo
        assert a.double_support.x_lo - a.double_support.x_td < 2e-6 * b.transition.xdot
        assert a.cost == pytest.approx(b.cost, rel=1e-4, abs=1e-9)


@pytest.mark.parametrize("name", ["greedy", "dp"])
def test_a_duration_no_step_fits_names_the_field_and_the_largest_value(name):
    """2 s fits no first step: infeasible, naming gait.double_support and the largest value
    found, which is feasible for that step while 1 cm/s-worth more is not (no shortest swing:
    the duration's limit alone)."""
    problem = problem_of(BUMP, gait={"double_support": 2.0, "min_swing_time": 0})
    with pytest.raises(planner.InfeasibleError) as err:
        planner.solve(problem, path_plan=bump_path(), planner=name)
    msg = str(err.value)
    assert "gait.double_support" in msg and "double support" in msg
    found = float(msg.split("feasible for this step")[1].split(" is ")[1].split(" s")[0])
    assert 0 < found < 2.0
    below = found - 0.002    # the bisection's resolution is 2 s / 4096
    first = planner.solve(problem_of(BUMP, gait={"double_support": below, "min_swing_time": 0,
                                                 "max_steps": 1,
                                                 "goal_x": -0.45}),
                          path_plan=bump_path(), planner="greedy")
    assert first.steps and first.steps[0].double_support.duration == pytest.approx(below,
                                                                                   abs=1e-9)
    with pytest.raises(planner.InfeasibleError):
        planner.solve(problem_of(BUMP, gait={"double_support": found + 0.01, "min_swing_time": 0,
                                             "max_steps": 1,
                                             "goal_x": -0.45}),
                      path_plan=bump_path(), planner="greedy")


@pytest.mark.parametrize("value", [-0.1, "abc", float("nan")])
def test_bad_durations_name_the_field(value):
    with pytest.raises(planner.SpecError, match="gait.double_support"):
        problem_of(BUMP, gait={"double_support": value})


def test_a_phase_method_without_double_support_is_a_spec_error():
    """The perturbation phase knows the instant switch only: a clear error naming the field
    (exit 2 on the command line), not a crash in the planner; with 0 it plans."""
    with pytest.raises(planner.SpecError, match="solver.phase.*gait.double_support"):
        problem_of(BUMP, gait={"double_support": T}, solver={"phase": "perturbation"})
    problem_of(BUMP, gait={"double_support": 0}, solver={"phase": "perturbation"})


def test_greedy_over_a_velocity_range_plans_and_certifies():
    problem = problem_of(BUMP, gait={"double_support": T, "apex_velocity": [0.8, 1.2]})
    plan = planner.solve(problem, path_plan=bump_path(), planner="greedy")
    assert plan.status == "ok" and all(s.double_support is not None for s in plan.steps)
    for s in plan.steps:
        assert s.double_support.duration == pytest.approx(T, abs=1e-9)
    report = plan.verify().verification
    assert report["ok"], [k for k, c in report["checks"].items() if not c["ok"]]
