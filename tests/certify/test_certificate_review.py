"""The certificate's review: the keep-out rule, the auto bend bound, the planner field, the
path length of the method used, the NLP "used" rule, tight contact margins read strictly, and
a plan's spec read back without the solve budget."""

from __future__ import annotations

import copy
import dataclasses as dc
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

import planner
from planner.errors import SpecError
from planner.geometry.terrain import Terrain
from planner.certify.certificate import failure_lines, foot_margin_check, verify_document
from planner.certify.consistency import shape_checks
from planner.certify.document import read_document
from planner.problems import resolve_spec
from planner.step.select import tie_tolerance


def _document(name: str, search: str, planner_name: str = "greedy",
              instant: bool = False) -> dict:
    """plan.json of shipped ``name`` planned by ``planner_name`` (its spec saying so) with
    ``search``; ``instant``: the paper's instant switch (no double support)."""
    problem = planner.load_problem(resolve_spec(name))
    problem = dc.replace(problem, solver=dc.replace(problem.solver, planner=planner_name,
                                                    foot_search=search))
    if instant:
        problem = dc.replace(problem, gait=dc.replace(problem.gait, double_support=0.0))
    return json.loads(json.dumps(planner.solve(problem).to_dict()))


@pytest.fixture(scope="module")
def step_up() -> dict:
    """step_up by greedy with the NLP search (steps[4] uses its NLP foothold; the piece from
    x = 0.2 to 0.3 m is steeper than the friction cone; the instant switch: the foothold NLP
    knows no double support)."""
    return _document("step_up", "nlp", instant=True)


@pytest.fixture(scope="module")
def flat() -> dict:
    return _document("flat", "grid")


def certify(doc: dict) -> dict:
    return verify_document(copy.deepcopy(doc))


def failed(report: dict) -> dict[str, dict]:
    return {k: c for k, c in report["checks"].items() if c["enforced"] and not c["ok"]}


def test_untampered_documents_hold(step_up, flat):
    for doc in (step_up, flat):
        report = certify(doc)
        assert report["ok"], failed(report)
        for name in ("foot_margin", "path_d2z_bound", "path_method_length", "planner"):
            assert report["checks"][name]["ok"] and report["checks"][name]["enforced"], name


# -- 1. the keep-out rule -------------------------------------------------------------------------
def test_foot_margin_from_a_steep_piece(step_up):
    doc = copy.deepcopy(step_up)
    doc["spec"]["robot"]["foot_margin"] = 0.1     # the keep-out (0.2 - 0.1, 0.3 + 0.1) holds F7
    bad = failed(certify(doc))
    assert set(bad) == {"foot_margin"}
    assert bad["foot_margin"]["field"] == "steps[6].to"
    assert bad["foot_margin"]["against"] == "spec.robot.foot_margin"
    # frictionless: no cone, no steep pieces to keep out of
    doc["spec"]["robot"]["friction"] = None
    assert certify(doc)["checks"]["foot_margin"]["ok"]


def test_foot_margin_from_a_no_step_zone(flat):
    doc = copy.deepcopy(flat)
    x = doc["steps"][2]["to"][0]
    doc["spec"]["terrain"]["no_step"] = [[x + 0.01, x + 0.05]]   # 1 cm away, margin 2 cm
    report = certify(doc)
    assert report["checks"]["footholds_allowed"]["ok"]
    assert set(failed(report)) == {"foot_margin"}
    assert report["checks"]["foot_margin"]["field"] == "steps[2].to"
    assert report["checks"]["foot_margin"]["value"] == pytest.approx(0.01, abs=1e-9)


def test_foot_margin_rule():
    terrain = Terrain(np.array([[0.0, 0.0], [1.0, 0.0], [1.1, 0.2], [3.0, 0.2]]), ((2.0, 2.5),))
    robot = SimpleNamespace(foot_margin=0.05, friction=0.7)
    steps = [None] * 3

    def depth(x, x_range=(0.0, 3.0), r=robot):
        fh = np.array([[0.5, 0.0], [x, float(terrain.height(x))]])
        return foot_margin_check(fh, terrain, r, x_range, steps, 1.0)

    assert depth(0.95)["ok"] and depth(0.95)["value"] == 0.0      # exactly the margin away
    assert not depth(0.97)["ok"] and depth(0.97)["value"] == pytest.approx(0.02)
    assert depth(0.97)["field"] == "steps[0].to"
    assert not depth(2.52)["ok"] and depth(2.52)["value"] == pytest.approx(0.03)
    assert depth(2.56)["ok"]
    assert not depth(2.9, x_range=(0.0, 2.8))["ok"]                # beyond the CoM path
    assert depth(0.97, r=SimpleNamespace(foot_margin=0.05, friction=None))["ok"]
    # F0 is where the gait puts it: not held to the margin
    fh = np.array([[0.97, 0.0], [0.5, 0.0]])
    assert foot_margin_check(fh, terrain, robot, (0.0, 3.0), steps, 1.0)["ok"]

    class Own:          # a TerrainModel of the user's own keeps its own rules
        no_step = ((0.0, 1.0),)
    out = foot_margin_check(fh, Own(), robot, (0.0, 3.0), steps, 1.0)
    assert not out["enforced"] and out["ok"]


# -- 2. max_d2z: auto --------------------------------------------------------------------------
def test_auto_bend_bound_is_certified(step_up):
    doc = read_document(copy.deepcopy(step_up))
    gait = SimpleNamespace(max_apex_velocity=6.0)     # auto: 0.5 G / 36 = 0.136 1/m < 0.195
    problem = SimpleNamespace(com_path=SimpleNamespace(max_d2z="auto"), gait=gait)
    out = shape_checks(doc, problem)["path_d2z_bound"]
    assert not out["ok"] and out["field"] == "com_path.max_abs_d2z"
    assert out["against"] == "spec.com_path.max_d2z"
    gait.max_apex_velocity = 1.0
    assert shape_checks(doc, problem)["path_d2z_bound"]["ok"]


# -- 4. the planner field ----------------------------------------------------------------------
@pytest.mark.parametrize("value", ["dp", 3, None])
def test_planner_field_is_the_spec_planner(flat, value):
    doc = copy.deepcopy(flat)
    doc["planner"] = value
    bad = failed(certify(doc))
    assert "planner" in bad and bad["planner"]["field"] == "planner"
    assert bad["planner"]["against"] == "spec.solver.planner"
    if not isinstance(value, str):
        assert "planner" in bad["document"]["fields"]


# -- 5. com_path.length is the length of the method used -----------------------------------------
def test_path_length_of_the_method_used(step_up, flat):
    assert step_up["com_path"]["method_used"] == "nlp"
    doc = copy.deepcopy(step_up)
    doc["com_path"]["nlp_length"] *= 0.99
    bad = failed(certify(doc))
    assert bad["path_method_length"]["field"] == "com_path.length"
    assert bad["path_method_length"]["against"] == "com_path.nlp_length"

    doc = copy.deepcopy(step_up)
    doc["com_path"]["family_length"] = doc["com_path"]["nlp_length"] - 1e-6
    assert failed(certify(doc))["path_method_length"]["field"] == "com_path.family_length"

    assert flat["com_path"]["method_used"] == "family"
    doc = copy.deepcopy(flat)
    doc["com_path"]["family_length"] *= 1.01
    bad = failed(certify(doc))
    assert bad["path_method_length"]["against"] == "com_path.family_length"

    doc = copy.deepcopy(flat)
    del doc["com_path"]["family_length"]       # still a planned path: the field is missing
    assert "com_path.family_length" in failed(certify(doc))["document"]["fields"]


# -- 6. the NLP foothold is used only when it beats the grid's by the tie tolerance -----------------
def test_nlp_used_needs_the_tie_tolerance(step_up):
    k = next(i for i, s in enumerate(step_up["steps"]) if s.get("nlp", {}).get("used"))
    doc = copy.deepcopy(step_up)
    s = doc["steps"][k]
    assert doc["spec"]["gait"]["progress_weight"] == 0.0
    land = s["landscape"]
    hit = next(i for i, (x, z) in enumerate(zip(land["x"], land["z"]))
               if [x, z] == s["grid"]["to"])
    gain = tie_tolerance([c for c in land["cost"] if c is not None])
    # the grid's foot worse than the NLP's by half the tie tolerance: the planner keeps the grid's
    land["cost"][hit] = s["grid"]["cost"] = s["nlp"]["cost"] + 0.5 * gain
    assert gain == tie_tolerance([c for c in land["cost"] if c is not None])
    report = certify(doc)
    bad = failed(report)
    assert set(bad) == {"records"}
    assert bad["records"]["field"] == f"steps[{k}].nlp.cost"
    assert "tie tolerance" in bad["records"]["note"]
    # by twice the tolerance: used rightly
    land["cost"][hit] = s["grid"]["cost"] = s["nlp"]["cost"] + 2.0 * gain
    assert certify(doc)["ok"]


# -- 7. contact margins: tight, and read strictly -------------------------------------------------
def _retop(doc):
    """The plan's contact: the worst of its steps'."""
    recs = [s["contact"] for s in doc["steps"]]
    doc["contact"] = {
        "max_friction_ratio": max(r["max_friction_ratio"] for r in recs),
        "min_normal_force": min(r["min_normal_force"] for r in recs),
        "min_leg_clearance": min(r["min_leg_clearance"] for r in recs)}


@pytest.mark.parametrize("key, edit, check", [
    ("min_normal_force", lambda v: v * (1 + 5e-3), "contact_normal_force"),
    ("max_friction_ratio", lambda v: v * (1 + 5e-3) + 1e-5, "contact_friction_ratio"),
    ("min_leg_clearance", lambda v: v + 1e-3, "contact_leg_clearance"),
])
def test_contact_margins_are_tight(step_up, key, edit, check):
    doc = copy.deepcopy(step_up)
    rec = doc["steps"][3]["contact"]
    rec[key] = edit(rec[key])
    _retop(doc)
    bad = failed(certify(doc))
    assert set(bad) == {check} and bad[check]["field"] == f"steps[3].contact.{key}"


@pytest.mark.parametrize("key", ["max_friction_ratio", "min_normal_force", "min_leg_clearance"])
def test_contact_numbers_as_strings_fail(step_up, key):
    doc = copy.deepcopy(step_up)
    doc["steps"][2]["contact"][key] = str(doc["steps"][2]["contact"][key])
    bad = failed(certify(doc))
    assert f"steps[2].contact.{key}" in bad["document"]["fields"]
    doc = copy.deepcopy(step_up)
    doc["contact"][key] = str(doc["contact"][key])
    assert f"contact.{key}" in failed(certify(doc))["document"]["fields"]


# -- 9. verifying does not solve: no solve budget -------------------------------------------------
def test_verify_does_not_apply_the_solve_budget(flat):
    doc = copy.deepcopy(flat)
    doc["spec"]["solver"]["work_budget"] = 1e-6
    with pytest.raises(SpecError, match="work_budget"):
        planner.load_problem(doc["spec"])
    assert planner.load_problem(doc["spec"], budget=False).solver.work_budget == 1e-6
    assert certify(doc)["ok"]
    plan = planner.Plan.from_dict(doc)
    assert plan.problem is not None and plan.verify().verification["ok"]


def test_integration_has_a_bounded_cost(flat, monkeypatch):
    """A leg that needs more evaluations than the cap fails ``integration`` naming its step."""
    from planner.certify import integration as certificate_integration
    monkeypatch.setattr(certificate_integration, "MAX_LEG_EVALUATIONS", 20)
    bad = failed(certify(flat))
    assert bad["integration"]["field"] == "steps[0]"
    assert "evaluations" in bad["integration"]["note"]
    assert math.isfinite(bad["integration"]["value"])


def test_contact_samples_on_a_joint_up_to_rounding():
    """paper_fig5d by dp: a stance's smallest normal force is just past a path joint, where an
    integration leg ends a rounding away from it; measured on the joint's far side, the record
    agrees to far better than the tolerance (2.9e-3 when the sample fell on the near piece)."""
    doc = _document("paper_fig5d", "grid", "dp")
    report = certify(doc)
    assert report["ok"], failed(report)
    assert report["checks"]["contact_normal_force"]["value"] < 1e-4


def test_a_free_waypoint_after_a_given_one_is_read_at_its_own_index():
    """com_path.waypoint_z lists every waypoint's height in the spec's order: a free waypoint
    after one with a given z is checked against its own entry (it was read by a count of the
    free waypoints, which failed this valid plan)."""
    spec = {"terrain": {"points": [[-1, 0], [0.3, 0.0], [0.4, 0.1], [2.5, 0.1]]},
            "robot": {"com_offset": [0.85, 1.10], "step_length": [0.1, 0.4]},
            "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                         "waypoints": [{"x": 0.0, "z": 0.96, "heading": 0},
                                       {"x": 1.0, "heading": 0},
                                       {"x": 2.2, "z": 1.05, "heading": 0}]},
            "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.0},
            "solver": {"planner": "greedy", "foot_search": "grid", "grid_step": 0.02}}
    plan = planner.solve(planner.load_problem(spec))
    assert failure_lines(planner.verify_plan(plan)) == []
    data = json.loads(plan.to_json())
    data["com_path"]["waypoint_z"][1] += 0.01
    report = planner.Plan.from_dict(data).verify().verification
    assert report["checks"]["path_waypoints"]["field"] == "com_path.waypoint_z[1]"
