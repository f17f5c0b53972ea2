"""Swing-foot trajectories: smooth, at rest at lift-off and touch-down, clear of the terrain by
``robot.swing_clearance`` (exactly, against the polyline), below the CoM, and in the
trajectory between each foothold's touch-down and lift-off."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import planner
from planner.geometry.terrain import Terrain
from planner.model.reasons import Reason
from planner.certify.certificate import failure_lines, verify_plan
from planner.results.swing import (SWING_RELIEF, Swing, carry_clearance, make_swing,
                                   needed_lift, swing_failures)
from planner.spec.loader import load_problem


def bump_terrain():
    return Terrain([[-1.0, 0.0], [0.1, 0.0], [0.15, 0.12], [0.2, 0.02],
                                [0.3, 0.0], [1.0, 0.0]])


def a_swing(terrain, start=(0.0, 0.0), end=(0.6, 0.0), clearance=0.05):
    return make_swing(2, start, end, 1.0, 1.5, terrain, clearance, 1.0)


def test_swing_starts_and_ends_on_its_footholds_at_rest():
    sw = a_swing(bump_terrain())
    x, z = sw.position([sw.t0, sw.t1])
    assert (x[0], z[0]) == sw.start and (x[1], z[1]) == sw.end
    xd, zd = sw.velocity([sw.t0, sw.t1])
    assert np.all(xd == 0) and np.all(zd == 0)
    x, z = sw.position([sw.t0 - 1e-3, sw.t1 + 1e-3])
    assert np.all(np.isnan(x)) and np.all(np.isnan(z))


def test_swing_is_smooth_and_its_rates_are_the_derivatives():
    sw = a_swing(bump_terrain())
    t = np.linspace(sw.t0, sw.t1, 20001)
    x, z = sw.position(t)
    xd, zd = sw.velocity(t)
    xdd, zdd = sw.acceleration(t)
    h = t[1] - t[0]
    assert np.max(np.abs(np.gradient(x, h) - xd)) <= 1e-3 * np.max(np.abs(xd))
    assert np.max(np.abs(np.gradient(z, h) - zd)) <= 1e-3 * np.max(np.abs(zd))
    assert np.max(np.abs(np.gradient(xd, h) - xdd)[1:-1]) <= 1e-3 * np.max(np.abs(xdd))
    assert np.max(np.abs(np.gradient(zd, h) - zdd)[1:-1]) <= 1e-3 * np.max(np.abs(zdd))
    # no acceleration jump anywhere (C2): each change between samples within a few samples'
    # worth of the largest jerk estimated on the samples
    jerk = np.abs(np.diff(zdd)) / h
    assert np.max(jerk) <= 50.0 * np.median(jerk[jerk > 0]) + 1e-9
    assert np.all(np.diff(x) >= 0)
    np.testing.assert_allclose([xdd[0], zdd[0], xdd[-1], zdd[-1]], 0.0, atol=1e-9)


def test_lift_clears_the_terrain_at_the_highest_vertex():
    terrain = bump_terrain()
    sw = a_swing(terrain)
    # the chord is z = 0: the bump's vertex at 0.12 m sets the needed lift; the design may
    # lift more (a gentler rise) but not less
    h0 = needed_lift(terrain, sw.start, sw.end, 0.05)
    assert h0 == pytest.approx(0.12 + 0.05, abs=1e-15)
    assert h0 <= sw.lift <= 1.5 * h0
    assert carry_clearance(sw, terrain) >= 0.05 - 1e-15
    t = np.linspace(sw.t0, sw.t1, 200001)
    x, z = sw.position(t)
    far = (x >= sw.start[0] + SWING_RELIEF) & (x <= sw.end[0] - SWING_RELIEF)
    margin = z - terrain.height(x)
    assert margin[far].min() >= 0.05 - 1e-12
    assert margin.min() >= -1e-12
    # the foot moves forward while it rises: the horizontal motion starts at once
    a0, _a1 = sw.carry_times()
    rising = (t > sw.t0) & (t < a0)
    assert np.all(x[rising] > sw.start[0])


def test_an_obstacle_next_to_the_foothold_makes_the_foot_rise_faster():
    """A wall 2 cm past the lift-off foothold: the foot must be over it within the first 2 cm
    of its way, so it rises harder than over the same wall in the middle of its way."""
    def wall_at(x0):
        return Terrain([[-1.0, 0.0], [x0, 0.0], [x0 + 1e-4, 0.1], [x0 + 0.02, 0.1],
                        [x0 + 0.0201, 0.0], [1.0, 0.0]])
    wall = wall_at(0.02)
    quick, gentle = a_swing(wall), a_swing(wall_at(0.29))
    assert (quick.peaks()["peak_vertical_acceleration"]
            > gentle.peaks()["peak_vertical_acceleration"])
    t = np.linspace(quick.t0, quick.t1, 400001)
    x, z = quick.position(t)
    far = (x >= SWING_RELIEF) & (x <= 0.6 - SWING_RELIEF)
    assert (z - wall.height(x))[far].min() >= 0.05 - 1e-9


def test_lift_on_a_sloped_chord_counts_the_terrain_above_it():
    terrain = Terrain([[-1.0, 0.0], [0.0, 0.0], [0.3, 0.3], [1.0, 0.3]])
    sw = a_swing(terrain, (-0.2, 0.0), (0.5, 0.3))
    # the chord passes 0.3 - 0.3 * 0.5 / 0.7 below the corner at x = 0.3
    h0 = 0.05 + 0.3 - 0.3 * 0.5 / 0.7
    assert needed_lift(terrain, sw.start, sw.end, 0.05) == pytest.approx(h0, abs=1e-12)
    assert h0 <= sw.lift <= 1.5 * h0
    assert carry_clearance(sw, terrain) == pytest.approx(0.05 + sw.lift - h0, abs=1e-12)


def test_plan_swings_in_the_trajectory(shipped_plan):
    plan = shipped_plan("step_up")
    swings = plan.swings()
    contacts = plan.contacts
    assert [s.foothold for s in swings] == list(range(2, len(plan.footholds)))
    assert all(s.ok for s in swings)
    traj = plan.trajectory()
    for s in swings:
        k = s.foothold - 1                    # in stance meanwhile
        # from the lift-off of foothold k-1 to the touchdown of k+1 (the instant switch: foothold
        # k's touchdown and lift-off)
        assert (s.t0, s.t1) == (contacts[k - 1].liftoff, contacts[k + 1].touchdown)
        assert s.start == tuple(plan.footholds[k - 1]) and s.end == tuple(plan.footholds[k + 1])
        inside = (traj.t > s.t0) & (traj.t < s.t1)
        assert np.all(traj.stance[inside] == k) and np.all(np.isfinite(traj.swing_x[inside]))
        i = int(np.flatnonzero(traj.t == s.t0)[0])
        assert (traj.swing_x[i], traj.swing_z[i]) == s.start      # lifts off at the switch
    assert np.all(np.isnan(traj.swing_x[traj.t < contacts[1].touchdown]))
    assert np.all(np.isnan(traj.swing_x[traj.t > contacts[-1].touchdown]))
    last = int(np.flatnonzero(traj.t == contacts[-1].touchdown)[0])
    assert traj.swing_x[last] == plan.footholds[-1][0]           # the last swing lands
    heights = traj.swing_z - plan.problem.terrain.height(np.nan_to_num(traj.swing_x))
    between = np.zeros(len(traj), bool)
    for s in swings:    # at a shared instant the sample is the next swing's, on its foothold
        during = (traj.t >= s.t0) & ((traj.t < s.t1) if s is not swings[-1] else (traj.t <= s.t1))
        between |= ((traj.swing_x >= s.start[0] + SWING_RELIEF)
                    & (traj.swing_x <= s.end[0] - SWING_RELIEF) & during)
    assert heights[between].min() >= plan.problem.robot.swing_clearance - 1e-12
    assert np.nanmin(heights) >= -1e-12
    assert np.all(traj.swing_z[between] < traj.z[between])


def test_no_swing_without_a_problem(shipped_plan):
    plan = dataclasses.replace(shipped_plan("flat"), problem=None)
    assert plan.swings() == ()
    assert np.all(np.isnan(plan.trajectory(0.05).swing_x))


def test_certificate_checks_the_swings(shipped_plan):
    plan = shipped_plan("step_up")
    report = plan.verify().verification
    assert report["checks"]["swing_clearance"]["ok"] and report["checks"]["swing_height"]["ok"]


def test_a_swing_that_cannot_stay_below_the_com_fails_naming_its_step(shipped_plan):
    plan = shipped_plan("step_up")
    robot = dataclasses.replace(plan.problem.robot, swing_clearance=1.5)   # above the CoM
    problem = dataclasses.replace(plan.problem, robot=robot)
    tall = dataclasses.replace(plan, problem=problem)
    swings = tall.swings()
    assert swings and all(s.reason == Reason.SWING_CLEARANCE for s in swings)
    assert swing_failures(swings)[0].startswith("steps[1]: the swing foot cannot clear")
    report = verify_plan(tall)
    check = report["checks"]["swing_height"]
    assert not check["ok"] and check["enforced"] and check["field"].startswith("steps[")
    assert "reason 26" in check["note"]
    assert any(line.startswith("swing_height at steps[") for line in failure_lines(report))


def test_swing_clearance_spec_key():
    spec = json.loads(json.dumps(load_problem(planner.load_problem(
        "problems/flat.yaml").to_dict()).to_dict()))
    assert spec["robot"]["swing_clearance"] == 0.05
    spec["robot"]["swing_clearance"] = 0.12
    assert load_problem(spec).robot.swing_clearance == 0.12
    assert load_problem(load_problem(spec).to_dict()) == load_problem(spec)
    spec["robot"]["swing_clearance"] = -0.01
    with pytest.raises(planner.SpecError, match="robot.swing_clearance"):
        load_problem(spec)
