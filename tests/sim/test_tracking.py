"""The point robot's force law (planner.sim.tracking): the CoM held on its path, the motion
along it the pendulum's. Checked on the point-mass model integrated by scipy (DOP853):
from a state on the path the CoM stays on it and its phase curve is the independent one
(tests/conftest.py reference_w), for any speed (a pushed CoM keeps its new curve); an error to
the path decays as the critically damped closed form; in double support the legs' forces are
the plan's (planner.results.ds_samples.leg_forces)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.model.dynamics import G
from planner.results.ds_samples import leg_forces
from planner.sim.tracking import KD, KP, double_support_share, leg_thrusts, path_force


def _closed_loop(path, pivots, x0, xd0, z_offset=0.0, zd_offset=0.0, x_end=None, sigma=None):
    """Integrate c'' = sum lambda_j (c - p_j) + (0, -G), lambdas from :func:`path_force`
    (the hip is the CoM), from (x0, g(x0) + z_offset) at (xd0, g' xd0 + zd_offset)."""
    def derivs(x):
        return tuple(float(np.asarray(v).ravel()[0]) for v in path.derivatives(x))

    def rhs(_t, y):
        x, z, xd, zd = y
        s = 0.0 if sigma is None else sigma(x)
        lams = path_force((x, z, xd, zd), derivs(x), (x, z), pivots, s)
        ax = sum(lam * (x - p[0]) for lam, p in zip(lams, pivots))
        az = sum(lam * (z - p[1]) for lam, p in zip(lams, pivots)) - G
        return [xd, zd, ax, az]

    g, dg, _ = derivs(x0)
    y0 = [x0, g + z_offset, xd0, dg * xd0 + zd_offset]
    events = None
    if x_end is not None:
        def reach(_t, y):
            return y[0] - x_end
        reach.terminal = True
        events = [reach]
    sol = solve_ivp(rhs, (0.0, 2.0), y0, method="DOP853", rtol=1e-11, atol=1e-12,
                    dense_output=True, events=events)
    return sol, derivs


@pytest.mark.parametrize("shape", ["bump", "dip", "two_piece"])
@pytest.mark.parametrize("speed", [0.7, 1.0, 1.3])
def test_on_the_path_the_motion_is_the_phase_curve(curved_paths, ivp_w, shape, speed):
    """Single support on a fixed foot: the CoM stays on g(x) and w(x) is the independent
    phase curve through its apex, whatever the speed (the law holds the path, not a clock)."""
    path = curved_paths[shape]
    foot = (0.4, 0.0)
    g0 = float(np.asarray(path.derivatives(foot[0])[0]).ravel()[0])
    assert g0 > 0.5
    sol, derivs = _closed_loop(path, [foot], foot[0], speed, x_end=foot[0] + 0.25)
    x, z, xd = sol.y[0], sol.y[1], sol.y[2]
    assert x[-1] == pytest.approx(foot[0] + 0.25, abs=1e-9)
    on_path = np.array([derivs(v)[0] for v in x])
    assert np.max(np.abs(z - on_path)) <= 1e-8
    w_ref = ivp_w(path, foot, speed, x)
    np.testing.assert_allclose(xd ** 2, w_ref, rtol=1e-7, atol=1e-9)


def test_an_error_to_the_path_decays_as_the_critically_damped_closed_form(flat_path):
    """e'' = -KP e - KD e' (KP = w^2, KD = 2 w): e(t) = e0 (1 + w t) exp(-w t) from rest."""
    omega = math.sqrt(KP)
    assert KD == pytest.approx(2 * omega)
    e0 = 0.003
    sol, derivs = _closed_loop(flat_path, [(0.0, 0.0)], -0.05, 1.0, z_offset=e0)
    ts = np.linspace(0.0, 0.15, 31)
    y = sol.sol(ts)
    e = y[1] - np.array([derivs(v)[0] for v in y[0]])
    np.testing.assert_allclose(e, e0 * (1 + omega * ts) * np.exp(-omega * ts), atol=1e-8)
    assert abs(e[-1]) < 0.1 * e0


def test_double_support_forces_are_the_plans_sliding_pivot(two_piece_path):
    """On the path, the two legs' forces per unit mass are those of the plan's model
    (Lambda (c - p(sigma)) split by the share): ds_samples.leg_forces, to 1e-12."""
    back, front = (0.1, 0.0), (0.55, 0.03)
    x_td, x_lo = 0.2, 0.45
    for x in (0.21, 0.3, 0.44):
        g, dg, d2g = (float(np.asarray(v).ravel()[0]) for v in two_piece_path.derivatives(x))
        w = 0.9
        state = {"x": np.array([x]), "z": np.array([g]), "dz": np.array([dg]),
                 "d2z": np.array([d2g]), "w": np.array([w])}
        _xd, _zd, _xdd, _zdd, legs = leg_forces(state, back, front, x_td, x_lo, "smoothstep")
        s = double_support_share(x, x_td, x_lo, "smoothstep")
        u = (x - x_td) / (x_lo - x_td)
        assert s == pytest.approx(3 * u * u - 2 * u ** 3, abs=1e-15)
        lb, lf = path_force((x, g, math.sqrt(w), dg * math.sqrt(w)), (g, dg, d2g), (x, g),
                            [back, front], s)
        got = (lb * (x - back[0]), lb * (g - back[1]), lf * (x - front[0]), lf * (g - front[1]))
        np.testing.assert_allclose(got, [float(v[0]) for v in legs], rtol=1e-10, atol=1e-12)
        thrusts = leg_thrusts(30.0, (x, g), [back, front], (lb, lf))
        assert thrusts[0] == pytest.approx(30.0 * lb * math.hypot(x - back[0], g - back[1]))
    assert double_support_share(0.1, x_td, x_lo) == 0.0
    assert double_support_share(0.5, x_td, x_lo) == 1.0


def test_a_leg_never_pulls():
    """Where the path would need a pull (falling faster than G), the thrust is 0."""
    lams = path_force((0.0, 1.0, 1.0, 0.0), (1.0, 0.0, -20.0), (0.0, 1.0), [(0.0, 0.0)])
    assert lams == (0.0,)
    lams = path_force((0.0, 1.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0), [(0.0, 0.0)])
    assert lams[0] == pytest.approx(G)
