"""The plan certificate: correct plans verify, corrupted ones fail the check that names the fault."""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

import planner
from planner.model.dynamics import G
from planner.geometry.hermite import HermiteSegment
from planner.geometry.path import ComPath
from planner.results.plan import Plan
from planner.certify.certificate import (DYNAMICS_RESIDUAL_TOL, TIME_TOL, VELOCITY_TOL,
                                         corridor_margin, verify_plan)
from planner.problems import PROBLEMS_DIR


def piece(p0, p1, m0=None, m1=None) -> HermiteSegment:
    """A Hermite piece; without tangents, the straight uniform-speed segment."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    chord = p1 - p0
    return HermiteSegment.make(p0, p1, chord if m0 is None else m0, chord if m1 is None else m1)


def _fig5a_path() -> ComPath:
    """Two G1 cubic pieces with slopes 0 -> 1/13 -> 0 on the paper_fig5a terrain."""
    slope = 0.1 / 1.3
    return ComPath((piece((-0.9, 0.95), (0.4, 1.0), (1.3, 0.0), (1.3, 0.1)),
                    piece((0.4, 1.0), (1.5, 1.15), (1.1, 1.1 * slope), (1.1, 0.0))))


# Hand-made x-monotone CoM paths inside each problem's corridor.
PATHS = {
    # straight, split so that the tail (beyond the last foothold, x = 1.8 m) can be replaced
    "flat": lambda: ComPath((piece((-0.8, 0.95), (1.9, 0.95)), piece((1.9, 0.95), (2.2, 0.95)))),
    # one S-shaped cubic with horizontal end tangents over the 15 cm step
    "step_up": lambda: ComPath((piece((-0.8, 0.95), (1.8, 1.10), (2.6, 0.0), (2.6, 0.0)),)),
    "paper_fig5a": _fig5a_path,
}

class _HandMadePlans:
    """``plans(NAME, instant=False, **robot)``: the plan of shipped problem NAME on its hand-made
    path (robot fields overridden; ``instant``: the paper's instant switch, no double support),
    solved on first use and kept for the module."""

    def __init__(self):
        self._plans: dict[str, Plan] = {}

    def __call__(self, name: str, instant: bool = False, **robot) -> Plan:
        key = name + repr(sorted(robot.items())) + repr(instant)
        if key not in self._plans:
            problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
            if instant:
                problem = replace(problem, gait=replace(problem.gait, double_support=0.0))
            if robot:
                problem = replace(problem, robot=replace(problem.robot, **robot))
            with warnings.catch_warnings():   # an Ipopt step may fall back to the grid foothold
                warnings.simplefilter("ignore", RuntimeWarning)
                self._plans[key] = planner.solve(problem, path_plan=PATHS[name](),
                                                 planner="greedy")
        return self._plans[key]


@pytest.fixture(scope="module")
def plan_of():
    """The module's plans on hand-made paths (see :class:`_HandMadePlans`)."""
    return _HandMadePlans()


def failed(report: dict) -> set[str]:
    return {k for k, c in report["checks"].items() if c["enforced"] and not c["ok"]}


def with_step(plan: Plan, k: int, **fields) -> Plan:
    steps = list(plan.steps)
    steps[k] = replace(steps[k], **fields)
    return replace(plan, steps=tuple(steps))


# -- correct plans ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(PATHS))
def test_correct_plan_verifies(plan_of, name):
    plan = plan_of(name)
    report = verify_plan(plan)
    assert report["ok"], {k: report["checks"][k] for k in failed(report)}
    checks = report["checks"]
    assert checks["integration"]["value"] == len(plan.steps)
    # eq. (5) holds on the integrated trajectory far below its tolerance
    assert checks["dynamics_residual"]["value"] < 1e-2 * DYNAMICS_RESIDUAL_TOL
    # the phase-space plan and the time integration agree at every transition and apex
    assert checks["transition_position"]["value"] < 1e-12
    assert checks["transition_velocity"]["value"] < 1e-3 * VELOCITY_TOL
    assert checks["apex_velocity"]["value"] < 1e-3 * VELOCITY_TOL
    assert checks["transition_time"]["value"] < 1e-3 * TIME_TOL
    assert len(report["transitions"]) == len(plan.steps)
    assert len(report["apexes"]) == len(plan.steps) + 1
    json.dumps(report, allow_nan=False)      # plain, finite JSON
    assert report["seconds"] < 2.0


def test_twenty_step_plan_is_fast(plan_of):
    # the instant switch: with double support the shortest swing makes step_up 7 long steps,
    # and this test needs a long plan
    plan = plan_of("step_up", instant=True)
    assert len(plan.steps) >= 15
    assert verify_plan(plan)["seconds"] < 1.5


def test_flat_transition_times_match_the_analytic_pendulum(plan_of):
    """docs/math.md section 3: on a straight path x(t) - p_x = (v/omega) sinh(omega t), omega^2 = G/h."""
    plan = plan_of("flat", instant=True)
    report = verify_plan(plan)
    for step, tr in zip(plan.steps, report["transitions"]):
        h = 0.95 - step.back[1]
        omega = math.sqrt(G / h)
        t_exact = math.asinh(omega * (step.transition.x - step.back[0]) / step.v_back) / omega
        assert tr["t_back"] == pytest.approx(t_exact, abs=1e-9)


def test_plan_verify_attaches_the_certificate(plan_of):
    plan = plan_of("flat")
    assert plan.verification is None
    checked = plan.verify()
    assert checked.verification["ok"] and checked.steps == plan.steps
    data = json.loads(checked.to_json())
    assert data["verification"]["ok"] is True
    assert "dynamics_residual" in data["verification"]["checks"]


def test_plan_reloaded_from_json_verifies(plan_of):
    plan = plan_of("step_up")
    reloaded = Plan.from_dict(json.loads(plan.to_json()))
    assert reloaded.problem is not None
    report, original = verify_plan(reloaded), verify_plan(plan)
    assert report["ok"]
    assert set(report["checks"]) == set(original["checks"])
    for name in ("apex_velocity", "transition_velocity", "corridor"):
        assert report["checks"][name]["value"] == pytest.approx(original["checks"][name]["value"],
                                                                rel=1e-6, abs=1e-12)


def test_without_problem_only_dynamics_and_path_are_checked(plan_of):
    report = verify_plan(replace(plan_of("flat"), problem=None))
    assert report["ok"]
    assert "corridor" not in report["checks"] and "footholds_on_terrain" not in report["checks"]
    assert "no problem" in report["message"]


# -- corrupted plans -------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["flat", "step_up"])
def test_shifted_transition_fails_velocity_continuity(plan_of, name):
    plan = plan_of(name)
    k = len(plan.steps) // 2
    tr = replace(plan.steps[k].transition, x=plan.steps[k].transition.x + 1e-3)
    report = verify_plan(with_step(plan, k, transition=tr))
    assert not report["ok"]
    assert {"transition_velocity", "apex_velocity"} <= failed(report)
    assert report["checks"]["chain"]["ok"] and report["checks"]["footholds_on_terrain"]["ok"]
    bad = [a["error"] > VELOCITY_TOL for a in report["apexes"]]
    assert not any(bad[:k + 1]) and bad[k + 1]      # the first wrong apex is the step's front foot


def test_wrong_apex_velocity_fails_the_apex_check(plan_of):
    plan = plan_of("step_up")
    k = 3
    v = plan.steps[k].v_front + 1e-3
    tampered = with_step(with_step(plan, k, v_front=v), k + 1, v_back=v)
    report = verify_plan(tampered)
    assert "apex_velocity" in failed(report)
    assert report["checks"]["chain"]["ok"] and report["checks"]["transition_position"]["ok"]
    assert report["apexes"][k + 1]["error"] == pytest.approx(1e-3, rel=1e-3)
    # changing one side only also breaks the chain of shared apex velocities
    assert "chain" in failed(verify_plan(with_step(plan, k, v_front=v)))


def test_foothold_off_the_terrain_fails(plan_of):
    plan = plan_of("paper_fig5a")
    k = 2
    foot = plan.steps[k].front + np.array([0.0, 0.01])
    report = verify_plan(with_step(with_step(plan, k, front=foot), k + 1, back=foot))
    assert "footholds_on_terrain" in failed(report)
    assert report["checks"]["footholds_on_terrain"]["value"] == pytest.approx(0.01, rel=1e-6)
    assert report["checks"]["chain"]["ok"]
    assert "transition_velocity" in failed(report)    # the dynamics no longer match either


def test_path_out_of_the_corridor_fails_only_the_corridor(plan_of):
    """A bump in the path's tail, beyond the last foothold: the stances are untouched."""
    plan = plan_of("flat")
    assert plan.footholds[-1, 0] < 1.9
    head = plan.path.segments[0]
    bump = ComPath((head, piece((1.9, 0.95), (2.05, 1.3), (0.15, 0.0), (0.15, 0.0)),
                    piece((2.05, 1.3), (2.2, 0.95), (0.15, 0.0), (0.15, 0.0))))
    report = verify_plan(replace(plan, path=bump))
    # and path_shape: the reported max |g''| is the original path's; path_d2z_bound: the bump
    # bends more than max_d2z (auto) allows
    assert failed(report) == {"corridor", "path_shape", "path_d2z_bound"}
    c_max = plan.problem.robot.com_offset[1]
    assert report["checks"]["corridor"]["value"] == pytest.approx(c_max - 1.3, abs=1e-9)
    assert corridor_margin(plan.path, plan.problem.terrain, *plan.problem.robot.com_offset) > 0


def test_kinked_path_fails_g1(plan_of):
    plan = plan_of("flat")
    a, b = plan.path.segments
    kinked = ComPath((a, HermiteSegment.make(b.p0, b.p1, b.m0 + np.array([0.0, 0.01]), b.m1)))
    assert "path_g1" in failed(verify_plan(replace(plan, path=kinked)))


def test_early_switch_stalls_the_integration(plan_of):
    """Support passed on far too early: the CoM stops before it is over the front foot."""
    plan = plan_of("flat", instant=True)
    step = plan.steps[1]
    tr = replace(step.transition, x=0.9 * step.back[0] + 0.1 * step.front[0])
    report = verify_plan(with_step(plan, 1, transition=tr))
    assert "integration" in failed(report)
    assert report["checks"]["integration"]["value"] < len(plan.steps)
    assert "did not reach" in report["message"]
    json.dumps(report, allow_nan=False)


def test_goal_is_enforced_only_for_a_plan_that_claims_success(plan_of):
    plan = plan_of("flat")
    short = replace(plan, steps=plan.steps[:2])
    assert "goal" in failed(verify_plan(short))
    assert verify_plan(replace(short, status="infeasible"))["ok"]


# -- contact limits --------------------------------------------------------------------------
def test_friction_and_leg_length_are_enforced_where_set(plan_of):
    plan = plan_of("flat", instant=True, friction=0.2)   # the refined footholds: the cone
    report = verify_plan(plan)
    checks = report["checks"]
    assert report["ok"]
    assert checks["friction_use"]["enforced"] and checks["normal_force"]["enforced"]
    assert 0.9 < checks["friction_use"]["value"] <= 1.0 + 1e-6   # the cone is nearly active
    assert not checks["leg_length"]["enforced"]
    # the same plan against a stricter robot fails the limits it now breaks
    strict = replace(plan.problem, robot=replace(plan.problem.robot, friction=0.1, leg_length=0.9))
    assert {"friction_use", "leg_length"} <= failed(verify_plan(plan, strict))


def test_unset_limits_are_reported_not_enforced(plan_of):
    checks = verify_plan(plan_of("flat", friction=None))["checks"]
    assert "friction_use" not in checks
    # the foot can only push: the normal force is enforced whatever the spec says
    assert checks["normal_force"]["enforced"] and checks["normal_force"]["value"] > 0
    assert not checks["leg_length"]["enforced"] and checks["leg_length"]["value"] > 0.95
