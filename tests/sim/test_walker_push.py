"""The walker follows replanned plans: a nominal run that replans keeps walking within the
targets, and a -0.2 m/s push 50 ms after an apex is survived with replanning, which restores
the speed of the unpushed run, while the fixed plan keeps (or grows) the lost speed."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.sim.reference import Reference
from planner.sim.replanning import THRESHOLD
from planner.sim.robots import ROBOTS
from planner.sim.run import simulate
from planner.sim.walker_reference import BlendedPath, WalkerReference, splice_walker

PROBLEMS = Path(planner.__file__).resolve().parent / "problems"
PUSH = -0.2          # [m/s]
AFTER_APEX = 0.05    # [s] the push this long after the apex over foothold 2


@pytest.fixture(scope="module")
def plans():
    """flat and rough as shipped (0.1 s of double support), and flat with the instant switch
    (``"flat@0"``)."""
    out = {name: planner.solve(planner.load_problem(PROBLEMS / f"{name}.yaml"))
           for name in ("flat", "rough")}
    problem = planner.load_problem(PROBLEMS / "flat.yaml")
    out["flat@0"] = planner.solve(replace(problem, gait=replace(problem.gait,
                                                               double_support=0.0)))
    return out


def _push_time(plan) -> float:
    return float(plan.contacts[2].apex_time) + AFTER_APEX


def _speed_error(run, reference, last: int = 3) -> float:
    """Mean |measured - planned| apex velocity over the last ``last`` apexes [m/s]."""
    apexes = run["apexes"][-last:]
    assert len(apexes) == last
    final = len(reference.apex_times) - 1     # a replanned walk may take more steps
    return float(np.mean([abs(a["xd"] - reference.apex_velocity(min(a["stance"], final)))
                          for a in apexes]))


def _off_nominal(run, nominal, last: int = 3) -> float:
    """Mean |measured - unpushed run's| apex velocity over the last ``last`` apexes [m/s], by
    stance (a stance past the unpushed run's last is compared with its last)."""
    speeds = {a["stance"]: a["xd"] for a in nominal["apexes"]}
    final = max(speeds)
    apexes = run["apexes"][-last:]
    assert len(apexes) == last
    return float(np.mean([abs(a["xd"] - speeds[min(a["stance"], final)]) for a in apexes]))


@pytest.mark.parametrize("name", ["flat", "rough", "flat@0"])
def test_walker_survives_a_backward_push_with_replanning(plans, name):
    plan = plans[name]
    t_push = _push_time(plan)
    reference = Reference.from_plan(plan)
    nominal = simulate(plan, "walker").to_dict()
    pushed = simulate(plan, "walker", pushes=[f"{t_push}:{PUSH}"]).to_dict()
    fixed = simulate(plan, "walker", pushes=[f"{t_push}:{PUSH}"], replan=False).to_dict()
    assert nominal["completed"], nominal["reason"]
    assert pushed["completed"], pushed["reason"]
    assert not pushed["fell"]
    assert len(pushed["pushes"]) == 1
    assert pushed["pushes"][0]["dvx"] == PUSH
    assert pushed["pushes"][0]["time"] == pytest.approx(t_push, abs=2e-3)
    after = [r for r in pushed["replans"] if r["reason"] == "push"]
    assert after and after[0]["time"] >= t_push and after[0]["stance"] == 2
    assert pushed["com_error"]["max"] <= 0.02
    assert pushed["trunk_pitch"]["max"] <= 0.3
    assert pushed["foothold_error"]["max"] <= 0.01
    # replanning restores the unpushed run's speed; the fixed plan does not (measured against
    # the unpushed run: the walker's own apex speed lies 4-7 cm/s above the plan's, more with
    # 0.1 s of double support, which would mask the fixed plan's lost speed)
    err_pushed = _speed_error(pushed, reference)
    err_nominal = _speed_error(nominal, reference)
    assert abs(err_pushed - err_nominal) <= 0.03
    off_pushed = _off_nominal(pushed, nominal)
    off_fixed = _off_nominal(fixed, nominal) if len(fixed["apexes"]) >= 3 else np.inf
    assert off_pushed <= 0.5 * off_fixed, (off_pushed, off_fixed)


def test_nominal_walker_replans_nothing(plans):
    """The walker's trigger lies above its own tracking error: a nominal run replans
    nothing (sim.json records the threshold)."""
    r = simulate(plans["rough"], "walker").to_dict()
    assert r["completed"], r["reason"]
    assert r["replans"] == []
    assert r["replanning"]["threshold"] == ROBOTS["walker"].replan_threshold


def test_walker_that_replans_every_step_stays_within_targets(plans):
    """With the point robot's 2 % trigger the walker replans at every stance of a nominal
    run (its apex velocity is predicted 2-3 % off): each new plan is spliced in and the run
    stays within the walker's targets in docs/walker.md, like the fixed plan."""
    plan = plans["flat"]
    eager = replace(ROBOTS["walker"], replan_threshold=THRESHOLD)
    r = simulate(plan, eager).to_dict()
    assert len(r["replans"]) >= 3
    assert all(x["reason"].startswith("apex velocity") for x in r["replans"])
    assert r["completed"], r["reason"]
    assert r["com_error"]["max"] <= 0.02 and r["com_error"]["rms"] <= 0.01
    assert r["foothold_error"]["max"] <= 0.01 and r["slip"]["max"] <= 0.005
    assert r["trunk_pitch"]["max"] <= 0.3
    assert len(r["footholds"]) == len(plan.footholds)
    for f in r["footholds"]:
        assert f["actual"] is not None


def _swing_states(ref, ts):
    out = []
    for t in ts:
        target = ref.at(t)
        out.append(np.concatenate(target.swing) if target.swing is not None else None)
    return out


def test_splice_keeps_the_past_and_moves_the_swing_without_a_jump(plans):
    """The spliced reference is the old one before the splice time; the swing in the air is
    continuous in position, velocity and acceleration across it and lands on the new
    foothold at the new touchdown; the CoM after it is the new plan's, shifted in time."""
    plan = plans["flat"]
    old = WalkerReference(plan, 0.08)
    stance = 2
    t_now = float(plan.contacts[stance].apex_time) + 0.06
    x = float(np.interp(t_now, old.t, old._com[:, 0]))
    xd = 0.95 * float(np.interp(t_now, old.t, old._com[:, 2]))
    new_plan = planner.replan(plan, stance, x, xd)
    tau = -0.06
    ref = splice_walker(old, new_plan, stance, t_now, tau)
    assert len(ref.footholds) == stance + len(new_plan.footholds)
    np.testing.assert_allclose(ref.footholds[:stance], old.footholds[:stance])
    np.testing.assert_allclose(ref.footholds[stance:], new_plan.footholds)
    for t in np.linspace(0.0, t_now - 0.01, 7):
        a, b = old.at(float(t)), ref.at(float(t))
        np.testing.assert_allclose(b.com, a.com, atol=1e-12)
        assert b.support == a.support
    # the CoM after the splice: the new plan's trajectory at t - (t_now + tau)
    traj = new_plan.trajectory(0.001)
    for t in (t_now + 0.05, t_now + 0.3):
        np.testing.assert_allclose(ref.at(t).com[0], np.interp(t - t_now - tau, traj.t, traj.x),
                                   atol=1e-6)
    # the swing in the air: continuous at t_now, on the new foothold at its touchdown
    eps = 1e-7      # the swing accelerates at up to ~100 m/s^2: 2 eps of it within the bound
    before, after = _swing_states(old, [t_now - eps])[0], _swing_states(ref, [t_now + eps])[0]
    np.testing.assert_allclose(after[:4], before[:4], atol=1e-4)
    assert isinstance(ref.swings[stance + 1], BlendedPath)
    land = float(ref.touchdowns[stance + 1])
    p, v, _a = ref.swings[stance + 1].state(land)
    np.testing.assert_allclose(p, new_plan.footholds[1], atol=1e-9)
    np.testing.assert_allclose(v, 0.0, atol=1e-9)
    assert ref.support_at(land + 1e-6) == (stance, stance + 1)


#: Stairs whose forward push leaves 1.2 m/s: a full 0.15 m/s slow-down per step (and half of
#: it) has no foothold in the step window with a 0.2 s swing; a quarter of it has.
PUSHED_STAIRS = """\
terrain: {generator: stairs, x_range: [-1.0, 3.0], start: 0.3, rise: 0.08, run: 0.35, count: 4}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40], mass: 40}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 1.0, heading: 0}, {x: 2.8, heading: 0, z: 1.30}]
gait: {apex_velocity: 0.9, first_foot: -0.6, goal_x: 2.4}
"""


@pytest.mark.slow   # a plan with the walker's keep-out and two walker runs: about 5 s
def test_a_forward_push_is_slowed_back_to_the_planned_speed(tmp_path):
    """+0.3 m/s at 1 s: the replan slows down by the largest share of the allowed change
    that has footholds (a quarter here, then more), and the last apexes are back within
    0.1 m/s of 0.9; the kept plan stays pushed (about 1.2 m/s)."""
    spec = tmp_path / "stairs.yaml"
    spec.write_text(PUSHED_STAIRS)
    problem, _ = ROBOTS["walker"].prepare(planner.load_problem(spec))
    plan = planner.solve(problem)
    replanned = simulate(plan, "walker", pushes=["1.0:0.3"])
    kept = simulate(plan, "walker", pushes=["1.0:0.3"], replan=False)
    assert replanned.completed and [r["reason"] for r in replanned.replans][:1] == ["push"]
    last = [a["xd"] for a in replanned.apexes[-2:]]
    assert all(abs(v - 0.9) < 0.1 for v in last), replanned.apexes
    assert kept.apexes[-1]["xd"] > 1.1, kept.apexes
    speeds = replanned.plan.problem.gait.apex_velocities
    assert speeds[1] < speeds[0] and min(speeds) == pytest.approx(0.9)
