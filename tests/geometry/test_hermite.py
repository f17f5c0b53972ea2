"""Cubic Hermite segments: the basis, the power coefficients, derivatives and arc length."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from planner.geometry.hermite import (HERMITE_TO_POWER, HermiteSegment, evaluate_power,
                                      hermite_power_coefficients)

RNG = np.random.default_rng(3)
SEGMENTS = [HermiteSegment.make(*RNG.normal(size=(4, 2))) for _ in range(6)] + [
    HermiteSegment.make((0.0, 1.0), (1.0, 1.2), (1.0, 0.5), (1.0, -0.3))]
S = np.linspace(0.0, 1.0, 41)
#: Path-like pieces (speed well away from zero, no cusp), where 32-point Gauss-Legendre on the
#: speed is accurate to rounding.
SMOOTH = [HermiteSegment.make((0.0, 1.0), (1.0, 1.2), (1.0, 0.5), (1.0, -0.3)),
          HermiteSegment.make((0.0, 0.0), (0.4, 0.1), (0.8, 0.6), (0.2, -0.4)),
          HermiteSegment.make((-1.0, 0.5), (2.0, 0.2), (4.0, -2.0), (1.0, 1.5))]


def basis(s):
    """The four Hermite basis functions of the module docstring, shape (..., 4)."""
    return np.stack([2 * s**3 - 3 * s**2 + 1, -2 * s**3 + 3 * s**2, s**3 - 2 * s**2 + s,
                     s**3 - s**2], axis=-1)


def test_basis_interpolates_the_end_points_and_tangents():
    b, db = basis(np.array([0.0, 1.0])), np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    np.testing.assert_array_equal(b, [[1, 0, 0, 0], [0, 1, 0, 0]])
    np.testing.assert_allclose(basis(S)[:, 0] + basis(S)[:, 1], 1.0, rtol=0, atol=1e-15)
    for seg in SEGMENTS:
        np.testing.assert_allclose(seg.evaluate([0.0, 1.0]), [seg.p0, seg.p1], atol=1e-14)
        np.testing.assert_allclose(seg.evaluate([0.0, 1.0], 1), [seg.m0, seg.m1], atol=1e-14)
        np.testing.assert_allclose(db @ np.stack(seg), [seg.m0, seg.m1])


def test_power_coefficients_evaluate_the_hermite_form():
    for seg in SEGMENTS:
        hermite = basis(S) @ np.stack(seg)                         # (m, 2)
        np.testing.assert_allclose(seg.evaluate(S), hermite, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(np.stack(hermite_power_coefficients(*seg)),
                                   seg.coefficients(), rtol=1e-14, atol=1e-14)


def test_power_map_is_the_table_for_numpy_and_casadi():
    unit = np.eye(4)
    for j in range(4):                                              # column j of the table
        terms = [unit[j, k] * np.ones(2) for k in range(4)]
        got = np.stack(hermite_power_coefficients(*terms))[:, 0]
        np.testing.assert_array_equal(got, HERMITE_TO_POWER[:, j])
    sym = [ca.SX.sym(n, 2) for n in ("p0", "p1", "m0", "m1")]
    f = ca.Function("f", sym, list(hermite_power_coefficients(*sym)))
    for seg in SEGMENTS:
        got = np.stack([np.array(c).ravel() for c in f(*seg)])
        np.testing.assert_array_equal(got, np.stack(hermite_power_coefficients(*seg)))


@pytest.mark.parametrize("derivative", [1, 2, 3])
def test_derivatives_match_finite_differences(derivative):
    h = 1e-4
    s = np.linspace(0.1, 0.9, 9)
    for seg in SEGMENTS:
        fd = (seg.evaluate(s + h, derivative - 1) - seg.evaluate(s - h, derivative - 1)) / (2 * h)
        np.testing.assert_allclose(seg.evaluate(s, derivative), fd, rtol=1e-7, atol=1e-7)


def test_higher_derivatives_vanish_and_negative_is_an_error():
    seg = SEGMENTS[0]
    np.testing.assert_array_equal(seg.evaluate(S, 4), np.zeros((S.size, 2)))
    with pytest.raises(ValueError):
        evaluate_power(seg.coefficients(), S, -1)


def test_arc_length_matches_a_dense_polyline():
    s = np.linspace(0.0, 1.0, 200_001)
    for seg in SMOOTH:
        pts = seg.evaluate(s)
        polyline = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        assert seg.arc_length() == pytest.approx(polyline, rel=1e-9)


def test_casadi_point_equals_numeric():
    s = ca.SX.sym("s")
    for seg in SEGMENTS:
        f = ca.Function("f", [s], [seg.casadi(s)])
        got = np.array([np.array(f(v)).ravel() for v in S])
        np.testing.assert_array_equal(got, seg.evaluate(S))


def test_curvature_of_a_circle_like_arc_and_the_ogh_objective():
    # a quadratic Bezier has P''' = 0, so the curvature variation objective vanishes
    quad = HermiteSegment.make((0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (2.0, -2.0))
    assert quad.curvature_variation() == pytest.approx(0.0, abs=1e-24)
    assert np.all(quad.curvature(S) < 0)                         # turning clockwise
    d1, d2 = quad.evaluate(0.5, 1), quad.evaluate(0.5, 2)
    assert quad.curvature(0.5) == pytest.approx(
        (d1[0] * d2[1] - d1[1] * d2[0]) / np.linalg.norm(d1) ** 3)
