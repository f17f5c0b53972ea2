"""The exact phase propagation, transition residual and strain energy as CasADi expressions.

The same scheme as :mod:`planner.phase` and :mod:`planner.energy` (Chebyshev-Lobatto panels
clipped to the path's pieces, the linear-ODE closed form for ``w = xd^2``, the Legendre
projection of ``h = zd``), written for one foot pair with the pieces of a *window* of the path
as parameters, so that a foothold NLP is built once and re-solved for every step.

Window coordinates: ``u`` in [0, P]; piece ``i`` of the window covers u in [i, i+1].
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.dynamics import G, contact_lever
from .energy import FIT_DEGREE, legendre_bending_matrix
from .spectral import panel


def _cubic(c, s, derivative=0):
    """Evaluate power-basis coefficients c = (c0, c1, c2, c3) (CasADi scalars) at s."""
    c0, c1, c2, c3 = c
    if derivative == 0:
        return c0 + s * (c1 + s * (c2 + s * c3))
    if derivative == 1:
        return c1 + s * (2 * c2 + 3 * s * c3)
    return 2 * c2 + 6 * s * c3


@dataclass
class WindowCurve:
    """Node expressions of one phase curve (lists over panels of (n, 1) column expressions)."""

    x: list
    z: list
    dz: list
    d2z: list
    w: list
    xs: list
    widths: list
    active: list      # per panel: 1 where the panel has non-zero width, else 0

    @property
    def w_end(self):
        return self.w[-1][-1]

    def stack(self, name):
        return ca.vertcat(*getattr(self, name))


class PathWindow:
    """Symbolic pieces of a window of P path pieces: ``coeffs`` is a (P*8) parameter vector,
    laid out piece by piece as X(c0..c3) then Z(c0..c3)."""

    def __init__(self, n_pieces: int, coeffs):
        self.P = n_pieces
        self.coeffs = coeffs
        self.cx = [[coeffs[8 * i + k] for k in range(4)] for i in range(n_pieces)]
        self.cz = [[coeffs[8 * i + 4 + k] for k in range(4)] for i in range(n_pieces)]

    @staticmethod
    def pack(path_coeffs: np.ndarray) -> np.ndarray:
        """Parameter vector from power-basis coefficients (P, 4, 2)."""
        return np.concatenate([np.concatenate([c[:, 0], c[:, 1]]) for c in path_coeffs])

    def point(self, u):
        """(X, Z) at window coordinate u, by the telescoping sum over clipped pieces."""
        x = _cubic(self.cx[0], 0)
        z = _cubic(self.cz[0], 0)
        for i in range(self.P):
            s = ca.fmin(ca.fmax(u - i, 0), 1)
            x += _cubic(self.cx[i], s) - _cubic(self.cx[i], 0)
            z += _cubic(self.cz[i], s) - _cubic(self.cz[i], 0)
        return x, z

    def curve(self, foot, v, u_foot, u_end, forward: bool, nodes: int) -> WindowCurve:
        """Phase curve from the foot at ``u_foot`` outward to ``u_end`` (forward: u_end >= u_foot)."""
        pan = panel(nodes)
        Q = ca.DM(pan.Q)
        t = pan.t
        px, pz = foot
        lo, hi = (u_foot, u_end) if forward else (u_end, u_foot)
        order = range(self.P) if forward else range(self.P - 1, -1, -1)
        out = WindowCurve([], [], [], [], [], [], [], [])
        a_off = 0
        c_off = 0
        pending = []
        for i in order:
            a_i = ca.fmin(ca.fmax(i, lo), hi)
            b_i = ca.fmin(ca.fmax(i + 1, lo), hi)
            start, end = (a_i, b_i) if forward else (b_i, a_i)
            width = end - start
            sig = start + 0.5 * (ca.DM(t) + 1) * width
            # A panel a curve never reaches has zero width; keep its nodes on the piece (s in
            # [0, 1]) and its integrands at 0 so that it adds nothing and cannot give NaN.
            active = ca.fabs(width) > 1e-14
            s = ca.fmin(ca.fmax(sig - i, 0), 1)
            X = _cubic(self.cx[i], s)
            Z = _cubic(self.cz[i], s)
            Xs = _cubic(self.cx[i], s, 1)
            Zs = _cubic(self.cz[i], s, 1)
            Xss = _cubic(self.cx[i], s, 2)
            Zss = _cubic(self.cz[i], s, 2)
            dz = Zs / Xs
            d2z = (Zss * Xs - Zs * Xss) / Xs**3
            lever = ca.if_else(active, contact_lever(X, Z, dz, px, pz), 1)
            coef = ca.if_else(active, 2 * Xs * (X - px) / lever, 0)
            A = 0.5 * width * ca.mtimes(Q, coef * d2z) + a_off
            pending.append((X, Z, dz, d2z, Xs, width, A, coef, active))
            a_off = A[-1]
        for X, Z, dz, d2z, Xs, width, A, coef, active in pending:
            E = ca.exp(-A)
            Cc = 0.5 * width * ca.mtimes(Q, E * coef * G) + c_off
            c_off = Cc[-1]
            w = (v**2 + Cc) / E
            for name, val in (("x", X), ("z", Z), ("dz", dz), ("d2z", d2z), ("w", w), ("xs", Xs),
                              ("widths", width), ("active", active)):
                getattr(out, name).append(val)
        return out


def legendre_moments(curve: WindowCurve, mid, half, nodes: int):
    """Integral of h(x) P_k(t(x)) dx over the curve's span, k = 0..5 (list of expressions)."""
    wts = ca.DM(panel(nodes).weights)
    moments = [0] * (FIT_DEGREE + 1)
    for x, dz, w, xs, width in zip(curve.x, curve.dz, curve.w, curve.xs, curve.widths):
        h = dz * ca.sqrt(w)
        tt = (x - mid) / half
        quad = 0.5 * ca.fabs(width) * wts * xs * h
        # Bonnet's recurrence (k+1) P_{k+1} = (2k+1) t P_k - k P_{k-1}, as in planner.energy.
        p_prev, p = 1, tt
        moments[0] = moments[0] + ca.sum1(quad)
        moments[1] = moments[1] + ca.dot(quad, tt)
        for k in range(1, FIT_DEGREE):
            p_prev, p = p, ((2 * k + 1) * tt * p - k * p_prev) / (k + 1)
            moments[k + 1] = moments[k + 1] + ca.dot(quad, p)
    return moments


def strain_energy_expr(back: WindowCurve, front: WindowCurve, x1, x2, nodes: int):
    """S as an expression of the two stance curves (same definition as planner.energy)."""
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    m1 = legendre_moments(back, mid, half, nodes)
    m2 = legendre_moments(front, mid, half, nodes)
    coef = ca.vertcat(*[(m1[k] + m2[k]) * (2 * k + 1) / 2 / half for k in range(FIT_DEGREE + 1)])
    M = ca.DM(legendre_bending_matrix())
    return ca.mtimes([coef.T, M, coef]) / half**3
