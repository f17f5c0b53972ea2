"""The reference read by x (planner.sim.reference): the plan's sample at a CoM position, the
contact schedule by x, the phase clock a controller sets, early lift-offs where a plan leaves a
swing no time, and a replanned plan spliced in the reference's own time."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.sim.reference import MIN_DS_FRACTION, MIN_SWING_TIME, Reference, splice
from planner.sim.replanning import time_to_apex

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def _plan(name, double_support, **gait_fields):
    problem = planner.load_problem(PROBLEMS / f"{name}.yaml")
    gait = dataclasses.replace(problem.gait, double_support=double_support, **gait_fields)
    return planner.solve(dataclasses.replace(problem, gait=gait))


@pytest.fixture(scope="module")
def flat_ds():
    return _plan("flat", 0.1)


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_the_plan_is_read_at_the_measured_x(flat_ds):
    ref = Reference.from_plan(flat_ds)
    xs = np.linspace(ref.table[0, 1], ref.table[-1, 1], 57)
    for x in xs:
        assert ref.at_x(x).x == pytest.approx(x, abs=1e-9)
    # and the time it gives is the plan's: x(t) of the trajectory inverted
    traj = flat_ds.trajectory(0.002)
    for t in (0.3, 0.9, 1.7):
        x = float(np.interp(t, traj.t, traj.x))
        assert ref.plan_time(x) == pytest.approx(t, abs=1e-6)


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_the_clock_maps_engine_time_to_the_plans(flat_ds):
    ref = Reference.from_plan(flat_ds)
    assert ref.at(0.5).t == ref.at_time(0.5).t and ref.duration == ref.end_time
    x = float(ref.at_time(0.6).x)
    ref.clock.set(0.75, x)               # the CoM is where the plan is at 0.6 s, 0.15 s late
    assert ref.phase(0.75) == pytest.approx(0.6, abs=1e-6)
    assert ref.at(0.75).x == pytest.approx(x, abs=1e-9)
    assert ref.duration == pytest.approx(0.75 + ref.end_time - 0.6, abs=1e-6)
    assert ref.at(ref.duration).x == pytest.approx(ref.table[-1, 1])


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_the_contact_schedule_is_by_x(flat_ds):
    ref = Reference.from_plan(flat_ds)
    for k, step in enumerate(flat_ds.steps):
        ds = step.double_support
        x_td, x_lo = float(ds.x_td), float(step.transition.x)
        assert ref.x_touch_plan[k + 1] == pytest.approx(x_td)
        assert ref.x_lift_plan[k] == pytest.approx(x_lo)
        mid = 0.5 * (x_td + x_lo)
        assert ref.planned_support(mid) == (k, k + 1)
        assert ref.planned_support(x_lo + 1e-6) == (k + 1,)
        assert ref.planned_support(x_td - 1e-6) == (k,)


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_a_swing_the_plan_leaves_no_time_lifts_off_earlier():
    # gait.min_swing_time 0: the plan is allowed swings of a few ms (the automatic 0.2 s limit
    # rules them out), which is what the reference's early lift-off is for
    plan = _plan("stairs", 0.1, min_swing_time=0.0)
    short = [s for s in plan.swings() if s.t1 - s.t0 < MIN_SWING_TIME]
    assert short, "the stairs plan at 0.1 s has swings of a few ms"
    ref = Reference.from_plan(plan)
    contacts = plan.contacts
    for k in range(1, len(plan.footholds) - 2):
        lift, planned = ref.x_lift[k], ref.x_lift_plan[k]
        assert lift <= planned + 1e-12
        # after the front foot's touchdown, with at least MIN_DS_FRACTION of the double support
        t_td, t_lo = float(contacts[k + 1].touchdown), float(contacts[k].liftoff)
        t_lift = ref.plan_time(lift)
        assert t_lift >= t_td + MIN_DS_FRACTION * (t_lo - t_td) - 2e-3
        # and the swing it starts (to foothold k + 2) lasts MIN_SWING_TIME where that allows
        t_land = float(contacts[k + 2].touchdown)
        assert t_land - t_lift >= min(MIN_SWING_TIME, t_land - t_td
                                      - MIN_DS_FRACTION * (t_lo - t_td)) - 2e-3


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_a_replanned_plan_is_spliced_in_the_references_own_time(flat_ds):
    plan = flat_ds
    ref = Reference.from_plan(plan)
    stance = 2
    foot = plan.footholds[stance]
    x, xd = float(foot[0]) + 0.05, 0.8            # slower than planned, past the apex
    ref.clock.set(3.0, x)                          # late on the engine's clock
    new = planner.replan(plan, stance, x, xd)
    tau = time_to_apex(new.path, foot, x, xd)
    out = splice(ref, new, stance, 3.0, tau)
    assert out.clock is ref.clock
    assert np.all(np.diff(out.table[:, 1]) >= -1e-9)          # x keeps increasing
    assert out.at(3.0).x == pytest.approx(x, abs=1e-4)
    assert out.at(3.0).xd == pytest.approx(xd, abs=1e-3)       # the new plan's curve
    np.testing.assert_allclose(out.footholds[stance:], new.footholds)
