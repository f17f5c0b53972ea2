"""The walker's tick: the foot paths' tables, the support lookup, the preallocated QP and the
torque refresh between QPs, each against a direct evaluation or an independent solver."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

import planner
from planner.sim import walker_control
from planner.sim.run import simulate
from planner.sim.walker_control import Gains, WalkerController
from planner.sim.walker_reference import (TABLE_DT, BlendedPath, FootPath, WalkerReference,
                                          path_state, path_states, splice_walker)
from planner.sim.wbc import QPSolution, TickQP, Task, build_qp, solve_qp

PROBLEMS = Path(planner.__file__).resolve().parent / "problems"


def _plan(name: str, double_support: float):
    problem = planner.load_problem(PROBLEMS / f"{name}.yaml")
    return planner.solve(replace(problem, gait=replace(problem.gait,
                                                       double_support=double_support)))


@pytest.fixture(scope="module")
def plans():
    return {ds: _plan("flat", ds) for ds in (0.0, 0.1)}


def _direct(path, t):
    return np.concatenate([np.asarray(x, float) for x in path.state(float(t))])


@pytest.mark.parametrize("ds", [0.0, 0.1])
def test_path_tables_are_the_paths_at_the_grid_and_off_it(plans, ds):
    """Every swing of the reference, the first and last foot paths and a blended path: the
    table entry at each 1 ms instant, and the path at instants off the grid, equal the path's
    own ``state``; the vectorised ``states`` too."""
    ref = WalkerReference(plans[ds], 0.08 if ds == 0 else 0.0)
    some = next(iter(ref.swings.values()))
    blend = BlendedPath(some, (np.array([0.01, -0.02]), np.array([0.3, 0.1]),
                               np.array([-2.0, 4.0])), some.t0 + 0.02, 0.05)
    paths = list(ref.swings.values()) + [ref.first, ref.last, blend]
    rng = np.random.default_rng(7)
    for path in paths:
        t0, t1 = float(path.t0) if hasattr(path, "t0") else 0.0, float(path.t1)
        grid = np.arange(np.floor(t0 / TABLE_DT) - 3, np.ceil(t1 / TABLE_DT) + 4) * TABLE_DT
        tables = {}
        for t in grid:
            np.testing.assert_allclose(path_state(path, float(t), tables), _direct(path, t),
                                       rtol=1e-12, atol=1e-9)
        off = rng.uniform(t0 - 0.01, t1 + 0.01, 25)
        for t in off:
            np.testing.assert_allclose(path_state(path, float(t), tables), _direct(path, t),
                                       rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(path_states(path, off), [_direct(path, t) for t in off],
                                   rtol=1e-12, atol=1e-9)


def test_foot_path_states_match_its_closed_form():
    path = FootPath((0.0, 0.05), (0.4, 0.0), 0.1, 0.5)
    u = np.linspace(0.0, 1.0, 11)
    rows = path.states(0.1 + 0.4 * u)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    np.testing.assert_allclose(rows[:, 0], 0.4 * s, atol=1e-15)
    np.testing.assert_allclose(rows[:, 1], 0.05 - 0.05 * s, atol=1e-15)
    assert rows[0, 2] == rows[-1, 2] == 0.0                      # at rest at both ends
    np.testing.assert_allclose(rows[5, 2], 0.4 * 1.875 / 0.4)     # peak speed 1.875 D / T


def test_support_lookup_is_the_windows_test(plans):
    """The stance footholds by bisection (ordered touchdowns and lift-offs) are those whose
    window holds t, at random instants and at every window's ends; an unordered reference
    (edited by hand) takes the direct test."""
    for ds, plan in plans.items():
        ref = WalkerReference(plan, 0.08 if ds == 0 else 0.0)
        downs, ups = ref.touchdowns, ref.liftoffs
        ends = np.concatenate([downs, ups, downs - 1e-9, ups - 1e-9, ups + 1e-9])
        times = np.concatenate([np.random.default_rng(1).uniform(0, ref.duration, 300), ends])
        for t in times:
            on = [k for k in range(len(downs)) if downs[k] <= t + 1e-12 and t < ups[k] - 1e-12]
            expect = tuple(on[-2:]) if on else (
                len(ref.footholds) - 1 if t >= ref.duration else 0,)
            assert ref.support_at(float(t)) == expect
    ref.touchdowns = ref.touchdowns.copy()
    ref.touchdowns[[2, 3]] = ref.touchdowns[[3, 2]]
    t = float(ref.touchdowns[2]) + 1e-6
    on = [k for k in range(len(ref.touchdowns))
          if ref.touchdowns[k] <= t + 1e-12 and t < ref.liftoffs[k] - 1e-12]
    assert ref.support_at(t) == (tuple(on[-2:]) if on else (0,))


def test_spliced_reference_reads_its_own_swings(plans):
    """After a splice the tables are the new reference's: the swing state at the grid is the
    spliced path's own."""
    plan = plans[0.1]
    old = WalkerReference(plan, 0.0)
    for t in np.arange(0.0, old.duration, 0.002):
        old.at(float(t))                      # fill the old tables
    stance = 2
    t_now = round(float(plan.contacts[stance].apex_time) + 0.06, 3)
    new_plan = planner.replan(plan, stance, float(np.interp(t_now, old.t, old._com[:, 0])),
                              0.95 * float(np.interp(t_now, old.t, old._com[:, 2])))
    ref = splice_walker(old, new_plan, stance, t_now, -0.06)
    for t in np.arange(t_now, ref.duration, 0.001):
        target = ref.at(float(t))
        if target.swing is None or target.swing_foothold < 0:
            continue
        path = ref.swings.get(target.swing_foothold, ref.first)
        np.testing.assert_allclose(np.concatenate(target.swing), _direct(path, t), atol=1e-9)


def _tick_qp(rng, n=7, nt=2, nc=3, ne=2, tasks=6):
    qp = TickQP(n, nt, nc, ne, tasks)
    qp.W[:tasks] = rng.normal(size=(tasks, n))
    qp.c[:tasks] = rng.normal(size=tasks)
    qp.C[:nt] = rng.normal(size=(nt, n))
    qp.C[nt:2 * nt] = -qp.C[:nt]
    qp.C[2 * nt:] = rng.normal(size=(nc + ne, n))
    qp.upper[2 * nt:2 * nt + nc] = rng.uniform(0.1, 1.0, nc)
    qp.upper[2 * nt + nc:] = rng.normal(size=ne)
    qp.lower[2 * nt + nc:] = qp.upper[2 * nt + nc:]
    return qp


def _reference(qp):
    """The same problem through qpsolvers' ProxQP from the task list (an independent path)."""
    mi = qp.mi
    tasks = [Task("t", qp.W[:-qp.n], qp.c[:-qp.n], 1.0)]
    return solve_qp(build_qp(qp.n, tasks, eq=(qp.C[mi:], qp.upper[mi:]),
                             ineq=(qp.C[:mi], qp.upper[:mi])), "proxqp")


@pytest.mark.parametrize("limit", [10.0, 0.05])
def test_tick_qp_matches_proxqp_with_and_without_active_torque_rows(limit):
    """Loose torque rows (the first solve's solution is kept) and tight ones (solved again
    with them, some active): DAQP's solution is ProxQP's, and the torque rows hold."""
    rng = np.random.default_rng(11)
    qp = _tick_qp(rng)
    nt = qp.nt
    qp.upper[:2 * nt] = limit
    sol = qp.solve(warm=False)
    assert sol.ok
    ref = _reference(qp)
    np.testing.assert_allclose(sol.u, ref.u, atol=2e-5)
    tau = qp.C[:nt] @ sol.u
    assert np.all(np.abs(tau) <= limit + 1e-6)
    assert qp.torque_solves == (0 if limit > 1 else 1)
    if limit < 1:
        assert np.max(np.abs(tau)) == pytest.approx(limit, abs=1e-6)
    again = qp.solve(warm=True)                 # from the last active set: the same optimum
    np.testing.assert_allclose(again.u, sol.u, atol=1e-9)


def test_refresh_at_the_qp_instant_gives_the_qp_torques(plans):
    """Between QPs the torques come from the last QP's accelerations and forces through the
    equations of motion: at the state the QP was solved at they are the QP's own torques."""
    plan = plans[0.1]
    ctrl = WalkerController(plan, gains=Gains(control_period=0.004))
    run_model = ctrl.own
    data = mujoco.MjData(run_model)
    ctrl.reset(run_model, data)
    for _ in range(60):                          # walk a little with the QP every 4 ms
        mujoco.mj_step1(run_model, data)
        ctrl.control(run_model, data)
        mujoco.mj_step2(run_model, data)
    mujoco.mj_forward(run_model, data)
    ctrl._t_last = -np.inf
    ctrl.control(run_model, data)                # a QP at this state
    qp_tau = ctrl._last[2].copy()
    assert ctrl._refresh(run_model, data, float(data.time))
    np.testing.assert_allclose(ctrl._ctrl, np.clip(qp_tau, -ctrl._lim, ctrl._lim), atol=1e-8)


def _walking(plan, steps: int = 60):
    """A walker controller (a QP every 4 ms) after ``steps`` engine steps of ``plan``: the
    controller, its model and the engine's data."""
    ctrl = WalkerController(plan, gains=Gains(control_period=0.004))
    run_model = ctrl.own
    data = mujoco.MjData(run_model)
    ctrl.reset(run_model, data)
    for _ in range(steps):
        mujoco.mj_step1(run_model, data)
        ctrl.control(run_model, data)
        mujoco.mj_step2(run_model, data)
    return ctrl, run_model, data


def test_a_failed_qp_leaves_nothing_to_refresh(plans, monkeypatch):
    """When every solver fails the torques are held and the refresh between QPs does not
    rebuild torques from the last solved QP's forces and support legs."""
    ctrl, run_model, data = _walking(plans[0.1])
    assert ctrl._last is not None
    failed = QPSolution(None, False, float("inf"), float("nan"), "none")
    monkeypatch.setattr(TickQP, "solve", lambda self, warm=True: failed)
    monkeypatch.setattr(walker_control, "solve_qp", lambda problem, solver=None: failed)
    held = ctrl._ctrl.copy()
    mujoco.mj_forward(run_model, data)
    ctrl._t_last = -np.inf
    data.ctrl[:] = 0.0
    ctrl.control(run_model, data)                # every solver fails at this state
    assert ctrl._last is None
    np.testing.assert_array_equal(data.ctrl, held)
    assert not ctrl._refresh(run_model, data, float(data.time))
    mujoco.mj_step(run_model, data)
    data.ctrl[:] = 0.0
    ctrl.control(run_model, data)                # between QPs: the held torques
    np.testing.assert_array_equal(data.ctrl, held)


def test_an_inaccurate_last_resort_is_applied_once_not_refreshed_from(plans, monkeypatch):
    """A solution failing the residual check (``ok`` false, ``u`` given) is applied at its
    tick, but the refresh between QPs does not rebuild torques from it."""
    ctrl, run_model, data = _walking(plans[0.1])
    u = ctrl._last[0].copy()
    rough = QPSolution(u, False, 1.0, float("nan"), "none")
    monkeypatch.setattr(TickQP, "solve", lambda self, warm=True: rough)
    monkeypatch.setattr(walker_control, "solve_qp", lambda problem, solver=None: rough)
    mujoco.mj_forward(run_model, data)
    ctrl._t_last = -np.inf
    ctrl.control(run_model, data)                # every solver inaccurate at this state
    assert ctrl._last is None
    assert not ctrl._refresh(run_model, data, float(data.time))


@pytest.mark.parametrize("ds", [0.0, 0.1])
def test_walker_with_a_longer_qp_period_keeps_the_targets(plans, ds):
    """One QP every 4 ms (torques refreshed every 2 ms tick): flat completes within the
    walker's targets in docs/walker.md, both double supports."""
    ctrl = (lambda p, m, ref: WalkerController(p, m, ref, gains=Gains(control_period=0.004)))
    r = simulate(plans[ds], "walker", controller=ctrl).to_dict()
    assert r["completed"], r["reason"]
    assert r["com_error"]["max"] <= 0.02 and r["com_error"]["rms"] <= 0.01
    assert r["foothold_error"]["max"] <= 0.01
    assert r["slip"]["max"] <= 0.005
    assert r["trunk_pitch"]["max"] <= 0.3


def test_the_simulation_loads_qpsolvers_only_for_a_qp_off_the_daqp_path():
    """qpsolvers' import (scipy.sparse and every backend) is not paid by ``planner simulate``:
    the tick QP goes to DAQP directly; build_qp and solve_qp load it when called."""
    code = ("import sys; import planner.sim.run, planner.sim.wbc as w; "
            "print('qpsolvers' in sys.modules); w.build_qp(2, []); "
            "print('qpsolvers' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out == ["False", "True"]
