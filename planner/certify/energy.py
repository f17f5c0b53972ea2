"""The certificate's own strain energy S of every step (docs/math.md sections 5 and 8).

Recomputed from the certificate's time integration, by another method than the planner's: the
vertical phase ``h = zd = g'(x) xd`` is sampled along the integrated trajectory (the back
foot's stance from the apex over it to the transition, the front foot's from the transition to
the apex over it), its Legendre coefficients of degree <= 5 on ``[p1x, p2x]`` are integrated in
*time* (``dx = xd dt``) by Gauss-Legendre quadrature on every step the integrator took, and
``S = int q''(x)^2 dx`` is integrated exactly from the Legendre series (its second derivative
by numpy's Legendre algebra, its square by the polynomials' orthogonality, ``int P_k^2 = 2 / (2k
+ 1)`` on [-1, 1]: no fixed matrix). The planner integrates in x with Clenshaw-Curtis panels and
the matrix M of eq. (10); both converge to the same number, the L2 fit's energy.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre as L

from .ode import evaluate_many

#: Degree of the L2 fit of the vertical phase (the paper's, eq. 10).
FIT_DEGREE = 5
#: Gauss-Legendre nodes per integrator step.
QUADRATURE_NODES = 12

_NODES, _WEIGHTS = L.leggauss(QUADRATURE_NODES)


def step_energy(path, legs, x1: float, x2: float) -> float | None:
    """S [1/(m s^2)] of the step from the foot at ``x1`` to the foot at ``x2`` [m], from the
    integrated ``legs`` covering ``[x1, x2]`` (None when they do not cover it)."""
    return step_energies(path, [(legs, x1, x2)])[0]


def step_energies(path, steps) -> list[float | None]:
    """:func:`step_energy` of every ``(legs, x1, x2)`` in ``steps``, the dense outputs and the
    path evaluated once for all of them."""
    return step_energies_rounding(path, steps, 0.0)[0]


def step_energies_rounding(path, steps, dx: float
                           ) -> tuple[list[float | None], list[float | None]]:
    """:func:`step_energies`, and for each step a bound [1/(m s^2)] on how much its S moves
    when the trajectory's positions move by ``dx`` [m] (their rounding far from the origin).

    S is ill-conditioned for a short step: ``S = r^-3 sum_k d_k^2 2/(2k+1)`` with ``d`` the
    fit's second derivative, small where the vertical phase is nearly linear, from moments
    ``m_k = int h P_k dx`` of size ``|h| r``. A shift ``dx`` of the positions moves each
    moment by at most ``|h|_max dx (1 + k(k+1))`` (the end of the step, and ``P_k`` moving
    under it: ``|P_k'| <= k(k+1)/2`` on [-1, 1], times ``dx/r`` over the ``2r`` of the step);
    propagated linearly, in absolute values, to S."""
    out: list[float | None] = [None] * len(steps)
    bound: list[float | None] = [None] * len(steps)
    legs, owner, mids, halves = [], [], [], []
    for j, (step_legs, x1, x2) in enumerate(steps):
        if not step_legs or not x2 > x1:
            continue
        covered = sum(leg.x1 - leg.x0 for leg in step_legs)
        if abs(covered - (x2 - x1)) > 1e-9 * max(1.0, abs(x1), abs(x2)):
            continue
        for leg in step_legs:
            legs.append(leg)
            owner.append(j)
            mids.append(0.5 * (x1 + x2))
            halves.append(0.5 * (x2 - x1))
    if not legs:
        return out, bound
    # the Gauss nodes of every integrator step of every leg
    nodes = []
    for leg in legs:
        a, b = leg.knots[:-1, None], leg.knots[1:, None]
        nodes.append(((0.5 * (a + b) + 0.5 * (b - a) * _NODES[None, :]).ravel(),
                      (0.5 * (b - a) * _WEIGHTS[None, :]).ravel()))
    per_node = np.repeat(np.arange(len(legs)), [t.size for t, _w in nodes])
    u, xd = np.concatenate(evaluate_many([leg.sol for leg in legs], [t for t, _w in nodes]),
                           axis=1)
    w = np.concatenate([w for _t, w in nodes])
    px = np.array([leg.px for leg in legs])[per_node]
    mid, r = np.array(mids)[per_node], np.array(halves)[per_node]
    _, dg, _ = path.derivatives(px + u)
    tau = (u + (px - mid)) / r                            # (x - mid) / r, without cancellation
    basis = L.legvander(tau, FIT_DEGREE)                  # P_k(tau), shape (m, 6)
    sums = np.zeros((len(steps), FIT_DEGREE + 1))
    # int h P_k dx = int h P_k xd dt, h = g'(x) xd: summed over each step's nodes
    np.add.at(sums, np.array(owner)[per_node],
              (np.asarray(dg, float) * xd * xd * w)[:, None] * basis)
    done = sorted(set(owner))
    r = np.array([0.5 * (steps[j][2] - steps[j][1]) for j in done])
    k = np.arange(FIT_DEGREE + 1)
    coeffs = sums[done] * (2.0 * k + 1.0) / (2.0 * r[:, None])
    # S = int q''(x)^2 dx = r^-3 int_{-1}^{1} (sum_k d_k P_k)^2 dtau = r^-3 sum_k d_k^2 2 / (2k + 1)
    d2 = L.legder(coeffs, 2, axis=1)
    weight = 2.0 / (2.0 * k[:-2] + 1.0)
    energy = np.sum(d2**2 * weight, axis=1) / r**3
    # the rounding bound: |delta m_k| <= |h|_max dx (1 + k(k+1)), through c = m (2k+1)/(2r),
    # d = D c (D: legder twice, in absolute values) and dS = 2 r^-3 sum_k w_k |d_k| |delta d_k|
    hmax = np.zeros(len(steps))
    np.maximum.at(hmax, np.array(owner)[per_node], np.abs(np.asarray(dg, float) * xd))
    dm = hmax[done][:, None] * dx * (1.0 + k * (k + 1.0))[None, :]
    dc = dm * (2.0 * k + 1.0) / (2.0 * r[:, None])
    D = np.abs(L.legder(np.eye(FIT_DEGREE + 1), 2, axis=0))     # (4, 6): d = D @ c
    dd = dc @ D.T
    slack = 2.0 * np.sum(weight * np.abs(d2) * dd + weight * dd**2, axis=1) / r**3
    for j, e, b in zip(done, energy, slack):
        out[j], bound[j] = float(e), float(b)
    return out, bound
