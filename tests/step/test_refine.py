"""The NLP refinement's search pieces: the terrain pieces in the window, cut by a user's
candidate limits into the runs of grid candidates they accept."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import planner
from planner.step.grid import grid_search
from planner.step.model import StepModel
from planner.step.refine import searched_pieces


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
