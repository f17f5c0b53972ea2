"""Push recovery in simulation (the point robot): a +-0.3 m/s push 50 ms after an early apex of
a long walk (a held-out case, not a shipped problem) is survived with and without replanning;
with replanning the speed over the last three apexes is within 0.05 m/s of the plan's, and the
apexes after the push's own are at most half the fixed plan's largest speed error; a nominal
run replans nothing."""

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


@pytest.fixture(scope="module")
def long_walk():
    return planner.solve(planner.load_problem(yaml.safe_load(LONG_WALK)))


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


def recovery_error(result, plan, t_push: float) -> float:
    """The largest apex speed error [m/s] from the second apex after the push on (the first
    one carries the push whatever the footholds: its stance foot was down already)."""
    errors = _errors(result, plan)
    after = errors[errors[:, 1] > t_push]
    return float(after[1:, 2].max())


def test_a_nominal_run_replans_nothing(long_walk):
    result = simulate(long_walk, "point")
    assert result.to_dict()["completed"]
    assert result.to_dict()["replans"] == []


@pytest.mark.parametrize("dvx", [0.3, -0.3])
def test_push_recovery_restores_the_planned_speed(long_walk, dvx):
    assert len(long_walk.steps) >= 12
    t_push = _apex_time(long_walk, 1) + AFTER_APEX
    push = f"{t_push}:{dvx}"
    fixed = simulate(long_walk, "point", pushes=[push], replan=False)
    replanned = simulate(long_walk, "point", pushes=[push])
    f, r = fixed.to_dict(), replanned.to_dict()
    assert f["completed"] and not f["fell"], f["reason"]
    assert r["completed"] and not r["fell"], r["reason"]
    assert f["replans"] == [] and r["pushes"] == f["pushes"] and len(r["pushes"]) == 1
    first = r["replans"][0]
    assert first["reason"] == "push" and first["stance"] == 1
    assert 0 < first["time"] - r["pushes"][0]["time"] <= 0.01
    err_fixed, err_replan = speed_error(fixed, long_walk), speed_error(replanned, long_walk)
    assert err_replan <= 0.05
    # the fixed plan's tracking also brings the speed back by the end of the walk (to ~1e-3
    # m/s, docs/replanning.md): replanning is no worse there, and recovers in fewer steps
    assert err_replan <= err_fixed + 0.005, (err_replan, err_fixed)
    rec_fixed = recovery_error(fixed, long_walk, t_push)
    rec_replan = recovery_error(replanned, long_walk, t_push)
    assert rec_replan <= 0.5 * rec_fixed, (rec_replan, rec_fixed)
