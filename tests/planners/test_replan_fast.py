"""What makes a warm replan cheap gives the numbers of the plain ways: the records of the new steps
refined together against one step at a time, the stance foot's probe curves against a
propagation to the state, a double-support Newton started from a given solution against one
started from the instant switch (gait.double_support 0 and 0.1)."""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

import planner
from planner.planners.common import evaluate_step
from planner.planners.replan import DEFAULT_HORIZON, replanner_of
from planner.planners.replan_bench import bench_states
from planner.planners.replan_state import apex_w_through
from planner.problems import PROBLEMS_DIR
from planner.step.landscape import cost_landscape


@lru_cache(maxsize=None)
def _plan(name: str, double_support: float):
    problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
    return planner.solve(replace(problem, gait=replace(problem.gait,
                                                       double_support=double_support)))


def _state(rec):
    t = rec.transition
    out = [rec.cost, t.x, t.z, t.xdot, t.zdot, t.t_back, t.t_front]
    if rec.double_support is not None:
        d = rec.double_support
        out += [d.x_td, d.x_lo, d.t_td, d.t_lo]
    return np.array(out, float)


@pytest.mark.parametrize("double_support", [0.0, 0.1])
@pytest.mark.parametrize("name", ["rough", "stairs"])
def test_records_together_match_one_step_at_a_time(name, double_support):
    plan = _plan(name, double_support)
    rp = replanner_of(plan)
    new_feet = 0
    for stance, x, xd in bench_states(plan):
        started = 0.0
        try:
            together = rp._replan(stance, x, xd, float(DEFAULT_HORIZON), None, started, True)
        except planner.InfeasibleError:
            # (a +-20 % state the 0.2 s swing floor cannot carry: infeasible both ways)
            with pytest.raises(planner.InfeasibleError):
                rp._replan(stance, x, xd, float(DEFAULT_HORIZON), None, started, False)
            continue
        alone = rp._replan(stance, x, xd, float(DEFAULT_HORIZON), None, started, False)
        assert together is not None
        np.testing.assert_array_equal(together.footholds, alone.footholds)
        assert [s.v_front for s in together.steps] == [s.v_front for s in alone.steps]
        assert together.steps[0].v_back != plan.steps[stance].v_back     # a new record
        for a, b in zip(together.steps, alone.steps):
            np.testing.assert_allclose(_state(a), _state(b), rtol=1e-9, atol=1e-10)
            new_feet += a.grid is not None
    assert new_feet       # some steps went to new footholds (their records made together)


@pytest.mark.parametrize("name", ["rough", "stairs", "step_up"])
def test_probe_curves_give_the_propagated_apex(name):
    plan = _plan(name, 0.1)
    rp = replanner_of(plan)
    reach = rp.model.step_length[1]
    lo, hi = plan.path.x_range
    fast = 0
    for stance in range(len(plan.steps)):
        foot = plan.footholds[stance]
        probe = rp.probe(stance)
        for x in np.linspace(foot[0] - 0.9 * reach, foot[0] + 0.9 * reach, 15):
            if not lo <= x <= hi:
                continue
            for xd in (0.4, 0.9, 1.3):
                direct = apex_w_through(plan.path, foot, float(x), xd)
                probed = apex_w_through(plan.path, foot, float(x), xd, probe)
                fast += probe.w_at(float(x)) is not None
                if np.isfinite(direct):
                    assert probed == pytest.approx(direct, rel=1e-11, abs=1e-11)
                else:
                    assert not np.isfinite(probed)
        # past the probe curves' reach the state is propagated as before
        assert probe.w_at(float(foot[0] + 1.5 * reach)) is None
    assert fast


@pytest.mark.parametrize("scale", [0.8, 1.0, 1.2])
def test_newton_from_the_coarser_resolution_same_solution(propagations, scale):
    plan = _plan("rough", 0.1)
    rp = replanner_of(plan)
    calls = propagations
    for step in plan.steps[:3]:
        out = {}
        for warm in (False, True):
            calls[0] = 0
            land = evaluate_step(plan.path, rp.terrain, step.back, step.front,
                                 step.v_back * scale, step.v_front, rp.exact_model, warm=warm)
            out[warm] = land, calls[0]
        (cold, n_cold), (hot, n_hot) = out[False], out[True]
        assert cold.reason[0] == hot.reason[0]
        if not cold.feasible[0]:
            continue
        for a, b in ((cold.support.x_td, hot.support.x_td), (cold.support.x_lo, hot.support.x_lo),
                     (cold.cost, hot.cost)):
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-10)
        assert n_hot < n_cold


def test_a_guess_outside_the_feet_is_ignored():
    plan = _plan("flat", 0.1)
    rp = replanner_of(plan)
    step = plan.steps[1]
    from_switch = evaluate_step(plan.path, rp.terrain, step.back, step.front, step.v_back,
                                step.v_front, rp.exact_model)
    args = (plan.path, step.back, step.front[None], step.v_back, step.v_front,
            replace(rp.exact_model, subdivide=4))
    bad = cost_landscape(*args, support_guess=(np.array([-1e3]), np.array([1e3])))
    nan = cost_landscape(*args, support_guess=(np.array([np.nan]), np.array([np.nan])))
    for land in (bad, nan):
        assert land.feasible[0]
        np.testing.assert_allclose(land.support.x_td, from_switch.support.x_td, atol=1e-10)
