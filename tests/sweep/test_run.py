"""One run as a worker executes it, without a cluster: its row matches a plan solved directly,
and every failure is a row of the right status."""

from __future__ import annotations

import json

import pytest

import planner
from planner.yaml_io import parse_text
from planner.sweep import run as run_module
from planner.sweep.run import Task, execute
from planner.sweep.spec import spec_hash

from .conftest import BASE


def task(overrides=None, spec=None) -> Task:
    mapping = parse_text(BASE) if spec is None else spec
    for key, value in (overrides or {}).items():
        section, _, name = key.partition(".")
        mapping[section][name] = value
    return Task("r", mapping, "base.yaml", dict(overrides or {}))


@pytest.mark.parametrize("planner_name", ["greedy", "dp"])
def test_ok_row_matches_a_direct_solve(planner_name):
    t = task({"gait.apex_velocity": 0.9, "solver.planner": planner_name})
    outcome = execute(t)
    plan = planner.solve(planner.load_problem(t.spec))
    f = outcome.fields
    assert f["status"] == "ok" and f["verified"] is True and f["message"] == ""
    assert f["steps"] == len(plan.steps) > 0
    assert f["total_cost"] == pytest.approx(plan.total_cost, rel=1e-12, abs=1e-300)
    assert f["length"] == pytest.approx(plan.path.length, rel=1e-12)
    assert f["spec_hash"] == spec_hash(t.spec)
    assert f["seconds"] > 0
    doc = json.loads(outcome.plan_json)
    assert doc["planner"] == planner_name and len(doc["steps"]) == f["steps"]
    assert planner.Plan.from_dict(doc).verify().verification["ok"]


def test_bad_input_row_names_the_field_and_the_run():
    outcome = execute(task({"gait.apex_velocity": -1.0}))
    f = outcome.fields
    assert f["status"] == "bad_input" and outcome.plan_json is None
    assert "gait.apex_velocity" in f["message"] and "run with gait.apex_velocity=-1.0" in \
        f["message"]
    assert f["steps"] is None and f["total_cost"] is None and f["verified"] is None


def test_infeasible_row_keeps_the_partial_plan():
    spec = parse_text(BASE)
    spec["terrain"]["no_step"] = [[-0.1, 0.45]]     # wider than the longest step
    outcome = execute(task(spec=spec))
    assert outcome.fields["status"] == "infeasible" and outcome.fields["message"]
    assert outcome.plan_json is not None
    assert json.loads(outcome.plan_json)["status"] == "infeasible"


def test_an_internal_error_is_a_row(monkeypatch):
    def broken(problem):
        raise ZeroDivisionError("boom")
    monkeypatch.setattr(run_module, "solve", broken)
    outcome = execute(task())
    assert outcome.fields["status"] == "error"
    assert outcome.fields["message"] == "ZeroDivisionError: boom"


def test_an_uncertified_plan_is_infeasible(monkeypatch):
    real = planner.solve

    def tampered(problem):
        from dataclasses import replace
        plan = real(problem)
        return replace(plan, apex_velocity=plan.apex_velocity * 2)   # no longer the spec's
    monkeypatch.setattr(run_module, "solve", tampered)
    outcome = execute(task())
    assert outcome.fields["status"] == "infeasible"
    assert outcome.fields["verified"] is False
    assert "fails its certificate" in outcome.fields["message"]
