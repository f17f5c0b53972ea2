"""The spec's JSON Schema: generated from the spec's pydantic models, shipped up to date, valid
draft 2020-12, accepting every shipped problem, refusing what the loader refuses for keys and
types; every shipped spec points editors at it."""

import copy
import dataclasses
import json
import os
from pathlib import Path

import jsonschema
import pytest
import yaml

from planner.cli.main import main
from planner.errors import SpecError
from planner.geometry.generators import GENERATORS
from planner.spec.issues import fields_of
from planner.spec.loader import Document, SolverOptions, load_problem
from planner.spec.model import ComPathSpec, Gait, Robot, Waypoint
from planner.spec.terrain_input import FORMS
from planner.spec.schema import SCHEMA_FILE, schema_text, spec_schema
from planner.problems import PROBLEMS_DIR, shipped_problems

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted(shipped_problems().values()) + sorted((PROBLEMS_DIR / "suite").glob("*.yaml"))
VALIDATOR = jsonschema.Draft202012Validator(spec_schema())

BASE = {
    "terrain": {"points": [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.6, "heading": 0}, {"x": 1.8, "z": 1.10, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.4},
    "solver": {"planner": "greedy"},
}


def test_shipped_schema_is_the_generated_one():
    """Regenerates planner/spec.schema.json when stale, and fails so that it is committed."""
    text = schema_text()
    if SCHEMA_FILE.read_text(encoding="utf-8") != text:
        SCHEMA_FILE.write_text(text, encoding="utf-8")
        pytest.fail(f"{SCHEMA_FILE} was stale and has been regenerated: commit it")


def test_schema_is_valid_draft_2020_12_and_printed_by_the_cli(capsys):
    schema = json.loads(SCHEMA_FILE.read_text())
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == schema


def test_schema_out_file(tmp_path):
    assert main(["schema", "--out", str(tmp_path / "s.json")]) == 0
    assert (tmp_path / "s.json").read_text() == schema_text()
    assert main(["schema", "--out", str(tmp_path / "no" / "s.json")]) == 2


@pytest.mark.parametrize("path", SPECS, ids=[f"{p.parent.name}/{p.stem}" for p in SPECS])
def test_every_shipped_spec_starts_with_the_schema_line_and_is_accepted(path):
    first = path.read_text(encoding="utf-8").splitlines()[0]
    prefix = "# yaml-language-server: $schema="
    assert first.startswith(prefix), first
    assert (path.parent / first[len(prefix):]).resolve() == SCHEMA_FILE
    # the same line read through the repository's top-level problems/ link (editors resolve
    # it beside the link: spec.schema.json at the top links to the package's)
    top = ROOT / "problems" / path.relative_to(PROBLEMS_DIR)
    lexical = Path(os.path.normpath(top.parent / first[len(prefix):]))
    assert lexical.resolve() == SCHEMA_FILE, lexical
    VALIDATOR.validate(yaml.safe_load(path.read_text()))
    load_problem(path)


def test_the_schema_defaults_are_the_loaded_ones():
    defs = spec_schema()["$defs"]
    p = load_problem(BASE)
    loaded = {"Robot": p.robot, "Gait": p.gait, "SolverOptions": dataclasses.replace(
        p.solver, planner=SolverOptions().planner)}
    checked = 0
    for name, obj in loaded.items():
        for key, prop in defs[name]["properties"].items():
            if "default" in prop:
                value = getattr(obj, key)
                assert (list(value) if isinstance(value, tuple) else value) == prop["default"]
                checked += 1
    assert checked >= 20


def test_a_problem_written_out_is_accepted():
    for path in SPECS[:3]:
        VALIDATOR.validate(json.loads(json.dumps(load_problem(path).to_dict())))


def edit(path: str, value) -> dict:
    out = copy.deepcopy(BASE)
    *parents, last = path.split(".")
    node = out
    for key in parents:
        node = node[int(key)] if key.isdigit() else node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return out


DELETE = object()

# Each refused by both the schema and the loader.
REFUSED = {
    "unknown top key": edit("colour", "red"),
    "unknown robot key": edit("robot.step-length", [0.1, 0.4]),
    "unknown waypoint key": edit("com_path.start.y", 0),
    "unknown solver key": edit("solver.plannr", "dp"),
    "missing section": edit("gait", DELETE),
    "missing key": edit("robot.step_length", DELETE),
    "start without z": edit("com_path.start.z", DELETE),
    "string for number": edit("gait.goal_x", "1.4"),
    "bool for number": edit("gait.first_foot", True),
    "pair of three": edit("robot.com_offset", [0.8, 0.9, 1.0]),
    "integer as float": edit("gait.max_steps", 2.5),
    "integer below": edit("com_path.z_samples", 2),
    "choice": edit("solver.phase", "exakt"),
    "planner not a name": edit("solver.planner", "d p"),
    "velocity <= 0": edit("gait.apex_velocity", 0),
    "heading 90": edit("com_path.waypoints.0.heading", 90),
    "window above 1": edit("gait.transition_window", [0.2, 1.5]),
    "negative margin": edit("robot.foot_margin", -0.01),
    "negative step window": edit("robot.step_length", [-0.1, 0.4]),
    "corridor from below the ground": edit("robot.com_offset", [-0.1, 1.1]),
    "corridor from the ground": edit("robot.com_offset", [0.0, 1.1]),
    "two terrain forms": edit("terrain.csv", "h.csv"),
    "unknown generator": edit("terrain", {"generator": "stares", "x_range": [-1, 2]}),
    "generator without its parameter": edit("terrain", {"generator": "step",
                                                        "x_range": [-1, 2], "at": 0.5}),
    "generator with a foreign key": edit("terrain", {"generator": "flat", "x_range": [-1, 2],
                                                     "at": 0.5}),
    "feature without generator": edit("terrain", {"features": [{"x_range": [-1, 2]}]}),
    "empty features": edit("terrain", {"features": []}),
    "name with a newline": edit("name", "a\nb"),
}


@pytest.mark.parametrize("name", list(REFUSED))
def test_schema_and_loader_both_refuse(name):
    raw = REFUSED[name]
    assert list(VALIDATOR.iter_errors(raw)), f"schema accepts {name}"
    with pytest.raises(SpecError):
        load_problem(raw)


ACCEPTED = {
    "base": BASE,
    "nulls": edit("robot.friction", None),
    "free waypoint z": edit("com_path.waypoints.0.z", None),
    "velocity range": edit("gait.apex_velocity", [0.8, 1.2]),
    "auto": edit("com_path.max_d2z", "auto"),
    "registered-style planner name": edit("solver.planner", "dp"),
    "no solver": edit("solver", DELETE),
    "features": edit("terrain", {"features": [
        {"generator": "step", "x_range": [-1.0, 2.0], "at": 0.25, "rise": 0.15},
        {"generator": "gap", "x_range": [-1.0, 2.0], "start": 0.6, "width": 0.1,
         "depth": 0.05}]}),
}


@pytest.mark.parametrize("name", list(ACCEPTED))
def test_schema_and_loader_both_accept(name):
    VALIDATOR.validate(ACCEPTED[name])
    load_problem(ACCEPTED[name])


def test_every_generator_and_terrain_form_has_a_definition():
    schema = spec_schema()
    defs = schema["$defs"]
    assert {f"generator_{g}" for g in GENERATORS} <= set(defs)
    for form in FORMS:
        assert any(form in d.get("properties", {}) for d in defs.values()), form
    models = {"top": Document, "Robot": Robot, "ComPathSpec": ComPathSpec, "Gait": Gait,
              "SolverOptions": SolverOptions, "Waypoint": Waypoint}
    for name, model in models.items():
        section = schema if name == "top" else defs[name]
        fields = fields_of(model)
        assert set(section["properties"]) == set(fields)
        assert set(section.get("required", [])) == {k for k, f in fields.items()
                                                    if f.is_required()}
        assert section["additionalProperties"] is False
