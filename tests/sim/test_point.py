"""The point robot executes every shipped plan in MuJoCo within its targets (docs/simulation.md),
with gait.double_support 0 and 0.1; its controller is phase-indexed (each foot touches down as the
CoM passes the planned touchdown x); Newton's law holds on sim.csv alone; a heavier robot
completes with a larger error; contacts are the engine's (too little friction slips or
falls)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from matplotlib.image import imread

from planner.sim.result import SimResult
from planner.sim.run import Push, simulate

#: Every shipped problem that has a plan (infeasible_corridor has none: tests/sim/test_cli.py).
FEASIBLE = ["flat", "gap", "paper_fig5a", "paper_fig5d", "rough", "slope", "stairs",
            "step_down", "step_up"]
#: The point robot's targets in docs/simulation.md [m].
COM_MAX, FOOTHOLD_MAX, SLIP_MAX = 5e-3, 10e-3, 3e-3
#: sim.json's names fixed by the contract.
CONTRACT = ("schema_version", "robot", "engine", "plan", "completed", "fell", "reached_goal",
            "reason", "duration", "wall_seconds", "com_error", "footholds", "foothold_error",
            "slip", "trunk_pitch", "max_friction_ratio", "max_leg_force", "apexes", "pushes",
            "replans", "mismatch")


@pytest.fixture(scope="module")
def runs(shipped_plan):
    """``runs(name, **options)``: the point robot's run of a shipped plan (once per options)."""
    cache = {}

    def run(name, **options):
        key = (name, tuple(sorted(options.items())))
        if key not in cache:
            cache[key] = simulate(shipped_plan(name), "point", **options)
        return cache[key]
    return run


@pytest.mark.filterwarnings("ignore:gait.double_support")
@pytest.mark.parametrize("double_support", [0.0, 0.1])
@pytest.mark.parametrize("name", FEASIBLE)
def test_every_shipped_plan_is_executed_within_the_targets(shipped_plan, name, double_support):
    plan = shipped_plan(name, double_support=double_support)
    result = simulate(plan, "point")
    assert result.completed, result.reason
    assert not result.fell and result.reached_goal
    assert result.com_error["max"] <= COM_MAX
    assert result.foothold_error["max"] <= FOOTHOLD_MAX
    assert result.slip["max"] <= SLIP_MAX
    # every planned foothold touched, in order
    ref = result.reference
    assert [f["planned"] for f in result.footholds] == ref.footholds.tolist()
    times = [f["touchdown_time"] for f in result.footholds]
    assert all(t is not None for t in times) and times[1:] == sorted(times[1:])
    # phase-indexed: each foot lands as the CoM passes its planned touchdown x (not at a time)
    rows = result.rows
    # (within 3.5 cm: a touchdown is a contact after 50 ms in the air; F1 may be down from
    # the start where the plan lands it sooner than a swing takes)
    for k, f in enumerate(result.footholds[1:], start=1):
        if not np.isfinite(ref.x_touch[k]):
            continue
        x_at = float(np.interp(f["touchdown_time"], rows[:, 0], rows[:, 1]))
        assert abs(x_at - ref.x_touch_plan[k]) <= 0.035, (k, x_at, ref.x_touch_plan[k])
    # the run ends when the CoM reaches the plan's end
    assert rows[-1, 1] == pytest.approx(plan.footholds[-1][0], abs=0.01)


def test_the_measured_apexes_are_the_plans(runs, shipped_plan):
    """An apex is measured over each foothold the CoM passes, at the planned velocity."""
    result, plan = runs("stairs"), shipped_plan("stairs")
    assert len(result.apexes) >= len(plan.footholds) - 1
    for apex in result.apexes:
        planned = plan.contacts[apex["stance"]]
        assert apex["x"] == pytest.approx(planned.x, abs=2e-3)   # over the contact point
        assert apex["time"] == pytest.approx(planned.apex_time, abs=0.01)
        assert apex["xd"] == pytest.approx(result.reference.apex_velocity(apex["stance"]),
                                           rel=0.02)


@pytest.mark.parametrize("mass", [5.0, 120.0])
def test_legs_are_light_whatever_the_robot_weighs(shipped_plan, mass):
    """The legs are 0.67 % of ``robot.mass`` for any mass (they were 0.2 kg always: 4 % of a
    5 kg robot); the scaled robot walks the same plan with the same errors."""
    from dataclasses import replace
    plan = shipped_plan("step_up")
    heavy = replace(plan, problem=replace(plan.problem, robot=replace(plan.problem.robot,
                                                                      mass=mass)))
    base, scaled = simulate(plan, "point").to_dict(), simulate(heavy, "point").to_dict()
    assert scaled["completed"]
    assert scaled["robot"]["leg_mass"] == pytest.approx(0.2 * mass / 30.0)
    assert scaled["robot"]["leg_mass"] <= 0.01 * scaled["robot"]["mass"]
    for key in ("com_error", "foothold_error", "slip"):
        assert scaled[key]["max"] == pytest.approx(base[key]["max"], rel=1e-6, abs=1e-9)


def test_sim_json_has_every_contract_name(runs, shipped_plan, tmp_path):
    result = runs("flat")
    result.save(tmp_path, figure=False)
    data = json.loads((tmp_path / "sim.json").read_text())
    for key in CONTRACT:
        assert key in data, key
    assert set(data["robot"]) >= {"name", "mass", "leg_mass", "dof"}
    assert data["engine"]["name"] == "mujoco"
    assert data["robot"]["dof"] == 6
    assert data["robot"]["mass"] == pytest.approx(shipped_plan("flat").problem.robot.mass)
    # legs at most 1 % of the body
    assert data["robot"]["leg_mass"] <= 0.01 * data["robot"]["mass"]
    assert data["trunk_pitch"] == {"max": None}
    assert data["mismatch"] == {"mass_error": 0.0, "friction": 0.7}
    assert data == result.to_dict()


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], np.array(rows[1:], float)
    return {name: body[:, i] for i, name in enumerate(header)}


def test_newton_holds_on_the_rows_of_a_pushed_run(shipped_plan, tmp_path):
    """A push is an external force too: sim.csv's push_fx, push_fz hold it in the tick it
    acts (0 elsewhere), and mass * CoM acceleration = contact force + push + weight on every
    row, the push's included (to 0.1 % of the weight)."""
    result = simulate(shipped_plan("rough"), "point", pushes=["0.6:0.2:0.05", "1.3:-0.2"])
    result.save(tmp_path, figure=False)
    c = _read_csv(tmp_path / "sim.csv")
    mass, g = result.robot["mass"], 9.81
    pushed = np.flatnonzero(c["push_fx"])
    assert len(pushed) == 2
    assert c["push_fz"][pushed[0]] > 0 and c["push_fz"][pushed[1]] == 0
    dt = np.diff(c["t"])
    ax, az = np.diff(c["xd"]) / dt, np.diff(c["zd"]) / dt
    rx = mass * ax - (c["fx"] + c["push_fx"])[:-1]
    rz = mass * (az + g) - (c["fz"] + c["push_fz"])[:-1]
    assert np.max(np.abs(rx)) <= 1e-3 * mass * g and np.max(np.abs(rz)) <= 1e-3 * mass * g
    # the push's impulse: its mean force times the tick is mass * dv
    assert c["push_fx"][pushed[0]] * dt[pushed[0]] == pytest.approx(mass * 0.2, rel=1e-9)


@pytest.mark.parametrize("name", ["rough", "step_up"])
def test_newton_holds_on_sim_csv_alone(runs, tmp_path, name):
    """mass * CoM acceleration = contact force + weight, row by row: the mass fitted from the
    csv by least squares explains every row (to 0.1 % of the weight) and is the engine's."""
    result = runs(name)
    result.save(tmp_path, figure=False)
    c = _read_csv(tmp_path / "sim.csv")
    dt = np.diff(c["t"])
    ax, az = np.diff(c["xd"]) / dt, np.diff(c["zd"]) / dt
    fx, fz = c["fx"][:-1], c["fz"][:-1]
    g = 9.81
    # least squares for m in m * (ax, az + g) = (fx, fz)
    a = np.concatenate([ax, az + g])
    f = np.concatenate([fx, fz])
    mass = float(a @ f / (a @ a))
    weight = mass * g
    assert np.max(np.abs(mass * ax - fx)) <= 1e-3 * weight
    assert np.max(np.abs(mass * (az + g) - fz)) <= 1e-3 * weight
    assert mass == pytest.approx(result.robot["mass"], rel=1e-3)
    # the stance column names the foothold whose contact point is foot_x, foot_z
    down = c["stance"] >= 0
    assert down.mean() > 0.9
    feet = np.asarray(result.plan.footholds)
    k = c["stance"][down].astype(int)
    assert np.max(np.hypot(c["foot_x"][down] - feet[k, 0], c["foot_z"][down] - feet[k, 1])) \
        <= FOOTHOLD_MAX


def test_a_heavier_robot_completes_with_a_larger_error(runs):
    nominal, heavy = runs("flat"), runs("flat", mass_error=0.1)
    assert heavy.completed, heavy.reason
    assert heavy.robot["mass"] == pytest.approx(1.1 * nominal.robot["mass"])
    assert nominal.com_error["max"] < heavy.com_error["max"] <= 0.02
    assert heavy.to_dict()["mismatch"]["mass_error"] == 0.1


def test_too_little_friction_slips_or_falls(runs):
    """The flat plan needs a friction ratio of about 0.2 (the engine's contacts measure it);
    on ground of friction 0.1 the feet slide and the run does not complete."""
    nominal = runs("flat")
    assert nominal.max_friction_ratio > 0.15
    low = runs("flat", friction=0.1)
    assert not low.completed
    assert low.fell or low.slip["max"] > 0.01
    assert low.max_friction_ratio <= 0.1 + 1e-6
    assert low.reason


def test_a_push_changes_the_momentum_by_mass_times_dv(runs):
    t_push, dvx = 0.9, 0.1
    result = runs("flat", pushes=(Push(t_push, dvx),))
    assert result.pushes == [{"time": pytest.approx(t_push, abs=1e-9), "dvx": dvx, "dvz": 0.0}]
    rows = result.rows
    i = int(np.argmin(np.abs(rows[:, 0] - t_push)))
    dt = rows[i + 1, 0] - rows[i, 0]
    m = result.robot["mass"]
    impulse = m * (rows[i + 1, 3] - rows[i, 3]) - rows[i, 10] * dt
    assert impulse == pytest.approx(m * dvx, rel=1e-3)
    # the feedback recovers: completed, the error back under the target by the end
    assert result.completed, result.reason
    assert result.com_errors[-200:].max() <= COM_MAX


@pytest.mark.filterwarnings("ignore:gait.double_support")
@pytest.mark.parametrize("double_support, during", [(0.0, False), (0.1, False), (0.1, True)])
def test_the_replanner_hook_is_called_with_the_measured_state(shipped_plan, double_support,
                                                               during):
    """After a push the run calls ``replanner(plan, stance, x, xd)`` from a stance foot the CoM
    is past (a push in a double support: from the front foot, once the back one lifts off);
    with replan=False never."""
    plan = shipped_plan("flat", double_support=double_support)
    t_push = 0.8
    if during:       # inside the double support of step 2
        t_push = float(plan.contacts[3].touchdown) + 0.03
        assert t_push < float(plan.contacts[2].liftoff)
    calls = []

    class Called(Exception):
        pass

    def replanner(p, stance, x, xd):
        calls.append((p, stance, x, xd))
        raise Called

    with pytest.raises(Called):
        simulate(plan, pushes=[f"{t_push}:0.2"], replanner=replanner)
    p, stance, x, xd = calls[0]
    assert p is plan and 0 <= stance < len(plan.footholds) - 1
    assert x >= plan.footholds[stance][0] and xd > 0
    if during:
        assert stance == 3
    result = simulate(plan, pushes=["0.8:0.2"], replanner=replanner, replan=False)
    assert len(calls) == 1 and result.replans == []
    assert result.to_dict()["replanning"]["enabled"] is False


def test_the_result_saves_its_files_whole(runs, tmp_path):
    result = runs("step_up")
    paths = result.save(tmp_path)
    assert sorted(paths) == ["csv", "json", "png"]
    image = imread(paths["png"])
    assert image.shape[0] >= 800 and image.shape[1] >= 1200
    assert isinstance(result, SimResult)
    assert "completed" in result.summary()


def test_the_bench_hook_reports_wall_seconds_per_simulated_second(shipped_plan, monkeypatch):
    """The hook divides the wall time of one whole simulate() call by the simulated time (a
    fake clock: 2.5 s between its two readings)."""
    import types

    from planner.sim import bench_hooks
    readings = iter([10.0, 12.5])
    monkeypatch.setattr(bench_hooks, "time",
                        types.SimpleNamespace(perf_counter=lambda: next(readings)))
    plan = shipped_plan("flat")
    # (the run lasts until the CoM reaches the plan's end: the plan's duration within 1 %)
    assert bench_hooks.simulate_point_rtf(plan) == pytest.approx(2.5 / plan.duration, rel=1e-2)
