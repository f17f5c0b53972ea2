"""The certificate covers every number a user reads: a plan.json edited after it was written
fails, naming the field; untampered plans of shipped problems pass; the certificate's own S
agrees with the planner's; a problem far from the origin is certified like one at it."""

from __future__ import annotations

import json
import re
from dataclasses import replace

import pytest

import planner
from planner.certify.certificate import failure_lines
from planner.results.plan import Plan
from planner.results.uncertified import certified_or_infeasible as uncertified

SHIPPED = ["step_up", "flat", "stairs", "slope", "paper_fig5d"]


def written(shipped_plan, tmp_path, name: str = "step_up") -> tuple[dict, object]:
    """A greedy plan.json (it carries every record: grid, NLP and landscape per step)."""
    path = tmp_path / "plan.json"
    shipped_plan(name, "greedy").save(path)
    return json.loads(path.read_text()), path


def failed_fields(report: dict) -> set[str]:
    """Every field a failed enforced check names (its ``field``, ``against`` and ``fields``)."""
    out = set()
    for c in report["checks"].values():
        if c["enforced"] and not c["ok"]:
            out.update(v for v in (c.get("field"), c.get("against")) if v)
            out.update(c.get("fields") or ())
    return out


def _moved(d, k, dx):
    d["footholds"][k][0] += dx


def _all_costs(d):
    for s in d["steps"]:
        s["cost"] *= 10
    d["total_cost"] *= 10


def _no_t_back(d):
    for s in d["steps"]:
        del s["transition"]["t_back"]


# (id, edit of the plan.json mapping, regex a failed check's field must match)
TAMPERS = [
    ("foothold 6 by 1 cm", lambda d: _moved(d, 6, 0.01), r"footholds\[6\]"),
    ("last foothold by 1 m", lambda d: _moved(d, -1, 1.0), r"footholds\[\d+\]"),
    ("apex_velocity +5%", lambda d: d.update(apex_velocity=1.05 * d["apex_velocity"]),
     r"apex_velocity"),
    ("spec.gait.apex_velocity +5%",
     lambda d: d["spec"]["gait"].update(apex_velocity=1.05 * d["spec"]["gait"]["apex_velocity"]),
     r"spec\.gait\.apex_velocity"),
    ("spec.gait.first_foot +1 cm",
     lambda d: d["spec"]["gait"].update(first_foot=d["spec"]["gait"]["first_foot"] + 0.01),
     r"spec\.gait\.first_foot"),
    ("spec.com_path.start.z +5 cm",
     lambda d: d["spec"]["com_path"]["start"].update(z=d["spec"]["com_path"]["start"]["z"] + 0.05),
     r"spec\.com_path\.start\.z"),
    ("every cost and total_cost x10", _all_costs, r"steps\[\d+\]\.cost"),
    ("every t_back removed", _no_t_back, r"steps\[0\]\.transition\.t_back"),
    ("spec removed", lambda d: d.pop("spec"), r"spec"),
    ("a step's friction ratio halved",
     lambda d: d["steps"][3]["contact"].update(
         max_friction_ratio=0.5 * d["steps"][3]["contact"]["max_friction_ratio"]),
     r"steps\[3\]\.contact\.max_friction_ratio"),
    ("a step's normal force +10%",
     lambda d: d["steps"][2]["contact"].update(
         min_normal_force=1.1 * d["steps"][2]["contact"]["min_normal_force"]),
     r"steps\[2\]\.contact\.min_normal_force"),
    ("a step's leg clearance +1 cm",
     lambda d: d["steps"][4]["contact"].update(
         min_leg_clearance=d["steps"][4]["contact"]["min_leg_clearance"] + 0.01),
     r"steps\[4\]\.contact\.min_leg_clearance"),
    ("the plan's friction ratio halved",
     lambda d: d["contact"].update(max_friction_ratio=0.5 * d["contact"]["max_friction_ratio"]),
     r"contact\.max_friction_ratio"),
    ("steps: []", lambda d: d.update(steps=[]), r"steps"),
]


@pytest.mark.parametrize(("edit", "field"), [t[1:] for t in TAMPERS], ids=[t[0] for t in TAMPERS])
def test_a_tampered_plan_fails_naming_the_field(shipped_plan, tmp_path, edit, field):
    data, path = written(shipped_plan, tmp_path)
    edit(data)
    path.write_text(json.dumps(data))
    report = Plan.load(path).verify().verification
    assert not report["ok"]
    names = failed_fields(report)
    assert any(re.fullmatch(field, n) for n in names), (names, failure_lines(report))
    lines = failure_lines(report)
    assert lines and any(re.search(field, line) for line in lines)
    json.dumps(report, allow_nan=False)


@pytest.mark.parametrize("name", SHIPPED)
def test_untampered_plans_pass_in_memory_and_reloaded(shipped_plan, tmp_path, name):
    plan = shipped_plan(name)
    report = planner.verify_plan(plan)
    assert report["ok"], failure_lines(report)
    path = tmp_path / "plan.json"
    plan.save(path)
    again = Plan.load(path).verify().verification
    assert again["ok"], failure_lines(again)
    assert set(again["checks"]) == set(report["checks"])
    for name_ in ("document", "footholds", "records", "gait_apex_velocity", "path_waypoints",
                  "first_foot", "step_cost", "total_cost", "spec"):
        assert again["checks"][name_]["enforced"], name_


@pytest.mark.parametrize("name", SHIPPED)
def test_independent_strain_energy_agrees_with_the_planner(shipped_plan, name):
    plan = shipped_plan(name)
    report = planner.verify_plan(plan)
    check = report["checks"]["step_cost"]
    energies = report["energies"]
    assert len(energies) == len(plan.steps) and all(e is not None for e in energies)
    assert check["ok"] and check["value"] <= check["tolerance"]
    scale = check["s_scale"]
    for step, e in zip(plan.steps, energies):
        assert abs(step.cost - e) <= 1e-6 * scale + 1e-12


def test_a_missing_record_is_a_failure(shipped_plan, tmp_path):
    data, path = written(shipped_plan, tmp_path)
    del data["steps"][2]["grid"]
    del data["steps"][3]["cost"]
    path.write_text(json.dumps(data))
    report = Plan.load(path).verify().verification
    names = failed_fields(report)
    assert "steps[2].grid" in names and "steps[3].cost" in names


def test_a_grid_record_that_lies_about_its_cost_fails(shipped_plan, tmp_path):
    data, path = written(shipped_plan, tmp_path)
    data["steps"][1]["grid"]["cost"] *= 1.01
    path.write_text(json.dumps(data))
    report = Plan.load(path).verify().verification
    assert report["checks"]["records"]["field"] == "steps[1].grid.cost"


FAR = {
    "terrain": {"points": [[299999.0, 0.0], [300003.0, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.1, 0.4]},
    "com_path": {"start": {"x": 300000.0, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 300002.0, "z": 0.95, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": 300000.2, "goal_x": 300001.5},
}


def test_a_problem_far_from_the_origin_is_certified(tmp_path):
    """At x ~ 3e5 m one ulp of x is 6e-11 m: the checks are relative to the problem's scale."""
    plan = planner.solve(planner.load_problem(FAR))
    report = plan.verify().verification
    assert report["ok"], failure_lines(report)
    checks = report["checks"]
    assert checks["dynamics_residual"]["value"] < 1e-2 * checks["dynamics_residual"]["tolerance"]
    assert checks["transition_position"]["tolerance"] < 1e-7     # still tight in absolute terms
    plan.save(tmp_path / "plan.json")
    assert Plan.load(tmp_path / "plan.json").verify().verification["ok"]


def test_uncertified_hint_depends_on_the_methods(shipped_plan):
    plan = shipped_plan("flat")
    fake = {"ok": False, "checks": {"dynamics_residual": {"value": 1.0, "tolerance": 0.1,
                                                          "sense": "<=", "ok": False,
                                                          "enforced": True}}}
    exact = uncertified(replace(plan, verification=fake))
    assert "dynamics_residual" in exact.message and "use solver.phase: exact" not in exact.message
    solver = replace(plan.problem.solver, phase="perturbation")
    approx = uncertified(replace(plan, verification=fake,
                                 problem=replace(plan.problem, solver=solver)))
    assert "use solver.phase: exact" in approx.message
