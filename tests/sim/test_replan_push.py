"""Push recovery in simulation (the point robot, CoM held on its path, phase-indexed): a +-0.3
m/s push 50 ms after an early apex of a long walk (a held-out case, not a shipped problem), or
50-100 ms before one, is survived with and without replanning; the fixed plan keeps the wrong
speed, replanning brings the last three apexes within 0.05 m/s of the plan's and at most half
the fixed plan's error; a nominal run replans nothing; gait.double_support 0 and 0.1."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

import planner
from planner.sim.run import simulate

LONG_WALK = """\
terrain: {generator: rough, x_range: [-1.0, 6.0], spacing: 0.10, amplitude: 0.02, seed: 11}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.97, heading: 0}
  waypoints: [{x: 5.7, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 4.6}
solver: {planner: greedy}
"""
#: The push comes this long after the apex over the first stance foot after F0 [s].
AFTER_APEX = 0.05


_WALKS = {}


def long_walk(double_support: float, min_swing_time: float | None = None):
    """The held-out long walk planned with ``gait.double_support`` and ``gait.min_swing_time``
    (null: automatic) (once)."""
    key = (double_support, min_swing_time)
    if key not in _WALKS:
        spec = yaml.safe_load(LONG_WALK)
        spec["gait"]["double_support"] = double_support
        if min_swing_time is not None:
            spec["gait"]["min_swing_time"] = min_swing_time
        _WALKS[key] = planner.solve(planner.load_problem(spec))
    return _WALKS[key]


def _apex_time(plan, stance: int) -> float:
    """[s] of the plan's apex over foothold ``stance`` (F0's apex at 0)."""
    return float(sum(s.transition.t_back + s.transition.t_front for s in plan.steps[:stance]))


def _errors(result, plan) -> np.ndarray:
    """(stance, time, |measured apex speed - plan's|) of each apex of the run."""
    planned = [plan.apex_velocity] + [s.v_front for s in plan.steps]
    return np.array([(a["stance"], a["time"], abs(a["xd"] - planned[a["stance"]]))
                     for a in result.to_dict()["apexes"]])


def speed_error(result, plan) -> float:
    """|mean measured apex speed - plan's| over the last three apexes [m/s]."""
    apexes = result.to_dict()["apexes"]
    assert len(apexes) >= 3
    planned = [plan.apex_velocity] + [s.v_front for s in plan.steps]
    last = apexes[-3:]
    return abs(np.mean([a["xd"] for a in last])
               - np.mean([planned[a["stance"]] for a in last]))


@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_a_nominal_run_replans_nothing(double_support):
    plan = long_walk(double_support)
    result = simulate(plan, "point")
    assert result.to_dict()["completed"]
    assert result.to_dict()["replans"] == []
    assert speed_error(result, plan) <= 0.01


def _push_bar(plan, t_push, dvx):
    """The bar for a push: survived with and without replanning; the fixed plan keeps a wrong
    speed (the CoM held on its path conserves the offset); replanning brings the last three
    apexes within 0.05 m/s of the plan's, at most half the fixed plan's error."""
    push = f"{t_push}:{dvx}"
    fixed = simulate(plan, "point", pushes=[push], replan=False)
    replanned = simulate(plan, "point", pushes=[push])
    f, r = fixed.to_dict(), replanned.to_dict()
    assert f["completed"] and not f["fell"], f["reason"]
    assert r["completed"] and not r["fell"], r["reason"]
    assert f["replans"] == [] and r["pushes"] == f["pushes"] and len(r["pushes"]) == 1
    first = r["replans"][0]
    assert first["reason"].startswith("push"), first["reason"]
    err_fixed, err_replan = speed_error(fixed, plan), speed_error(replanned, plan)
    assert err_fixed >= 0.5 * abs(dvx), err_fixed          # a fixed plan keeps the offset
    assert err_replan <= 0.05, err_replan
    assert err_replan <= 0.5 * err_fixed, (err_replan, err_fixed)
    # apex by apex: from the third after the push (the first carries it, the second is the
    # first a new foothold changes, half-way) every one within 0.05 m/s with replanning, none
    # back with the fixed plan
    for result, bound in ((replanned, 0.05), (fixed, None)):
        errors = _errors(result, plan)
        later = errors[errors[:, 1] > t_push][2:, 2]
        assert len(later) >= 3
        if bound is None:
            assert later.min() >= 0.5 * abs(dvx), later
        else:
            assert later.max() <= bound, later
    return f, r


@pytest.mark.filterwarnings("ignore:gait.double_support")
@pytest.mark.parametrize("double_support", [0.0, 0.1])
@pytest.mark.parametrize("dvx", [0.3, -0.3])
def test_push_after_an_apex_the_planned_speed_is_restored(dvx, double_support):
    # +0.3 m/s with 0.1 s of double support: at 1.3 m/s no 10-40 cm step fits the automatic
    # 0.2 s min swing, so the replans take recovery steps (test_a_push_beyond_...)
    plan = long_walk(double_support)
    assert len(plan.steps) >= 12
    t_push = _apex_time(plan, 1) + AFTER_APEX
    _f, r = _push_bar(plan, t_push, dvx)
    first = r["replans"][0]
    assert first["stance"] == 1
    assert 0 < first["time"] - r["pushes"][0]["time"] <= 0.01


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_a_push_beyond_the_min_swing_speed_is_replanned_with_recovery_steps():
    """+0.3 m/s after an apex at 0.1 s of double support and the automatic 0.2 s min swing:
    no step of the full swing time carries 1.3 m/s, so the replans take recovery steps (half
    the swing time), say so, and restore the plan's speed; a replanned plan's problem carries
    the recovery value, and with the recovery off (a floor of 0) the replan fails naming it."""
    from planner.planners.replan_recovery import RECOVERY_SWING, recovery_plan
    plan = long_walk(0.1)
    assert plan.problem.gait.swing_time_floor == pytest.approx(0.2)
    _f, r = _push_bar(plan, _apex_time(plan, 1) + AFTER_APEX, 0.3)
    assert any("recovery steps: gait.min_swing_time 0.1 s" in p["reason"] for p in r["replans"])
    relaxed = recovery_plan(plan)
    assert relaxed.problem.gait.min_swing_time == pytest.approx(RECOVERY_SWING * 0.2)
    assert np.array_equal(relaxed.footholds, plan.footholds)
    assert recovery_plan(long_walk(0.0)) is None
    with pytest.raises(planner.InfeasibleError, match="gait.min_swing_time"):
        x, xd = float(plan.footholds[1][0]) + 0.05, 1.31
        planner.replan(plan, 1, x, xd)


@pytest.mark.parametrize("before, dvx", [(0.05, 0.3), (0.1, -0.3)])
def test_push_before_an_apex_the_planned_speed_is_restored(before, dvx):
    """50-100 ms before the apex over F2: the replan comes once the CoM is over that foot."""
    plan = long_walk(0.0)
    t_push = _apex_time(plan, 2) - before
    _f, r = _push_bar(plan, t_push, dvx)
    assert r["replans"][0]["stance"] == 2
