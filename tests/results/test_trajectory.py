"""``Plan.trajectory``: the plan in time from the phase curves' time law, against the
certificate's independent integration in time (DOP853), the straight path's closed form, and
its own records at every apex and transition."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.model.dynamics import G
from planner.certify.integration import Trajectory as Integration
from planner.results.trajectory import COLUMNS, Phase, sample_times

#: The accuracy asked of the trajectory [m, m/s]; measured about 4e-9 on the shipped plans.
POSITION_TOL, VELOCITY_TOL = 1e-6, 1e-6


def integrate(plan):
    """The certificate's integration of ``plan`` (its own graph and dynamics, DOP853)."""
    run = Integration(plan.path, 1e-11, 1e-12)
    feet = plan.footholds
    run.y = np.array([feet[0][0], plan.steps[0].v_back])
    for j, s in enumerate(plan.steps):
        assert run.run_to(j, feet[j], s.transition.x)
        assert run.run_to(j + 1, feet[j + 1], feet[j + 1][0])
    return run


def errors(plan, traj):
    """Largest |trajectory - integration| in x, z, xd, zd, xdd over every sample."""
    run = integrate(plan)
    worst = dict.fromkeys(("x", "z", "xd", "zd", "xdd"), 0.0)
    compared = 0
    for leg in run.legs:
        # the plan's times and the integration's differ by about 1e-10 s at the switches
        m = (traj.t >= leg.t0 - 1e-8) & (traj.t <= leg.t1 + 1e-8) & (traj.stance == leg.stance)
        if not m.any():
            continue
        compared += int(m.sum())
        x, xd = leg.state(traj.t[m])
        g, dg, d2g = plan.path.derivatives(x)
        xdd = (x - leg.px) * (d2g * xd**2 + G) / (g - leg.pz - (x - leg.px) * dg)
        for name, mine in (("x", x), ("z", g), ("xd", xd), ("zd", dg * xd), ("xdd", xdd)):
            worst[name] = max(worst[name], float(np.max(np.abs(getattr(traj, name)[m] - mine))))
    assert compared >= len(traj) - 1
    return worst


@pytest.mark.parametrize("name", ["flat", "step_up"])
def test_trajectory_matches_the_certificates_integration(shipped_plan, name):
    plan = shipped_plan(name)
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


def test_first_stance_follows_the_straight_paths_closed_form(shipped_plan):
    """On a level straight path x(t) - p_x = (v / omega) sinh(omega t), omega^2 = G / h."""
    plan = shipped_plan("flat")
    traj = plan.trajectory(0.002)
    seg = plan.path.segments[0]
    assert abs(seg.m0[1]) < 1e-12 and abs(seg.m1[1]) < 1e-12 and plan.path.n_segments == 1
    foot, v = plan.footholds[0], plan.steps[0].v_back
    omega = math.sqrt(G / (float(plan.path.height(foot[0])) - foot[1]))
    m = traj.stance == 0
    t = traj.t[m]
    assert np.max(np.abs(traj.x[m] - foot[0] - v / omega * np.sinh(omega * t))) <= 1e-9
    assert np.max(np.abs(traj.xd[m] - v * np.cosh(omega * t))) <= 1e-9


def test_every_apex_and_transition_is_a_sample_with_its_recorded_state(shipped_plan):
    plan = shipped_plan("step_up")
    traj = plan.trajectory(0.0123)
    contacts = plan.contacts
    assert traj.t[0] == 0.0 and traj.t[-1] == plan.duration == contacts[-1].apex_time
    for k, s in enumerate(plan.steps):
        i = int(np.flatnonzero(traj.t == contacts[k + 1].touchdown)[0])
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


def test_stance_force_and_phase_are_consistent(shipped_plan):
    plan = shipped_plan("step_up")
    traj = plan.trajectory()
    feet = plan.footholds
    assert np.array_equal(traj.foot_x, feet[traj.stance, 0])
    assert np.array_equal(traj.foot_z, feet[traj.stance, 1])
    assert np.array_equal(traj.fx, traj.xdd) and np.allclose(traj.fz, traj.zdd + G, 0, 1e-12)
    # eq. (5): the force points along the leg
    lever = (traj.x - traj.foot_x) * traj.fz - (traj.z - traj.foot_z) * traj.fx
    assert np.max(np.abs(lever)) <= 1e-9
    assert np.all(np.diff(traj.stance) >= 0) and traj.stance[-1] == len(plan.steps)
    assert set(np.unique(traj.phase)) == {int(Phase.PAST_APEX), int(Phase.TO_APEX)}
    # past the apex the CoM is ahead of its stance foot, before it behind
    ahead = traj.x - traj.foot_x
    assert np.all(ahead[traj.phase == Phase.PAST_APEX] >= 0)
    assert np.all(ahead[traj.phase == Phase.TO_APEX] <= 0)
    assert traj.step.min() == 1 and traj.step.max() == len(plan.steps)
    assert all(np.all(np.isfinite(getattr(traj, c))) for c in COLUMNS if not c.startswith(("swing", "foot2")))


@pytest.mark.parametrize("dt", [0.0, -0.01, float("nan"), float("inf"), True, "0.1", 1e-9])
def test_bad_dt_is_refused(shipped_plan, dt):
    with pytest.raises(ValueError, match="dt"):
        shipped_plan("flat").trajectory(dt)


def test_a_plan_without_steps_is_its_first_apex(shipped_plan):
    import dataclasses
    plan = dataclasses.replace(shipped_plan("flat"), steps=())
    traj = plan.trajectory()
    assert len(traj) == 1 and traj.t[0] == 0.0 and traj.x[0] == plan.first_foot[0]
    assert plan.duration == 0.0 and len(plan.contacts) == 1


def test_arrays_are_read_only(shipped_plan):
    traj = shipped_plan("flat").trajectory(0.05)
    with pytest.raises(ValueError):
        traj.x[0] = 1.0
