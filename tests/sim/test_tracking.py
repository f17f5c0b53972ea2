"""The stance legs' LQR gains (planner.sim.tracking): in double support (two inputs, fully
actuated) the backward Riccati recursion converges to scipy's discrete algebraic Riccati
solution; in single support the gains stabilise the point-mass model along a plan, which
feed-forward alone does not."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from planner.model.dynamics import G
from planner.sim.reference import COLUMNS, DISCRETE, Reference
from planner.sim.tracking import QP, QV, RS, Gains


def _double_support_reference(n=4000, dt=0.002):
    """The CoM at rest at (0, 0.95) over feet at -0.2 and +0.3, each carrying its share of the
    weight along its leg."""
    col = {name: i for i, name in enumerate(COLUMNS)}
    table = np.zeros((n, len(COLUMNS)))
    table[:, col["t"]] = dt * np.arange(n)
    table[:, col["z"]] = 0.95
    f1, f2 = np.array([-0.2, 0.0]), np.array([0.3, 0.0])
    p = np.array([0.0, 0.95])
    r1, r2 = p - f1, p - f2
    # s1 r1 + s2 r2 = (0, G)
    s1, s2 = np.linalg.solve(np.column_stack([r1, r2]), [0.0, G])
    table[:, col["fx1"]], table[:, col["fz1"]] = s1 * r1
    table[:, col["fx2"]], table[:, col["fz2"]] = s2 * r2
    table[:, col["foot_x"]], table[:, col["foot2_x"]] = f1[0], f2[0]
    disc = np.zeros((n, len(DISCRETE)), int)
    disc[:, 1] = 1
    disc[:, 2] = -1
    ref = Reference(table, disc, np.array([f1, f2]), np.array([0.0, np.inf]))
    return ref, (s1, s2), (r1, r2), dt


def test_double_support_gains_converge_to_the_algebraic_riccati_solution():
    ref, (s1, s2), (r1, r2), dt = _double_support_reference()
    gains = Gains(ref)
    a = np.eye(4)
    a[0:2, 2:4] = dt * np.eye(2)
    a[2:4, 0:2] = dt * (s1 + s2) * np.eye(2)
    b = np.zeros((4, 2))
    b[2:4, 0], b[2:4, 1] = dt * r1, dt * r2
    q, r = dt * np.diag([QP, QP, QV, QV]), dt * RS * np.eye(2)
    p = solve_discrete_are(a, b, q, r)
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    k_far, s_ref = gains.at(0.0)       # far from the horizon's end
    np.testing.assert_allclose(k_far, k, rtol=1e-6, atol=1e-6 * np.abs(k).max())
    np.testing.assert_allclose(s_ref, [s1, s2], rtol=1e-12)
    # the closed loop is stable
    assert np.max(np.abs(np.linalg.eigvals(a - b @ k))) < 1.0


def _closed_loop(plan, feedback: bool, offset=(0.002, 0.0), dt=1e-4):
    """Largest CoM error [m] of the plan's point-mass model, from an initial offset, with the
    plan's leg force as feed-forward and (``feedback``) the LQR correction."""
    ref = Reference.from_plan(plan)
    gains = Gains(ref)
    r0 = ref.at(0.0)
    p = np.array([r0.x, r0.z]) + offset
    v = np.array([r0.xd, r0.zd])
    t, errors = 0.0, []
    while t < ref.duration - dt:
        r = ref.at(t)
        e = np.array([p[0] - r.x, p[1] - r.z, v[0] - r.xd, v[1] - r.zd])
        lever = p - np.array(r.foot)
        s = (r.fx1 * lever[0] + r.fz1 * lever[1]) / (lever @ lever)
        if feedback:
            s -= float(gains.at(t)[0][0] @ e)
        a = max(s, 0.0) * lever + np.array([0.0, -G])
        v = v + dt * a
        p = p + dt * v
        t += dt
        errors.append(np.hypot(e[0], e[1]))
    return np.array(errors)


@pytest.mark.parametrize("name", ["flat", "step_up"])
def test_single_support_gains_stabilise_the_plans_model(shipped_plan, name):
    plan = shipped_plan(name)
    with_lqr = _closed_loop(plan, True)
    open_loop = _closed_loop(plan, False)
    assert with_lqr[-1] < 0.1 * with_lqr[0]            # a 2 mm offset decays
    assert with_lqr.max() <= 1.5 * with_lqr[0]
    assert open_loop[-1] > 10 * open_loop[0]            # feed-forward alone diverges
