"""``Plan.trajectory``: the plan in time from the phase curves' time law, against the
certificate's independent integration in time (DOP853), the straight path's closed form, and
its own records at every apex and transition."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import planner
from planner.model.dynamics import G
from planner.certify.integration import Trajectory as Integration
from planner.results.trajectory import COLUMNS, Phase, sample_times
from planner.problems import shipped_problems

#: The accuracy asked of the trajectory [m, m/s]; measured about 4e-9 on the shipped plans.
POSITION_TOL, VELOCITY_TOL = 1e-6, 1e-6
#: Double-support durations tested [s]: the default and the paper's instant switch.
DURATIONS = [0.1, 0.0]
_PLANS: dict = {}


def plan_of(shipped_plan, name: str, duration: float):
    """The shipped problem ``name`` planned with ``gait.double_support = duration``: the
    session's plan when the file asks that duration, else greedy's (solved once here)."""
    problem = planner.load_problem(shipped_problems()[name])
    if problem.gait.double_support == duration:
        return shipped_plan(name)
    key = (name, duration)
    if key not in _PLANS:
        gait = dataclasses.replace(problem.gait, double_support=duration)
        _PLANS[key] = planner.solve(dataclasses.replace(problem, gait=gait), planner="greedy")
    return _PLANS[key]


def share(plan, x, x_td, x_lo):
    """The front leg's share of the load over a double support (the spec's profile)."""
    r = np.clip((x - x_td) / (x_lo - x_td), 0.0, 1.0)
    return r if plan.problem.gait.double_support_profile == "linear" else r * r * (3 - 2 * r)


def integrate(plan):
    """The certificate's integration of ``plan`` (its own graph and dynamics, DOP853), each
    double support on its sliding pivot."""
    run = Integration(plan.path, 1e-11, 1e-12)
    feet = plan.footholds
    linear = plan.problem.gait.double_support_profile == "linear"
    run.y = np.array([feet[0][0], plan.steps[0].v_back])
    for j, s in enumerate(plan.steps):
        ds = s.double_support
        if ds is not None:
            assert run.run_to(j, feet[j], ds.x_td)
            assert run.run_double(j, feet[j], feet[j + 1], ds.x_td, s.transition.x, linear)
        else:
            assert run.run_to(j, feet[j], s.transition.x)
        assert run.run_to(j + 1, feet[j + 1], feet[j + 1][0])
    return run


def errors(plan, traj):
    """Largest |trajectory - integration| in x, z, xd, zd, xdd over every sample."""
    run = integrate(plan)
    worst = dict.fromkeys(("x", "z", "xd", "zd", "xdd"), 0.0)
    compared = 0
    single = traj.phase != Phase.DOUBLE
    doubles = {id(leg): j for j, leg in run.double_legs}
    feet = plan.footholds
    for leg in run.legs:
        # the plan's times and the integration's differ by about 1e-10 s at the switches
        m = (traj.t >= leg.t0 - 1e-8) & (traj.t <= leg.t1 + 1e-8)
        j = doubles.get(id(leg))
        m &= (traj.stance == leg.stance) & single if j is None else \
            (traj.phase == Phase.DOUBLE) & (traj.step == j + 1)
        if not m.any():
            continue
        compared += int(m.sum())
        x, xd = leg.state(traj.t[m])
        g, dg, d2g = plan.path.derivatives(x)
        px, pz = leg.px, leg.pz
        if j is not None:       # the pivot slides from the back foot to the front one
            ds = plan.steps[j].double_support
            sig = share(plan, x, ds.x_td, plan.steps[j].transition.x)
            px, pz = (1 - sig) * feet[j][0] + sig * feet[j + 1][0], \
                (1 - sig) * feet[j][1] + sig * feet[j + 1][1]
        xdd = (x - px) * (d2g * xd**2 + G) / (g - pz - (x - px) * dg)
        for name, mine in (("x", x), ("z", g), ("xd", xd), ("zd", dg * xd), ("xdd", xdd)):
            worst[name] = max(worst[name], float(np.max(np.abs(getattr(traj, name)[m] - mine))))
    assert compared >= len(traj) - 1
    assert bool(run.double_legs) == (plan.problem.gait.double_support > 0)
    return worst


@pytest.mark.parametrize("duration", DURATIONS)
@pytest.mark.parametrize("name", ["flat", "step_up"])
def test_trajectory_matches_the_certificates_integration(shipped_plan, name, duration):
    plan = plan_of(shipped_plan, name, duration)
    err = errors(plan, plan.trajectory(0.005))
    assert err["x"] <= POSITION_TOL and err["z"] <= POSITION_TOL, err
    assert err["xd"] <= VELOCITY_TOL and err["zd"] <= VELOCITY_TOL, err
    assert err["xdd"] <= 1e-5, err


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_fig5a", "paper_fig5d"])
def test_trajectory_matches_the_integration_on_the_papers_plans(shipped_plan, name):
    plan = shipped_plan(name)
    err = errors(plan, plan.trajectory(0.01))
    assert max(err["x"], err["z"]) <= POSITION_TOL and max(err["xd"], err["zd"]) <= VELOCITY_TOL


@pytest.mark.parametrize("duration", DURATIONS)
def test_first_stance_follows_the_straight_paths_closed_form(shipped_plan, duration):
    """On a level straight path x(t) - p_x = (v / omega) sinh(omega t), omega^2 = G / h, in the
    single support on F0 (up to the front foot's touchdown, with a double support)."""
    plan = plan_of(shipped_plan, "flat", duration)
    traj = plan.trajectory(0.002)
    seg = plan.path.segments[0]
    assert abs(seg.m0[1]) < 1e-12 and abs(seg.m1[1]) < 1e-12 and plan.path.n_segments == 1
    foot, v = plan.footholds[0], plan.steps[0].v_back
    omega = math.sqrt(G / (float(plan.path.height(foot[0])) - foot[1]))
    m = (traj.stance == 0) & (traj.phase != Phase.DOUBLE)
    assert (traj.phase[traj.stance == 0] == Phase.DOUBLE).any() == (duration > 0)
    t = traj.t[m]
    assert np.max(np.abs(traj.x[m] - foot[0] - v / omega * np.sinh(omega * t))) <= 1e-9
    assert np.max(np.abs(traj.xd[m] - v * np.cosh(omega * t))) <= 1e-9


@pytest.mark.parametrize("duration", DURATIONS)
def test_every_apex_and_transition_is_a_sample_with_its_recorded_state(shipped_plan, duration):
    plan = plan_of(shipped_plan, "step_up", duration)
    traj = plan.trajectory(0.0123)
    contacts = plan.contacts
    assert traj.t[0] == 0.0 and traj.t[-1] == plan.duration == contacts[-1].apex_time
    for k, s in enumerate(plan.steps):
        ds = s.double_support
        assert (ds is None) == (duration == 0)
        if ds is not None:      # the front foot's touchdown: x_td, both feet down from there
            i = int(np.flatnonzero(traj.t == contacts[k + 1].touchdown)[0])
            assert contacts[k + 1].touchdown < contacts[k].liftoff
            assert abs(traj.x[i] - ds.x_td) <= POSITION_TOL and traj.phase[i] == Phase.DOUBLE
            assert traj.stance[i] == k and traj.stance2[i] == k + 1
        else:
            assert contacts[k + 1].touchdown == contacts[k].liftoff
        # the transition (the back foot's lift-off): the recorded state, on the new stance
        i = int(np.flatnonzero(traj.t == contacts[k].liftoff)[0])
        tr = s.transition
        assert (traj.x[i], traj.z[i], traj.xd[i], traj.zd[i]) == (tr.x, tr.z, tr.xdot, tr.zdot)
        assert traj.stance[i] == k + 1 and traj.phase[i] == Phase.TO_APEX   # the new stance
        j = int(np.flatnonzero(traj.t == contacts[k].apex_time)[0])
        assert traj.x[j] == plan.footholds[k][0] and traj.xd[j] == s.v_back
        assert traj.xdd[j] == 0.0
    assert traj.x[-1] == plan.footholds[-1][0] and traj.xd[-1] == plan.steps[-1].v_front


def test_grid_is_uniform_between_the_events(shipped_plan):
    plan = shipped_plan("flat")
    dt = 0.01
    traj = plan.trajectory(dt)
    assert np.all(np.diff(traj.t) > 0) and np.all(np.diff(traj.t) <= dt + 1e-12)
    uniform = dt * np.arange(int(plan.duration / dt) + 1)
    assert np.all(np.min(np.abs(traj.t[:, None] - uniform[None, :]), axis=0) <= 1e-9 * dt)
    assert len(sample_times(plan.contacts, dt)) == len(traj)


@pytest.mark.parametrize("duration", DURATIONS)
def test_stance_force_and_phase_are_consistent(shipped_plan, duration):
    plan = plan_of(shipped_plan, "step_up", duration)
    traj = plan.trajectory()
    feet = plan.footholds
    both = traj.phase == Phase.DOUBLE
    assert both.any() == (duration > 0)
    assert np.array_equal(traj.foot_x, feet[traj.stance, 0])
    assert np.array_equal(traj.foot_z, feet[traj.stance, 1])
    assert np.array_equal(traj.stance2 >= 0, both) and np.all(traj.stance2[both] == traj.stance[both] + 1)
    assert np.array_equal(traj.foot2_x[both], feet[traj.stance2[both], 0])
    assert np.all(np.isnan(traj.foot2_x[~both]))
    assert np.array_equal(traj.fx, traj.xdd) and np.allclose(traj.fz, traj.zdd + G, 0, 1e-12)
    assert np.allclose(traj.fx1 + traj.fx2, traj.fx, 0, 1e-12)
    assert np.allclose(traj.fz1 + traj.fz2, traj.fz, 0, 1e-12)
    assert np.all(traj.fx2[~both] == 0) and np.all(traj.fz2[~both] == 0)
    # eq. (5): each leg's force points along that leg, and pushes
    lever = (traj.x - traj.foot_x) * traj.fz1 - (traj.z - traj.foot_z) * traj.fx1
    assert np.max(np.abs(lever)) <= 1e-9
    lever2 = (traj.x - traj.foot2_x) * traj.fz2 - (traj.z - traj.foot2_z) * traj.fx2
    assert not both.any() or np.max(np.abs(lever2[both])) <= 1e-9
    assert np.all(traj.fz1 >= -1e-9) and np.all(traj.fz2 >= -1e-9)
    assert np.all(np.diff(traj.stance) >= 0) and traj.stance[-1] == len(plan.steps)
    phases = {int(Phase.PAST_APEX), int(Phase.TO_APEX)} | ({int(Phase.DOUBLE)} if duration else set())
    assert set(np.unique(traj.phase)) == phases
    # past the apex the CoM is ahead of its stance foot, before it behind; between both feet
    # in a double support
    ahead = traj.x - traj.foot_x
    assert np.all(ahead[traj.phase == Phase.PAST_APEX] >= 0)
    assert np.all(ahead[traj.phase == Phase.TO_APEX] <= 0)
    assert np.all(ahead[both] >= 0) and np.all(traj.x[both] <= traj.foot2_x[both])
    assert traj.step.min() == 1 and traj.step.max() == len(plan.steps)
    assert all(np.all(np.isfinite(getattr(traj, c))) for c in COLUMNS if not c.startswith(("swing", "foot2")))


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf"), True, "0.1", 1e-9])
def test_bad_dt_is_refused(shipped_plan, dt):
    with pytest.raises(ValueError, match="dt"):
        shipped_plan("flat").trajectory(dt)


def test_a_plan_without_steps_is_its_first_apex(shipped_plan):
    plan = dataclasses.replace(shipped_plan("flat"), steps=())
    traj = plan.trajectory()
    assert len(traj) == 1 and traj.t[0] == 0.0 and traj.x[0] == plan.first_foot[0]
    assert plan.duration == 0.0 and len(plan.contacts) == 1


def test_arrays_are_read_only(shipped_plan):
    traj = shipped_plan("flat").trajectory(0.05)
    with pytest.raises(ValueError):
        traj.x[0] = 1.0


@pytest.mark.parametrize("duration", DURATIONS)
def test_a_plan_read_back_from_its_json_samples_identically(shipped_plan, duration):
    """plan.json holds the double support's times from the plan's start, the steps from their
    back apex: the trajectory reads them from the contact schedule, the same in both."""
    plan = plan_of(shipped_plan, "step_up", duration)
    back = planner.Plan.from_dict(plan.to_dict())
    a, b = plan.trajectory(0.007), back.trajectory(0.007)
    for name in COLUMNS + ("step", "phase"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
