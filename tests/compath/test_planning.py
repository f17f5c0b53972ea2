"""The minimum-length CoM path end to end: reference problems, random terrain, max_d2z."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.compath.corridor import segment_check
from planner.compath.planning import plan_com_path
from planner.errors import InfeasibleError, SpecError
from planner.geometry.path import ComPath
from planner.geometry.terrain import Terrain
from planner.spec.loader import ComPathSpec, Waypoint, load_problem


# -- reference problems --------------------------------------------------------------------------
def test_flat_terrain_level_headings_give_the_straight_line(robot, certified):
    flat = Terrain([[-1.0, 0.0], [0.0, 0.0], [2.0, 0.0]])
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(0.6, 0.0), Waypoint(1.8, 0.0, 0.95)),
                       z_samples=41, max_d2z=None)
    plan = plan_com_path(flat, robot(0.85, 1.10), spec)
    assert plan.waypoint_z == pytest.approx((0.95, 0.95), abs=1e-9)
    assert plan.length == pytest.approx(2.6, abs=1e-9)
    assert all(c.kind == "line" for c in plan.curves)
    xs = np.linspace(-0.8, 1.8, 101)
    np.testing.assert_allclose(plan.path.height(xs), 0.95, atol=1e-9)
    certified(plan, flat, 0.85, 1.10)


@pytest.mark.parametrize("method", ["family", "nlp"])
def test_step_terrain_path_rises_inside_the_corridor(method, step_terrain, robot, step_spec,
                                                     certified, samples):
    c_min, c_max = 0.88, 1.05
    plan = plan_com_path(step_terrain, robot(c_min, c_max), step_spec(), method=method,
                         samples_per_piece=samples)
    certified(plan, step_terrain, c_min, c_max)
    z = plan.path.height(np.array([-0.8, 0.15, 0.35, 1.8]))
    assert z[2] >= 0.15 + c_min - 1e-12       # over the step the CoM is lifted
    assert z[1] <= c_max + 1e-12              # before it, it stays under the low ceiling
    assert plan.path.height(1.8) == pytest.approx(1.10, abs=1e-12)
    if method == "family":
        assert plan.method_used == "family" and plan.nlp_length is None
    else:
        assert plan.nlp_status == "Solve_Succeeded" and plan.method_used == "nlp"
        assert plan.nlp_length <= plan.family_length + 1e-9
        assert plan.length == pytest.approx(plan.nlp_length, abs=1e-12)


def test_waypoint_heights_are_reported_per_waypoint(step_terrain, robot, step_spec):
    plan = plan_com_path(step_terrain, robot(0.88, 1.05), step_spec(11))
    assert len(plan.waypoint_z) == 3 and plan.waypoint_z[-1] == 1.10
    for x, z in zip((-0.2, 0.6, 1.8), plan.waypoint_z):
        g = step_terrain.height(x)
        assert g + 0.88 - 1e-12 <= z <= g + 1.05 + 1e-12
    assert set(plan.seconds) >= {"total", "family", "nlp"}


# The fixtures used here are stateless factories, so sharing them across examples is safe.
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 10_000))
def test_random_rough_terrain_plans_are_certified(robot, certified, samples, seed):
    rng = np.random.default_rng(seed)
    xs = np.linspace(-1.0, 3.0, 25)
    zs = np.cumsum(rng.normal(0.0, 0.02, xs.size))
    terrain = Terrain(np.column_stack([xs, zs]))
    h = lambda x: float(terrain.height(x))  # noqa: E731
    wps = tuple(Waypoint(x, 0.0) for x in (0.0, 0.9, 1.8)) + (Waypoint(2.7, 0.0, h(2.7) + 0.95),)
    spec = ComPathSpec(Waypoint(-0.9, 0.0, h(-0.9) + 0.95), wps, z_samples=9, max_d2z=None)
    try:
        plan = plan_com_path(terrain, robot(0.85, 1.10), spec, samples_per_piece=samples)
    except InfeasibleError as exc:
        assert "com_path.waypoints[" in str(exc)
        return
    certified(plan, terrain, 0.85, 1.10)
    assert plan.length <= plan.family_length + 1e-9
    for curve in plan.curves:
        assert segment_check(curve, terrain, 0.85, 1.10).ok


# -- com_path.max_d2z: a bound on the path's |d2z/dx2| -------------------------------------------
def max_abs_d2z(path: ComPath, n: int = 2000) -> float:
    _, _, d2z = path.derivatives(np.linspace(*path.x_range, n))
    return float(np.max(np.abs(d2z)))


@pytest.mark.parametrize("method", ["family", "nlp"])
def test_max_d2z_bounds_the_bend_on_paper_fig5a(method, fig5a, certified):
    problem = load_problem(fig5a)
    c_min, c_max = problem.robot.com_offset
    free = plan_com_path(problem.terrain, problem.robot, problem.com_path, method=method)
    bounded_spec = dataclasses.replace(problem.com_path, max_d2z=3.0)
    plan = plan_com_path(problem.terrain, problem.robot, bounded_spec, method=method)
    assert max_abs_d2z(free.path) > 3.0                     # the bound is active here
    assert max_abs_d2z(plan.path) <= 3.0 + 1e-6
    certified(plan, problem.terrain, c_min, c_max)          # corridor and x-monotone
    assert plan.length >= free.length - 1e-12
    if method == "nlp":
        assert plan.method_used == "nlp", plan.nlp_status
        assert plan.nlp_length <= plan.family_length + 1e-12
    rejected = [m for m in plan.family if not m.accepted and "bends too sharply" in m.reason]
    assert rejected and all("com_path.max_d2z" in m.reason for m in rejected)


def test_max_d2z_none_changes_nothing(fig5a):
    problem = load_problem(fig5a)
    spec = dataclasses.replace(problem.com_path, max_d2z=None)
    a = plan_com_path(problem.terrain, problem.robot, problem.com_path)
    b = plan_com_path(problem.terrain, problem.robot, spec)
    assert a.waypoint_z == b.waypoint_z and a.length == b.length
    assert [m.reason for m in a.family] == [m.reason for m in b.family]


def test_max_d2z_spec_round_trip_and_mistakes(fig5a):
    raw = load_problem(fig5a).to_dict()
    assert raw["com_path"]["max_d2z"] is None          # the paper's rule, written explicitly
    raw["com_path"].pop("max_d2z")
    assert load_problem(raw).com_path.max_d2z == "auto"   # the default
    raw["com_path"]["max_d2z"] = 3.0
    p = load_problem(raw)
    assert p.com_path.max_d2z == 3.0
    d = p.to_dict()
    assert d["com_path"]["max_d2z"] == 3.0
    assert load_problem(d) == p
    assert load_problem(yaml.safe_load(yaml.safe_dump(d))) == p
    for bad in (0.0, -1.0, math.inf, "steep", True):
        raw["com_path"]["max_d2z"] = bad
        with pytest.raises(SpecError) as info:
            load_problem(raw)
        assert info.value.field == "com_path.max_d2z"
