"""The paper's grid search (docs/math.md section 6): candidates on the terrain inside the step
window, vertices and no-step zones, and the choice of the selection rule."""

from __future__ import annotations

import numpy as np
import pytest

from planner.geometry.terrain import Terrain
from planner.step.grid import candidate_feet, grid_search
from planner.step.model import StepModel
from planner.step.select import select

# A jagged terrain: vertices at 0.23, 0.41, 0.55 m inside the window below, a no-step zone.
POINTS = np.array([[-1.0, 0.0], [0.23, 0.02], [0.41, -0.03], [0.55, 0.05], [0.9, 0.01],
                   [2.0, 0.0]])
NO_STEP = ((0.6, 0.72),)
TERRAIN = Terrain(POINTS, NO_STEP)
BACK_X, WINDOW, SPACING = 0.0, (0.15, 0.8), 0.01


def height(x):
    """The polyline's height, independently of Terrain: linear interpolation of the vertices."""
    return np.interp(x, POINTS[:, 0], POINTS[:, 1])


def right_slope(x):
    """Slope of the piece to the right of x (the terrain's convention at a vertex)."""
    k = np.searchsorted(POINTS[:, 0], x, side="right") - 1
    return np.diff(POINTS[:, 1])[k] / np.diff(POINTS[:, 0])[k]


@pytest.fixture(scope="module")
def feet_and_slopes():
    return candidate_feet(TERRAIN, BACK_X, WINDOW, SPACING)


def test_candidates_stand_on_the_terrain_inside_the_window(feet_and_slopes):
    feet, slopes = feet_and_slopes
    assert feet.ndim == 2 and feet.shape[1] == 2 and slopes.shape == (len(feet),)
    lo, hi = BACK_X + WINDOW[0], BACK_X + WINDOW[1]
    assert np.all(feet[:, 0] >= lo - 1e-12) and np.all(feet[:, 0] <= hi + 1e-12)
    assert feet[0, 0] == pytest.approx(lo, abs=1e-12) and feet[-1, 0] == pytest.approx(hi, abs=1e-12)
    assert np.all(np.diff(feet[:, 0]) > 0)
    np.testing.assert_allclose(feet[:, 1], height(feet[:, 0]), atol=1e-15)
    np.testing.assert_allclose(slopes, right_slope(feet[:, 0]), rtol=1e-12)


def test_candidates_include_every_vertex_and_no_step_edge(feet_and_slopes):
    feet, _ = feet_and_slopes
    for x in (0.23, 0.41, 0.55, 0.6, 0.72):
        assert np.min(np.abs(feet[:, 0] - x)) == 0.0, x


def test_no_candidate_inside_a_no_step_zone(feet_and_slopes):
    feet, _ = feet_and_slopes
    a, b = NO_STEP[0]
    assert not np.any((feet[:, 0] > a) & (feet[:, 0] < b))
    # elsewhere the grid is no coarser than its spacing
    gaps = np.diff(feet[:, 0])
    assert np.all(gaps[gaps > 0.1 - 1e-9] == pytest.approx(b - a, abs=1e-12))
    assert np.all(gaps[gaps < 0.1] <= SPACING + 1e-12)


def test_window_beyond_the_terrain_is_empty():
    feet, slopes = candidate_feet(TERRAIN, 1.9, WINDOW, SPACING)
    assert feet.shape == (0, 2) and slopes.shape == (0,)


@pytest.mark.parametrize("weight, tie_break", [(0.0, "progress"), (0.8, "progress"),
                                               (0.8, "nearest")])
def test_grid_search_picks_the_minimum_score_of_its_landscape(bump_path, weight, tie_break):
    back = np.array([BACK_X, height(BACK_X)])
    model = StepModel(step_length=WINDOW)
    res = grid_search(bump_path, TERRAIN, back, 1.0, 1.0, model, SPACING, weight, tie_break)
    land = res.landscape
    feet, _ = candidate_feet(TERRAIN, BACK_X, WINDOW, SPACING)
    np.testing.assert_array_equal(land.feet, feet)
    assert res.evaluated == len(feet)
    assert land.feasible.sum() > 10
    # the minimum of cost - weight * step, by hand over the feasible candidates
    steps = feet[:, 0] - back[0]
    scores = np.where(land.feasible, land.cost - weight * steps, np.inf)
    best = np.min(scores)
    ties = np.flatnonzero(scores <= best + 1e-12 + 1e-9 * abs(best))
    expected = ties[np.argmax(steps[ties])] if tie_break == "progress" else ties[np.argmin(steps[ties])]
    assert res.index == expected == select(land.cost, steps, weight, tie_break)
    np.testing.assert_array_equal(res.foot, feet[expected])
    assert res.cost == land.cost[expected]
    assert res.seconds >= 0


def test_grid_search_weight_moves_the_choice_forward(bump_path):
    """Over the bump S peaks mid-window: on (0.15, 0.5) m the shortest step costs least, and a
    large progress weight takes the longest instead."""
    back = np.array([BACK_X, height(BACK_X)])
    model = StepModel(step_length=(0.15, 0.5))
    near = grid_search(bump_path, TERRAIN, back, 1.0, 1.0, model, SPACING, 0.0)
    far = grid_search(bump_path, TERRAIN, back, 1.0, 1.0, model, SPACING, 50.0)
    assert near.foot[0] == pytest.approx(BACK_X + 0.15, abs=1e-12)
    assert far.foot[0] == pytest.approx(BACK_X + 0.5, abs=1e-12)


@pytest.mark.parametrize("terrain, back_x", [
    (TERRAIN, 1.9),                                             # the window is off the terrain
    (Terrain(POINTS, ((0.1, 0.9),)), 0.0),                      # the window is all no-step
])
def test_an_empty_window_has_no_choice(bump_path, terrain, back_x):
    back = np.array([back_x, float(height(back_x))])
    res = grid_search(bump_path, terrain, back, 1.0, 1.0, StepModel(step_length=WINDOW), SPACING)
    assert res.index is None and res.foot is None and res.cost is None
    assert not res.landscape.feasible.any()
