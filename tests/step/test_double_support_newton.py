"""The replanner's double-support solver (Newton, the Jacobian by differences at every iterate
in the iterate's own propagation) against the planners' (Broyden's update between
differences): the same verdicts, touchdowns, lift-offs and costs to the solver's tolerances,
on grid windows and single steps, at several velocities; its interpolant of fixed curves
against interpolate_exact; an unknown solver name is refused."""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

import planner
import planner.phase.double_support as pds
from planner.phase.curves import interpolate_exact, propagate_exact, sigma_of_x
from planner.phase.double_support_newton import Interpolant
from planner.planners.replan import replanner_of
from planner.problems import PROBLEMS_DIR
from planner.step.landscape import cost_landscape


@lru_cache(maxsize=None)
def _plan(name: str):
    problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
    return planner.solve(replace(problem, gait=replace(problem.gait, double_support=0.1)))


def _both(plan, back, feet, v1, v2, slopes=None):
    model = replanner_of(plan).model
    out = {}
    for solver in ("broyden", "newton"):
        out[solver] = cost_landscape(plan.path, back, feet, v1, v2,
                                     replace(model, double_support_solver=solver),
                                     front_slopes=slopes)
    return out["broyden"], out["newton"]


def _agree(a, b):
    np.testing.assert_array_equal(a.reason, b.reason)
    assert a.feasible.any()
    for x, y in ((a.support.x_td, b.support.x_td), (a.support.x_lo, b.support.x_lo)):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-10)
    np.testing.assert_allclose(b.cost, a.cost, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.support.t_td, a.support.t_td, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["rough", "stairs"])
@pytest.mark.parametrize("scale", [0.85, 1.0, 1.15])
def test_grid_window_same_as_broyden(name, scale):
    plan = _plan(name)
    rp = replanner_of(plan)
    stance = 1
    back = plan.footholds[stance]
    feet, slopes = rp.window(float(back[0]))
    v1 = plan.steps[stance].v_back * scale
    _agree(*_both(plan, back, feet, v1, np.full(len(feet), v1), slopes))


@pytest.mark.parametrize("scale", [0.8, 0.9, 1.0, 1.1])
def test_single_steps_same_as_broyden_in_fewer_propagations(propagations, scale):
    plan = _plan("rough")
    calls = propagations
    model = replanner_of(plan).model
    fewer = feasible = 0
    for step in plan.steps[:4]:
        lands, counts = [], []
        for solver in ("broyden", "newton"):
            calls[0] = 0
            lands.append(cost_landscape(plan.path, step.back, step.front[None],
                                        step.v_back * scale, step.v_front,
                                        replace(model, double_support_solver=solver)))
            counts.append(calls[0])
        if not lands[0].feasible[0]:
            assert not lands[1].feasible[0]
            continue
        _agree(*lands)
        feasible += 1
        fewer += counts[1] < counts[0]
    assert feasible >= 2 and fewer == feasible


def test_interpolant_is_interpolate_exact():
    plan = _plan("rough")
    feet = plan.footholds[:4]
    curves = propagate_exact(plan.path, feet, np.full(4, 1.0), feet[:, 0] + 0.3)
    rng = np.random.default_rng(3)
    at = Interpolant(curves, curves.w)
    rows = np.array([0, 1, 2, 3, 2, 0])
    lo, hi = curves.sigma[rows, 0], curves.sigma[rows, -1]
    sigma = lo + rng.uniform(0, 1, len(rows)) * (hi - lo)
    sigma[-1] = hi[-1]                          # an end node
    want = interpolate_exact(curves.take(rows), curves.w[rows], sigma)
    np.testing.assert_allclose(at(rows, sigma), want, rtol=1e-15, atol=0)


def test_unknown_solver_is_refused():
    plan = _plan("flat")
    with pytest.raises(ValueError, match="double_support_solver"):
        replace(replanner_of(plan).model, double_support_solver="secant")


def test_lean_propagation_is_the_full_one():
    plan = _plan("rough")
    steps = plan.steps[:4]
    back = np.array([s.back for s in steps])
    front = np.array([s.front for s in steps])
    a = sigma_of_x(plan.path, np.array([s.double_support.x_td for s in steps]))
    b = sigma_of_x(plan.path, np.array([s.double_support.x_lo for s in steps]))
    w = np.array([s.transition.xdot for s in steps]) ** 2
    full = pds.propagate_double(plan.path, back, front, w, a, b)
    lean = pds.propagate_double(plan.path, back, front, w, a, b, lean=True)
    for x, y in ((full.x_td, lean.x_td), (full.x_lo, lean.x_lo), (full.curve.w, lean.curve.w),
                 (full.curve.t, lean.curve.t), (full.share, lean.share)):
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(lean.x_td, [s.double_support.x_td for s in steps], atol=1e-12)


def test_halvings_are_the_fewest_that_keep_the_bounds():
    from planner.phase.double_support_newton import MAX_HALVINGS, halvings
    rng = np.random.default_rng(7)
    n = 2000
    lo = rng.uniform(0.0, 0.3, n)
    hi = lo + rng.uniform(0.5, 1.0, n)
    ra = lo + rng.uniform(0.0, 0.2, n)
    rb = ra + rng.uniform(0.05, 0.3, n)
    rb = np.minimum(rb, hi)
    da, db = rng.normal(0, 0.5, n) * rng.choice([1e-3, 1, 10], n), rng.normal(0, 0.5, n)
    width = rb - ra
    got = halvings(ra, rb, da, db, lo, hi, width)

    def ok(s):
        na, nb = ra + s * da, rb + s * db
        return ~((na < lo) | (nb > hi) | (nb - na <= 0.02 * width))

    brute = np.ones(n)            # the planners' loop: halve each row until it keeps them
    for _ in range(MAX_HALVINGS):
        bad = ~ok(brute)
        brute = np.where(bad, 0.5 * brute, brute)
    assert (got < 1).any() and (got == 1).any()
    fine = ok(got)
    # the same scale except where rounding at a bound asks one halving more (then checked)
    assert np.mean(got == brute) > 0.99
    assert np.all((got == brute) | (got == 0.5 * brute) | ~fine)
    assert np.all(fine | (brute == 2.0 ** -MAX_HALVINGS))   # kept unless the planners' gave up


def test_a_singular_or_overflowing_system_stops_its_row():
    """A row whose 2x2 system is singular (or whose step overflows) makes no step and stops
    (``finished`` then judges it at its iterate); the other rows step as Newton's."""
    a, b = np.array([0.2, 0.2, 0.2]), np.array([0.8, 0.8, 0.8])
    stuck, rows = np.zeros(3, int), np.arange(3)
    big = np.finfo(float).max
    jac = (np.array([1.0, 0.0, 1e-300]), np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 1e-300]))
    left = pds.newton_move(a, b, stuck, rows, a.copy(), b.copy(), jac, np.array([0.01, 0.01, big]),
                           np.array([0.01, 0.01, big]), np.zeros(3), np.ones(3))
    assert list(left) == [0] and list(stuck) == [0, 4, 4]
    np.testing.assert_allclose(a, [0.19, 0.2, 0.2])
    np.testing.assert_allclose(b, [0.79, 0.8, 0.8])
