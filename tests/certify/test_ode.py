"""The certificate's integrator (planner.certify.ode, an adapter over scipy's DOP853): the
integration, its dense output, events, the evaluation cap and failures, against closed forms,
and the adapter's stacked polynomials against scipy's own evaluation of them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.certify import ode
from planner.certify.ode import Event, TooManyEvaluations, evaluate_many, integrate


def oscillator(_t, y):
    return [y[1], -y[0]]


def test_it_names_scipy():
    assert ode.METHOD == "scipy DOP853"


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
    np.testing.assert_allclose(sol.sol(sol.t).T, sol.y, rtol=0, atol=1e-15)


def test_the_stacked_polynomials_are_scipys_dense_output():
    """The adapter evaluates scipy's per-step polynomials itself (many legs at once): the same
    values as scipy's OdeSolution, to rounding, inside the steps and beyond the ends."""
    def pendulum(_t, y):
        return [y[1], -9.81 * math.sin(y[0]) - 0.1 * y[1]]

    mine = integrate(pendulum, 0.0, [2.5, 0.0], 8.0, 1e-10, 1e-12)
    ref = solve_ivp(pendulum, (0.0, 8.0), [2.5, 0.0], method="DOP853", rtol=1e-10, atol=1e-12,
                    dense_output=True)
    np.testing.assert_allclose(mine.t, ref.t, rtol=0, atol=0)
    t = np.linspace(0.0, 8.0, 1601)
    np.testing.assert_allclose(mine.sol(t), ref.sol(t), rtol=1e-13, atol=1e-13)


def test_the_dense_output_between_knots_is_of_order_7():
    """On one step of size h, the interpolant's error in the middle falls as h^8."""
    errs = []
    for h in (0.4, 0.2):
        sol = integrate(lambda _t, y: y, 0.0, [1.0], h, 1.0, 1.0)   # loose: one step
        assert len(sol.t) == 2
        errs.append(abs(sol.sol(0.5 * h)[0] - math.exp(0.5 * h)))
    assert 6.5 < math.log2(errs[0] / errs[1]) < 9.0


def test_exponential_and_a_scalar_time():
    sol = integrate(lambda _t, y: [-2.0 * y[0]], 0.0, [3.0], 5.0, 1e-10, 1e-14)
    assert abs(sol.y[-1, 0] - 3.0 * math.exp(-10.0)) < 1e-12
    assert sol.sol(1.25).shape == (1,)
    assert abs(sol.sol(1.25)[0] - 3.0 * math.exp(-2.5)) < 1e-10 * 3.0


def test_a_blow_up_against_its_closed_form():
    """y' = y^2, y(0) = 1: y = 1 / (1 - t), steep near t = 1."""
    sol = integrate(lambda _t, y: [y[0] * y[0]], 0.0, [1.0], 0.95, 1e-11, 1e-12)
    t = np.linspace(0.0, 0.95, 200)
    np.testing.assert_allclose(sol.sol(t)[0], 1.0 / (1.0 - t), rtol=1e-8)


def test_work_grows_as_the_eighth_root_of_the_tolerance():
    coarse = integrate(oscillator, 0.0, [1.0, 0.0], 20.0, 1e-5, 1e-5)
    fine = integrate(oscillator, 0.0, [1.0, 0.0], 20.0, 1e-13, 1e-13)
    ratio = (len(fine.t) - 1) / (len(coarse.t) - 1)
    assert 10 ** (8 / 8) / 2 < ratio < 10 ** (8 / 8) * 2          # 1e8 tighter: ~10x the steps


def test_evaluations_are_counted():
    calls = []

    def f(t, y):
        calls.append(t)
        return [y[1], -y[0]]

    sol = integrate(f, 0.0, [1.0, 0.0], 3.0, 1e-8, 1e-8)
    assert sol.evaluations == len(calls) > 12 * (len(sol.t) - 1)   # 12 stages per step


# -- events ------------------------------------------------------------------------------------
def test_an_event_ends_the_integration_where_it_is_crossed():
    """cos t falls through 0.5 at pi/3; the knots end there, the state is the event's."""
    ev = Event(lambda _t, y: y[0] - 0.5, -1.0)
    sol = integrate(oscillator, 0.0, [1.0, 0.0], 10.0, 1e-11, 1e-12, events=(ev,))
    assert sol.status == "event" and sol.event == 0
    assert abs(sol.t_event - math.pi / 3) < 1e-11
    assert sol.t[-1] == sol.t_event
    np.testing.assert_allclose(sol.y_event, [0.5, -math.sin(math.pi / 3)], atol=1e-11)
    np.testing.assert_allclose(sol.y[-1], sol.y_event, rtol=0, atol=1e-15)
    np.testing.assert_allclose(sol.sol(sol.t_event), sol.y_event, rtol=0, atol=1e-15)
    assert abs(ev.fun(sol.t_event, sol.y_event)) < 1e-13     # located to rounding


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
    assert sol.event == 0 and abs(sol.t_event - 0.3) <= 16 * np.finfo(float).eps


# -- limits ------------------------------------------------------------------------------------
def test_the_evaluation_cap_raises_before_exceeding_it():
    calls = [0]

    def f(_t, y):
        calls[0] += 1
        return [y[1], -y[0]]

    with pytest.raises(TooManyEvaluations) as info:
        integrate(f, 0.0, [1.0, 0.0], 1e3, 1e-11, 1e-12, max_evaluations=50)
    assert calls[0] == 50 and info.value.evaluations == 50


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_right_hand_side_without_a_finite_value_fails(bad):
    sol = integrate(lambda _t, y: [bad], 0.0, [1.0], 1.0, 1e-9, 1e-9)
    assert sol.status == "failed" and "not finite" in sol.message and sol.evaluations == 1
    np.testing.assert_array_equal(sol.sol(np.array([0.0, 0.5])), [[1.0, 1.0]])


def test_it_runs_forward_only():
    with pytest.raises(ValueError):
        integrate(oscillator, 1.0, [1.0, 0.0], 0.0, 1e-9, 1e-9)


def test_dense_outputs_evaluated_together_equal_each_alone():
    runs = [integrate(lambda _t, y, w=w: [y[1], -w * w * y[0]], 0.0, [1.0, 0.0], 3.0, 1e-10,
                      1e-12) for w in (1.0, 2.0, 3.5)]
    times = [np.linspace(-0.1, 3.1, 57), np.array([0.0, 1.5, 3.0]), np.array([])]
    together = evaluate_many([r.sol for r in runs], times)
    for run, t, y in zip(runs, times, together):
        np.testing.assert_array_equal(y, run.sol(t))
