"""The certificate's integrator (planner.certify.rk): its tableau against the order conditions,
and the integration, dense output, events and evaluation cap against closed forms (and against
scipy's DOP853 as an independent reference)."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest

from planner.certify import rk
from planner.certify.rk import Event, TooManyEvaluations, integrate


# -- the tableau -------------------------------------------------------------------------------
@lru_cache(maxsize=None)
def trees(order: int) -> tuple:
    """Rooted trees with ``order`` nodes, each a sorted tuple of its subtrees."""
    if order == 1:
        return ((),)
    out = set()

    def grow(left: int, smallest: tuple, children: tuple) -> None:
        if left == 0:
            out.add(tuple(sorted(children)))
            return
        for k in range(1, left + 1):
            for sub in trees(k):
                if (k, sub) >= smallest:
                    grow(left - k, (k, sub), children + (sub,))

    grow(order - 1, (0, ()), ())
    return tuple(sorted(out))


def nodes(tree: tuple) -> int:
    return 1 + sum(nodes(s) for s in tree)


def density(tree: tuple) -> float:
    return nodes(tree) * math.prod(density(s) for s in tree)


def stage_weights(tree: tuple, a: np.ndarray) -> np.ndarray:
    """Phi_i of ``tree`` at every stage: the product over subtrees of A @ Phi(subtree)."""
    v = np.ones(a.shape[0])
    for sub in tree:
        v = v * (a @ stage_weights(sub, a))
    return v


def order_residual(weights: np.ndarray, order: int, theta: float = 1.0) -> float:
    """Largest |sum_i w_i Phi_i(t) - theta^|t| / gamma(t)| over the trees up to ``order``."""
    return max(abs(weights @ stage_weights(t, rk.A) - theta ** nodes(t) / density(t))
               for p in range(1, order + 1) for t in trees(p))


def test_the_number_of_rooted_trees():
    assert [len(trees(p)) for p in range(1, 9)] == [1, 1, 2, 4, 9, 20, 48, 115]


def test_the_nodes_are_the_row_sums():
    assert np.max(np.abs(rk.A.sum(axis=1) - rk.C)) < 1e-15
    assert np.all(np.triu(rk.A) == 0.0)          # explicit


def test_the_weights_are_of_order_8_and_not_9():
    assert order_residual(rk.B, 8) < 1e-14
    assert order_residual(rk.B, 9) > 1e-6


def test_the_error_estimators_are_of_order_5_and_3():
    assert order_residual(rk.B - rk.E5, 5) < 1e-14
    assert order_residual(rk.B - rk.E5, 6) > 1e-6
    assert order_residual(rk.B - rk.E3, 3) < 1e-14
    assert order_residual(rk.B - rk.E3, 4) > 1e-6
    assert np.all((rk.B - rk.E3)[[i for i in range(16) if i not in (0, 8, 11)]] == 0.0)


def dense_weights(theta: float) -> np.ndarray:
    """The dense output's weights: y(theta) - y0 = h sum_i w_i(theta) k_i."""
    e1, e13 = np.eye(16)[0], np.eye(16)[12]
    r = np.stack([np.zeros(16), rk.B, e1 - rk.B, 2.0 * rk.B - e1 - e13, *rk.D])
    return rk._nested(r[None, :, :], theta, 1.0 - theta)[0]


@pytest.mark.parametrize("theta", [0.0, 0.1, 0.37, 0.5, 0.9, 1.0])
def test_the_dense_output_is_of_order_7(theta):
    assert order_residual(dense_weights(theta), 7, theta) < 1e-14
    if 0.0 < theta < 1.0:
        assert order_residual(dense_weights(theta), 8, theta) > 1e-7
    assert np.max(np.abs(dense_weights(1.0) - rk.B)) < 1e-12


def fixed_step(f, y0, t_end: float, steps: int) -> np.ndarray:
    """The tableau's 12 stages and 8th-order weights at a fixed step (no error control)."""
    h, y, t = t_end / steps, np.array(y0, float), 0.0
    for _ in range(steps):
        k = np.zeros((12, y.size))
        for i in range(12):
            k[i] = f(t + rk.C[i] * h, y + h * (rk.A[i, :i] @ k[:i]))
        y, t = y + h * (rk.B[:12] @ k), t + h
    return y


def test_observed_order_of_convergence_is_8():
    f = lambda _t, y: np.array([y[1], -y[0]])                      # noqa: E731
    errs = [abs(fixed_step(f, [1.0, 0.0], 4.0, n)[0] - math.cos(4.0)) for n in (4, 8)]
    assert 7.5 < math.log2(errs[0] / errs[1]) < 8.6


# -- the integration ---------------------------------------------------------------------------
def oscillator(_t, y):
    return [y[1], -y[0]]


@pytest.mark.parametrize("rtol", [1e-6, 1e-9, 1e-11])
def test_harmonic_oscillator_at_the_knots_and_between(rtol):
    sol = integrate(oscillator, 0.0, [1.0, 0.0], 10.0, rtol, 0.1 * rtol)
    assert sol.status == "end" and sol.t[-1] == 10.0 and sol.event is None
    assert np.max(np.abs(sol.y[:, 0] - np.cos(sol.t))) < 10 * rtol
    assert np.max(np.abs(sol.y[:, 1] + np.sin(sol.t))) < 10 * rtol
    t = np.linspace(0.0, 10.0, 2001)
    y = sol.sol(t)
    assert y.shape == (2, t.size)
    assert np.max(np.abs(y[0] - np.cos(t))) < 30 * rtol
    assert np.max(np.abs(y[1] + np.sin(t))) < 30 * rtol
    np.testing.assert_array_equal(sol.sol(sol.t[:-1]).T, sol.y[:-1])  # exact at a piece's start


def test_the_dense_output_between_knots_is_of_order_7():
    """On one step of size h, the interpolant's error in the middle falls as h^8."""
    errs = []
    for h in (0.4, 0.2):
        sol = integrate(lambda _t, y: y, 0.0, [1.0], h, 1.0, 1.0)   # loose: one step
        assert sol.steps == 1
        errs.append(abs(sol.sol(0.5 * h)[0] - math.exp(0.5 * h)))
    assert 7.0 < math.log2(errs[0] / errs[1]) < 9.0


def test_exponential_and_a_scalar_time():
    sol = integrate(lambda _t, y: [-2.0 * y[0]], 0.0, [3.0], 5.0, 1e-10, 1e-14)
    assert abs(sol.y[-1, 0] - 3.0 * math.exp(-10.0)) < 1e-12
    assert sol.sol(1.25).shape == (1,)
    assert abs(sol.sol(1.25)[0] - 3.0 * math.exp(-2.5)) < 1e-10 * 3.0


def test_work_grows_as_the_eighth_root_of_the_tolerance():
    coarse = integrate(oscillator, 0.0, [1.0, 0.0], 20.0, 1e-5, 1e-5)
    fine = integrate(oscillator, 0.0, [1.0, 0.0], 20.0, 1e-13, 1e-13)
    ratio = fine.steps / coarse.steps
    assert 10 ** (8 / 8) / 2 < ratio < 10 ** (8 / 8) * 2          # 1e8 tighter: ~10x the steps


def test_evaluations_are_counted_per_stage():
    calls = []

    def f(t, y):
        calls.append(t)
        return [y[1], -y[0]]

    sol = integrate(f, 0.0, [1.0, 0.0], 3.0, 1e-8, 1e-8)
    assert sol.evaluations == len(calls) == 2 + 15 * sol.steps + 11 * sol.rejected


# -- events ------------------------------------------------------------------------------------
def test_an_event_ends_the_integration_where_it_is_crossed():
    """cos t falls through 0.5 at pi/3; the knots end there, the state is the event's."""
    ev = Event(lambda _t, y: y[0] - 0.5, -1.0)
    sol = integrate(oscillator, 0.0, [1.0, 0.0], 10.0, 1e-11, 1e-12, events=(ev,))
    assert sol.status == "event" and sol.event == 0
    assert abs(sol.t_event - math.pi / 3) < 1e-11
    assert sol.t[-1] == sol.t_event
    np.testing.assert_allclose(sol.y_event, [0.5, -math.sin(math.pi / 3)], atol=1e-11)
    np.testing.assert_array_equal(sol.y[-1], sol.y_event)
    assert abs(ev.fun(sol.t_event, sol.y_event)) < 1e-14     # located to rounding


def test_an_event_only_in_its_direction_and_the_first_one_crossed():
    up = Event(lambda _t, y: y[0] - 0.5, 1.0)           # cos t rises through 0.5 at 5 pi / 3
    stall = Event(lambda _t, y: y[1], 1.0)              # -sin t rises through 0 at pi
    sol = integrate(oscillator, 0.0, [1.0, 0.0], 10.0, 1e-11, 1e-12, events=(up, stall))
    assert sol.event == 1 and abs(sol.t_event - math.pi) < 1e-11
    sol = integrate(oscillator, 0.0, [1.0, 0.0], 10.0, 1e-11, 1e-12, events=(up,))
    assert sol.event == 0 and abs(sol.t_event - 5 * math.pi / 3) < 1e-10   # global error


def test_an_event_never_crossed_reaches_the_end():
    ev = Event(lambda _t, y: y[0] - 2.0, 0.0)
    sol = integrate(oscillator, 0.0, [1.0, 0.0], 7.0, 1e-9, 1e-9, events=(ev,))
    assert sol.status == "end" and sol.t_event is None and sol.t[-1] == 7.0


def test_event_in_a_step_much_longer_than_its_time():
    """x' = 1: one step spans the whole interval; the event at 0.3 is found on the dense
    output to a few ulps."""
    ev = Event(lambda _t, y: y[0] - 0.3, 1.0)
    sol = integrate(lambda _t, y: [1.0], 0.0, [0.0], 100.0, 1e-11, 1e-12, events=(ev,))
    assert sol.event == 0 and abs(sol.t_event - 0.3) <= 4 * np.finfo(float).eps
    assert sol.y_event[0] >= 0.3 - 1e-16


# -- limits ------------------------------------------------------------------------------------
def test_the_evaluation_cap_raises_before_exceeding_it():
    calls = [0]

    def f(_t, y):
        calls[0] += 1
        return [y[1], -y[0]]

    with pytest.raises(TooManyEvaluations) as info:
        integrate(f, 0.0, [1.0, 0.0], 1e3, 1e-11, 1e-12, max_evaluations=50)
    assert calls[0] == 50 and info.value.evaluations == 50


def test_a_right_hand_side_without_a_value_fails():
    sol = integrate(lambda _t, y: [math.nan], 0.0, [1.0], 1.0, 1e-9, 1e-9)
    assert sol.status == "failed" and "rounding" in sol.message


def test_it_runs_forward_only():
    with pytest.raises(ValueError):
        integrate(oscillator, 1.0, [1.0, 0.0], 0.0, 1e-9, 1e-9)


# -- against scipy's DOP853, an independent implementation -------------------------------------
def test_a_nonlinear_problem_against_scipy():
    integrate_ref = pytest.importorskip("scipy.integrate").solve_ivp

    def pendulum(_t, y):
        return [y[1], -9.81 * math.sin(y[0]) - 0.1 * y[1]]

    mine = integrate(pendulum, 0.0, [2.5, 0.0], 8.0, 1e-11, 1e-12)
    ref = integrate_ref(pendulum, (0.0, 8.0), [2.5, 0.0], method="DOP853", rtol=1e-13,
                        atol=1e-14, dense_output=True)
    t = np.linspace(0.0, 8.0, 801)
    assert np.max(np.abs(mine.sol(t) - ref.sol(t))) < 1e-8
