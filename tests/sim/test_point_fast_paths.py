"""The point controller's per-step shortcuts agree with the laws they stand for: the support
schedule's lookup table with its rule at every x, the scalar stance thrusts with
:func:`planner.sim.tracking.path_force` and :func:`~planner.sim.tracking.leg_thrusts`, and
the one-tuple motion read with :meth:`Reference.at_time`, with gait.double_support 0 and 0.1."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

import planner
from planner.sim import point
from planner.sim.reference import Reference
from planner.sim.tracking import double_support_share, leg_thrusts, path_force


PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


@pytest.fixture(scope="module", params=[0.0, 0.1])
def setup(request):
    problem = planner.load_problem(PROBLEMS / "rough.yaml")
    gait = dataclasses.replace(problem.gait, double_support=request.param)
    plan = planner.solve(dataclasses.replace(problem, gait=gait))
    model = point.build(plan, friction=1.0)
    data = mujoco.MjData(model)
    reference = Reference.from_plan(plan)
    ctrl = point.PointController(plan, model, reference)
    ctrl.reset(model, data)
    return plan, model, data, reference, ctrl


def test_support_table_is_the_rule_everywhere(setup):
    _plan, _model, _data, reference, _ctrl = setup
    cuts = [v for v in np.concatenate([reference.x_touch, reference.x_lift]) if np.isfinite(v)]
    xs = np.concatenate([np.linspace(-2.0, 6.0, 4001), cuts, np.nextafter(cuts, -np.inf)])
    for x in xs.tolist():
        assert reference.planned_support(x) == reference._support_rule(x), x


def test_motion_tuple_is_at_time(setup):
    _plan, _model, _data, reference, _ctrl = setup
    ts = np.linspace(reference.start - 0.01, reference.end_time + 0.01, 2503).tolist()
    for t in ts + reference.table[:, 0].tolist():
        ref = reference.at_time(t)
        want = (ref.xd, ref.xdd, ref.zdd, ref.swing_leg, ref.swing_to) + ref.swing_pos \
            + ref.swing_vel + ref.swing_acc
        got = reference.motion_at(t)
        assert np.allclose(got, want, rtol=0, atol=1e-12, equal_nan=True), t


def test_stance_thrusts_are_the_tracking_law(setup):
    _plan, model, data, reference, ctrl = setup
    rng = np.random.default_rng(5)
    geom_xpos = data.geom_xpos
    for _ in range(200):
        x = float(rng.uniform(reference.footholds[0, 0], reference.footholds[-1, 0]))
        z, xd, zd = float(rng.uniform(0.9, 1.1)), float(rng.uniform(0.3, 1.5)), \
            float(rng.uniform(-0.3, 0.3))
        hx, hz = x + float(rng.normal(0, 0.01)), z + float(rng.normal(0, 0.01))
        geom_xpos[ctrl.foot_geom[0]] = [x - 0.2, 0.0, 0.01]
        geom_xpos[ctrl.foot_geom[1]] = [x + 0.2, 0.0, 0.02]
        k = int(rng.integers(0, len(reference.footholds) - 1))
        for support in ((k,), (k, k + 1)):
            got = ctrl._stance_thrusts(geom_xpos, support, x, z, xd, zd, hx, hz)
            pivots = []
            for j in support:
                nx, nz, d = point.foot_seat(ctrl.terrain, float(reference.footholds[j, 0]),
                                            ctrl.radius)
                c = geom_xpos[ctrl.foot_geom[j % 2]]
                pivots.append((c[0] - d * nx, c[2] - d * nz))
            sigma = 0.0
            if len(support) == 2:
                sigma = double_support_share(x, reference.x_touch_plan[k + 1],
                                             reference.x_lift_plan[k], reference.profile)
            derivs = ctrl._path_at(x)          # the same inputs: its path table
            lambdas = path_force((x, z, xd, zd), derivs, (hx, hz), pivots, sigma)
            want = leg_thrusts(ctrl.mass, (hx, hz), pivots, lambdas)
            for j, f in zip(support, want):
                assert math.isclose(got[j % 2], f, rel_tol=1e-12, abs_tol=1e-9), (support, x)
