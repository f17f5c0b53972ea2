"""The power-basis cubic helper and the graph derivatives: one formula for numpy and CasADi."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpy.polynomial import polynomial as Poly

from planner.geometry import cubic, graph

RNG = np.random.default_rng(7)
COEFFS = RNG.normal(size=(4, 5))          # five cubics, coefficients c0..c3 along axis 0
S = np.linspace(-0.3, 1.4, 23)


@pytest.mark.parametrize("derivative", [0, 1, 2, 3, 4, 7])
def test_horner_matches_numpy_polynomial(derivative):
    for c in COEFFS.T:
        ref = Poly.polyval(S, Poly.polyder(c, derivative)) if derivative <= 3 else 0.0 * S
        got = cubic.evaluate(*c, S, derivative)
        np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-13)


def test_named_forms_are_evaluate():
    c = COEFFS[:, 0]
    for k, f in enumerate((cubic.value, cubic.first, cubic.second, cubic.third)):
        np.testing.assert_array_equal(f(*c, S), cubic.evaluate(*c, S, k))
    assert np.shape(cubic.third(*c, S)) == S.shape        # broadcasts like s


def test_negative_derivative_is_an_error():
    with pytest.raises(ValueError):
        cubic.evaluate(1.0, 2.0, 3.0, 4.0, 0.5, -1)


def test_broadcasts_over_pieces_and_samples():
    c = COEFFS[:, :, None]                                 # (4, pieces, 1) against s (m,)
    out = cubic.value(*c, S)
    assert out.shape == (5, S.size)
    for i in range(5):
        np.testing.assert_array_equal(out[i], cubic.value(*COEFFS[:, i], S))


@pytest.mark.parametrize("derivative", [0, 1, 2, 3])
@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_casadi_evaluation_equals_numpy(sym, derivative):
    """The same code on CasADi symbols, evaluated, gives numpy's result to the last bit (the
    same operations in the same order)."""
    c = [sym.sym(f"c{k}") for k in range(4)]
    s = sym.sym("s")
    f = ca.Function("f", [*c, s], [cubic.evaluate(*c, s, derivative)])
    for col in COEFFS.T:
        got = np.array([float(f(*col, si)) for si in S])
        np.testing.assert_array_equal(got, cubic.evaluate(*col, S, derivative))


def test_end_derivatives_are_the_derivatives_at_0_and_1():
    for c in COEFFS.T:
        (d1a, d2a), (d1b, d2b) = cubic.end_derivatives(*c)
        assert d1a == cubic.first(*c, 0.0) and d2a == cubic.second(*c, 0.0)
        assert d1b == pytest.approx(cubic.first(*c, 1.0), rel=1e-14, abs=1e-14)
        assert d2b == pytest.approx(cubic.second(*c, 1.0), rel=1e-14, abs=1e-14)


def test_power_rows_form_matches_horner_and_casadi():
    s = np.linspace(0.0, 1.0, 9)
    rows = cubic.power_rows(s)
    c = [COEFFS[k, :2, None] for k in range(4)]            # 2-vectors as (2, 1) columns
    horner = np.stack([cubic.value(*COEFFS[:, i], s) for i in range(2)])
    d_horner = np.stack([cubic.first(*COEFFS[:, i], s) for i in range(2)])
    np.testing.assert_allclose(cubic.value_at_powers(*c, rows), horner, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(cubic.first_at_powers(*c, rows), d_horner, rtol=1e-14, atol=1e-14)
    sym = [ca.SX.sym(f"c{k}", 2) for k in range(4)]
    dm_rows = tuple(ca.DM(r) for r in rows)
    f = ca.Function("f", sym, [cubic.value_at_powers(*sym, dm_rows),
                               cubic.first_at_powers(*sym, dm_rows)])
    v, d = f(*(ck.ravel() for ck in c))
    np.testing.assert_allclose(np.array(v), cubic.value_at_powers(*c, rows), rtol=1e-15,
                               atol=1e-15)
    np.testing.assert_allclose(np.array(d), cubic.first_at_powers(*c, rows), rtol=1e-15,
                               atol=1e-15)


def test_graph_derivatives_of_a_known_graph():
    """X = s + s^2 / 2, Z = X^2: g' = 2 X, g'' = 2 whatever the parametrisation."""
    s = np.linspace(0.0, 1.0, 11)
    x, dx, d2x = s + 0.5 * s**2, 1.0 + s, np.ones_like(s)
    dz, d2z = 2 * x * dx, 2 * dx**2 + 2 * x * d2x
    g1, g2 = graph.derivatives(dx, dz, d2x, d2z)
    np.testing.assert_allclose(g1, 2 * x, rtol=1e-14)
    np.testing.assert_allclose(g2, 2.0, rtol=1e-14)
    np.testing.assert_array_equal(graph.slope(dx, dz), g1)
    np.testing.assert_array_equal(graph.cross(dx, dz, d2x, d2z) / (dx * dx * dx), g2)
    sym = [ca.SX.sym(n) for n in ("a", "b", "c", "d")]
    f = ca.Function("f", sym, list(graph.derivatives(*sym)))
    got = np.array([[float(v) for v in f(*args)] for args in zip(dx, dz, d2x, d2z)])
    np.testing.assert_allclose(got, np.column_stack([g1, g2]), rtol=1e-15)


@pytest.mark.parametrize("k", range(5))
def test_derivative_rows_take_powers_to_value_and_two_derivatives(k):
    c = COEFFS[:, k]
    powers = np.stack([S**j for j in range(4)])
    rows = np.array(cubic.derivative_rows(*c), float)
    assert rows.shape == (3, 4)
    for d in range(3):
        ref = Poly.polyval(S, Poly.polyder(c, d))
        np.testing.assert_allclose(rows[d] @ powers, ref, rtol=1e-13, atol=1e-13)
