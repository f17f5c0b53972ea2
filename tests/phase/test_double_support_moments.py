"""The Legendre moments of a double-support curve (the part of S between touchdown and
lift-off) against scipy: DOP853 on the double-support phase equation in x and adaptive
quadrature of ``h P_k``, split at the path joint. The case is the one that showed the error:
a double support over a joint close to its lift-off, so one of its two panels is long."""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre as L
from scipy.integrate import quad, solve_ivp

from planner.geometry.hermite import HermiteSegment
from planner.geometry.path import ComPath
from planner.model.dynamics import G
from planner.phase.double_support import load_share, propagate_double, solve_double_support
from planner.phase.energy import FIT_DEGREE, _project, _project_refined, strain_energy_from_moments
from planner.phase.transition import step_transitions

BACK = np.array([0.40, 0.01])
FRONT = np.array([[0.52, 0.0], [0.50 + 0.001, 0.02], [0.62, 0.0]])


def solve(path, back, front, v1, v2, T):
    tr = step_transitions(path, back, front, v1, v2)
    return solve_double_support(path, tr.back, tr.front, tr.sigma, tr.xd, T)


def ds_rhs(path, back, front, x_td, x_lo):
    """dw/dx over the double support (the pivot slides from back to front), by floats."""
    def rhs(x, y):
        g, dg, d2g = (float(v) for v in path.derivatives(x))
        s = float(load_share(min(max((x - x_td) / (x_lo - x_td), 0.0), 1.0), "smoothstep"))
        px, pz = (1 - s) * back[0] + s * front[0], (1 - s) * back[1] + s * front[1]
        return [2 * (x - px) * (d2g * y[0] + G) / (g - pz - (x - px) * dg)]
    return rhs


def reference_moments(path, back, front, x_td, x_lo, w_td, x1, x2):
    """int h P_k(t(x)) dx over [x_td, x_lo], h = g'(x) sqrt(w), by scipy alone."""
    rhs = ds_rhs(path, back, front, x_td, x_lo)
    cuts = [x_td] + [b for b in path.x_breaks if x_td < b < x_lo] + [x_lo]
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments, w = np.zeros(FIT_DEGREE + 1), w_td
    for a, b in zip(cuts[:-1], cuts[1:]):
        sol = solve_ivp(rhs, (a, b), [w], method="DOP853", rtol=1e-13, atol=1e-15,
                        dense_output=True)
        w = sol.y[0, -1]
        for k in range(FIT_DEGREE + 1):
            unit = np.eye(FIT_DEGREE + 1)[k]
            f = lambda x: (float(path.derivatives(x)[1]) * np.sqrt(sol.sol(x)[0])
                           * L.legval((x - mid) / half, unit))
            moments[k] += quad(f, a, b, epsabs=1e-16, epsrel=1e-13, limit=200)[0]
    return moments


def test_moments_over_a_joint_match_scipy(two_piece_path, ivp_w):
    """Every moment to 1e-10 of the largest, and S of the part to 1e-6 relative (the
    Chebyshev-Lobatto sum of the panels' nodes alone missed the latter by 1e-4)."""
    path = two_piece_path
    sol = solve(path, BACK, FRONT, 1.0, 1.0, 0.1)
    assert np.all(sol.reason == 0)
    assert np.all(sol.x_td < 0.5) and np.all(sol.x_lo > 0.5)      # every one spans the joint
    x1, x2 = np.full(len(FRONT), BACK[0]), FRONT[:, 0]
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    ours = _project_refined(sol.curves.curve, mid, half)
    for i in range(len(FRONT)):
        w_td = ivp_w(path, BACK, 1.0, [sol.x_td[i]])[0]
        ref = reference_moments(path, BACK, FRONT[i], sol.x_td[i], sol.x_lo[i], w_td,
                                x1[i], x2[i])
        scale = np.max(np.abs(ref))
        np.testing.assert_allclose(ours[i], ref, rtol=0, atol=1e-10 * scale, err_msg=f"{i}")
        s_ref = strain_energy_from_moments(ref, half[i])
        s_ours = strain_energy_from_moments(ours[i], half[i])
        assert abs(s_ours - s_ref) <= 1e-6 * abs(s_ref), (i, s_ours, s_ref)


def test_refined_equals_plain_sum_on_many_nodes(two_piece_path):
    """With many nodes per panel both quadratures converge to the same moments."""
    sol = solve(two_piece_path, BACK, FRONT, 1.0, 1.0, 0.1)
    fine = propagate_double(two_piece_path, np.broadcast_to(BACK, FRONT.shape), FRONT,
                            sol.curves.curve.w[:, 0], sol.sig_td, sol.sig_lo, nodes=40)
    mid, half = 0.5 * (BACK[0] + FRONT[:, 0]), 0.5 * (FRONT[:, 0] - BACK[0])
    a, b = _project(fine.curve, mid, half), _project_refined(fine.curve, mid, half)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.max(np.abs(a)))


def test_a_double_support_over_two_joints_is_refused_not_extrapolated():
    """Two panels per step keep to the path over one joint; over two, the second would run
    on the first joint's piece past its end: such a step is DOUBLE_SUPPORT (so no plan uses
    it unchecked), one joint inside stays OK."""
    a, b = (0.5, 1.0), (0.55, 1.0)
    path = ComPath((HermiteSegment.make((-0.5, 1.0), a, (1.0, 0.0), (1.0, 0.0)),
                    HermiteSegment.make(a, b, (0.05, 0.0), (0.05, 0.0)),
                    HermiteSegment.make(b, (1.5, 1.0), (0.95, 0.0), (0.95, 0.0))))
    back, front = np.array([[0.3, 0.0]] * 3), np.array([[1.2, 0.0]] * 3)
    sig_td = np.array([0.9, 0.9, 1.2])
    sig_lo = np.array([1.5, 2.5, 2.0])       # one joint inside, two joints, one at its end
    curves = propagate_double(path, back, front, np.ones(3), sig_td, sig_lo)
    np.testing.assert_allclose(curves.x_lo, [0.525, 1.025, 0.55])
    assert curves.curve.valid.all()          # every curve computed: the verdict is the joints'
    assert list(curves.curve.reason == 0) == [True, False, True]
