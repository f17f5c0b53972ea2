"""planner.replan: the same footholds from a state on the plan, the first transition of a
perturbed state against an independent integration (scipy), certification, plan.json round trip,
unrecoverable states and bad arguments."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest
from scipy.optimize import brentq

import planner
from planner.errors import InfeasibleError, SpecError
from planner.planners.replan_bench import BENCH_SCALES, bench_states, replan_times
from planner.results.plan import Plan
from planner.problems import PROBLEMS_DIR

CASES = ["flat", "rough", "stairs"]


def _velocities(plan):
    return np.array([plan.apex_velocity] + [s.v_front for s in plan.steps])


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("stance", [0, 1, 2])
def test_from_the_plans_own_state_the_same_footholds(shipped_plan, name, stance):
    plan = shipped_plan(name)
    foot = plan.footholds[stance]
    new = planner.replan(plan, stance, float(foot[0]), float(_velocities(plan)[stance]))
    assert new.footholds.shape == plan.footholds[stance:].shape
    np.testing.assert_allclose(new.footholds, plan.footholds[stance:], rtol=0, atol=1e-6)
    np.testing.assert_allclose(_velocities(new), _velocities(plan)[stance:], rtol=0, atol=1e-9)


@lru_cache(maxsize=None)
def _instant_plan(name: str):
    """Shipped ``name`` with the paper's instant switch: the crossing of the two feet's curves
    is then the transition (with a double support the CoM leaves the back foot's curve at
    x_td)."""
    problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
    return planner.solve(replace(problem, gait=replace(problem.gait, double_support=0.0)))


def _state_between(plan, stance, frac, reference_w):
    """A state (x, xd) on the plan's phase curve of ``stance``: ``frac`` of the way from the
    stance foot to its step's transition."""
    step = plan.steps[stance]
    x = float(step.back[0] + frac * (step.transition.x - step.back[0]))
    if frac == 0:
        return x, float(step.v_back)
    w = reference_w(plan.path, step.back, step.v_back, [x])[0]
    return x, math.sqrt(w)


def _ref_transition(path, back, v_back, front, v_front, reference_w):
    """The crossing x [m] of the two feet's curves, both by scipy (DOP853, 1e-12)."""
    def gap(x):
        return (reference_w(path, back, v_back, [x])[0]
                - reference_w(path, front, v_front, [x])[0])
    lo, hi = float(back[0]) + 1e-9, float(front[0]) - 1e-9
    return brentq(gap, lo, hi, xtol=1e-12)


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("scale,frac", [(1.25, 0.3), (0.8, 0.3), (1.1, -0.5), (0.9, 0.0)])
def test_perturbed_first_transition_agrees_with_scipy(ivp_w, name, scale, frac):
    plan = _instant_plan(name)
    stance = 1
    x, xd = _state_between(plan, stance, frac, ivp_w)
    xd *= scale
    new = planner.replan(plan, stance, x, xd)
    first = new.steps[0]
    np.testing.assert_allclose(first.back, plan.footholds[stance], atol=0)
    # the apex velocity of the curve through (x, xd): scipy's curve from that apex meets it
    w = ivp_w(plan.path, first.back, new.apex_velocity, [x])[0] if frac else \
        new.apex_velocity ** 2
    assert w == pytest.approx(xd * xd, rel=1e-8)
    assert (new.apex_velocity - _velocities(plan)[stance]) * (scale - 1) > 0
    x_ref = _ref_transition(plan.path, first.back, first.v_back, first.front, first.v_front,
                           ivp_w)
    assert abs(first.transition.x - x_ref) <= 1e-6
    if frac > 0:
        assert first.transition.x > x     # the transition lies ahead of the measured state


#: (plan, push): at the default 0.1 s double support with its automatic 0.2 s shortest swing,
#: a 30 % push is more than steps of at most 0.4 m carry (at >= 1.35 m/s the 0.1 s double
#: support and the two 0.1 s half swings take over 0.4 m): those plans get 10 %, the paper's
#: instant switch keeps 30 %.
PUSHES = [("default", 1.1), ("instant", 1.3)]


def _pushed_plan(shipped_plan, name: str, kind: str):
    return shipped_plan(name) if kind == "default" else _instant_plan(name)


@pytest.mark.parametrize("kind,push", PUSHES)
@pytest.mark.parametrize("name", ["rough", "stairs"])
def test_replanned_plan_certifies_and_round_trips(shipped_plan, ivp_w, tmp_path, name, kind,
                                                  push):
    plan = _pushed_plan(shipped_plan, name, kind)
    x, xd = _state_between(plan, 1, 0.4, ivp_w)
    new = planner.replan(plan, 1, x, xd * push)
    assert new.verify().verification["ok"]
    path = new.save(tmp_path / "plan.json")
    back = Plan.load(path)
    np.testing.assert_allclose(back.footholds, new.footholds, atol=1e-12)
    assert back.verify().verification["ok"]


@pytest.mark.parametrize("kind,push", PUSHES)
@pytest.mark.parametrize("name", CASES)
def test_steers_back_within_the_velocity_change(shipped_plan, ivp_w, name, kind, push):
    plan = _pushed_plan(shipped_plan, name, kind)
    x, xd = _state_between(plan, 1, 0.3, ivp_w)
    new = planner.replan(plan, 1, x, xd * push)
    assert new.apex_velocity > _velocities(plan)[1]       # the push is felt
    dv = plan.problem.gait.max_velocity_change
    v = _velocities(new)
    if dv is not None:
        assert np.all(np.abs(np.diff(v)) <= dv + 1e-9)
    lo, hi = plan.problem.gait.velocity_range or (v[-1], v[-1])
    assert lo - 1e-9 <= v[-1] <= hi + 1e-9
    assert new.footholds[-1, 0] >= plan.problem.gait.goal_x - 1e-9


def test_planned_again_to_the_goal_with_an_infinite_horizon(shipped_plan, ivp_w):
    plan = shipped_plan("rough")
    x, xd = _state_between(plan, 1, 0.3, ivp_w)
    new = planner.replan(plan, 1, x, xd * 1.2, horizon=math.inf)
    assert new.verify().verification["ok"]
    assert new.footholds[-1, 0] >= plan.problem.gait.goal_x - 1e-9


def test_a_speed_the_swing_floor_keeps_is_said_and_recovered_on_request(shipped_plan):
    """At 1.24 m/s over rough's foothold 1 no slower step meets the automatic 0.2 s swing floor
    (each half of a slowing stance is too short): the plan keeps the speed and says so; with
    ``recovery=True`` recovery steps (0.1 s) steer it back to 1 m/s within the velocity
    change per step, certified, their floor in the new plan's spec."""
    plan = shipped_plan("rough")
    assert plan.problem.gait.swing_time_floor == pytest.approx(0.2)
    kept = planner.replan(plan, 1, -0.25, 1.25)
    v = _velocities(kept)
    assert np.ptp(v) < 1e-12 and v[0] > 1.2
    (said,) = [w for w in kept.warnings if "comes back to" in w]
    assert "gait.min_swing_time 0.2 s" in said and "recovery=True" in said
    back = planner.replan(plan, 1, -0.25, 1.25, recovery=True)
    v = _velocities(back)
    assert v[0] == pytest.approx(kept.apex_velocity) and v[-1] == pytest.approx(1.0)
    assert np.all(np.abs(np.diff(v)) <= plan.problem.gait.max_velocity_change + 1e-9)
    assert back.problem.gait.min_swing_time == pytest.approx(0.1)
    assert any("recovery steps, gait.min_swing_time 0.1 s" in w for w in back.warnings)
    assert back.verify().verification["ok"]
    # a state the spec's floor steers back needs no recovery and says nothing of it
    slow = planner.replan(plan, 1, -0.25, 0.8, recovery=True)
    assert _velocities(slow)[-1] == pytest.approx(1.0)
    assert slow.problem.gait.min_swing_time is None
    assert not any("recovery" in w or "comes back" in w for w in slow.warnings)


def test_recovery_of_a_replanned_plan_is_not_cut_again(shipped_plan):
    """A replanned plan's spec carries its recovery floor (0.1 s): given as seconds (as the
    simulation gives half its first plan's floor), a replan of it keeps that floor rather than
    halving it again; True halves the given plan's own; a bad value is named."""
    plan = shipped_plan("rough")
    once = planner.replan(plan, 1, -0.25, 1.25, recovery=True)
    assert once.problem.gait.min_swing_time == pytest.approx(0.1)
    x = float(once.footholds[1][0]) + 0.05
    again = planner.replan(once, 1, x, 1.3, recovery=0.1)
    assert again.problem.gait.swing_time_floor == pytest.approx(0.1)
    halved = planner.replan(once, 1, x, 1.3, recovery=True)
    assert halved.problem.gait.swing_time_floor <= 0.1 + 1e-12
    with pytest.raises(SpecError, match="recovery"):
        planner.replan(plan, 1, -0.25, 1.25, recovery="yes")


def test_a_stalling_state_cannot_recover(shipped_plan):
    plan = shipped_plan("rough")
    step = plan.steps[1]
    x = float(step.back[0] - 0.12)       # behind the stance foot, too slow to climb over it
    with pytest.raises(InfeasibleError, match="cannot recover: xdot 0.05 m/s") as info:
        planner.replan(plan, 1, x, 0.05)
    assert "stalls before the apex" in str(info.value)


def test_a_backward_state_cannot_recover(shipped_plan):
    plan = shipped_plan("flat")
    with pytest.raises(InfeasibleError, match="cannot recover"):
        planner.replan(plan, 1, float(plan.footholds[1, 0]), -0.2)


@pytest.mark.parametrize("kwargs,field", [
    (dict(stance=99), "stance"), (dict(stance=-1), "stance"), (dict(stance=True), "stance"),
    (dict(x=float("nan")), "x"), (dict(x=1e3), "x"), (dict(horizon=0), "horizon"),
    (dict(horizon=1.5), "horizon")])
def test_bad_arguments_name_their_field(shipped_plan, kwargs, field):
    plan = shipped_plan("flat")
    args = dict(stance=1, x=float(plan.footholds[1, 0]), xd=1.0) | kwargs
    horizon = args.pop("horizon", None)
    with pytest.raises(SpecError) as info:
        planner.replan(plan, args["stance"], args["x"], args["xd"], horizon=horizon)
    assert info.value.field == field


def test_bench_hook_times_every_state():
    # the instant switch: on the default plan (0.1 s double support, 0.2 s shortest swing) the
    # greedy replan of one of the benchmark's states (stance 0, -20 %) gets stuck at step 4
    plan = _instant_plan("rough")
    states = bench_states(plan)
    assert len(states) == min(4, len(plan.steps) - 1) * len(BENCH_SCALES)
    out = replan_times(plan.problem, plan)
    assert out["states"] == len(states) == len(out["seconds"])
    assert out["min_s"] <= out["median_s"] and all(s > 0 for s in out["seconds"])
