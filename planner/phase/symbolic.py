"""The exact phase propagation, transition residual and strain energy as CasADi expressions
(docs/math.md sections 3-5).

The same scheme as :mod:`planner.phase.curves` and :mod:`planner.phase.energy`
(Chebyshev-Lobatto panels clipped to the path's pieces, the linear-ODE closed form for
``w = xd^2``, the Legendre projection of ``h = zd``), written for one foot pair with the pieces
of a *window* of the path as parameters, so that a foothold NLP is built once and re-solved for
every step. The formulas are the numeric ones, shared: :mod:`planner.geometry.cubic`,
:mod:`planner.geometry.graph`, :mod:`planner.phase.ode` and
:func:`planner.phase.energy.legendre_polynomials`.

Window coordinates: ``u`` in [0, P]; piece ``i`` of the window covers u in [i, i+1].
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..geometry import cubic, graph
from ..model.dynamics import contact_lever
from . import ode
from .energy import FIT_DEGREE, legendre_bending_matrix, legendre_coefficient, legendre_polynomials
from .spectral import panel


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
        x = cubic.value(*self.cx[0], 0)
        z = cubic.value(*self.cz[0], 0)
        for i in range(self.P):
            s = ca.fmin(ca.fmax(u - i, 0), 1)
            x += cubic.value(*self.cx[i], s) - cubic.value(*self.cx[i], 0)
            z += cubic.value(*self.cz[i], s) - cubic.value(*self.cz[i], 0)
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
            X = cubic.value(*self.cx[i], s)
            Z = cubic.value(*self.cz[i], s)
            Xs = cubic.first(*self.cx[i], s)
            Zs = cubic.first(*self.cz[i], s)
            Xss = cubic.second(*self.cx[i], s)
            Zss = cubic.second(*self.cz[i], s)
            dz, d2z = graph.derivatives(Xs, Zs, Xss, Zss)
            lever = ca.if_else(active, contact_lever(X, Z, dz, px, pz), 1)
            coef = ca.if_else(active, ode.factor(Xs, X, px, lever), 0)
            A = 0.5 * width * ca.mtimes(Q, ode.rate(coef, d2z)) + a_off
            pending.append((X, Z, dz, d2z, Xs, width, A, coef, active))
            a_off = A[-1]
        for X, Z, dz, d2z, Xs, width, A, coef, active in pending:
            E = ca.exp(-A)
            Cc = 0.5 * width * ca.mtimes(Q, ode.forcing(coef, E)) + c_off
            c_off = Cc[-1]
            w = ode.closed_form(v**2, E, Cc)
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
        moments[0] = moments[0] + ca.sum1(quad)
        for k, p in enumerate(legendre_polynomials(tt, FIT_DEGREE), start=1):
            moments[k] = moments[k] + ca.dot(quad, p)
    return moments


def strain_energy_expr(back: WindowCurve, front: WindowCurve, x1, x2, nodes: int):
    """S as an expression of the two stance curves (same definition as planner.phase.energy)."""
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    m1 = legendre_moments(back, mid, half, nodes)
    m2 = legendre_moments(front, mid, half, nodes)
    coef = ca.vertcat(*[legendre_coefficient(m1[k] + m2[k], k, half)
                        for k in range(FIT_DEGREE + 1)])
    M = ca.DM(legendre_bending_matrix())
    return ca.mtimes([coef.T, M, coef]) / half**3
