"""The certificate's own strain energy S of every step (docs/math.md sections 5 and 8).

Recomputed from the certificate's time integration, by another method than the planner's: the
vertical phase ``h = zd = g'(x) xd`` is sampled along the integrated trajectory (the back
foot's stance from the apex over it to the transition, the front foot's from the transition to
the apex over it), its Legendre coefficients of degree <= 5 on ``[p1x, p2x]`` are integrated in
*time* (``dx = xd dt``) by Gauss-Legendre quadrature on every step the integrator took, and
``S = int q''(x)^2 dx`` is integrated exactly from the Legendre series with numpy's polynomial
algebra (no fixed matrix). The planner integrates in x with Clenshaw-Curtis panels and the
matrix M of eq. (10); both converge to the same number, the L2 fit's energy.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre as L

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
    """:func:`step_energy` of every ``(legs, x1, x2)`` in ``steps``, the path evaluated once
    for all of them."""
    out: list[float | None] = [None] * len(steps)
    parts = []                    # (step, xd, dt-weights, tau, x) at each leg's nodes
    for j, (legs, x1, x2) in enumerate(steps):
        if not legs or not x2 > x1:
            continue
        covered = sum(leg.x1 - leg.x0 for leg in legs)
        if abs(covered - (x2 - x1)) > 1e-9 * max(1.0, abs(x1), abs(x2)):
            continue
        mid, r = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
        for leg in legs:
            knots = leg.knots
            a, b = knots[:-1, None], knots[1:, None]
            t = (0.5 * (a + b) + 0.5 * (b - a) * _NODES[None, :]).ravel()
            w = (0.5 * (b - a) * _WEIGHTS[None, :]).ravel()
            u, xd = np.asarray(leg.sol(t), float)
            tau = (u + (leg.px - mid)) / r                    # (x - mid) / r, without cancellation
            parts.append((j, xd, w, tau, leg.px + u))
    if not parts:
        return out
    step, xd, w, tau, x = (np.concatenate([np.broadcast_to(p[k], p[4].shape) for p in parts])
                           for k in range(5))
    _, dg, _ = path.derivatives(x)
    basis = L.legvander(tau, FIT_DEGREE)                  # P_k(tau), shape (m, 6)
    sums = np.zeros((len(steps), FIT_DEGREE + 1))
    # int h P_k dx = int h P_k xd dt, h = g'(x) xd: summed over each step's nodes
    np.add.at(sums, step.astype(int), (np.asarray(dg, float) * xd * xd * w)[:, None] * basis)
    coeffs = {j: sums[j] for j in dict.fromkeys(int(p[0]) for p in parts)}
    for j, c in coeffs.items():
        _, x1, x2 = steps[j]
        r = 0.5 * (x2 - x1)
        c = c * (2.0 * np.arange(FIT_DEGREE + 1) + 1.0) / (2.0 * r)
        d2 = L.legder(c, 2)
        antiderivative = L.legint(L.legmul(d2, d2))
        out[j] = float((L.legval(1.0, antiderivative) - L.legval(-1.0, antiderivative)) / r**3)
    return out
