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
