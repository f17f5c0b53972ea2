"""Chebyshev-Lobatto panels: cumulative integration, quadrature, interpolation and roots."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import polynomial as Poly

from planner.phase import spectral
from planner.phase.spectral import (PRODUCT_ROWS, bracketed_newton, cumulative, interpolate, panel,
                                    root, row_products)

RNG = np.random.default_rng(5)


@pytest.mark.parametrize("n", [3, 8, 20])
def test_nodes_ascend_on_the_closed_interval(n):
    pan = panel(n)
    assert pan.t[0] == -1.0 and pan.t[-1] == 1.0 and np.all(np.diff(pan.t) > 0)
    np.testing.assert_allclose(pan.t, -pan.t[::-1], atol=1e-15)   # symmetric
    assert panel(n) is pan                                          # cached
    with pytest.raises(ValueError):
        pan.t[0] = 0.0                                              # read-only


def test_too_few_nodes_is_an_error():
    with pytest.raises(ValueError):
        panel(2)


@pytest.mark.parametrize("n", [5, 12, 20])
def test_cumulative_integration_is_exact_up_to_degree_n_minus_2(n):
    pan = panel(n)
    for degree in range(n - 1):
        c = RNG.normal(size=degree + 1)
        antiderivative = Poly.polyint(c, lbnd=-1.0)
        got = pan.Q @ Poly.polyval(pan.t, c)
        np.testing.assert_allclose(got, Poly.polyval(pan.t, antiderivative), rtol=0,
                                   atol=1e-13 * max(1.0, np.abs(c).sum()))


@pytest.mark.parametrize("n", [5, 12, 20])
def test_quadrature_weights(n):
    pan = panel(n)
    assert pan.weights.sum() == pytest.approx(2.0, abs=1e-14)
    assert np.all(pan.weights > 0)
    np.testing.assert_allclose(pan.weights, pan.weights[::-1], atol=1e-15)
    np.testing.assert_array_equal(pan.weights, pan.Q[-1])
    for degree in range(n):                         # Clenshaw-Curtis: exact to degree n - 1
        exact = (1 - (-1) ** (degree + 1)) / (degree + 1)
        assert pan.weights @ pan.t**degree == pytest.approx(exact, abs=1e-14)


def test_cumulative_over_panels_adds_the_offsets_and_signed_widths():
    pan = panel(10)
    # f(x) = x^2 on [0, 1] then [1, 3], integrated cumulatively from x = 0
    widths = np.array([[1.0, 2.0]])
    starts = np.array([0.0, 1.0])
    x = starts[:, None] + 0.5 * (pan.t + 1.0) * widths[0][:, None]
    got = cumulative((x**2)[None], widths, pan)
    np.testing.assert_allclose(got[0], x**3 / 3, rtol=0, atol=1e-14)
    back = cumulative((x**2)[None, ::-1, ::-1], -widths[:, ::-1], pan)  # from x = 3 down
    np.testing.assert_allclose(back[0], (x[::-1, ::-1] ** 3 - 27.0) / 3, rtol=0, atol=1e-13)


@pytest.mark.parametrize("n", [6, 20])
def test_barycentric_interpolation_is_exact_for_polynomials(n):
    pan = panel(n)
    c = RNG.normal(size=n)                                           # degree n - 1
    t = np.concatenate([RNG.uniform(-1, 1, 50), pan.t[[0, 3, -1]]])
    got = interpolate(Poly.polyval(pan.t, c)[None].repeat(t.size, 0), t, pan)
    np.testing.assert_allclose(got, Poly.polyval(t, c), rtol=0, atol=1e-13)
    at_nodes = interpolate(np.tile(Poly.polyval(pan.t, c), (n, 1)), pan.t, pan)
    np.testing.assert_array_equal(at_nodes, Poly.polyval(pan.t, c))   # nodes hit exactly


def test_root_of_the_interpolant():
    pan = panel(20)
    roots = np.array([-0.73, -0.1, 0.0, 0.42, 0.95])
    values = np.stack([np.sinh(2.0 * (pan.t - r)) for r in roots])  # one sign change each
    got = root(values, np.full(roots.size, -1.0), np.full(roots.size, 1.0), pan)
    np.testing.assert_allclose(got, roots, rtol=0, atol=1e-13)
    at_nodes = root(values, np.full(roots.size, -1.0), np.full(roots.size, 1.0), pan,
                    ends=(values[:, 0], values[:, -1]))      # the ends' values given
    np.testing.assert_allclose(at_nodes, got, rtol=0, atol=1e-15)
    falling = root(-values, np.full(roots.size, -1.0), np.ones(roots.size), pan)
    np.testing.assert_allclose(falling, roots, rtol=0, atol=1e-13)
    # a bracket narrower than the panel, around the root
    inner = root(values[:1], np.array([-0.8]), np.array([-0.7]), pan)
    assert inner[0] == pytest.approx(-0.73, abs=1e-13)


@pytest.mark.parametrize("n", [6, 20])
def test_differentiation_matrix_is_exact_for_polynomials(n):
    """D takes a polynomial of degree n - 1 at the nodes to its derivative there (numpy's)."""
    pan = panel(n)
    c = RNG.normal(size=n)
    np.testing.assert_allclose(pan.D @ Poly.polyval(pan.t, c), Poly.polyval(pan.t, Poly.polyder(c)),
                               rtol=0, atol=1e-11 * np.abs(c).sum() * n ** 2)
    np.testing.assert_allclose(pan.D @ np.ones(n), 0.0, rtol=0, atol=1e-13)


def test_root_where_newton_leaves_the_bracket(monkeypatch):
    """A steep arctan: Newton from the secant over the whole panel overshoots the bracket; the
    safeguarded solve of those rows finds the root, as it does alone."""
    pan = panel(20)
    again = []
    monkeypatch.setattr(spectral, "bracketed_newton",
                        lambda both, *a: (again.append(len(both)), bracketed_newton(both, *a))[1])
    roots = np.array([-0.5, 0.3, 0.31])
    values = np.stack([np.arctan(6.0 * (pan.t - r)) for r in roots])
    lo, hi = -np.ones(3), np.ones(3)
    got = root(values, lo, hi, pan)
    both = np.stack([values, values @ pan.D.T], axis=1)
    alone = bracketed_newton(both, lo, hi, values[:, 0], values[:, -1], pan)
    np.testing.assert_allclose(got, alone, rtol=0, atol=1e-14)
    assert again and again[0] >= 1                   # the safeguarded solve was needed
    # the interpolant's root, near the function's (degree 19 resolves this arctan to ~1e-3)
    np.testing.assert_allclose(got, roots, rtol=0, atol=5e-3)
    f_at = interpolate(values, got, pan)
    np.testing.assert_allclose(f_at, 0.0, rtol=0, atol=1e-13)


def test_root_without_a_sign_change_is_the_bracket_middle():
    pan = panel(20)
    values = np.stack([pan.t ** 2 + 1.0, np.zeros(20), np.sinh(pan.t - 0.2)])
    got = root(values, np.array([-1.0, -0.5, -1.0]), np.array([1.0, 0.0, 1.0]), pan)
    np.testing.assert_allclose(got, [0.0, -0.25, 0.2], rtol=0, atol=1e-13)


@pytest.mark.parametrize("m", [1, 2, 3, PRODUCT_ROWS - 1, PRODUCT_ROWS, PRODUCT_ROWS + 1,
                               3 * PRODUCT_ROWS + 1, 5000])
def test_row_products_in_blocks_equal_each_block_alone(m):
    """Every row of the blocked product is the bits that row gets alone or in any other batch
    (one row, any slice, any offset into a block: the products always have the same shape, so
    the same BLAS code path on every CPU), and the plain product's to rounding."""
    pan = panel(20)
    rows = np.random.default_rng(m).standard_normal((m, 20)) * 10.0 ** np.arange(-3, 3, 0.3)
    out = row_products(rows, pan.Q.T)
    for a, b in ((0, 1), (0, 2), (m // 2 - 1, m // 2 + 1), (max(m - 3, 0), m), (m // 3, m),
                 (0, m)):
        a = max(a, 0)
        np.testing.assert_array_equal(out[a:b], row_products(rows[a:b], pan.Q.T))
    # the same row at every offset into a block
    row = rows[m // 2]
    for offset in (0, 1, 5, PRODUCT_ROWS - 1, PRODUCT_ROWS, PRODUCT_ROWS + 7):
        batch = np.random.default_rng(offset).standard_normal((offset + 3, 20))
        batch[offset] = row
        np.testing.assert_array_equal(row_products(batch, pan.Q.T)[offset], out[m // 2])
    # a strided view (not contiguous) gives the same bits
    np.testing.assert_array_equal(row_products(np.asfortranarray(rows), pan.Q.T), out)
    np.testing.assert_allclose(out, rows @ pan.Q.T, rtol=1e-15,
                               atol=1e-15 * np.abs(rows).max())


def test_cumulative_of_stacked_panels_equals_each_curve_alone():
    """A batch of curves integrates as each curve alone (at least two panels, so that each is
    one product of several rows), bit for bit."""
    pan = panel(20)
    rng = np.random.default_rng(3)
    values = rng.standard_normal((700, 3, 20))
    widths = rng.uniform(-1.0, 1.0, (700, 3))
    batch = cumulative(values, widths, pan)
    for r in (0, 1, 350, 699):
        np.testing.assert_array_equal(batch[r], cumulative(values[r], widths[r], pan))
