"""Strain energy of the vertical phase between two footholds (docs/math.md section 5, eq. (10)).

``h(x) = zd`` on ``[p1_x, p2_x]`` comes from the back foot's forward phase up to the transition
and the front foot's backward phase after it. ``q`` is the L2-best degree-5 polynomial
approximation of ``h`` on that interval (Legendre projection, quadrature split at the
transition and at path joints, so it is converged to rounding), and

.. math:: S = \\int_{p_{1x}}^{p_{2x}} q''(x)^2\\,dx = \\frac{c^T M c}{r^3},
          \\qquad M_{kl} = \\int_{-1}^{1} P_k'' P_l''\\,dt,

with ``c`` the Legendre coefficients of ``q`` in ``t = (x - x_mid)/r``, ``r`` the half width.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as L

from ..geometry.path import ComPath
from .curves import PhaseCurves, nan_to_num, phase_curve
from .spectral import panel, row_products

FIT_DEGREE = 5


@lru_cache(maxsize=4)
def legendre_bending_matrix(degree: int = FIT_DEGREE) -> np.ndarray:
    """M_kl = integral over [-1, 1] of P_k''(t) P_l''(t) dt, shape (degree+1, degree+1)."""
    t, wts = L.leggauss(degree + 2)
    second = np.stack([L.legval(t, L.legder(np.eye(degree + 1)[k], 2)) for k in range(degree + 1)])
    M = (second * wts) @ second.T
    M.flags.writeable = False
    return M


def _project(curves: PhaseCurves, mid, half) -> np.ndarray:
    """Unnormalised Legendre moments: integral of h(x) P_k(t(x)) dx over one curve's span."""
    t = (curves.x - mid[:, None]) / half[:, None]
    h = nan_to_num(curves.zd)
    if curves.method == "exact":
        P, n = curves.panel_shape
        B = len(mid)
        wts = np.abs(curves.widths)[..., None] * 0.5 * panel(n).weights   # (B, P, n)
        wts = wts.reshape(B, P * n) * curves.dx_dsigma
    else:
        dx = np.abs(np.diff(curves.x, axis=1))
        wts = np.zeros_like(curves.x)
        wts[:, 1:] += 0.5 * dx
        wts[:, :-1] += 0.5 * dx
    return legendre_weighted_sums(t, wts * h)


@lru_cache(maxsize=8)
def _refinement(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """The (n, m) matrix taking values at the ``n`` Chebyshev-Lobatto nodes of a panel to
    their interpolant at the ``m`` Gauss-Legendre nodes (both on [-1, 1]), and the latter's
    weights."""
    t, wts = L.leggauss(m)
    to_gauss = np.polynomial.chebyshev.chebvander(t, n - 1) @ panel(n).to_cheb   # (m, n)
    to_gauss = np.ascontiguousarray(to_gauss.T)
    for arr in (to_gauss, wts):
        arr.flags.writeable = False
    return to_gauss, wts


def _project_refined(curves: PhaseCurves, mid, half) -> np.ndarray:
    """:func:`_project` of exact-method curves by product quadrature, for the double support:
    its panels are long (two per double support) and few-noded, and a Chebyshev-Lobatto sum
    of ``h P_k`` there was off by up to 1e-7 of the moments, which S (a small difference of
    them) turned into up to 2e-4 of itself. Here ``h dx/dσ`` and ``x`` are interpolated on
    each panel (``x`` exactly: a cubic in σ within a piece; a panel straddles no joint unless
    the double support spans two, see :mod:`planner.phase.double_support`) at
    Gauss-Legendre nodes that integrate the interpolant (degree n - 1 in σ) times
    ``P_k(t(x(σ)))`` (degree <= 3 k) exactly."""
    P, n = curves.panel_shape
    B = len(mid)
    nodes = (n - 1 + 3 * FIT_DEGREE) // 2 + 1
    to_gauss, wts = _refinement(n, nodes)
    f = nan_to_num(curves.zd) * curves.dx_dsigma
    x = row_products(curves.x.reshape(B * P, n), to_gauss).reshape(B, P * nodes)
    f = row_products(f.reshape(B * P, n), to_gauss).reshape(B, P, nodes)
    f *= np.abs(curves.widths)[..., None] * 0.5 * wts
    t = (x - mid[:, None]) / half[:, None]
    return legendre_weighted_sums(t, f.reshape(B, P * nodes))


def legendre_polynomials(t, degree: int = FIT_DEGREE):
    """``P_1(t), ..., P_degree(t)`` in turn, by Bonnet's recurrence
    :math:`(k+1) P_{k+1} = (2k+1) t P_k - k P_{k-1}` (docs/math.md section 5).

    Plain arithmetic on ``t``: numpy arrays (whole arrays at a time) and CasADi expressions
    alike. ``P_0 = 1`` is not yielded: its moment is a plain sum.
    """
    if degree < 1:
        return
    p_prev, p = 1, t
    yield p
    for k in range(1, degree):
        p_prev, p = p, ((2 * k + 1) * t * p - k * p_prev) / (k + 1)
        yield p


def legendre_coefficient(moment, k, half):
    """Coefficient ``c_k = (2k + 1) m_k / (2 r)`` of the L2-best Legendre fit from its moment
    ``m_k`` (the integral of ``h P_k`` over x) and the half width ``r`` [m]; numpy arrays
    (``k`` an array of degrees) and CasADi expressions alike."""
    return moment * (2 * k + 1) / 2 / half


def legendre_weighted_sums(t: np.ndarray, f: np.ndarray, degree: int = FIT_DEGREE) -> np.ndarray:
    """Sums over the last axis of ``f * P_k(t)`` for k = 0..degree, shape (..., degree + 1).

    :func:`legendre_polynomials` on whole arrays (a Vandermonde matrix with the degree as its
    last, short axis is several times slower).
    """
    out = np.empty(f.shape[:-1] + (degree + 1,))
    out[..., 0] = f.sum(-1)
    for k, p in enumerate(legendre_polynomials(t, degree), start=1):
        out[..., k] = np.einsum("...m,...m->...", f, p)
    return out


def strain_energy_from_curves(back: PhaseCurves, front: PhaseCurves, x1, x2) -> np.ndarray:
    """S from the back curve on [x1, x_tp] and the front curve on [x_tp, x2] (each (B, M))."""
    x1, x2 = np.asarray(x1, float), np.asarray(x2, float)
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments = _project(back, mid, half) + _project(front, mid, half)
    return strain_energy_from_moments(moments, half)


def strain_energy_of_parts(parts, x1, x2) -> np.ndarray:
    """S from the back stance, the double support and the front stance covering [x1, x2]
    (each a batch of curves (B, M); docs/math.md section 8; h has no kink at the touchdown
    and the lift-off, the quadrature splits there anyway). The double support's moments are
    summed by :func:`_project_refined` (its two long panels)."""
    x1, x2 = np.asarray(x1, float), np.asarray(x2, float)
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    back, double, front = parts
    project = _project_refined if double.method == "exact" else _project
    moments = _project(back, mid, half) + project(double, mid, half) + _project(front, mid, half)
    return strain_energy_from_moments(moments, half)


def strain_energy_of_stances(stances: PhaseCurves, x1, x2) -> np.ndarray:
    """:func:`strain_energy_from_curves` of steps whose two stances are one batch ``stances``
    (the back curves' rows, then the front curves'): each node's term and each row's sum are
    the same numbers, computed for both stances at once."""
    x1, x2 = np.asarray(x1, float), np.asarray(x2, float)
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments = _project(stances, np.concatenate([mid, mid]), np.concatenate([half, half]))
    return strain_energy_from_moments(moments[:len(mid)] + moments[len(mid):], half)


def strain_energy_from_moments(moments: np.ndarray, half) -> np.ndarray:
    """S = c^T M c / r^3 from the Legendre moments (..., 6) of h over [x1, x2] (the integrals
    of h P_k dx) and the half width ``r`` (...,) [m]."""
    half = np.asarray(half, float)
    k = np.arange(FIT_DEGREE + 1)
    coef = legendre_coefficient(moments, k, half[..., None])    # Legendre coefficients of q
    M = legendre_bending_matrix()
    return np.einsum("...k,kl,...l->...", coef, M, coef) / half**3


def strain_energy(path: ComPath, back, front, v_back: float, v_front: float, x_transition,
                  phase: str = "exact", **phase_options) -> np.ndarray:
    """S [1/(m s^2)]: the integral of q''(x)^2 dx with q fitting zd [m/s], for back foot (2,) and
    front feet (B, 2).

    ``x_transition`` (B,) is the transition x from :func:`planner.phase.transition.step_transitions`;
    the phase curves are re-propagated exactly up to it so that the quadrature splits there.
    """
    front = np.atleast_2d(np.asarray(front, dtype=float))
    back = np.broadcast_to(np.asarray(back, dtype=float), front.shape)
    x_tp = np.asarray(x_transition, dtype=float)
    c1 = phase_curve(path, back, v_back, x_tp, method=phase, **phase_options)
    c2 = phase_curve(path, front, v_front, x_tp, method=phase, **phase_options)
    return strain_energy_from_curves(c1, c2, back[:, 0], front[:, 0])
