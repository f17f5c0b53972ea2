"""The stance legs' force law of the point robot: the CoM held on its path, phase-indexed.

The plan is a function of x (docs/math.md sections 3 and 8): the CoM path ``z = g(x)``, and in
double support the front leg's load share ``sigma(u)``, ``u = (x - x_td) / (x_lo - x_td)``.
Each stance leg ``j`` pushes along itself, from its contact point ``p_j`` to the hip ``h``,
with ``lambda_j >= 0`` per unit mass and length:

    c'' = lambda_b (h - p_b) + lambda_f (h - p_f) + (0, -G)
    lambda_b = (1 - sigma) Lambda,   lambda_f = sigma Lambda

(single support: ``sigma = 0`` on the one foot). One number, ``Lambda``, is left, and it is
chosen so that the CoM's error to its path, ``e = z - g(x)``, obeys ``e'' = -KP e - KD e'``
(:data:`KP`, :data:`KD`: critically damped at 30 rad/s). Since ``e'' = z'' - g' x'' - g'' x'^2``,

    Lambda = (G + g'' x'^2 - KP e - KD e') / (L_z - g' L_x),   L = (1 - sigma)(h - p_b) + sigma (h - p_f)

from the measured state alone (:func:`path_force`). Nothing tracks the clock: the motion along
the path is the pendulum's on the (virtual) pivot, exactly the plan's model, so a CoM pushed
faster or slower keeps its new phase curve (the fixed plan keeps a wrong speed) and only foot
placement changes the apex velocity from step to step (docs/replanning.md). The thrust of leg
``j`` is ``T_j = m lambda_j |h - p_j|`` (``m`` the planned mass), clipped at 0 (a leg cannot
pull).
"""

from __future__ import annotations

import math

from ..model.dynamics import G
from ..phase.double_support import load_share

#: Feedback on the CoM's error to its path [1/s^2, 1/s] (critically damped, 30 rad/s).
KP, KD = 900.0, 60.0


def double_support_share(x: float, x_td: float, x_lo: float,
                         profile: str = "smoothstep") -> float:
    """The front leg's load share ``sigma`` at ``x`` of a double support on ``[x_td, x_lo]``
    (0 before it, 1 after it)."""
    if not x_lo > x_td:
        return 0.0 if x < x_lo else 1.0
    u = min(max((x - x_td) / (x_lo - x_td), 0.0), 1.0)
    return float(load_share(u, profile))


def path_force(state, path_derivatives, hip, pivots, sigma: float = 0.0,
               kp: float = KP, kd: float = KD) -> tuple[float, ...]:
    """Each stance leg's ``lambda_j`` [1/s^2] (module docstring): ``state = (x, z, xd, zd)``
    the CoM's, ``path_derivatives = (g, g', g'')`` at x, ``hip`` its point (x, z), ``pivots``
    the contact points of the back and (in double support) front foot, ``sigma`` the front
    leg's share. Returns ``(lambda_b,)`` or ``(lambda_b, lambda_f)``; ``Lambda`` is 0 where
    the legs cannot hold the path (``L_z - g' L_x <= 0``)."""
    x, z, xd, zd = state
    g, dg, d2g = path_derivatives
    hx, hz = hip
    shares = (1.0,) if len(pivots) == 1 else (1.0 - sigma, sigma)
    lx = lz = 0.0
    for share, (px, pz) in zip(shares, pivots):
        lx += share * (hx - px)
        lz += share * (hz - pz)
    den = lz - dg * lx
    need = G + d2g * xd * xd - kp * (z - g) - kd * (zd - dg * xd)
    lam = need / den if den > 1e-9 else 0.0
    return tuple(max(0.0, share * lam) for share in shares)


def leg_thrusts(mass: float, hip, pivots, lambdas) -> tuple[float, ...]:
    """Thrust [N] of each stance leg: ``m lambda_j |h - p_j|``."""
    return tuple(mass * lam * math.hypot(hip[0] - px, hip[1] - pz)
                 for lam, (px, pz) in zip(lambdas, pivots))
