"""Polynomials of a few coefficients in Python floats, against numpy's (an independent
implementation: a Vandermonde least-squares fit, companion-matrix eigenvalues)."""

import numpy as np
import pytest

from planner.geometry.cubic import value
from planner.geometry.path import lowest_value
from planner.geometry.polynomial import interpolating_polynomial, real_roots


@pytest.mark.parametrize("points", [3, 4, 5])
def test_the_interpolant_is_numpys_fit_and_its_roots_numpys(points):
    """The polynomial through a few points (the refinement's grid scores) equals numpy.polyfit's (to
    rounding), and the real roots of its derivative where it changes sign are numpy.roots'
    real roots in the interval (companion-matrix eigenvalues: an independent method)."""
    rng = np.random.default_rng(points)
    found = 0
    for _ in range(300):
        t = np.arange(points, dtype=float) - rng.integers(0, points)
        f = rng.normal(size=points)
        coef = interpolating_polynomial(t, f)
        np.testing.assert_allclose(np.polyval(coef, t), f, rtol=0, atol=1e-12)
        np.testing.assert_allclose(coef, np.polyfit(t, f, points - 1), rtol=0,
                                   atol=1e-12 * np.abs(coef).max())
        d = np.polyder(coef)
        lo, hi = sorted(rng.uniform(-3, 3, 2))
        r = np.roots(d)
        # simple real roots of numpy's, away from the ends (a root within rounding of an end
        # may fall either side of it)
        inside = (np.abs(r.imag) < 1e-9) & (r.real > lo + 1e-9) & (r.real < hi - 1e-9)
        want = np.sort(r.real[inside])
        got = np.array(real_roots(d, lo, hi))
        got = got[(got > lo + 1e-9) & (got < hi - 1e-9)]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        found += len(want)
    assert found > 50


def test_real_roots_of_known_factors():
    """Roots of products of known factors: simple roots to rounding, in order, ends included;
    a double root (no sign change) found only where the polynomial rounds to zero; leading
    zeros dropped; none for a constant or a complex pair."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        roots = np.sort(rng.uniform(-1, 1, rng.integers(1, 6)))
        coef = np.poly(roots) * rng.uniform(0.5, 2) * rng.choice([-1, 1])
        got = real_roots(coef, -1.0, 1.0)
        if np.min(np.diff(roots), initial=1.0) > 1e-3:
            np.testing.assert_allclose(got, roots, rtol=0, atol=1e-9)
    double = real_roots(np.poly([0.5, 0.5, -0.25]), -1.0, 1.0)    # a double root at 0.5
    assert double[0] == pytest.approx(-0.25, abs=1e-15) and double[1:] in ([], [0.5])
    assert real_roots([1.0, -1.0], -1.0, 1.0) == [1.0]                     # on an end
    assert real_roots([0.0, 2.0, -4.0], -5.0, 5.0) == [2.0]
    assert real_roots([0.0, 3.0], -1.0, 1.0) == []
    assert real_roots([1.0, 0.0, 1.0], -5.0, 5.0) == []                     # complex pair


def test_lowest_value_of_a_cubic_on_the_unit_interval():
    """A path piece's lowest point: the cubic's minimum over [0, 1] against a dense sample
    (never above it, and within the sample's resolution of it)."""
    rng = np.random.default_rng(11)
    s = np.linspace(0.0, 1.0, 100001)
    for _ in range(300):
        c = rng.normal(size=4)
        low = lowest_value(*c)
        dense = value(*c, s).min()
        assert low <= dense + 1e-15
        assert low >= dense - 1e-9 * max(1.0, abs(dense))
