"""planner.phase.perturbation: the paper's Euler steps solved over a whole batch at once, against
the same steps taken one candidate at a time in plain floats (the paper's per-candidate series),
to 1e-12 of each curve's scale; the stops, singular nodes and their reasons the same; the rows
whose products fail stepped by the loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.model.dynamics import G
from planner.phase import perturbation
from planner.phase.curves import FOLDS, OK, SINGULAR, STOPS, phase_curve


def per_candidate(path, foot, v, x_to, steps):
    """One candidate's curve, step by step in Python floats, the path's geometry from
    ComPath.derivatives (another evaluation than the batch's)."""
    px, pz = float(foot[0]), float(foot[1])
    x = px + (x_to - px) * np.linspace(0.0, 1.0, steps + 1)
    z, dz, d2z = path.derivatives(x)
    dx = (x_to - px) / steps
    w = [v * v]
    for k in range(steps):
        lever = z[k] - pz - (x[k] - px) * dz[k]
        w.append(w[-1] + 2.0 * ((x[k] - px) * (d2z[k] * w[-1] + G) / lever) * dx)
    return np.array(w), z - pz - (x - px) * dz


def _batch(seed, n, lo, hi):
    rng = np.random.default_rng(seed)
    fx = rng.uniform(lo, hi, n)
    return np.column_stack([fx, rng.uniform(-0.05, 0.05, n)]), rng.uniform(0.1, 0.4, n)


def _check_against_per_candidate(path, feet, v, x_to, steps) -> int:
    """The batch's curves against each candidate's own series; how many turned invalid."""
    curves = phase_curve(path, feet, v, x_to, method="perturbation", steps=steps)
    invalid = 0
    for i in range(len(feet)):
        w, lever = per_candidate(path, feet[i], v, float(x_to[i]), steps)
        ok = np.cumprod((w > 0) & (lever > 0)).astype(bool)
        assert np.array_equal(curves.valid[i], ok)
        scale = np.max(np.abs(w[ok]))
        np.testing.assert_allclose(curves.w[i][ok], w[ok], rtol=0, atol=1e-12 * scale)
        assert np.all(np.isnan(curves.w[i][~ok]))
        invalid += not ok.all()
        if ok.all():
            assert curves.reason[i] == OK
        else:
            assert curves.reason[i] in (STOPS, SINGULAR, FOLDS)
    return invalid


@pytest.mark.parametrize("name", ["bump", "dip", "two_piece"])
@pytest.mark.parametrize("v", [1.0, 0.45])
def test_the_batch_is_the_per_candidate_series(curved_paths, name, v):
    path = curved_paths[name]
    x0, x1 = path.x_range
    feet, reach = _batch(3, 24, x0 + 0.45, x1 - 0.45)
    sign = np.where(np.arange(len(feet)) % 2 == 0, 1.0, -1.0)        # forward and backward
    _check_against_per_candidate(path, feet, v, feet[:, 0] + sign * reach, 400)


@pytest.mark.parametrize("v,steps", [(4.0, 4), (6.0, 4), (6.0, 8)])
def test_stops_where_the_per_candidate_series_stops(ogh, v, steps):
    """Fast on a tight concave arc (g'' = -4 1/m) with feet just below its apex and coarse
    steps: the Euler steps overshoot w through zero (reason STOPS)."""
    arc = ogh((-0.5, 1.0), (0.0, 2.0), (0.5, 1.0))
    rng = np.random.default_rng(int(v * 10))
    feet = np.column_stack([rng.uniform(-0.05, 0.05, 30), rng.uniform(1.40, 1.499, 30)])
    x_to = np.where(np.arange(30) % 2 == 0, 0.45, -0.45)
    invalid = _check_against_per_candidate(arc, feet, v, x_to, steps)
    assert invalid, "some curves must stop (else this shows nothing)"


def test_the_times_are_the_trapezoid_law_of_the_nodes(bump_path):
    feet, reach = _batch(5, 6, -0.1, 1.2)
    curves = phase_curve(bump_path, feet, 1.0, feet[:, 0] + reach, method="perturbation",
                         steps=300)
    for i in range(len(feet)):
        dx = reach[i] / 300
        inv = 1.0 / np.sqrt(curves.w[i])
        expected = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * dx)])
        np.testing.assert_allclose(curves.t[i], expected, rtol=1e-14, atol=1e-15)


def test_a_row_whose_products_overflow_is_stepped_by_the_loop(bump_path):
    feet, reach = _batch(7, 5, 0.0, 1.0)
    nodes = perturbation.euler_nodes(bump_path, feet, feet[:, 0] + reach, 200)
    nodes.lever[2, [40, 60]] = 1e-300    # two steps of 1e300 m/s^2: the products overflow
    nodes.d2z[2, [40, 60]] = 1.0
    w = perturbation.euler_w(nodes, feet[:, 0], np.ones(5))
    loop = perturbation.euler_loop(nodes.x, nodes.d2z, nodes.lever, feet[:, 0], np.ones(5),
                                   nodes.dx)
    assert not np.all(np.isfinite(loop[2]))
    assert np.array_equal(w[2], loop[2], equal_nan=True)     # the loop's own numbers
    for i in (0, 1, 3, 4):
        np.testing.assert_allclose(w[i], loop[i], rtol=1e-12, atol=0)


def test_one_step_and_zero_steps_of_length():
    from planner.geometry.hermite import HermiteSegment
    from planner.geometry.path import ComPath
    path = ComPath((HermiteSegment.make((-1.0, 1.0), (2.0, 1.0), (1.0, 0.0), (1.0, 0.0)),))
    one = phase_curve(path, (0.0, 0.0), 1.0, 0.3, method="perturbation", steps=1)
    # flat path: xdd = x G / h, zero at the foot: the one Euler step keeps w
    assert one.w.shape == (1, 2) and one.w[0, 1] == pytest.approx(1.0, abs=1e-15)
    many = phase_curve(path, (0.0, 0.0), 1.0, 0.3, method="perturbation", steps=2000)
    # LIPM on h = 1: w = v^2 + G x^2 / h, first order in the step
    assert many.w[0, -1] == pytest.approx(1.0 + G * 0.09, rel=2e-3)
    assert math.isfinite(many.t[0, -1]) and many.t[0, -1] > 0


@pytest.mark.parametrize("name", ["bump", "dip", "two_piece"])
def test_the_inverse_table_is_locate_to_1e_14(curved_paths, name):
    path = curved_paths[name]
    x0, x1 = path.x_range
    x = np.concatenate([np.random.default_rng(1).uniform(x0 - 0.1, x1 + 0.1, 5000),
                        np.asarray(path.x_breaks, float), [x0, x1]])
    table = perturbation.inverse_table(path)
    assert table is not None and perturbation.inverse_table(path) is table   # made once
    idx, s = table(x)
    ref_idx, ref_s = path.locate(x)
    # at a break the two may name either piece: the same point
    same = idx == ref_idx
    np.testing.assert_allclose(s[same], ref_s[same], rtol=0, atol=1e-14)
    np.testing.assert_allclose(path.point(idx, s), path.point(ref_idx, ref_s), rtol=0,
                               atol=1e-13)


def test_a_path_the_table_cannot_hold_is_located_by_the_path(two_piece_path, monkeypatch):
    monkeypatch.setattr(perturbation, "TABLE_TOLERANCE", -1.0)     # no table is good enough
    monkeypatch.setattr(perturbation, "MAX_CELLS", 512)
    monkeypatch.setattr(perturbation, "_TABLES", type(perturbation._TABLES)())
    assert perturbation.inverse_table(two_piece_path) is None
    x = np.linspace(-0.4, 1.4, 101)
    idx, s = perturbation.locate(two_piece_path, x)
    ref_idx, ref_s = two_piece_path.locate(x)
    assert np.array_equal(idx, ref_idx) and np.array_equal(s, ref_s)


@pytest.mark.parametrize("double_support", [0.0, 0.1])
def test_the_paper_methods_spec_under_either_double_support(double_support):
    """The bench's paper-methods spec pins double_support 0: the Euler method knows the instant
    switch only, and a spec asking it for 0.1 s is refused naming solver.phase (exit 2), the
    default the spec would otherwise take being 0.1 s on the way."""
    import copy

    from planner.bench.performance_iii import PAPER_METHODS_SPEC
    from planner.errors import SpecError
    from planner.planners import solve
    from planner.spec.loader import load_problem
    raw = copy.deepcopy(PAPER_METHODS_SPEC)
    raw["gait"]["double_support"] = double_support
    raw["solver"]["planner"] = "greedy"
    if double_support > 0:
        with pytest.raises(SpecError) as info:
            load_problem(raw)
        assert info.value.field == "solver.phase"
        return
    plan = solve(load_problem(raw))
    assert plan.steps and plan.verify().ok
