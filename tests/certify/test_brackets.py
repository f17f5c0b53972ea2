"""The certificate's bracket solver (planner.certify.brackets): the safeguarded Illinois method
against closed-form roots, on brackets of either sign, with a zero at an end, on many brackets
at once (the same numbers as one at a time) and under its iteration cap."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.certify.brackets import MAX_ITERATIONS, illinois

EPS = np.finfo(float).eps


def closed(near, far, root, lo, hi) -> bool:
    """Whether ``[near, far]`` is a closed bracket (a few ulps) holding ``root``."""
    width = 4.0 * EPS * max(abs(lo), abs(hi))
    return near <= far and far - near <= width and near - width <= root <= far + width


def test_a_closed_form_root_to_a_few_ulps():
    near, far = illinois(lambda t: math.exp(t) - 2.0, 0.0, 1.0, -1.0, math.e - 2.0)
    assert isinstance(near, float) and isinstance(far, float)
    assert closed(near, far, math.log(2.0), 0.0, 1.0)
    assert math.exp(near) - 2.0 <= 0.0 <= math.exp(far) - 2.0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_both_signs_of_the_bracket(sign):
    def fun(t):
        return sign * (t**3 - 0.5)

    near, far = illinois(fun, 0.0, 2.0, fun(0.0), fun(2.0))
    assert closed(near, far, 0.5 ** (1.0 / 3.0), 0.0, 2.0)
    # near keeps lo's sign, far hi's
    assert sign * fun(near) <= 0.0 <= sign * fun(far)


def test_a_decreasing_function_is_the_same_search_mirrored():
    up = illinois(lambda t: t * t - 2.0, 0.0, 3.0, -2.0, 7.0)
    down = illinois(lambda t: 2.0 - t * t, 0.0, 3.0, 2.0, -7.0)
    assert up == down


@pytest.mark.parametrize("at_lo", [True, False])
def test_a_root_at_a_bracket_end_is_that_point(at_lo):
    calls = []

    def fun(t):
        calls.append(t)
        return t - (0.25 if at_lo else 0.75)

    lo, hi = 0.25, 0.75
    near, far = illinois(fun, lo, hi, fun(lo), fun(hi))
    root = lo if at_lo else hi
    assert near == far == root
    assert len(calls) == 2                  # the two ends' values only: no step


def test_a_step_landing_on_the_root_closes_the_bracket_there():
    near, far = illinois(lambda t: t - 0.5, 0.0, 1.0, -0.5, 0.5)   # the chord hits 0.5
    assert near == far == 0.5


def test_many_brackets_at_once_agree_with_one_at_a_time():
    rng = np.random.default_rng(7)
    n = 500
    roots = rng.uniform(-3.0, 3.0, n)
    lo = roots - rng.uniform(1e-9, 2.0, n)
    hi = roots + rng.uniform(1e-9, 2.0, n)
    scale = rng.choice([-1.0, 1.0], n) * rng.uniform(0.1, 10.0, n)
    lo[:5] = roots[:5]                        # a few with the root at an end
    hi[5:10] = roots[5:10]

    def fun(t, i=slice(None)):
        return scale[i] * (np.sinh(t - roots[i]) + 0.3 * (t - roots[i]) ** 3)

    near, far = illinois(fun, lo, hi, fun(lo), fun(hi))
    assert near.shape == far.shape == (n,)
    for i in range(n):
        one = illinois(lambda t: float(fun(t, i)), float(lo[i]), float(hi[i]),
                       float(fun(lo[i], i)), float(fun(hi[i], i)))
        assert one == (near[i], far[i])
        assert closed(near[i], far[i], roots[i], lo[i], hi[i])


def test_a_bracket_without_a_sign_change_is_returned_as_it_is():
    lo, hi = np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0])
    flo, fhi = np.array([-1.0, 1.0, np.nan]), np.array([1.0, 2.0, 1.0])
    near, far = illinois(lambda t: t - 0.5, lo, hi, flo, fhi)
    assert closed(near[0], far[0], 0.5, 0.0, 1.0)
    assert (near[1:] == 0.0).all() and (far[1:] == 1.0).all()


def test_the_iteration_cap():
    calls = []

    def fun(t):
        calls.append(t)
        return t**9 - 1e-3

    lo, hi = 0.0, 4.0
    exact = illinois(fun, lo, hi, fun(lo), fun(hi))
    needed = len(calls) - 2
    assert 3 < needed < MAX_ITERATIONS
    calls.clear()
    near, far = illinois(fun, lo, hi, fun(lo), fun(hi), max_iterations=3)
    assert len(calls) - 2 == 3              # three steps, then the bracket as far as it got
    assert lo <= near < far <= hi and far - near > 4.0 * EPS * hi
    assert fun(near) < 0.0 < fun(far) and near <= exact[0] and exact[1] <= far
    assert illinois(fun, lo, hi, fun(lo), fun(hi), max_iterations=0) == (lo, hi)
