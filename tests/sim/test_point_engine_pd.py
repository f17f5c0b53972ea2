"""The point robot's legs' stiffness and damping in the engine's affine actuators
(``PointController(engine_pd=True)``, an option, not the default): at a control
the engine's actuator force is the controller's command; controlled at every engine step the
run is the forces-only controller's (the affine form changes nothing then); between controls
a stance leg only pushes; gait.double_support 0 and 0.1."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from planner.sim import point
from planner.sim.reference import Reference
from planner.sim.run import simulate


@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_the_engine_force_at_a_control_is_the_command_and_a_stance_leg_only_pushes(
        shipped_plan, double_support):
    plan = shipped_plan("rough", double_support=double_support)
    model = point.build(plan, friction=1.0)
    data = mujoco.MjData(model)
    ctrl = point.PointController(plan, model, Reference.from_plan(plan), engine_pd=True)
    assert ctrl.engine_pd and ctrl.control_period == point.CONTROL_PERIOD_PD
    ctrl.reset(model, data)
    ids = [model.actuator(n).id for n in point.COMMANDS]
    thrust = ids[:2]
    stance_seen = swing_seen = 0
    for step in range(1500):
        mujoco.mj_step1(model, data)
        if step % 2 == 0:
            ctrl.control(model, data)
            mujoco.mj_fwdActuation(model, data)
            np.testing.assert_allclose(data.actuator_force[ids], ctrl.command_values(),
                                       rtol=1e-9, atol=1e-7)
        mujoco.mj_step2(model, data)
        pushing = model.actuator_forcelimited[thrust].astype(bool)
        stance_seen += int(pushing.sum())
        swing_seen += int((~pushing).sum())
        assert np.all(data.actuator_force[thrust][pushing] >= -1e-9)
        # a stance leg's actuator has no stiffness left on its hip (a free pivot)
        for leg in np.flatnonzero(pushing):
            assert model.actuator_biasprm[ids[2 + leg], 1] == 0.0
            assert model.actuator_biasprm[ids[leg], 1] < 0.0
    assert stance_seen > 0 and swing_seen > 0


def _every_step(plan, model, reference):
    ctrl = point.PointController(plan, model, reference, engine_pd=True)
    ctrl.control_period = 0.001
    return ctrl


def _forces_only(plan, model, reference):
    return point.PointController(plan, model, reference, engine_pd=False)


@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_controlled_at_every_step_the_affine_actuators_change_nothing(shipped_plan, double_support):
    plan = shipped_plan("flat", double_support=double_support)
    a = simulate(plan, "point", controller=_every_step, replan=False)
    b = simulate(plan, "point", controller=_forces_only, replan=False)
    assert a.rows.shape == b.rows.shape
    np.testing.assert_allclose(a.rows, b.rows, rtol=1e-6, atol=1e-6)
