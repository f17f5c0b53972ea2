"""The minimum-length CoM path: corridor, monotonicity, family vs NLP, infeasibility."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.errors import InfeasibleError, SpecError
from planner.geometry.ogh import hermite_curve
from planner.geometry.path import ComPath
from planner.compath.planning import (CORRIDOR_TOL, batch_length, batch_margin, build_path_nlp,
                                   corridor_margin, plan_com_path, segment_check)
from planner.spec.loader import ComPathSpec, Robot, Waypoint, load_problem
from planner.geometry.terrain import Terrain

SAMPLES = 16          # NLP corridor samples per piece used below
STEP = Terrain([[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]])


def robot(c_min: float, c_max: float) -> Robot:
    return Robot(com_offset=(c_min, c_max), step_length=(0.15, 0.40))


def dense_margin(path: ComPath, terrain: Terrain, c_min: float, c_max: float, n: int) -> float:
    """Corridor margin [m] over ``n`` samples per piece plus every terrain vertex."""
    s = np.linspace(0.0, 1.0, n + 1)
    pts = np.concatenate([path.point(i, s) for i in range(path.n_segments)])
    x0, x1 = path.x_range
    vx = terrain.vertices_x[(terrain.vertices_x >= x0) & (terrain.vertices_x <= x1)]
    idx, sv = path.locate(vx)
    pts = np.concatenate([pts, path.point(idx, sv).reshape(-1, 2)])
    ground = terrain.height(pts[:, 0])
    return float(np.min(np.minimum(pts[:, 1] - ground - c_min, ground + c_max - pts[:, 1])))


def assert_certified(plan, terrain, c_min, c_max):
    path = plan.path
    assert path.min_dx_ds(10 * SAMPLES) > 0.0
    assert dense_margin(path, terrain, c_min, c_max, 10 * SAMPLES) >= -CORRIDOR_TOL
    cert = plan.verify(terrain)
    assert cert["ok"], cert


# -- reference problems --------------------------------------------------------------------------
def test_flat_terrain_level_headings_give_the_straight_line():
    flat = Terrain([[-1.0, 0.0], [0.0, 0.0], [2.0, 0.0]])
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(0.6, 0.0), Waypoint(1.8, 0.0, 0.95)),
                       z_samples=41)
    plan = plan_com_path(flat, robot(0.85, 1.10), spec)
    assert plan.waypoint_z == pytest.approx((0.95, 0.95), abs=1e-9)
    assert plan.length == pytest.approx(2.6, abs=1e-9)
    assert all(c.kind == "line" for c in plan.curves)
    xs = np.linspace(-0.8, 1.8, 101)
    np.testing.assert_allclose(plan.path.height(xs), 0.95, atol=1e-9)
    assert_certified(plan, flat, 0.85, 1.10)


def step_spec(z_samples: int = 21) -> ComPathSpec:
    return ComPathSpec(Waypoint(-0.8, 0.0, 0.95),
                       (Waypoint(-0.2, 0.0), Waypoint(0.6, 0.0), Waypoint(1.8, 0.0, 1.10)),
                       z_samples=z_samples)


@pytest.mark.parametrize("method", ["family", "nlp"])
def test_step_terrain_path_rises_inside_the_corridor(method):
    c_min, c_max = 0.88, 1.05
    plan = plan_com_path(STEP, robot(c_min, c_max), step_spec(), method=method,
                         samples_per_piece=SAMPLES)
    assert_certified(plan, STEP, c_min, c_max)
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


def test_plan_is_no_longer_than_any_accepted_family_combination():
    plan = plan_com_path(STEP, robot(0.88, 1.05), step_spec(11))
    by_segment: dict = {}
    for m in plan.family:
        if m.accepted:
            by_segment.setdefault(m.segment, {})[(m.z0, m.z1)] = m.length
    assert set(by_segment) == {0, 1, 2}
    totals = []
    for (a, b), la in by_segment[0].items():
        for (b2, c), lb in by_segment[1].items():
            if b2 == b and (c, 1.10) in by_segment[2]:
                totals.append(la + lb + by_segment[2][c, 1.10])
    assert totals
    assert plan.family_length == pytest.approx(min(totals), abs=1e-10)
    assert plan.family_length <= min(totals) + 1e-10
    assert plan.length <= plan.family_length + 1e-9
    rejected = [m for m in plan.family if not m.accepted]
    assert rejected and all("corridor" in m.reason or "folds" in m.reason for m in rejected)


def test_waypoint_heights_are_reported_per_waypoint():
    plan = plan_com_path(STEP, robot(0.88, 1.05), step_spec(11))
    assert len(plan.waypoint_z) == 3 and plan.waypoint_z[-1] == 1.10
    for x, z in zip((-0.2, 0.6, 1.8), plan.waypoint_z):
        g = STEP.height(x)
        assert g + 0.88 - 1e-12 <= z <= g + 1.05 + 1e-12
    assert set(plan.seconds) >= {"total", "family", "nlp"}


# -- infeasibility -------------------------------------------------------------------------------
def test_too_narrow_corridor_names_the_waypoint():
    with pytest.raises(InfeasibleError) as info:
        plan_com_path(STEP, robot(0.9, 1.0), step_spec())
    message = str(info.value)
    assert "com_path.waypoints[1]" in message and "x=0.6" in message
    assert "leaves the corridor by" in message
    assert info.value.reasons["miss"] > 0


def test_fixed_height_outside_the_corridor_is_infeasible():
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(1.8, 0.0, 1.5),), z_samples=5)
    with pytest.raises(InfeasibleError, match=r"com_path.waypoints\[0\] \(x=1.8 m\).*outside"):
        plan_com_path(STEP, robot(0.85, 1.10), spec)


def test_backward_headings_fold_back():
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(0.0, 2.5, 0.95),), z_samples=5)
    with pytest.raises(InfeasibleError, match="folds back"):
        plan_com_path(STEP, robot(0.85, 1.10), spec)


# -- the checks themselves -----------------------------------------------------------------------
def test_exact_margin_matches_dense_sampling():
    curve = hermite_curve((-0.8, 0.95), (0.6, 1.06), 0.0, 0.0)
    path = curve.to_path()
    exact, where = corridor_margin(path, STEP, 0.88, 1.05)
    dense = dense_margin(path, STEP, 0.88, 1.05, 20000)
    assert exact <= dense + 1e-15
    assert exact == pytest.approx(dense, abs=1e-8)
    assert STEP.vertices_x.min() <= where <= 0.6


def test_batch_margin_matches_the_path_certificate():
    curves = [hermite_curve((-0.8, 0.95), (0.6, z), h0, h1)
              for z in (0.9, 1.0, 1.06, 1.1) for h0, h1 in ((0.0, 0.0), (0.2, -0.1))]
    assert len({c.n_pieces for c in curves}) > 1
    for n in {c.n_pieces for c in curves}:
        group = [c for c in curves if c.n_pieces == n]
        coeffs = np.stack([np.stack([s.coefficients() for s in c.segments]) for c in group])
        margin, where = batch_margin(coeffs, STEP, 0.88, 1.05)
        for curve, m, x in zip(group, margin, where):
            exact, x_exact = corridor_margin(curve.to_path(), STEP, 0.88, 1.05)
            assert m == pytest.approx(exact, abs=1e-12)
            assert x == pytest.approx(x_exact, abs=1e-9)
            assert segment_check(curve, STEP, 0.88, 1.05).margin == pytest.approx(exact, abs=1e-12)
        np.testing.assert_allclose(batch_length(coeffs), [c.arc_length() for c in group],
                                   rtol=1e-12)


def test_nlp_objective_is_the_arc_length_at_the_warm_start():
    from planner.compath.planning import _chain, _curves_at, _structure, _vertex_start
    spec = step_spec()
    chain = _chain(STEP, robot(0.88, 1.05), spec)
    z = [0.95, 0.99, 1.05, 1.10]
    curves = _curves_at(chain, z)
    structure = _structure(curves, STEP)
    nlp = build_path_nlp(chain, STEP, 0.88, 1.05, structure, SAMPLES)
    x0 = np.array([z[i] for i in chain.free] + _vertex_start(structure, curves))
    assert float(nlp.objective(x0)) == pytest.approx(sum(c.arc_length() for c in curves),
                                                     rel=1e-10)
    g = np.array(nlp.constraints(x0)).ravel()
    assert np.all(g >= nlp.lbg - 1e-9) and np.all(g <= nlp.ubg + 1e-9)   # warm start feasible
    # the objective's gradient matches central finite differences
    import casadi as ca
    xs = ca.SX.sym("x", x0.size)
    grad = ca.Function("df", [xs], [ca.gradient(nlp.objective(xs), xs)])
    h = 1e-6
    for k in range(len(chain.free)):
        e = np.zeros_like(x0)
        e[k] = h
        fd = (float(nlp.objective(x0 + e)) - float(nlp.objective(x0 - e))) / (2 * h)
        assert float(grad(x0)[k]) == pytest.approx(fd, rel=1e-6, abs=1e-9)


@settings(max_examples=6, deadline=None)
@given(st.integers(0, 10_000))
def test_random_rough_terrain_plans_are_certified(seed):
    rng = np.random.default_rng(seed)
    xs = np.linspace(-1.0, 3.0, 25)
    zs = np.cumsum(rng.normal(0.0, 0.02, xs.size))
    terrain = Terrain(np.column_stack([xs, zs]))
    h = lambda x: float(terrain.height(x))  # noqa: E731
    wps = tuple(Waypoint(x, 0.0) for x in (0.0, 0.9, 1.8)) + (Waypoint(2.7, 0.0, h(2.7) + 0.95),)
    spec = ComPathSpec(Waypoint(-0.9, 0.0, h(-0.9) + 0.95), wps, z_samples=9)
    try:
        plan = plan_com_path(terrain, robot(0.85, 1.10), spec, samples_per_piece=SAMPLES)
    except InfeasibleError as exc:
        assert "com_path.waypoints[" in str(exc)
        return
    assert_certified(plan, terrain, 0.85, 1.10)
    assert plan.length <= plan.family_length + 1e-9
    for curve in plan.curves:
        assert segment_check(curve, terrain, 0.85, 1.10).ok


# -- com_path.max_d2z: a bound on the path's |d2z/dx2| -------------------------------------------
FIG5A = Path(__file__).parent.parent / "problems" / "paper_fig5a.yaml"


def max_abs_d2z(path: ComPath, n: int = 2000) -> float:
    _, _, d2z = path.derivatives(np.linspace(*path.x_range, n))
    return float(np.max(np.abs(d2z)))


@pytest.mark.parametrize("method", ["family", "nlp"])
def test_max_d2z_bounds_the_bend_on_paper_fig5a(method):
    problem = load_problem(FIG5A)
    c_min, c_max = problem.robot.com_offset
    free = plan_com_path(problem.terrain, problem.robot, problem.com_path, method=method)
    bounded_spec = dataclasses.replace(problem.com_path, max_d2z=3.0)
    plan = plan_com_path(problem.terrain, problem.robot, bounded_spec, method=method)
    assert max_abs_d2z(free.path) > 3.0                     # the bound is active here
    assert max_abs_d2z(plan.path) <= 3.0 + 1e-6
    assert_certified(plan, problem.terrain, c_min, c_max)   # corridor and x-monotone
    assert plan.length >= free.length - 1e-12
    if method == "nlp":
        assert plan.method_used == "nlp", plan.nlp_status
        assert plan.nlp_length <= plan.family_length + 1e-12
    rejected = [m for m in plan.family if not m.accepted and "bends too sharply" in m.reason]
    assert rejected and all("com_path.max_d2z" in m.reason for m in rejected)


def test_max_d2z_none_changes_nothing():
    problem = load_problem(FIG5A)
    spec = dataclasses.replace(problem.com_path, max_d2z=None)
    a = plan_com_path(problem.terrain, problem.robot, problem.com_path)
    b = plan_com_path(problem.terrain, problem.robot, spec)
    assert a.waypoint_z == b.waypoint_z and a.length == b.length
    assert [m.reason for m in a.family] == [m.reason for m in b.family]


def test_impossible_max_d2z_names_the_field():
    spec = dataclasses.replace(step_spec(), max_d2z=1e-4)
    with pytest.raises(InfeasibleError, match=r"com_path\.max_d2z") as info:
        plan_com_path(STEP, robot(0.88, 1.05), spec)
    assert "com_path.waypoints[" in str(info.value)
    assert info.value.reasons["max_d2z"] == 1e-4


def test_max_d2z_spec_round_trip_and_mistakes():
    raw = load_problem(FIG5A).to_dict()
    assert "max_d2z" not in raw["com_path"]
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
