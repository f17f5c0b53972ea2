"""Panel grading of the exact phase curves: the bound that rules it out without evaluating the
path (ungraded) against the exact levels, and the path's lowest points it rests on."""

from __future__ import annotations

import numpy as np
import pytest

import planner.phase.panels as panels
from planner.phase.curves import sigma_of_x
from planner.phase.panels import pair_grading_levels, ungraded


@pytest.fixture
def paths(two_piece_path, bump_path, dip_path):
    return [two_piece_path, bump_path, dip_path]


def test_lowest_is_each_piece_minimum(paths):
    s = np.linspace(0.0, 1.0, 4001)
    for path in paths:
        for k in range(path.n_segments):
            z = path.point(np.full(s.shape, k), s)[:, 1]
            assert path.lowest[k] <= z.min() + 1e-15
            assert path.lowest[k] >= z.min() - 1e-6


def exact_pair_levels(path, feet, v, sig, monkeypatch) -> int:
    with monkeypatch.context() as m:
        m.setattr(panels, "ungraded", lambda *a: False)
        return pair_grading_levels(path, feet, v, sig)


def test_ungraded_implies_the_exact_levels_are_zero(paths, monkeypatch):
    """Over random step batches (apex velocities 0.02-2 m/s, feet 0.3-1.1 m under the path,
    steps up to 0.6 m): wherever the bound rules grading out, the exact levels are 0 (the
    levels with the bound are the exact ones); it rules grading out for most batches that are
    not graded, and the slow ones are."""
    rng = np.random.default_rng(4)
    told, graded, flat = 0, 0, 0
    for path in paths:
        x0, x1 = path.x_range
        for _ in range(150):
            B = int(rng.integers(1, 12))
            back = rng.uniform(x0, x1 - 0.05, B)
            front = np.minimum(back + rng.uniform(0.05, 0.6, B), x1)
            x = np.concatenate([back, front])
            feet = np.column_stack([x, path.height(x) - rng.uniform(0.3, 1.1, 2 * B)])
            v = np.exp(rng.uniform(np.log(0.02), np.log(2.0), 2 * B))
            if rng.random() < 0.5:
                v[:] = v[0]
            sig = sigma_of_x(path, x)
            exact = exact_pair_levels(path, feet, v, sig, monkeypatch)
            bound = pair_grading_levels(path, feet, v, sig)
            if exact == 0 and bound == 0 and \
                    ungraded(path, feet[:, 1].max(), v.min(), sig.min(), sig.max(),
                             np.abs(front - back).max()):
                told += 1
            assert bound == exact
            graded += exact > 0
            flat += exact == 0
    assert graded > 20 and flat > 20 and told >= 0.7 * flat


def test_ungraded_leaves_what_it_cannot_bound_to_the_exact_levels(bump_path):
    for args in ((0.0, 0.0, 0.0, 1.0, 0.3), (0.0, 1.0, np.nan, 1.0, 0.3),
                 (np.inf, 1.0, 0.0, 1.0, 0.3), (0.0, 1.0, 0.0, 1.0, np.nan)):
        assert not ungraded(bump_path, *args)
    assert ungraded(bump_path, 0.0, 1.0, 0.0, 1.0, 0.3)      # 1 m/s, 0.3 m: not graded
