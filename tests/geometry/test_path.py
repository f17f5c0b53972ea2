"""The CoM path as a function of x: the inverse of X(s), the graph derivatives, the joints."""

from __future__ import annotations

import numpy as np
import pytest

from planner.geometry.hermite import HermiteSegment
from planner.results.serialize import path_from_dict, path_to_dict
from planner.geometry import path as path_module
from planner.geometry.path import ComPath


@pytest.fixture
def paths(two_piece_path, bump_path, dip_path) -> list[ComPath]:
    three = ComPath((HermiteSegment.make((0.0, 1.0), (0.4, 1.1), (0.5, 0.3), (0.3, 0.0)),
                     HermiteSegment.make((0.4, 1.1), (0.9, 1.0), (0.3, 0.0), (0.6, -0.2)),
                     HermiteSegment.make((0.9, 1.0), (1.2, 1.05), (0.6, -0.2), (0.2, 0.3))))
    return [two_piece_path, bump_path, dip_path, three]


def test_locate_inverts_x_to_1e13(paths):
    rng = np.random.default_rng(11)
    for path in paths:
        x0, x1 = path.x_range
        xs = np.concatenate([rng.uniform(x0, x1, 500), path.x_breaks])
        idx, s = path.locate(xs)
        assert np.all((s >= 0.0) & (s <= 1.0))
        np.testing.assert_allclose(path.point(idx, s)[:, 0], xs, rtol=0, atol=1e-13)
        xm = x0 + 0.3 * (x1 - x0)                          # a scalar locates like an array
        (i1, s1), (i2, s2) = path.locate(xm), path.locate(np.array([xm]))
        assert np.ndim(s1) == 0 and (int(i1), float(s1)) == (int(i2[0]), float(s2[0]))


def test_locate_bracketed_rows_agree_with_newton(paths, monkeypatch):
    """Rows Newton leaves unconverged are solved again inside a bracket: with one Newton step
    on the batch nearly every row is, and the parameters agree with Newton's to 1e-13."""
    rng = np.random.default_rng(12)
    for path in paths:
        x0, x1 = path.x_range
        xs = np.concatenate([rng.uniform(x0, x1, 200), path.x_breaks])
        idx, s = path.locate(xs)
        with monkeypatch.context() as m:
            m.setattr(path_module, "LOCATE_STEPS", 1)
            idx1, s1 = path.locate(xs)
            i0, s0 = path.locate(xs[7])                    # a scalar too
        np.testing.assert_array_equal(idx1, idx)
        np.testing.assert_allclose(s1, s, rtol=0, atol=1e-13)
        assert np.ndim(s0) == 0 and abs(float(s0) - s[7]) < 1e-13


def test_locate_clips_outside_the_range(two_piece_path):
    idx, s = two_piece_path.locate([-5.0, 5.0])
    np.testing.assert_array_equal(idx, [0, two_piece_path.n_segments - 1])
    np.testing.assert_array_equal(s, [0.0, 1.0])


def test_graph_derivatives_match_finite_differences(paths):
    h = 1e-5
    for path in paths:
        x0, x1 = path.x_range
        xs = np.linspace(x0 + 0.01, x1 - 0.01, 57)
        near_joint = np.min(np.abs(xs[:, None] - path.x_breaks[None, 1:-1]), axis=1,
                            initial=np.inf) < 2 * h
        xs = xs[~near_joint]
        g, dg, d2g = path.derivatives(xs)
        np.testing.assert_array_equal(g, path.height(xs))
        up, down = path.height(xs + h), path.height(xs - h)
        np.testing.assert_allclose(dg, (up - down) / (2 * h), rtol=0, atol=1e-8)
        np.testing.assert_allclose(d2g, (up - 2 * g + down) / h**2, rtol=0, atol=2e-4)


def test_joints_are_continuous_in_height_and_slope(paths):
    for path in paths:
        for k, xb in enumerate(path.x_breaks[1:-1], start=1):
            idx, s = path.locate(xb)
            assert int(idx) == k and float(s) == 0.0        # a joint belongs to the right piece
            left = ComPath((path.segments[k - 1],)).derivatives(xb)
            right = ComPath((path.segments[k],)).derivatives(xb)
            assert left[0] == pytest.approx(right[0], abs=1e-12)
            assert left[1] == pytest.approx(right[1], abs=1e-12)    # G1: one tangent direction


def test_segments_must_share_their_joints():
    a = HermiteSegment.make((0.0, 1.0), (0.5, 1.0), (0.5, 0.0), (0.5, 0.0))
    b = HermiteSegment.make((0.5, 1.001), (1.0, 1.0), (0.5, 0.0), (0.5, 0.0))
    with pytest.raises(ValueError, match="do not share their joint"):
        ComPath((a, b))
    with pytest.raises(ValueError):
        ComPath(())


def test_monotonicity_sampling_and_round_trip(paths):
    for path in paths:
        assert path.is_x_monotone() and path.min_dx_ds() > 0
        pts = path.sample(20)
        assert pts.shape == (20 * path.n_segments + 1, 2)
        np.testing.assert_array_equal(pts[-1], path.segments[-1].p1)
        again = path_from_dict(path_to_dict(path))
        np.testing.assert_array_equal(again.coeffs, path.coeffs)
        assert path_to_dict(path)["length"] == pytest.approx(path.length)
