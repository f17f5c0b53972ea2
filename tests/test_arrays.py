"""The mask tests of planner.arrays give numpy's all() and any()."""

from __future__ import annotations

import numpy as np
import pytest

from planner.arrays import every, some

RNG = np.random.default_rng(11)


@pytest.mark.parametrize("mask", [
    np.zeros(0, bool), np.ones(0, bool), np.array(True), np.array(False),
    np.ones(680, bool), np.zeros(680, bool), RNG.random(680) < 0.999, RNG.random(680) < 0.001,
    (RNG.random((34, 20)) < 0.5).T, np.ones((34, 20), bool)[:, ::3],
    np.isfinite(np.array([1.0, np.nan, np.inf])),
])
def test_every_and_some_are_all_and_any(mask):
    assert every(mask) is bool(mask.all())
    assert some(mask) is bool(mask.any())
