"""The NLP refinement's search pieces: the terrain pieces in the window, cut by a user's
candidate limits into the runs of grid candidates they accept."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import planner
from planner.step.grid import grid_search
from planner.step.model import StepModel
from planner.step.refine import CandidateRows, searched_pieces, starting_points


@dataclass(frozen=True)
class Forbid(planner.CandidateLimit):
    """No foothold strictly inside (a, b) [m]."""

    a: float
    b: float
    message = "foothold in a forbidden band"

    def candidate_ok(self, candidates):
        x = candidates.feet[:, 0]
        return ~((x > self.a) & (x < self.b))


def _setup(bump_path, extra=()):
    terrain = planner.Terrain(np.array([[-1.0, 0.0], [0.5, 0.0], [0.8, 0.06], [2.0, 0.06]]))
    model = StepModel(step_length=(0.2, 1.0), extra_limits=tuple(extra))
    back = np.array([0.0, 0.0])
    grid = grid_search(bump_path, terrain, back, 1.0, 1.0, model, 0.05)
    return terrain, model, back, grid


def test_without_user_candidate_limits_the_pieces_are_the_terrains(bump_path):
    terrain, model, back, grid = _setup(bump_path)
    assert searched_pieces(terrain, back, grid.landscape, model, 0.2, 1.0) == \
        terrain.pieces_in(0.2, 1.0, exclude_no_step=True)


def test_a_user_band_cuts_the_pieces_into_accepted_runs(bump_path):
    band = Forbid(0.52, 0.68)
    terrain, model, back, grid = _setup(bump_path, [band])
    pieces = searched_pieces(terrain, back, grid.landscape, model, 0.2, 1.0)
    xs = grid.landscape.feet[:, 0]
    accepted = xs[(xs <= band.a) | (xs >= band.b)]
    for xa, xb, slope, intercept in pieces:
        assert not (xa < band.b and xb > band.a), (xa, xb)        # no run reaches into the band
        assert xa in xs and xb in xs                              # runs end on grid candidates
        z = slope * np.array([xa, xb]) + intercept                # on the terrain's own line
        np.testing.assert_allclose(z, terrain.height(np.array([xa, xb])), atol=1e-12)
    covered = [x for x in accepted if any(a - 1e-12 <= x <= b + 1e-12 for a, b, *_ in pieces)]
    assert covered == list(accepted)                              # every accepted point is searched
    assert all(0.2 <= a <= b <= 1.0 for a, b, *_ in pieces)      # inside the step window


def test_candidate_rows_are_those_on_the_piece_in_any_order():
    rng = np.random.default_rng(5)
    x = np.round(np.sort(rng.uniform(0.0, 1.0, 40)), 3)
    x = np.unique(x)
    for xa, xb in [(0.2, 0.4), (x[3], x[9]), (x[3] + 1e-13, x[9] - 1e-13), (0.95, 2.0), (-1, -0.5)]:
        want = np.flatnonzero((x >= xa - 1e-12) & (x <= xb + 1e-12))
        got = CandidateRows(x)(xa, xb)
        assert CandidateRows(x).ascending and np.array_equal(got, want)
        order = rng.permutation(len(x))
        shuffled = CandidateRows(x[order])
        assert not shuffled.ascending
        assert sorted(order[shuffled(xa, xb)].tolist()) == want.tolist()


def test_starting_points_are_each_pieces_best_feasible_candidate(bump_path):
    terrain, model, back, grid = _setup(bump_path)
    land = grid.landscape
    scores = np.where(land.feasible, land.cost, np.nan)
    xs = land.feet[:, 0]
    found = starting_points(terrain, back, land, model, land.cost, np.inf)
    assert found
    for xa, xb, slope, intercept, k in found:
        on = np.flatnonzero((xs >= xa - 1e-12) & (xs <= xb + 1e-12) & land.feasible)
        assert k == on[np.nanargmin(scores[on])]                 # the first of the least
    best = float(np.nanmin(scores))
    # pruned: only the pieces whose best is within the bound stay
    assert all(land.cost[k] <= best for *_, k in starting_points(terrain, back, land, model,
                                                                  land.cost, best))
