"""plan.json's contact schedule, duration and versions: written by the serializer, read back,
checked by the certificate (a tampered time fails naming its field), and the whole file valid
against plan.schema.json."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

import planner
from planner.certify.certificate import failure_lines
from planner.results.serialize import SCHEMA_VERSION

SCHEMA = json.loads((Path(__file__).resolve().parents[2] / "planner" /
                     "plan.schema.json").read_text())


def test_schedule_follows_the_steps(shipped_plan):
    plan = shipped_plan("step_up")
    c = plan.contacts
    assert len(c) == len(plan.footholds) and [k.foothold for k in c] == list(range(len(c)))
    assert c[0].touchdown == 0.0 == c[0].apex_time
    t = 0.0
    for k, s in enumerate(plan.steps):
        assert c[k].apex_time == t
        ds = s.double_support
        if ds is None:                     # the instant switch: one foot down at a time
            t += s.transition.t_back
            assert c[k].liftoff == c[k + 1].touchdown == t
        else:                              # both feet down from x_td to x_lo (t_back: to x_lo)
            assert c[k + 1].touchdown == pytest.approx(t + ds.t_td, abs=1e-12)
            t += s.transition.t_back
            assert c[k].liftoff == pytest.approx(t, abs=1e-12)
            assert c[k + 1].touchdown < c[k].liftoff
        t += s.transition.t_front
        assert (c[k + 1].x, c[k + 1].z) == tuple(s.front)
    assert c[-1].liftoff == c[-1].apex_time == plan.duration == t


def test_plan_json_records_and_reloads_the_schedule(shipped_plan):
    plan = shipped_plan("step_up")
    data = json.loads(plan.to_json())
    assert data["schema_version"] == SCHEMA_VERSION and data["planner_version"] == \
        planner.__version__
    assert data["duration"] == plan.duration
    assert data["contacts"][1] == {"foothold": 1, "x": plan.contacts[1].x,
                                   "z": plan.contacts[1].z,
                                   "touchdown": plan.contacts[1].touchdown,
                                   "liftoff": plan.contacts[1].liftoff,
                                   "apex_time": plan.contacts[1].apex_time}
    again = planner.Plan.from_dict(data)
    assert again.contacts == plan.contacts and again.to_json() == plan.to_json()
    assert again.verify().verification["ok"]


@pytest.mark.parametrize("field,change", [("touchdown", 1e-5), ("liftoff", -1e-5),
                                          ("apex_time", 1e-3), ("x", 1e-6)])
def test_a_tampered_contact_fails_naming_the_field(shipped_plan, field, change):
    data = json.loads(shipped_plan("step_up").to_json())
    data["contacts"][3][field] += change
    report = planner.Plan.from_dict(data).verify().verification
    assert not report["ok"]
    assert report["checks"]["contacts"]["field"] == f"contacts[3].{field}"
    assert any(f"contacts[3].{field}" in line for line in failure_lines(report))


def test_contact_times_are_held_to_the_integration(shipped_plan):
    report = shipped_plan("step_up").verify().verification
    check = report["checks"]["contact_times"]
    assert check["ok"] and check["value"] <= 1e-8


def test_missing_schedule(shipped_plan):
    data = json.loads(shipped_plan("flat").to_json())
    data["contacts"][2]["touchdown"] = "soon"
    report = planner.Plan.from_dict(data).verify().verification
    assert "contacts[2].touchdown" in report["checks"]["document"]["fields"]
    del data["contacts"]
    report = planner.Plan.from_dict(data).verify().verification
    assert not report["ok"] and report["checks"]["contacts"]["field"] == "contacts"
    # a plan.json written before the schedule (no schema_version) is not failed for it
    for key in ("schema_version", "planner_version", "duration"):
        data.pop(key)
    report = planner.Plan.from_dict(data).verify().verification
    assert report["ok"] and not report["checks"]["contacts"]["enforced"]


@pytest.mark.parametrize("name", ["flat", "step_up"])
def test_shipped_plans_are_valid_against_the_schema(shipped_plan, name):
    plan = shipped_plan(name).verify()
    jsonschema.validate(json.loads(plan.to_json()), SCHEMA)
    jsonschema.validate(json.loads(plan.to_json(reproducible=True)), SCHEMA)


def test_partial_plan_without_steps_is_valid_against_the_schema():
    with pytest.raises(planner.InfeasibleError) as err:
        planner.solve(planner.load_problem("problems/infeasible_corridor.yaml"))
    data = json.loads(err.value.partial.verify().to_json())
    jsonschema.validate(data, SCHEMA)
    assert data["duration"] == 0.0 and len(data["contacts"]) == 1


def test_schema_covers_every_top_level_key(shipped_plan):
    data = json.loads(shipped_plan("step_up").verify().to_json())
    assert set(data) <= set(SCHEMA["properties"])
    step_keys = set().union(*(set(s) for s in data["steps"]))
    assert step_keys <= set(SCHEMA["properties"]["steps"]["items"]["properties"])
    for key in ("contacts", "duration", "schema_version", "planner_version"):
        assert key in SCHEMA["required"]


def test_reproducible_text_is_the_same_twice(shipped_plan):
    plan = shipped_plan("flat")
    assert plan.to_json(reproducible=True) == plan.to_json(reproducible=True)
    assert f'"planner_version": "{planner.__version__}"' in plan.to_json(reproducible=True)
