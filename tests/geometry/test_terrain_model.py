"""A user-written terrain that implements TerrainModel (and is no Terrain) plans end to end."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import planner
from planner.geometry.terrain import Terrain, TerrainModel

FLAT = Path(__file__).resolve().parents[2] / "planner" / "problems" / "flat.yaml"


class ExtraNoStep:
    """A polyline (held, not inherited) with one more no-step interval ``forbidden`` (open), or
    none: only the members of :class:`TerrainModel`, so the planner can use nothing else."""

    def __init__(self, base: Terrain, forbidden: tuple[float, float] | None = None):
        self._base = base
        self._forbidden = forbidden

    @property
    def x_range(self):
        return self._base.x_range

    @property
    def vertices_x(self):
        return self._base.vertices_x

    def height(self, x):
        return self._base.height(x)

    def slope(self, x):
        return self._base.slope(x)

    def contains_point(self, p, tol: float = 1e-9):
        return self._base.contains_point(p, tol)

    def height_casadi(self, x, x_min=None, x_max=None):
        return self._base.height_casadi(x, x_min, x_max)

    def allowed(self, x):
        ok = np.asarray(self._base.allowed(x), bool)
        if self._forbidden is not None:
            a, b = self._forbidden
            xs = np.asarray(x, float)
            ok = ok & ~((xs > a) & (xs < b))
        return ok.item() if ok.ndim == 0 else ok

    def candidates(self, spacing, x_min, x_max):
        xs = self._base.candidates(spacing, x_min, x_max)
        if self._forbidden is not None:
            lo, hi = max(x_min, self.x_range[0]), min(x_max, self.x_range[1])
            edges = [e for e in self._forbidden if lo <= e <= hi]
            xs = np.union1d(xs, edges)
        return xs[np.asarray(self.allowed(xs), bool)]

    def pieces_in(self, x_min, x_max, *, exclude_no_step=False):
        pieces = self._base.pieces_in(x_min, x_max, exclude_no_step=exclude_no_step)
        if not exclude_no_step or self._forbidden is None:
            return pieces
        a, b = self._forbidden
        out = []
        for xa, xb, slope, icpt in pieces:
            if not (xa < b and xb > a):
                out.append((xa, xb, slope, icpt))
                continue
            if xa < a:
                out.append((xa, a, slope, icpt))
            if xb > b:
                out.append((b, xb, slope, icpt))
        return out


def fronts(plan) -> np.ndarray:
    return np.array([step.front for step in plan.steps])


def test_the_polyline_and_a_user_class_are_terrain_models():
    base = planner.load_problem(FLAT).terrain
    assert isinstance(base, TerrainModel)
    user = ExtraNoStep(base)
    assert isinstance(user, TerrainModel) and not isinstance(user, Terrain)
    for polyline_only in ("points", "slopes", "piece_index", "no_step"):
        assert not hasattr(user, polyline_only)


def test_user_terrain_without_a_rule_plans_exactly_like_the_polyline(shipped_plan):
    problem = planner.load_problem(FLAT)
    plan = planner.solve(dataclasses.replace(problem, terrain=ExtraNoStep(problem.terrain)))
    assert plan.status == "ok"
    np.testing.assert_array_equal(fronts(plan), fronts(shipped_plan("flat")))


def test_user_no_step_rule_is_respected(shipped_plan):
    problem = planner.load_problem(FLAT)
    plain = fronts(shipped_plan("flat"))[:, 0]
    a, b = plain[1] - 0.05, plain[1] + 0.05            # forbid the plain plan's second foothold
    user_problem = dataclasses.replace(problem, terrain=ExtraNoStep(problem.terrain, (a, b)))
    plan = planner.solve(user_problem)
    assert plan.status == "ok"
    assert planner.verify_plan(plan, user_problem)["ok"]     # the certificate asks it too
    xs = fronts(plan)[:, 0]
    assert not np.any((xs > a) & (xs < b))
    assert xs[-1] >= problem.gait.goal_x - 1e-12
    assert not np.array_equal(xs[:2], plain[:2])


def test_a_plan_on_a_user_terrain_writes_and_reloads(shipped_plan):
    """plan.json records a user terrain by its vertices (exact for linear pieces)."""
    import json

    problem = planner.load_problem(FLAT)
    plan = planner.solve(dataclasses.replace(problem, terrain=ExtraNoStep(problem.terrain)))
    again = planner.Plan.from_dict(json.loads(plan.to_json()))
    np.testing.assert_array_equal(again.problem.terrain.points, problem.terrain.points)
    np.testing.assert_array_equal(again.footholds, plan.footholds)


def test_a_plan_on_a_user_terrain_plots_its_own_no_step_rule(shipped_plan):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    problem = planner.load_problem(FLAT)
    plain = fronts(shipped_plan("flat"))[:, 0]
    a, b = plain[1] - 0.05, plain[1] + 0.05
    plan = planner.solve(dataclasses.replace(problem, terrain=ExtraNoStep(problem.terrain, (a, b))))
    fig = plan.plot()
    spans = [p for p in fig.axes[0].patches if p.get_label() == "no-step zone"]
    assert len(spans) == 1
    x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
    assert a - 0.02 < x0 <= a + 0.02 and b - 0.02 <= x1 < b + 0.02   # the band, to the sampling
    plt.close(fig)
