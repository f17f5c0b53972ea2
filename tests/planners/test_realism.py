"""Plans a robot can stand on, by default: the friction cone, the foot margin around keep-out
zones, the gait's curvature bound on the CoM path, ties that rounding cannot decide, and the
contact margins every step reports."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

import planner
from planner.compath.planning import AUTO_D2Z_FRACTION, d2z_bound
from planner.geometry.terrain import Terrain, keep_out_intervals
from planner.model.dynamics import G
from planner.spec.model import DEFAULT_FOOT_MARGIN, DEFAULT_FRICTION
from planner.problems import resolve_spec
from planner.step.contact import leg_clearance

PAPER = ("paper_fig5a", "paper_fig5d")
EDGY = ("step_up", "stairs", "step_down", "gap", "rough")


def load(name: str) -> planner.Problem:
    return planner.load_problem(resolve_spec(name))


def solve(problem, planner_name: str = "greedy") -> planner.Plan:
    """The plan of ``problem`` by the greedy loop unless told otherwise (its rules are what
    these tests are about; the whole-sequence planners search the same keep-out terrain)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return planner.solve(problem, planner=planner_name)


def with_(problem, **sections):
    """``problem`` with fields of its sections replaced: ``with_(p, robot={"friction": None})``."""
    return dataclasses.replace(problem, **{
        name: dataclasses.replace(getattr(problem, name), **fields)
        for name, fields in sections.items()})


# -- the defaults and the paper's rules ------------------------------------------------------------
def test_defaults_are_a_robot_on_dry_ground(small_spec):
    robot = planner.load_problem(small_spec).robot
    assert robot.friction == DEFAULT_FRICTION == 0.7
    assert robot.foot_margin == DEFAULT_FOOT_MARGIN == 0.02
    assert planner.load_problem(small_spec).com_path.max_d2z == "auto"
    # null restores the paper's frictionless rule and survives the spec round trip
    raw = planner.load_problem(small_spec).to_dict()
    raw["robot"]["friction"] = None
    raw["com_path"]["max_d2z"] = None
    back = planner.load_problem(planner.load_problem(raw).to_dict())
    assert back.robot.friction is None and back.com_path.max_d2z is None


@pytest.mark.parametrize("name", PAPER)
def test_paper_problems_say_they_use_the_papers_rules(name):
    p = load(name)
    assert p.robot.friction is None and p.robot.foot_margin == 0.0 and p.com_path.max_d2z is None


@pytest.mark.parametrize("field, value", [("robot.foot_margin", -0.01),
                                          ("robot.friction", 0.0),
                                          ("com_path.max_d2z", "sometimes")])
def test_bad_values_name_the_field(small_spec, field, value):
    raw = planner.load_problem(small_spec).to_dict()
    section, key = field.split(".")
    raw[section][key] = value
    with pytest.raises(planner.SpecError) as info:
        planner.load_problem(raw)
    assert info.value.field == field


# -- keep-out zones and the foot margin ------------------------------------------------------------
def test_keep_out_zones_widen_steep_pieces_and_no_step_zones():
    terrain = Terrain([[-1, 0], [0.0, 0], [0.01, 0.15], [1.0, 0.15], [1.1, 0.16], [2, 0.16]],
                      no_step=((0.5, 0.6),))
    def flat(zones):
        return [v for zone in zones for v in zone]

    zones = keep_out_intervals(terrain, 0.02, 0.7)
    # the 86 degree riser and the no-step zone, each 2 cm wider; the gentle 6 degree ramp stays
    assert flat(zones) == pytest.approx([-0.02, 0.03, 0.48, 0.62])
    assert flat(keep_out_intervals(terrain, 0.02, None)) == pytest.approx([0.48, 0.62])
    assert flat(keep_out_intervals(terrain, 0.0, 0.05)) == pytest.approx(
        [0.0, 0.01, 0.5, 0.6, 1.0, 1.1])
    # overlapping zones merge; the path's extent clips both ends
    merged = keep_out_intervals(terrain, 0.3, 0.7, x_range=(-0.8, 1.8))
    assert list(merged[1]) == pytest.approx([-0.3, 0.9]) and merged[-1][0] == 1.8
    assert merged[0][1] == -0.8


def distance_to_keep_out(x: float, zones) -> float:
    """Distance [m] from x to the nearest zone (0 inside one)."""
    return min(max(a - x, x - b, 0.0) for a, b in zones) if zones else math.inf


@pytest.mark.parametrize("name", EDGY)
def test_default_footholds_keep_the_margin_and_the_cone(name, shipped_plan):
    plan = shipped_plan(name)
    terrain, robot = plan.problem.terrain, plan.problem.robot
    bare = keep_out_intervals(terrain, 0.0, robot.friction)   # steep pieces and no-step zones
    for foot in plan.footholds[1:]:
        assert distance_to_keep_out(foot[0], bare) >= robot.foot_margin - 1e-12, foot
        assert abs(float(terrain.slope(foot[0]))) <= robot.friction
    assert plan.contact.max_friction_ratio <= robot.friction + 1e-9


def test_step_up_no_longer_stands_on_the_riser(shipped_plan):
    """Frictionless, the paper's rule lands a foot on the 56 degree riser (ratio 1.68)."""
    # the paper's rule: its instant switch (double support 0)
    frictionless = solve(with_(load("step_up"), robot={"friction": None, "foot_margin": 0.0},
                               gait={"double_support": 0.0}))
    riser = keep_out_intervals(frictionless.problem.terrain, 0.0, 0.7)
    on_riser = [f for f in frictionless.footholds if distance_to_keep_out(f[0], riser) == 0.0]
    assert on_riser and frictionless.contact.max_friction_ratio > 1.0
    default = shipped_plan("step_up", "greedy")
    assert all(distance_to_keep_out(f[0], riser) >= 0.02 - 1e-12 for f in default.footholds[1:])


def test_a_window_inside_a_keep_out_zone_names_the_fix():
    terrain = {"points": [[-1, 0], [0.0, 0], [1.0, 0.8], [2.5, 0.8]]}
    spec = {"terrain": terrain, "robot": {"com_offset": [0.80, 1.15], "step_length": [0.1, 0.4]},
            "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                         "waypoints": [{"x": 0.5, "heading": 35},
                                       {"x": 2.2, "z": 1.75, "heading": 0}]},
            # min_swing_time 0: the short steps up the slope would hit the automatic 0.2 s
            # swing limit before the keep-out zone this test is about
            "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 2.0,
                     "min_swing_time": 0}}
    with pytest.raises(planner.InfeasibleError) as info:
        solve(planner.load_problem(spec))
    message = str(info.value)
    assert "keep-out zone" in message and "robot.friction" in message
    assert "robot.foot_margin" in message
    assert info.value.partial is not None and info.value.partial.steps


def test_footholds_never_pass_the_path_end():
    """The apex over a foothold lies on the path: its end bounds the footholds exactly."""
    spec = {"terrain": {"points": [[-1, 0], [0.2, 0], [2, 0]]},
            "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
            "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                         "waypoints": [{"x": 0.6, "z": 0.95, "heading": 0}]},
            "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.5}}
    plan = solve(planner.load_problem(spec))
    assert plan.ok and plan.footholds[-1, 0] <= plan.path.x_range[1]
    assert planner.verify_plan(plan)["ok"]


# -- the gait's curvature bound on the CoM path ----------------------------------------------------
def test_auto_bound_follows_the_fastest_apex():
    gait = load("rough").gait
    assert d2z_bound("auto", gait) == pytest.approx(AUTO_D2Z_FRACTION * G / 1.0**2)
    fast = dataclasses.replace(gait, apex_velocities=(0.8, 1.25))
    assert d2z_bound("auto", fast) == pytest.approx(0.5 * G / 1.25**2)
    assert d2z_bound(None, gait) is None and d2z_bound(3.0) == 3.0
    with pytest.raises(ValueError, match="gait"):
        d2z_bound("auto")


def test_auto_bound_straightens_the_sharpest_shipped_path():
    paper = load("paper_fig5a")
    free = solve(paper)
    bounded = solve(with_(paper, com_path={"max_d2z": "auto"}))
    bound = AUTO_D2Z_FRACTION * G / paper.gait.apex_velocity**2
    assert free.path_report.max_abs_d2z > 2 * bound           # 12.7 1/m, the paper's rule
    assert bounded.path_report.max_abs_d2z <= bound * (1 + 1e-6)
    assert bounded.path.length >= free.path.length - 1e-12     # the price: a longer path
    assert planner.verify_plan(bounded)["ok"]


# -- ties: rounding never decides the gait ---------------------------------------------------------
@pytest.mark.parametrize("path_search", ["family", "nlp"])
def test_rough_plans_the_same_whichever_path_search(path_search):
    """The straight level path fits rough.yaml's corridor: S is rounding noise everywhere, and
    every step is the longest (before, a 20 micrometre path artefact made 21 short steps)."""
    plan = solve(with_(load("rough"), solver={"path_search": path_search}))
    assert plan.path_report.waypoint_z == (0.97, 0.97)
    assert len(plan.steps) == 6
    np.testing.assert_allclose(np.diff(plan.footholds[:, 0]), 0.4, atol=1e-12)
    assert plan.total_cost < 1e-20


# -- contact margins, measured whether or not enforced --------------------------------------------
def test_leg_clearance_is_the_lowest_gap_under_the_leg():
    ledge = Terrain([[-1, 0], [0.3, 0], [0.3001, 0.5], [2, 0.5]])
    # a leg from (0, 0) to (0.6, 1.0) passes x = 0.3 at height 0.5: it grazes the ledge's corner
    assert leg_clearance([0.6], [1.0], 0.0, 0.0, ledge) == pytest.approx(0.0, abs=1e-3)
    # leaning over less, it passes above; more, it cuts through the ledge
    assert leg_clearance([0.5], [1.0], 0.0, 0.0, ledge) == pytest.approx(0.1, abs=1e-3)
    assert leg_clearance([0.9], [1.0], 0.0, 0.0, ledge) < 0
    # no vertex under the leg: the gap at the CoM
    assert leg_clearance([0.2], [0.9], 0.0, 0.0, ledge) == pytest.approx(0.9)


@pytest.mark.parametrize("name", ["flat", "stairs", "paper_fig5a"])
def test_contact_margins_agree_with_the_certificate(name, shipped_plan):
    plan = shipped_plan(name)
    report = planner.verify_plan(plan)
    stances = report["stances"]
    ratio = max(s["max_friction_ratio"] for s in stances)
    normal = min(s["min_normal_force"] for s in stances) / G
    # measured at the planner's nodes vs the certificate's dense time samples
    assert plan.contact.max_friction_ratio == pytest.approx(ratio, rel=1e-3)
    assert plan.contact.min_normal_force == pytest.approx(normal, rel=1e-3)
    assert 0 < plan.contact.min_leg_clearance <= min(s.contact.min_leg_clearance
                                                     for s in plan.steps)
    data = plan.to_dict()
    assert data["contact"]["max_friction_ratio"] == plan.contact.max_friction_ratio
    assert all(set(s["contact"]) == {"max_friction_ratio", "min_normal_force",
                                     "min_leg_clearance"} for s in data["steps"])
    assert planner.Plan.from_dict(data).contact == plan.contact


def test_the_foothold_nlp_converges_relative_to_small_s():
    """On rough.yaml's path held 20 micrometres off the straight line (what the path NLP once
    returned), S is about 1e-8: the scaled foothold NLP still reaches the continuous optimum (an
    unscaled one stopped 13% above it at step 5)."""
    from planner.planners.common import search_terrain, step_model
    from planner.step.grid import candidate_feet
    from planner.step.landscape import cost_landscape

    rough = load("rough")
    heights = (0.9699877276934968, 0.9699749906268035)
    waypoints = tuple(dataclasses.replace(w, z=z) for w, z in zip(rough.com_path.waypoints,
                                                                  heights))
    problem = with_(rough, com_path={"waypoints": waypoints},
                    gait={"goal_x": 0.0, "double_support": 0.0})   # the NLP runs
    plan = solve(problem)
    model, terrain = step_model(problem), search_terrain(problem, plan.path)
    assert 1e-9 < max(s.cost for s in plan.steps) < 1e-6
    for step in plan.steps:
        feet, slopes = candidate_feet(terrain, step.back[0], model.step_length, 2e-4)
        fine = cost_landscape(plan.path, step.back, feet, step.v_back, step.v_front, model,
                              back_slope=float(terrain.slope(step.back[0])), front_slopes=slopes)
        assert step.cost <= np.nanmin(fine.cost) * (1 + 1e-6), step.index
