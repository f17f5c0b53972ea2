"""Exact corridor checks: the path certificate, the batched candidate margins, segment checks."""

from __future__ import annotations

import numpy as np
import pytest

from planner.compath.corridor import batch_margin, corridor_margin, segment_check, terrain_lines
from planner.geometry.ogh import hermite_curve
from planner.geometry.terrain import Terrain


def test_exact_margin_matches_dense_sampling(step_terrain, dense):
    curve = hermite_curve((-0.8, 0.95), (0.6, 1.06), 0.0, 0.0)
    path = curve.to_path()
    exact, where = corridor_margin(path, step_terrain, 0.88, 1.05)
    dense_value = dense(path, step_terrain, 0.88, 1.05, 20000)
    assert exact <= dense_value + 1e-15
    assert exact == pytest.approx(dense_value, abs=1e-8)
    assert step_terrain.vertices_x.min() <= where <= 0.6


def test_batch_margin_matches_the_path_certificate(step_terrain, curve_groups):
    for group, coeffs in curve_groups:
        margin, where = batch_margin(coeffs, step_terrain, 0.88, 1.05)
        for curve, m, x in zip(group, margin, where):
            exact, x_exact = corridor_margin(curve.to_path(), step_terrain, 0.88, 1.05)
            assert m == pytest.approx(exact, abs=1e-12)
            assert x == pytest.approx(x_exact, abs=1e-9)
            assert segment_check(curve, step_terrain, 0.88, 1.05).margin == pytest.approx(
                exact, abs=1e-12)


@pytest.mark.parametrize("xa, xb", [(-0.5, 1.5), (0.2, 0.8), (-0.9, -0.4), (1.2, 1.6), (0.5, 1.0)])
def test_terrain_lines_follow_the_pieces_and_extend_the_ends(xa, xb):
    terrain = Terrain([[0.0, 0.0], [0.5, 0.25], [1.0, 0.0]])
    edges, slopes, icpts = terrain_lines(terrain, xa, xb)
    assert edges[0] == xa and edges[-1] == xb and np.all(np.diff(edges) > 0)
    inner = terrain.vertices_x[(terrain.vertices_x > xa) & (terrain.vertices_x < xb)]
    np.testing.assert_array_equal(edges[1:-1], inner)
    mids = 0.5 * (edges[:-1] + edges[1:])
    np.testing.assert_array_equal(slopes, terrain.slope(mids))
    np.testing.assert_allclose(slopes * mids + icpts, terrain.height(mids), atol=1e-15)


def reference_batch_margin(coeffs, terrain, c_min, c_max):
    """:func:`batch_margin` as a loop over pieces and terrain intervals, every candidate at
    once per step, keeping strict improvements (the implementation before it gathered the
    overlapping intervals)."""
    from planner.compath.corridor import _cubic, _cubic_extremes, _solve_x

    n = coeffs.shape[0]
    xa, xb = float(coeffs[0, 0, 0, 0]), float(_cubic(coeffs[0, -1, :, 0], 1.0))
    edges, slopes, icpts = terrain_lines(terrain, xa, xb)
    best, where = np.full(n, np.inf), np.full(n, xa)
    for p in range(coeffs.shape[1]):
        cx, cz = coeffs[:, p, :, 0], coeffs[:, p, :, 1]
        x0, x1 = cx[:, 0], cx.sum(axis=1)
        for j in range(len(edges) - 1):
            lo, hi = np.maximum(edges[j], x0), np.minimum(edges[j + 1], x1)
            valid = hi >= lo
            sa, sb = _solve_x(cx, lo), _solve_x(cx, hi)
            g = cz - slopes[j] * cx
            g[:, 0] -= icpts[j]
            s_all, gv = _cubic_extremes(g, sa, sb)
            m = np.where(valid, np.minimum(gv - c_min, c_max - gv), np.inf)
            arg = np.argmin(m, axis=0)
            m_min = m[arg, np.arange(n)]
            better = m_min < best
            best = np.where(better, m_min, best)
            where = np.where(better, _cubic(cx, s_all[arg, np.arange(n)]), where)
    return best, where


@pytest.mark.parametrize("seed", range(4))
def test_batch_margin_equals_the_interval_loop(seed):
    """Random rough terrain, candidates of every piece count (folding ones included, and ties
    where a candidate touches the corridor at several places): the gathered computation gives
    the loop's margins and places."""
    from planner.geometry.ogh import hermite_curves

    rng = np.random.default_rng(seed)
    xs = np.linspace(-1.0, 3.0, 41)
    terrain = Terrain(np.column_stack([xs, 0.05 * rng.standard_normal(xs.size)]))
    z = rng.uniform(0.7, 1.3, (600, 2))
    for h0, h1 in ((0.0, 0.0), (0.4, -0.3), (1.2, 1.0), (2.9, 2.8), (0.3, 2.6)):
        batch = hermite_curves(np.column_stack([np.full(600, -0.5), z[:, 0]]),
                               np.column_stack([np.full(600, 2.0), z[:, 1]]), h0, h1)
        for count in np.unique(batch.n_pieces):
            coeffs = batch.coefficients(np.flatnonzero(batch.n_pieces == count))
            margin, where = batch_margin(coeffs, terrain, 0.85, 1.10)
            ref_margin, ref_where = reference_batch_margin(coeffs, terrain, 0.85, 1.10)
            np.testing.assert_array_equal(margin, ref_margin)
            np.testing.assert_array_equal(where, ref_where)
    flat = Terrain([[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    level = hermite_curves([[-0.5, 0.9], [-0.5, 0.95]], [[2.0, 0.9], [2.0, 0.95]], 0.0, 0.0)
    coeffs = level.coefficients([0, 1])
    margin, where = batch_margin(coeffs, flat, 0.85, 1.10)
    ref_margin, ref_where = reference_batch_margin(coeffs, flat, 0.85, 1.10)
    np.testing.assert_array_equal(margin, ref_margin)
    np.testing.assert_array_equal(where, ref_where)
    assert margin[0] == pytest.approx(0.05, abs=1e-15)


def test_batch_margin_in_groups_equals_all_at_once(step_terrain, curve_groups, monkeypatch):
    from planner.compath import corridor

    whole = [batch_margin(coeffs, step_terrain, 0.88, 1.05) for _, coeffs in curve_groups]
    monkeypatch.setattr(corridor, "MARGIN_CHUNK", 5)       # a few candidates per group
    for (_, coeffs), (margin, where) in zip(curve_groups, whole):
        chunked = batch_margin(coeffs, step_terrain, 0.88, 1.05)
        np.testing.assert_array_equal(chunked[0], margin)
        np.testing.assert_array_equal(chunked[1], where)
