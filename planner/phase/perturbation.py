"""The paper's perturbation method, eqs. (7)-(9), vectorised over the candidates and the steps
(docs/math.md section 3; :func:`planner.phase.curves.phase_curve` dispatches here).

Explicit Euler on ``w = xd^2`` over ``N`` uniform steps in x from each foot,

.. math:: w_{k+1} = w_k + 2 \\ddot x(x_k, w_k) \\, \\Delta x, \\qquad
          \\ddot x = \\frac{x - p_x}{D} (g'' w + G),

is, since eq. (6) is linear in ``w``, the linear recurrence ``w_{k+1} = m_k w_k + c_k`` with
``m_k = 1 + 2 \\Delta x q_k g''_k``, ``c_k = 2 \\Delta x G q_k`` and ``q_k = (x_k - p_x) / D_k``.
Its solution is, with the products ``P_k = m_0 \\cdots m_{k-1}``,

.. math:: w_k = P_k \\Big(w_0 + \\sum_{j<k} \\frac{c_j}{P_{j+1}}\\Big),

two cumulative operations over the (candidates, nodes) array instead of ``N`` steps of a Python
loop over the batch, as the exact method takes its integrals. Its rounding differs from the
loop's by a few ulps per step (tests/phase/test_perturbation.py checks it against the loop to
1e-12 of each curve's ``w`` scale). A row where the products vanish or overflow before the
curve turns invalid (``m_k <= 0``: a step longer than the curve's own scale) is stepped by the
loop, :func:`euler_loop`.

Pure maths: the path's geometry at the nodes and the recurrence; the curves' validity and the
:class:`~planner.phase.curves.PhaseCurves` they make are :mod:`planner.phase.curves`'s.
"""

from __future__ import annotations

import numpy as np

from ..arrays import every
from ..geometry import graph
from ..geometry.path import ComPath
from ..model.dynamics import G, contact_lever, sagittal_acceleration_w
from .panels import piece_geometry

__all__ = ["EulerNodes", "euler_loop", "euler_nodes", "euler_w", "euler_times"]


class EulerNodes:
    """The nodes of a batch of perturbation curves (B feet, ``steps + 1`` nodes each, outward
    from the foot): ``x``, ``z``, ``dz`` (g'), ``d2z`` (g''), ``xs`` (X'(σ)), ``lever`` (D),
    ``sigma`` and the step ``dx`` (B,) [m, signed], each (B, steps + 1) but ``dx``."""

    __slots__ = ("x", "z", "dz", "d2z", "xs", "lever", "sigma", "dx")

    def __init__(self, x, z, dz, d2z, xs, lever, sigma, dx):
        self.x, self.z, self.dz, self.d2z, self.xs = x, z, dz, d2z, xs
        self.lever, self.sigma, self.dx = lever, sigma, dx


def euler_nodes(path: ComPath, foot: np.ndarray, x_to: np.ndarray, steps: int) -> EulerNodes:
    """The path's geometry at the Euler nodes ``x_k = p_x + k (x_to - p_x) / steps`` of each
    foot (B, 2) out to ``x_to`` (B,)."""
    frac = np.linspace(0.0, 1.0, steps + 1)
    px, pz = foot[:, 0:1], foot[:, 1:2]
    x = px + (x_to[:, None] - px) * frac
    idx, s = path.locate(x)
    (_, z), (xs, zs), (xss, zss) = piece_geometry(path, idx, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        dz, d2z = graph.derivatives(xs, zs, xss, zss)
        lever = contact_lever(x, z, dz, px, pz)
    return EulerNodes(x, z, dz, d2z, xs, lever, idx + s, (x_to - foot[:, 0]) / steps)


def euler_w(nodes: EulerNodes, px: np.ndarray, w0: np.ndarray) -> np.ndarray:
    """``w`` (B, steps + 1) at the nodes from ``w0`` (B,) at the foot (x = ``px`` (B,)): the
    linear recurrence solved by cumulative products and sums; rows where that is not finite
    while the curve is still valid are stepped by :func:`euler_loop`."""
    B, M = nodes.x.shape
    w = np.empty((B, M))
    w[:, 0] = w0
    if M == 1:
        return w
    two_dx = (2.0 * nodes.dx)[:, None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = (nodes.x[:, :-1] - px[:, None]) / nodes.lever[:, :-1]
        prod = np.cumprod(1.0 + two_dx * q * nodes.d2z[:, :-1], axis=1)      # P_1 .. P_N
        total = np.cumsum(two_dx * G * q / prod, axis=1)
        np.multiply(prod, w0[:, None] + total, out=w[:, 1:])
    if not every(np.isfinite(w)):
        # Not finite: past a singular node (the curve is invalid from there on, as the
        # loop's would be) or where a product vanished or overflowed (stepped again).
        ok = nodes.lever > 0
        before = np.arange(M) < np.where(ok.all(axis=1), M, np.argmin(ok, axis=1))[:, None]
        again = np.flatnonzero(np.any(~np.isfinite(w) & before, axis=1))
        if again.size:
            w[again] = euler_loop(nodes.x[again], nodes.d2z[again], nodes.lever[again],
                                  px[again], w0[again], nodes.dx[again])
    return w


def euler_loop(x, d2z, lever, px, w0, dx) -> np.ndarray:
    """``w`` by the explicit Euler steps one after the other (the paper's loop over the batch):
    ``w_{k+1} = w_k + 2 xdd(x_k, w_k) dx``."""
    w = np.empty_like(x)
    w[:, 0] = w0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k in range(x.shape[1] - 1):
            accel = sagittal_acceleration_w(x[:, k], w[:, k], d2z[:, k], px, lever[:, k])
            w[:, k + 1] = w[:, k] + 2.0 * accel * dx
    return w


def euler_times(w: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """Time [s] from the foot at each node (B, M): the trapezoid law of ``dt = dx / xd`` on the
    Euler grid (NaN from the first invalid node, where ``w`` is NaN)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / np.sqrt(w)
    t = np.empty_like(w)
    t[:, 0] = 0.0
    np.cumsum(0.5 * (inv[:, 1:] + inv[:, :-1]) * dx[:, None], axis=1, out=t[:, 1:])
    return t
