"""The CasADi forms of the phase scheme agree with the numpy ones on the same window."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from planner.geometry.path import ComPath
from planner.model.dynamics import G
from planner.phase import ode
from planner.phase.curves import propagate_sigma, sigma_of_x
from planner.phase.energy import (legendre_polynomials, legendre_weighted_sums,
                                  strain_energy_from_curves)
from planner.phase.symbolic import PathWindow, legendre_moments, strain_energy_expr
from planner.phase.transition import step_transitions

NODES = 20


def window_function(path: ComPath, build):
    """A CasADi function of the window's coefficients, evaluated at ``path``'s pieces."""
    coeffs = ca.SX.sym("coeffs", 8 * path.n_segments)
    win = PathWindow(path.n_segments, coeffs)
    outputs = build(win)
    f = ca.Function("f", [coeffs], outputs)
    return [np.array(v).ravel() for v in f.call([PathWindow.pack(path.coeffs)])]


def symbolic_curve(path, foot, v, u_from, u_to):
    forward = u_to >= u_from

    def build(win):
        c = win.curve(tuple(foot), v, u_from, u_to, forward, NODES)
        return [c.stack(name) for name in ("x", "z", "dz", "d2z", "w", "xs")] + [
            ca.vertcat(*c.active)]
    return build


def active_nodes(numeric, active):
    """Node values of the numeric curve on the panels the window keeps active (outward)."""
    return numeric.reshape(-1, NODES)[active.astype(bool)].ravel()


@pytest.mark.parametrize("foot, x_to", [((-0.1, 0.0), 1.4), ((1.2, 0.05), -0.4)],
                         ids=["forward", "backward"])
def test_window_curve_matches_numpy_curve(two_piece_path, foot, x_to):
    path = two_piece_path
    u_from, u_to = float(sigma_of_x(path, foot[0])), float(sigma_of_x(path, x_to))
    x, z, dz, d2z, w, xs, active = window_function(
        path, symbolic_curve(path, foot, 0.8, u_from, u_to))
    num = propagate_sigma(path, np.array([foot]), 0.8, u_from, u_to, nodes=NODES, subdivide=1,
                          grade=0)
    assert num.valid.all()
    on = active > 0.5
    assert on.sum() == num.panel_shape[0]
    # the window lists its pieces outward too, so the active panels line up one to one
    for sym, arr in ((x, num.x), (z, num.z), (dz, num.dz), (d2z, num.d2z), (xs, num.dx_dsigma)):
        np.testing.assert_allclose(sym.reshape(-1, NODES)[on].ravel(), arr[0], rtol=1e-12,
                                   atol=1e-12)
    np.testing.assert_allclose(w.reshape(-1, NODES)[on].ravel(), num.w[0], rtol=1e-12)


def test_window_point_matches_the_path(two_piece_path):
    path = two_piece_path
    us = np.linspace(0.0, path.n_segments, 13)

    def build(win):
        return [ca.horzcat(*[ca.vertcat(*win.point(float(u))) for u in us])]
    got = window_function(path, build)[0].reshape(2, -1).T          # rows (x, z)
    idx = np.clip(np.floor(us), 0, path.n_segments - 1).astype(int)
    np.testing.assert_allclose(got, path.point(idx, us - idx), rtol=0, atol=1e-13)


def test_legendre_recurrence_is_the_same_for_both_backends():
    t = np.linspace(-1.0, 1.0, 9)
    ts = ca.SX.sym("t")
    f = ca.Function("P", [ts], list(legendre_polynomials(ts, 5)))
    sym = np.array([[float(v) for v in f(ti)] for ti in t]).T
    num = np.stack(list(legendre_polynomials(t, 5)))
    np.testing.assert_array_equal(sym, num)
    np.testing.assert_allclose(num, [np.polynomial.legendre.legval(t, np.eye(6)[k])
                                     for k in range(1, 6)], atol=1e-15)
    weights = np.linspace(0.1, 1.0, 9)
    sums = legendre_weighted_sums(t, weights)
    np.testing.assert_allclose(sums[1:], num @ weights, rtol=1e-15)
    assert sums[0] == pytest.approx(weights.sum())


@pytest.mark.parametrize("name", ["bump", "dip", "two_piece"])
def test_strain_energy_expression_matches_numpy(curved_paths, name):
    path = curved_paths[name]
    x0, x1 = path.x_range
    back = np.array([x0 + 0.3 * (x1 - x0), 0.05])
    front = np.array([x0 + 0.6 * (x1 - x0), 0.0])
    tr = step_transitions(path, back, front[None], 0.8, 0.8)
    assert tr.feasible[0]
    u_tp = float(tr.sigma[0])
    u1, u2 = float(sigma_of_x(path, back[0])), float(sigma_of_x(path, front[0]))

    def build(win):
        c1 = win.curve(tuple(back), 0.8, u1, u_tp, True, NODES)
        c2 = win.curve(tuple(front), 0.8, u2, u_tp, False, NODES)
        mid, half = 0.5 * (back[0] + front[0]), 0.5 * (front[0] - back[0])
        return [strain_energy_expr(c1, c2, back[0], front[0], NODES),
                ca.vertcat(*legendre_moments(c1, mid, half, NODES))]
    S_sym, _ = window_function(path, build)
    num_back = propagate_sigma(path, back[None], 0.8, u1, u_tp, nodes=NODES, subdivide=1, grade=0)
    num_front = propagate_sigma(path, front[None], 0.8, u2, u_tp, nodes=NODES, subdivide=1,
                                grade=0)
    S_num = strain_energy_from_curves(num_back, num_front, back[:1], front[:1])
    assert S_sym[0] == pytest.approx(float(S_num[0]), rel=1e-12, abs=1e-14)


def test_ode_forms_agree_across_backends():
    f, d2z, decay = np.array([0.3, -1.2, 2.5]), np.array([1.5, -0.4, 0.0]), np.array([0.9, 1.7, 1.0])
    sym = [ca.SX.sym(n) for n in ("f", "d2z", "E")]
    fun = ca.Function("o", sym, [ode.rate(sym[0], sym[1]), ode.forcing(sym[0], sym[2]),
                                 ode.closed_form(0.64, sym[2], sym[0])])
    got = np.array([[float(v) for v in fun(*args)] for args in zip(f, d2z, decay)]).T
    np.testing.assert_array_equal(got[0], ode.rate(f, d2z))
    # the two backends order the forcing product differently: equal to rounding only
    np.testing.assert_allclose(got[1], ode.forcing(f, decay), rtol=4e-16)
    np.testing.assert_allclose(ode.forcing(f, decay), f * G * decay, rtol=0)
    np.testing.assert_array_equal(got[2], ode.closed_form(0.64, decay, f))
    assert ode.factor(2.0, 1.5, 0.5, 4.0) == pytest.approx(2 * 2.0 * 1.0 / 4.0)
