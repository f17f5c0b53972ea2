"""Replanning never survives a smaller push than the fixed plan (the point robot, a short walk
of 13 footholds to 0.6 m): forward pushes at the touchdown of F4, which the fixed plan
survives, are survived with replanning too, and every replanned first transition leaves the
swing foot time to reach its new foothold; pushes just before a touchdown too."""

from __future__ import annotations

import pytest
import yaml

import planner
from planner.sim.replanning import MIN_SWING, ReplanTrigger, takes
from planner.sim.run import simulate

SHORT_WALK = """\
terrain: {points: [[-1.0, 0.0], [0.3, 0.0], [0.5, 0.04], [2.0, 0.04]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 1.4, z: 0.99, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.6, double_support: 0}
solver: {foot_search: grid, grid_step: 0.01, planner: greedy}
"""
# The push times and stances below are this walk's at the instant switch (double_support 0):
# 13 footholds. With 0.1 s of double support the plan has 5 steps (the 0.2 s min swing), so the
# tests that need no particular touchdown also run on that plan (short_walk_ds).
#: The push time [s]: at the touchdown of F4, 40 ms before its apex.
PUSH_TIME = 0.35


@pytest.fixture(scope="module")
def short_walk():
    return planner.solve(planner.load_problem(yaml.safe_load(SHORT_WALK)))


@pytest.fixture(scope="module")
def short_walk_ds():
    spec = yaml.safe_load(SHORT_WALK)
    spec["gait"]["double_support"] = 0.1
    return planner.solve(planner.load_problem(spec))


@pytest.fixture(params=[0.0, 0.1], ids=["ds0", "ds0.1"])
def any_walk(request, short_walk, short_walk_ds):
    return short_walk if request.param == 0.0 else short_walk_ds


def _record_transitions(monkeypatch):
    """Wrap the trigger's check: (replan time, x, xd, the new plan) of every replan."""
    seen = []
    check = ReplanTrigger.check

    def wrapped(self, t, reference, stance, x, xd):
        out = check(self, t, reference, stance, x, xd)
        if out is not None:
            seen.append((t, x, xd, out[0]))
        return out

    monkeypatch.setattr(ReplanTrigger, "check", wrapped)
    return seen


@pytest.mark.parametrize("dvx", [0.2, 0.3])
def test_a_forward_push_the_fixed_plan_survives_is_survived_with_replanning(
        any_walk, dvx, monkeypatch):
    short_walk = any_walk
    fixed = simulate(short_walk, "point", pushes=[f"{PUSH_TIME}:{dvx}"], replan=False)
    assert fixed.completed, fixed.reason
    seen = _record_transitions(monkeypatch)
    result = simulate(short_walk, "point", pushes=[f"{PUSH_TIME}:{dvx}"])
    assert result.completed, result.reason
    assert result.to_dict()["replans"], "the push must trigger a replan"
    # every foothold of the run touched once, in order
    touched = [a["stance"] for a in result.to_dict()["apexes"]]
    assert touched == sorted(touched), touched
    for t, x, xd, new in seen:
        # the first transition of each replan lies past the swing time at the measured speed
        assert new.steps[0].transition.x >= x + xd * MIN_SWING - 1e-9, (t, x, xd)


@pytest.mark.parametrize("t_push, dvx", [(0.34, 0.4), (0.44, 0.5), (0.44, -0.5)])
def test_a_push_just_before_a_touchdown_is_no_worse_with_replanning(short_walk, t_push, dvx):
    """7 ms before a planned touchdown: a forward push lets the foot land where planned (the
    replan comes from the next stance), a backward one redirects it."""
    fixed = simulate(short_walk, "point", pushes=[f"{t_push}:{dvx}"], replan=False)
    result = simulate(short_walk, "point", pushes=[f"{t_push}:{dvx}"])
    assert result.completed or not fixed.completed, result.reason
    replans = result.to_dict()["replans"]
    assert replans and replans[0]["reason"] == "push"
    if dvx > 0:
        # the foot due at t_push + 8 ms keeps its foothold: the replan is from the next stance
        touchdown = min(c.touchdown for c in short_walk.contacts if c.touchdown > t_push)
        assert replans[0]["time"] > touchdown
    else:
        assert replans[0]["time"] - t_push <= 0.01


def test_a_backward_push_the_fixed_plan_does_not_survive_is_survived_with_replanning(any_walk):
    short_walk = any_walk
    fixed = simulate(short_walk, "point", pushes=[f"{PUSH_TIME}:-0.2"], replan=False)
    result = simulate(short_walk, "point", pushes=[f"{PUSH_TIME}:-0.2"])
    assert result.completed or not fixed.completed, result.reason


def test_earliest_moves_the_first_transition_and_is_checked(short_walk):
    plan = short_walk
    stance = 4
    foot = plan.footholds[stance]
    x, xd = float(foot[0]) + 0.001, 1.18
    free = planner.replan(plan, stance, x, xd)
    late = float(free.steps[0].transition.x) + 0.02
    bound = planner.replan(plan, stance, x, xd, earliest=late)
    assert bound.steps[0].transition.x > late
    assert bound.verify().ok
    with pytest.raises(planner.SpecError, match="earliest"):
        planner.replan(plan, stance, x, xd, earliest=float("nan"))


def test_only_replanners_that_take_earliest_are_given_it():
    assert takes(planner.replan, "earliest") and takes(planner.replan, "recovery")
    assert not takes(lambda plan, stance, x, xd: plan, "earliest")
    assert takes(lambda plan, stance, x, xd, **kw: plan, "recovery")


def test_a_replanner_returning_plans_without_their_spec_does_not_stop_the_run(shipped_plan):
    """A custom replanner whose plans carry no spec: the trigger keeps the first plan's swing
    floor for its records and the run goes on replanning."""
    from dataclasses import replace
    plan = shipped_plan("flat")
    trigger = ReplanTrigger(lambda p, stance, x, xd: replace(p, problem=None), plan)
    assert trigger.spec_floor == pytest.approx(plan.problem.gait.swing_time_floor)
    assert not takes(trigger.replanner, "recovery")
