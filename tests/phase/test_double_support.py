"""Double support (docs/double_support.md): the two unknowns x_td < x_lo of a step against an
independent scipy integration, the T -> 0 limit, the per-leg forces and the infeasible case."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from planner.geometry.path import ComPath
from planner.model.dynamics import G
from planner.model.reasons import Reason
from planner.phase.curves import OK
from planner.phase.double_support import (DOUBLE_SUPPORT, load_share, propagate_double,
                                          solve_double_support)
from planner.phase.transition import step_transitions

BACK = np.array([0.0, 0.0])
FRONT = np.array([[0.35, 0.02], [0.45, 0.05], [0.6, 0.0]])


def solve(path, back, front, v1, v2, T, profile="smoothstep"):
    tr = step_transitions(path, back, front, v1, v2)
    assert np.all(tr.reason == OK)
    return tr, solve_double_support(path, tr.back, tr.front, tr.sigma, tr.xd, T, profile)


def _ds_rhs(path: ComPath, back, front, x_td, x_lo, profile):
    """d(w, t)/dx over the double support: the pivot slides along back -> front."""
    def rhs(x, y):
        g, dg, d2g = (float(v) for v in path.derivatives(x))
        u = min(max((x - x_td) / (x_lo - x_td), 0.0), 1.0)
        s = float(load_share(u, profile))
        px, pz = (1 - s) * back[0] + s * front[0], (1 - s) * back[1] + s * front[1]
        D = g - pz - (x - px) * dg
        return [2 * (x - px) * (d2g * y[0] + G) / D, 1.0 / np.sqrt(y[0])]
    return rhs


def reference_support(path, back, front, v1, v2, T, guess, ivp_w, profile="smoothstep"):
    """(x_td, x_lo) by scipy alone: DOP853 in x for the three phases, fsolve on (i)-(ii)."""
    def residual(z):
        x_td, x_lo = z
        w_td = ivp_w(path, back, v1, [x_td])[0]
        sol = solve_ivp(_ds_rhs(path, back, front, x_td, x_lo, profile), (x_td, x_lo),
                        [w_td, 0.0], method="DOP853", rtol=1e-12, atol=1e-13)
        w_lo = ivp_w(path, front, v2, [x_lo])[0]
        return [(sol.y[0, -1] - w_lo) / w_lo, sol.y[1, -1] - T]
    z, _, ier, msg = fsolve(residual, guess, xtol=1e-13, full_output=True)
    assert ier == 1, msg
    return z


@pytest.mark.parametrize("profile", ["smoothstep", "linear"])
@pytest.mark.parametrize("v1, v2", [(1.0, 1.0), (0.8, 1.1)])
def test_matches_independent_integration(curved_paths, ivp_w, profile, v1, v2):
    """Brief: an independent scipy integration of (i)-(ii) agrees to 1e-6 m."""
    for name, path in curved_paths.items():
        tr, sol = solve(path, BACK, FRONT, v1, v2, 0.1, profile)
        assert np.all(sol.reason == OK), name
        for i in range(len(FRONT)):
            ref = reference_support(path, BACK, FRONT[i], v1, v2, 0.1,
                                    [sol.x_td[i], sol.x_lo[i]], ivp_w, profile)
            np.testing.assert_allclose([sol.x_td[i], sol.x_lo[i]], ref, rtol=0, atol=1e-6,
                                       err_msg=f"{name} step {i}")
        assert np.all(sol.x_td < tr.x) and np.all(tr.x < sol.x_lo)
        np.testing.assert_allclose(sol.curves.duration, 0.1, rtol=0, atol=1e-9)


def test_converges_to_instant_switch(bump_path):
    """T -> 0: x_td and x_lo tend to x_tp, about linearly (x_lo - x_td ~ T xd_tp)."""
    gaps = []
    for T in (1e-1, 1e-2, 1e-3, 1e-4):
        tr, sol = solve(bump_path, BACK, FRONT, 1.0, 1.0, T)
        assert np.all(sol.reason == OK)
        gap = np.maximum(np.abs(sol.x_td - tr.x), np.abs(sol.x_lo - tr.x))
        gaps.append(gap.max())
        np.testing.assert_allclose(sol.x_lo - sol.x_td, T * tr.xd, rtol=0.1)
    assert gaps[-1] < 1e-4
    assert all(b < 0.2 * a for a, b in zip(gaps, gaps[1:]))


def test_leg_forces_sum_to_total_and_push(curved_paths):
    """lambda_b + lambda_f = Lambda: the per-leg forces add up to (xdd, zdd + G)."""
    for path in curved_paths.values():
        _, sol = solve(path, BACK, FRONT, 1.0, 1.0, 0.12)
        ds = sol.curves
        (fxb, fzb), (fxf, fzf) = ds.leg_forces()
        np.testing.assert_allclose(fxb + fxf, ds.xdd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(fzb + fzf, ds.zdd + G, rtol=0, atol=1e-11)
        assert np.all(ds.total > 0)
        # each leg pushes along itself: its force is a non-negative multiple of c - p_i
        c = ds.curve
        for (fx, fz), foot in (((fxb, fzb), ds.back), ((fxf, fzf), ds.front)):
            lx, lz = c.x - foot[:, 0:1], c.z - foot[:, 1:2]
            np.testing.assert_allclose(fx * lz - fz * lx, 0.0, atol=1e-12)
            assert np.all(fx * lx + fz * lz >= -1e-12)
        # the share rises from 0 at the touchdown to 1 at the lift-off
        np.testing.assert_allclose(ds.share[:, 0], 0.0, atol=1e-12)
        np.testing.assert_allclose(ds.share[:, -1], 1.0, atol=1e-12)
        # the leg zdd each stance limit sees: back + front + G = zdd + G
        zb, zf = ds.leg_zdd()
        lam = ds.total
        np.testing.assert_allclose((zb + G) + (zf + G),
                                   lam * ((1 - ds.share) * (c.z - ds.back[:, 1:2])
                                          + ds.share * (c.z - ds.front[:, 1:2])), rtol=1e-12)


def test_straight_path_duration_by_quadrature(flat_path):
    """On a horizontal path the double support's w is propagated exactly: compare the duration
    of a prescribed interval with a dense trapezoid of dx/sqrt(w) from solve_ivp."""
    back, front = np.array([0.0, 0.0]), np.array([0.4, 0.0])
    ds = propagate_double(flat_path, back, front, 1.2, 1.15 / 3.0, 1.25 / 3.0)   # x 0.15..0.25
    x_td, x_lo = float(ds.x_td[0]), float(ds.x_lo[0])
    sol = solve_ivp(_ds_rhs(flat_path, back, front, x_td, x_lo, "smoothstep"), (x_td, x_lo),
                    [1.2, 0.0], method="DOP853", rtol=1e-12, atol=1e-13)
    assert ds.curve.w[0, -1] == pytest.approx(sol.y[0, -1], rel=1e-10)
    assert ds.duration[0] == pytest.approx(sol.y[1, -1], rel=1e-10)


def test_too_long_is_infeasible_with_its_reason(bump_path):
    """A duration the step cannot hold at its speed: p_b_x <= x_td < x_lo <= p_f_x fails, and
    the reason names the double support."""
    _, sol = solve(bump_path, BACK, FRONT, 1.0, 1.0, 2.0)
    assert np.all(sol.reason == DOUBLE_SUPPORT)
    assert np.all(np.isnan(sol.x_td)) and np.all(np.isnan(sol.x_lo))
    assert "gait.double_support" in Reason.DOUBLE_SUPPORT.message
