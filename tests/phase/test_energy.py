"""Strain energy S (docs/math.md section 5): zero on the flat, positive on curves, converged, and
equal to an independent computation."""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre as L

from planner.phase.energy import legendre_bending_matrix, strain_energy
from planner.phase.transition import step_transitions

BACK = np.array([0.0, 0.0])
XS = np.linspace(0.3, 1.0, 8)
FRONT = np.stack([XS, 0.02 * XS], axis=1)


def test_bending_matrix_is_exact():
    """M_kl = int P_k'' P_l'' on [-1, 1]: P_2'' = 3, so M_22 = 18; M is symmetric PSD of rank 4."""
    M = legendre_bending_matrix()
    assert abs(M[2, 2] - 18.0) < 1e-12
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.linalg.matrix_rank(M, tol=1e-9) == 4


def test_zero_on_horizontal_straight_path(flat_path):
    feet = np.array([[0.3, 0.0], [0.5, 0.1], [0.8, -0.1], [1.1, 0.05]])
    tr = step_transitions(flat_path, BACK, feet, 0.8, 1.1)
    S = strain_energy(flat_path, BACK, feet, 0.8, 1.1, tr.x)
    assert np.all(np.abs(S) <= 1e-20)          # brief: h = zd = 0 identically, S = 0 to 1e-20


def test_positive_on_curved_paths(curved_paths):
    for path in curved_paths.values():
        tr = step_transitions(path, BACK, FRONT, 1.0, 1.0)
        S = strain_energy(path, BACK, FRONT, 1.0, 1.0, tr.x)
        assert np.all(S > 1e-3)


def test_converged_in_nodes_and_panels(curved_paths):
    for path in curved_paths.values():
        tr = step_transitions(path, BACK, FRONT, 1.0, 1.0)
        S = strain_energy(path, BACK, FRONT, 1.0, 1.0, tr.x, nodes=20, subdivide=1)
        S2 = strain_energy(path, BACK, FRONT, 1.0, 1.0, tr.x, nodes=40, subdivide=2)
        np.testing.assert_allclose(S, S2, rtol=1e-10)   # brief: doubling changes S < 1e-10


def test_matches_independent_least_squares(curved_paths, ivp_w):
    """Independent S: h = g' sqrt(w) with w from DOP853 on each side of the transition, sampled
    on 60-point Gauss grids per sub-interval (split at the transition and path joints), degree-5
    Legendre least squares with the Gauss weights (= the L2 projection), then int q''^2."""
    gx, gw = L.leggauss(60)
    for name, path in curved_paths.items():
        for (px2, pz2) in FRONT[::3]:
            tr = step_transitions(path, BACK, [[px2, pz2]], 1.0, 1.0)
            x_tp = float(tr.x[0])
            x1, x2 = BACK[0], px2
            cuts = sorted({x1, x_tp, x2, *[b for b in path.x_breaks if x1 < b < x2]})
            xq, wq = [], []
            for a, b in zip(cuts[:-1], cuts[1:]):
                xq.append(0.5 * (a + b) + 0.5 * (b - a) * gx)
                wq.append(0.5 * (b - a) * gw)
            xq, wq = np.concatenate(xq), np.concatenate(wq)
            w = np.empty_like(xq)
            left = xq <= x_tp
            w[left] = ivp_w(path, BACK, 1.0, xq[left])
            w[~left] = ivp_w(path, (px2, pz2), 1.0, xq[~left])
            h = path.derivatives(xq)[1] * np.sqrt(w)
            mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
            t = (xq - mid) / half
            V = L.legvander(t, 5)
            sw = np.sqrt(wq)
            coef = np.linalg.lstsq(V * sw[:, None], h * sw, rcond=None)[0]
            q2 = L.legder(coef, 2)
            tt, ww = L.leggauss(10)
            S_ref = float(ww @ L.legval(tt, q2) ** 2) / half**3
            S = strain_energy(path, BACK, [[px2, pz2]], 1.0, 1.0, tr.x)[0]
            # 1e-6 relative from the brief (both are converged to ~1e-10 here).
            np.testing.assert_allclose(S, S_ref, rtol=1e-6, err_msg=f"{name} foot {px2}")
