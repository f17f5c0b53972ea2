"""The walker: its model, its whole-body QP, its reference, and runs on flat and rough ground
within the targets of the simulation issue (CoM error <= 2 cm, RMS <= 1 cm, footholds <= 1 cm,
slip <= 5 mm, trunk pitch <= 0.3 rad)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

import planner
from planner.model.dynamics import G
from planner.sim import walker_model as wm
from planner.sim.robots import ROBOTS
from planner.sim.run import simulate
from planner.sim.walker_control import rest_offset
from planner.sim.walker_reference import MIN_SWING, WalkerReference, shortest_swing
from planner.sim.wbc import Task, build_qp, solve_qp

PROBLEMS = Path(planner.__file__).resolve().parent / "problems"


def _problem(name: str, double_support: float):
    problem = planner.load_problem(PROBLEMS / f"{name}.yaml")
    return replace(problem, gait=replace(problem.gait, double_support=double_support))


@pytest.fixture(scope="module")
def plans():
    """flat and rough with a planned double support of 0.1 s (``"flat"``, ``"rough"``) and with
    the instant switch (``"flat@0"``, ``"rough@0"``: the walker synthesises 80 ms)."""
    out = {}
    for name in ("flat", "rough"):
        out[name] = planner.solve(_problem(name, 0.1))
        out[f"{name}@0"] = planner.solve(_problem(name, 0.0))
    return out


@pytest.fixture(scope="module")
def runs(plans):
    return {name: simulate(plan, "walker") for name, plan in plans.items()}


# -- the model --------------------------------------------------------------------------------

def test_model_masses_dof_and_limits(plans):
    plan = plans["flat"]
    model = wm.build(plan, friction=1.0, mass_error=0.1)
    total = float(np.sum(model.body_mass))
    assert model.nv == ROBOTS["walker"].dof == 7
    assert total == pytest.approx(1.1 * plan.problem.robot.mass, rel=1e-9)
    legs = sum(float(model.body(f"{part}{i}").mass[0]) for part in ("thigh", "shank")
               for i in (0, 1))
    assert legs / total >= 0.10
    assert 2 * ROBOTS["walker"].leg_mass(plan) == pytest.approx(legs / 1.1, rel=1e-9)
    for name in wm.ACTUATED:
        lo, hi = model.actuator(name).ctrlrange
        assert lo < 0 < hi and model.actuator(name).ctrllimited
    radius = model.geom("foot0").size[0]
    assert radius == pytest.approx(wm.DEFAULT_FOOT_RADIUS if plan.problem.robot.foot_radius == 0
                                   else plan.problem.robot.foot_radius)


@pytest.mark.parametrize("pitch", [0.0, 0.2])
def test_pose_puts_the_com_and_the_feet_where_asked(pitch):
    """The inverse kinematics against the engine's forward kinematics."""
    d = wm.WalkerDims(mass=30.0, foot_radius=0.025)
    model = wm.build_walker(d)
    data = mujoco.MjData(model)
    com, feet = np.array([0.1, 0.9]), [np.array([-0.15, 0.02]), np.array([0.25, 0.06])]
    data.qpos[:] = wm.pose(com, feet, d, pitch=pitch)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.subtree_com[0][[0, 2]], com, atol=1e-9)
    for i, f in enumerate(feet):
        np.testing.assert_allclose(data.site_xpos[model.site(f"foot{i}").id][[0, 2]], f,
                                   atol=1e-9)
    assert data.qpos[2] == pytest.approx(pitch)


# -- the QP -----------------------------------------------------------------------------------

def test_qp_matches_the_kkt_solution_and_respects_bounds():
    """An equality-constrained least-squares problem against numpy's KKT solve; an active
    bound against its closed form."""
    rng = np.random.default_rng(3)
    n = 6
    A1, b1 = rng.normal(size=(4, n)), rng.normal(size=4)
    A2, b2 = rng.normal(size=(3, n)), rng.normal(size=3)
    E, e = rng.normal(size=(2, n)), rng.normal(size=2)
    tasks = [Task("a", A1, b1, 2.0), Task("b", A2, b2, 0.5)]
    sol = solve_qp(build_qp(n, tasks, eq=(E, e), regularisation=0.0))
    assert sol.ok
    P = 4.0 * A1.T @ A1 + 0.25 * A2.T @ A2
    q = -(4.0 * A1.T @ b1 + 0.25 * A2.T @ b2)
    kkt = np.block([[P, E.T], [E, np.zeros((2, 2))]])
    expect = np.linalg.solve(kkt, np.concatenate([-q, e]))[:n]
    np.testing.assert_allclose(sol.u, expect, atol=1e-6)
    # min (u - 1)^2 subject to u <= 0.25: the bound
    one = solve_qp(build_qp(1, [Task("c", np.eye(1), np.ones(1), 1.0)],
                            ineq=(np.eye(1), np.array([0.25]))))
    assert one.u[0] == pytest.approx(0.25, abs=1e-6)
    for backend in ("proxqp",):
        other = solve_qp(build_qp(n, tasks, eq=(E, e), regularisation=0.0), backend)
        np.testing.assert_allclose(other.u, expect, atol=1e-5)


# -- the reference ----------------------------------------------------------------------------

def test_synthesised_double_support_shares_the_plan_force(plans):
    plan = plans["flat@0"]          # the instant switch: the reference synthesises one
    T = 0.08
    ref = WalkerReference(plan, double_support=T)
    traj = plan.trajectory(0.001)
    transition = float(plan.contacts[2].touchdown)   # the plan's instant switch F1 -> F2
    inside = [transition - 0.03, transition - 0.001, transition + 0.02]
    for t in inside:
        target = ref.at(t)
        assert target.support == (1, 2)
        total = target.forces.sum(axis=0)
        np.testing.assert_allclose(total, target.com_acc + np.array([0.0, G]), atol=1e-9)
        assert np.all(target.forces[:, 1] >= -1e-12)
    # the load moves from the back leg to the front one
    back = [ref.at(t).forces[0, 1] / ref.at(t).forces.sum(axis=0)[1] for t in inside]
    assert back[0] > back[1] > back[2]
    assert ref.at(transition - 0.5 * T - 0.005).support == (1,)
    assert ref.at(transition + 0.5 * T + 0.005).support == (2,)
    # the CoM reference is the plan's
    i = len(traj.t) // 3
    np.testing.assert_allclose(ref.at(float(traj.t[i])).com, [traj.x[i], traj.z[i]], atol=1e-9)


def test_rest_offset_touches_both_pieces_of_a_hollow():
    """At a hollow vertex the resting centre is the foot radius from both pieces."""
    terrain = planner.Terrain(np.array([[-1.0, 0.0], [0.0, 0.0], [1.0, 0.4]]))
    r = 0.025
    centre = np.array([0.0, 0.0]) + rest_offset(terrain, 0.0, r)
    for (x0, z0), (x1, z1) in (((-1.0, 0.0), (0.0, 0.0)), ((0.0, 0.0), (1.0, 0.4))):
        d = np.array([x1 - x0, z1 - z0]) / math.hypot(x1 - x0, z1 - z0)
        rel = centre - np.array([x0, z0])
        assert abs(rel[0] * d[1] - rel[1] * d[0]) == pytest.approx(r, abs=1e-9)
    # on a piece: the radius along its normal
    off = rest_offset(terrain, 0.5, r)
    np.testing.assert_allclose(off, r * np.array([-0.4, 1.0]) / math.hypot(0.4, 1.0), atol=1e-9)


# -- runs -------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["flat", "rough", "flat@0", "rough@0"])
def test_walker_completes_within_targets(runs, name):
    r = runs[name].to_dict()
    assert r["completed"], r["reason"]
    assert not r["fell"] and r["reached_goal"]
    assert r["robot"]["dof"] == 7
    assert r["com_error"]["max"] <= 0.02
    assert r["com_error"]["rms"] <= 0.01
    assert r["foothold_error"]["max"] <= 0.01
    assert all(f["actual"] is not None for f in r["footholds"])
    assert r["slip"]["max"] <= 0.005
    assert r["trunk_pitch"]["max"] <= 0.3


def test_walker_rows_obey_newton(runs):
    """mass * CoM acceleration = contact force + weight, from the recorded rows alone (to
    0.5 % of g: the rows' largest residual is 0.2 % of g, 0.02 m/s^2, their median 0.002)."""
    res = runs["flat"]
    cols = {c: i for i, c in enumerate(res.columns)}
    rows = res.rows
    dt = np.diff(rows[:, cols["t"]])
    mass = res.robot["mass"]
    for axis, force, g in (("xd", "fx", 0.0), ("zd", "fz", -G)):
        acc = np.diff(rows[:, cols[axis]]) / dt
        expect = rows[:-1, cols[force]] / mass + g
        assert np.max(np.abs(acc - expect)) < 5e-3 * G


def test_walker_commands_are_torques_within_limits(runs):
    res = runs["flat"]
    names = [c for c in res.columns if c.startswith("tau_")]
    assert names == [f"tau_{j}" for j in wm.ACTUATED]
    limits = wm.WalkerDims(res.robot["mass"], 0.025).torque_limits
    taus = res.rows[:, [res.columns.index(c) for c in names]]
    assert np.all(np.abs(taus) <= limits + 1e-9)
    assert np.max(np.abs(taus)) > 1.0          # the motors do work


def test_walker_leg_force_is_a_contact_force_and_the_torque_is_separate(runs):
    """sim.json ``max_leg_force`` [N] is the largest contact force on one foot: at least half
    the largest total ground force of sim.csv (two feet share it at most) and at least the
    weight (one foot carries it in single support); ``max_joint_torque`` [N m] is the largest
    commanded joint torque of sim.csv; the summary labels both."""
    res = runs["flat"]
    d = res.to_dict()
    rows, cols = res.rows, res.columns
    total = np.hypot(rows[:, cols.index("fx")], rows[:, cols.index("fz")])
    assert d["max_leg_force"] >= 0.5 * total.max() - 1e-9
    assert d["max_leg_force"] >= res.robot["mass"] * G
    taus = rows[:, [cols.index(c) for c in cols if c.startswith("tau_")]]
    assert d["max_joint_torque"] == pytest.approx(np.abs(taus).max(), rel=1e-9)
    text = res.summary()
    assert f"leg force max {d['max_leg_force']:.0f} N" in text
    assert f"joint torque max {d['max_joint_torque']:.0f} N m" in text


def test_walker_heavier_than_planned_completes_with_a_larger_error(plans, runs):
    """--mass-error 0.1: the engine's walker 10 % heavier than the controller's."""
    r = simulate(plans["flat"], "walker", mass_error=0.1).to_dict()
    nominal = runs["flat"].to_dict()
    assert r["completed"], r["reason"]
    assert r["robot"]["mass"] == pytest.approx(1.1 * nominal["robot"]["mass"])
    assert nominal["com_error"]["rms"] < r["com_error"]["rms"]
    assert r["com_error"]["max"] <= 0.02


def test_walker_slips_or_falls_on_ice(plans):
    """Friction 0.1 on a plan needing more: the engine's contacts, not a replay."""
    r = simulate(plans["flat"], "walker", friction=0.1).to_dict()
    assert not r["completed"]
    assert r["fell"] or r["slip"]["max"] > 0.005


def test_walker_from_the_command_line(tmp_path, capsys):
    """``planner simulate SPEC --robot walker``: exit 0, sim.json names the walker, its seven
    degrees of freedom and its trunk pitch; sim.csv carries the joint torques."""
    from planner.cli.main import main

    spec = tmp_path / "short.yaml"
    spec.write_text(
        "terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}\n"
        "robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}\n"
        "com_path:\n  start: {x: -0.8, z: 0.95, heading: 0}\n"
        "  waypoints: [{x: 1.4, heading: 0}]\n"
        "gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.6, max_steps: 6}\n"
        "solver: {foot_search: grid, grid_step: 0.01, planner: greedy}\n")
    out = tmp_path / "out"
    assert main(["simulate", str(spec), "--robot", "walker", "--out", str(out)]) == 0
    assert "info: planning with robot.foot_radius = 0.025 m" in capsys.readouterr().err
    doc = json.loads((out / "sim.json").read_text())
    assert doc["robot"]["plan_foot_radius"] == doc["robot"]["foot_radius"] == 0.025
    assert doc["robot"]["name"] == "walker" and doc["robot"]["dof"] == 7
    assert doc["completed"] and 0.0 < doc["trunk_pitch"]["max"] <= 0.3
    header = (out / "sim.csv").read_text().splitlines()[0].split(",")
    assert [c for c in header if c.startswith("tau_")] == [f"tau_{j}" for j in wm.ACTUATED]


@pytest.mark.slow
def test_walker_completes_the_long_rough_plan():
    """The bench's 6 m rough sequence problem planned greedily (with the default 0.1 s of double
    support and 0.2 s shortest swing: ~19 steps of 0.31-0.35 m; 35 shorter ones without)."""
    from planner.bench import SEQUENCE_SPEC

    problem = planner.load_problem(SEQUENCE_SPEC)
    problem = replace(problem, solver=replace(problem.solver, planner="greedy"))
    plan = planner.solve(problem)
    assert plan.problem.gait.double_support > 0
    # the whole 6 m: from the first foot to the goal, in steps of at most 0.35 m
    assert plan.footholds[0, 0] == problem.gait.first_foot
    assert plan.footholds[-1, 0] >= problem.gait.goal_x
    assert len(plan.footholds) - 1 >= 15
    r = simulate(plan, "walker").to_dict()
    assert r["completed"], r["reason"]
    assert r["com_error"]["max"] <= 0.02 and r["com_error"]["rms"] <= 0.01
    assert r["slip"]["max"] <= 0.005 and r["trunk_pitch"]["max"] <= 0.3


# -- footholds the walker can stand on -----------------------------------------------------

def test_riser_keep_out_is_the_shank_reach_before_each_riser():
    """stairs: three risers of 8 cm, each 5 cm wide; the keep-out before each ends at its top
    corner and reaches (H - r) tan(lean) + rho / cos(lean) before it (closed form)."""
    problem = planner.load_problem(PROBLEMS / "stairs.yaml")
    zones = wm.riser_keep_out(problem.terrain, 0.025)
    depth = (0.08 - 0.025) * math.tan(wm.SHANK_LEAN) + wm.LINK_RADIUS / math.cos(wm.SHANK_LEAN)
    np.testing.assert_allclose(zones, [(top - depth, top) for top in (0.25, 0.55, 0.85)],
                               atol=1e-9)
    # flat ground and a gentle slope have no riser
    assert wm.riser_keep_out(planner.load_problem(PROBLEMS / "flat.yaml").terrain) == ()
    assert wm.riser_keep_out(planner.load_problem(PROBLEMS / "slope.yaml").terrain) == ()


def test_prepare_sets_the_walker_feet_only_when_the_spec_has_none():
    problem = _problem("stairs", 0.0)
    prepared, notes = wm.prepare_problem(problem)
    assert problem.robot.foot_radius == 0.0
    assert prepared.robot.foot_radius == wm.DEFAULT_FOOT_RADIUS
    assert len(prepared.terrain.no_step) == len(problem.terrain.no_step) + 3
    assert any("foot_radius" in n for n in notes) and any("keep-out" in n for n in notes)
    own = replace(problem, robot=replace(problem.robot, foot_radius=0.03))
    again, notes = wm.prepare_problem(own)
    assert again.robot.foot_radius == 0.03 and not any("foot_radius" in n for n in notes)


def test_walker_completes_stairs_planned_for_it():
    """stairs planned with the walker's feet and shank keep-out (as ``planner simulate
    --robot walker`` plans it): no foothold within reach of a riser's corner; completed.
    Without them the stance shank touched the second riser's corner at 1.2 s."""
    problem, _notes = wm.prepare_problem(_problem("stairs", 0.0))
    plan = planner.solve(problem)
    feet = np.asarray(plan.footholds)[1:, 0]
    for a, b in wm.riser_keep_out(problem.terrain, wm.DEFAULT_FOOT_RADIUS):
        assert not np.any((feet > a) & (feet < b))
    r = simulate(plan, "walker").to_dict()
    assert r["completed"], r["reason"]
    assert r["com_error"]["max"] <= 0.02 and r["foothold_error"]["max"] <= 0.01
    assert r["slip"]["max"] <= 0.005 and r["trunk_pitch"]["max"] <= 0.3
    assert r["robot"]["plan_foot_radius"] == wm.DEFAULT_FOOT_RADIUS


def test_a_double_support_too_long_for_the_swings_is_shortened(plans):
    """Short steps (10-18 cm) with a planned double support of 0.1 s leave swings of under
    0.08 s: the reference reads them as instant switches at each window's middle with a
    synthesised double support (capped at DS_SHARE of the step), keeps the plan's CoM, shares
    the total force between the feet, and the walker completes; the flat plan's 0.3 s swings
    are read as planned."""
    spec = {"name": "short_steps", "terrain": {"points": [[-1.0, 0.0], [3.0, 0.0]]},
            "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.18]},
            "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                         "waypoints": [{"x": 1.4, "heading": 0}]},
            # min_swing_time 0: the plan must leave swings shorter than the walker's (the
            # automatic 0.2 s limit would rule out every 10-18 cm step at 1 m/s)
            "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.6,
                     "double_support": 0.1, "min_swing_time": 0},
            "solver": {"planner": "greedy"}}
    plan = planner.solve(planner.load_problem(spec))
    planned = shortest_swing([c.touchdown for c in plan.contacts],
                              [c.liftoff for c in plan.contacts])
    assert planned < MIN_SWING
    ref = WalkerReference(plan)
    assert ref.shortened and not ref.planned_double
    assert shortest_swing(ref.touchdowns, ref.liftoffs) > planned
    traj = plan.trajectory(0.001)
    for i in range(0, len(traj.t), max(1, len(traj.t) // 40)):
        target = ref.at(float(traj.t[i]))
        np.testing.assert_allclose(target.com, [traj.x[i], traj.z[i]], atol=1e-9)
        np.testing.assert_allclose(target.forces.sum(axis=0),
                                   target.com_acc + np.array([0.0, G]), atol=1e-9)
    assert not WalkerReference(plans["flat"]).shortened
    r = simulate(plan, "walker").to_dict()
    assert r["completed"], r["reason"]
    assert r["com_error"]["max"] <= 0.02 and r["com_error"]["rms"] <= 0.01
    assert r["slip"]["max"] <= 0.005 and r["trunk_pitch"]["max"] <= 0.3
