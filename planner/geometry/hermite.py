"""Cubic Hermite segments: the building block of every CoM path (docs/math.md section 1).

A segment is

.. math::

    P(s) = (2s^3-3s^2+1) p_0 + (-2s^3+3s^2) p_1 + (s^3-2s^2+s) m_0 + (s^3-s^2) m_1,
    \\qquad s \\in [0, 1],

with points in metres and end derivatives ``m0``, ``m1`` in metres per unit ``s``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import cubic, graph

#: The Hermite -> power map, the one place it is written: row k gives the coefficient ``c_k``
#: of ``s^k`` as a combination of ``(p0, p1, m0, m1)``.
HERMITE_TO_POWER = np.array([
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [-3.0, 3.0, -2.0, -1.0],
    [2.0, -2.0, 1.0, 1.0],
])
HERMITE_TO_POWER.flags.writeable = False

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(32)
_GL_S = 0.5 * (_GL_NODES + 1.0)
_GL_W = 0.5 * _GL_WEIGHTS


class HermiteSegment(NamedTuple):
    """One cubic Hermite piece; unpacks as ``(p0, p1, m0, m1)``, each a length-2 array [m]."""

    p0: np.ndarray
    p1: np.ndarray
    m0: np.ndarray
    m1: np.ndarray

    @classmethod
    def make(cls, p0, p1, m0, m1) -> "HermiteSegment":
        """Build a segment from any four 2-vectors (copied to float arrays)."""
        vecs = [np.array(v, dtype=float).reshape(2) for v in (p0, p1, m0, m1)]
        return cls(*vecs)

    def coefficients(self) -> np.ndarray:
        """Power-basis coefficients, shape (4, 2): ``P(s) = sum_k c[k] s**k``.

        One matrix product with :data:`HERMITE_TO_POWER` (its rounding is the matrix
        product's, not :func:`hermite_power_coefficients`' term order).
        """
        return HERMITE_TO_POWER @ np.stack([self.p0, self.p1, self.m0, self.m1])

    def evaluate(self, s, derivative: int = 0) -> np.ndarray:
        """Point (or its ``derivative``-th derivative in s) at parameters ``s``; shape (..., 2)."""
        return evaluate_power(self.coefficients(), np.asarray(s, dtype=float), derivative)

    def __call__(self, s) -> np.ndarray:
        return self.evaluate(s)

    def arc_length(self) -> float:
        """Arc length [m] by 32-point Gauss-Legendre quadrature (exact to rounding for
        the smooth speed of a cubic without cusps)."""
        speed = np.linalg.norm(self.evaluate(_GL_S, 1), axis=-1)
        return float(speed @ _GL_W)

    def curvature(self, s) -> np.ndarray:
        """Signed curvature [1/m] at ``s`` (positive when turning counter-clockwise)."""
        return curvature(self.evaluate(s, 1), self.evaluate(s, 2))

    def curvature_variation(self) -> float:
        """The OGH objective (3): the integral of |P'''|^2 over s in [0, 1]."""
        d3 = self.evaluate(0.0, 3)
        return float(d3 @ d3)

    def casadi(self, s):
        """The point ``P(s)`` as a CasADi 2-vector (``SX`` or ``MX``) for a symbolic ``s``."""
        import casadi as ca     # symbolic: loaded with the NLPs that ask
        c = self.coefficients()
        return ca.vertcat(*(cubic.value(*c[:, i], s) for i in range(2)))


def hermite_power_coefficients(p0, p1, m0, m1):
    """Power-basis coefficients of a Hermite segment for numeric or CasADi inputs.

    Returns the four coefficient 2-vectors ``(c0, c1, c2, c3)`` with ``P(s) = sum c_k s^k``,
    each the combination of row k of :data:`HERMITE_TO_POWER` written out term by term
    (``c2 = -3 p0 + 3 p1 - 2 m0 - m1``, ``c3 = 2 p0 - 2 p1 + m0 + m1``). Works for numpy
    arrays and for CasADi expressions alike.
    """
    return tuple(_combine(row, (p0, p1, m0, m1)) for row in HERMITE_TO_POWER)


def _combine(weights, terms):
    """``sum_j weights[j] terms[j]`` left to right, skipping zero weights, a weight of +-1 as
    adding or subtracting the term and a negative weight as subtracting its magnitude."""
    out = None
    for weight, term in zip(weights, terms):
        weight = float(weight)
        if weight == 0.0:
            continue
        size = abs(weight)
        part = term if size == 1.0 else size * term
        if out is None:
            out = part if weight > 0 else (-size) * term
        else:
            out = out + part if weight > 0 else out - part
    return out


def curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Signed curvature [1/m] of a plane curve from ``P'`` and ``P''`` (..., 2):
    ``cross(P', P'') / |P'|^3`` (positive when turning counter-clockwise)."""
    cross = graph.cross(d1[..., 0], d1[..., 1], d2[..., 0], d2[..., 1])
    return cross / np.linalg.norm(d1, axis=-1) ** 3


def evaluate_power(coeffs: np.ndarray, s: np.ndarray, derivative: int = 0) -> np.ndarray:
    """Evaluate power-basis cubics ``coeffs`` (..., 4, 2) at ``s`` (broadcast); returns (..., 2).

    ``coeffs`` of shape (4, 2) evaluates one segment at every ``s``; of shape (n, 4, 2) with
    ``s`` of shape (n,) evaluates segment i at s[i]. The arithmetic is :func:`cubic.evaluate`'s.
    """
    c = np.asarray(coeffs, dtype=float)
    s = np.asarray(s, dtype=float)[..., None]
    return cubic.evaluate(c[..., 0, :], c[..., 1, :], c[..., 2, :], c[..., 3, :], s, derivative)
