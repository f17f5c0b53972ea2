"""The transition window over a double support bounds its middle, where each leg carries half
the load (the instant switch's transition as T -> 0), in the planners and the certificate;
other step limits hold at both ends."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import planner
from planner.model.limits import StepLimit, TransitionWindow, double_support_points
from planner.problems import resolve_spec


def test_the_window_is_taken_at_the_middle_other_step_limits_at_both_ends():
    x_td, x_lo = np.array([0.1, -2.0]), np.array([0.3, 1.0])
    (mid,) = double_support_points(TransitionWindow(0.3, 0.7), x_td, x_lo)
    assert np.array_equal(mid, 0.5 * (x_td + x_lo))

    class Other(StepLimit):
        def step_excess(self, back_x, front_x, transition_x, values):
            return (transition_x - front_x,)
    ends = double_support_points(Other(), x_td, x_lo)
    assert len(ends) == 2 and ends[0] is x_td and ends[1] is x_lo


def fraction(step, x) -> float:
    return (x - step["from"][0]) / (step["to"][0] - step["from"][0])


@pytest.fixture(scope="module")
def ranged_double_support_json():
    """paper_fig5a over an apex velocity range, with a 0.1 s double support (greedy, grid)."""
    raw = planner.load_problem(resolve_spec("paper_fig5a")).to_dict()
    raw["gait"].update({"apex_velocity": [0.7, 1.3], "start_velocity": 1.0,
                        "double_support": 0.1})
    raw["solver"].update({"foot_search": "grid", "grid_step": 0.02, "velocity_levels": 5})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        plan = planner.solve(planner.load_problem(raw), planner="greedy")
    assert plan.ok and all(s.double_support is not None for s in plan.steps)
    return json.loads(plan.to_json())


def test_a_ranged_plan_keeps_each_double_supports_middle_in_the_window(ranged_double_support_json):
    data = ranged_double_support_json
    a, b = 0.3, 0.7      # the window "auto" gives with a range
    mids = [fraction(s, 0.5 * (s["double_support"]["x_td"] + s["double_support"]["x_lo"]))
            for s in data["steps"]]
    assert all(a - 1e-9 <= f <= b + 1e-9 for f in mids), mids
    report = planner.Plan.from_dict(data).verify().verification
    assert report["ok"] and report["checks"]["transition_window"]["enforced"]


def test_the_certificate_checks_the_middle_against_the_window(ranged_double_support_json):
    data = ranged_double_support_json
    mids = [fraction(s, 0.5 * (s["double_support"]["x_td"] + s["double_support"]["x_lo"]))
            for s in data["steps"]]
    ends = [f for s in data["steps"] for f in
            (fraction(s, s["double_support"]["x_td"]), fraction(s, s["double_support"]["x_lo"]))]
    # a window holding every middle but not every end: certified
    inner = json.loads(json.dumps(data))
    lo, hi = min(mids) - 1e-6, max(mids) + 1e-6
    assert min(ends) < lo or max(ends) > hi      # the ends lie outside it
    inner["spec"]["gait"]["transition_window"] = [lo, hi]
    report = planner.Plan.from_dict(inner).verify().verification
    assert report["checks"]["transition_window"]["ok"], report["checks"]["transition_window"]
    # a window that leaves one middle out: fails, naming the double support
    outer = json.loads(json.dumps(data))
    outer["spec"]["gait"]["transition_window"] = [lo, max(mids) - 1e-4]
    report = planner.Plan.from_dict(outer).verify().verification
    check = report["checks"]["transition_window"]
    assert not report["ok"] and not check["ok"] and "double_support" in check["field"]
