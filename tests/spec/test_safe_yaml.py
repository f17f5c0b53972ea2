"""Safe input: hostile YAML refused fast, wrong file kinds named, resource limits enforced
before any work (planner/spec)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
import yaml

from planner import SpecError, load_problem
from planner.spec import bounds as spec_module



def _refused(tmp_path: Path, text: str | bytes, name: str = "spec.yaml") -> str:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    with pytest.raises(SpecError) as info:
        load_problem(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


# -- hostile or malformed YAML ----------------------------------------------------------------
def billion_laughs(levels: int = 10) -> str:
    text = 'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    for i in range(1, levels):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]\n"
    return text


def test_billion_laughs_is_refused_fast(tmp_path):
    start = time.perf_counter()
    message = _refused(tmp_path, billion_laughs())
    assert time.perf_counter() - start < 1.0
    assert "aliases that add more than" in message


def test_recursive_alias_is_refused(tmp_path):
    message = _refused(tmp_path, "terrain: &t [1, *t]\n")
    assert "recursive alias" in message


def test_deep_nesting_is_refused(tmp_path):
    message = _refused(tmp_path, "terrain: " + "[" * 5000 + "]" * 5000 + "\n")
    assert f"deeper than {spec_module.MAX_YAML_DEPTH}" in message


def test_a_few_aliases_are_fine(tmp_path, small_yaml):
    path = tmp_path / "anchors.yaml"
    path.write_text(small_yaml)
    problem = load_problem(path)
    assert problem.com_path.waypoints[0].heading == 0.0


def test_oversized_file_is_refused(tmp_path):
    message = _refused(tmp_path, "# pad\n" * (spec_module.MAX_FILE_BYTES // 6 + 1))
    assert "byte limit" in message


def test_python_tags_are_refused(tmp_path):
    message = _refused(tmp_path, "terrain: !!python/object/apply:os.system ['true']\n")
    assert "YAML" in message


@pytest.mark.parametrize("text,field", [
    ("gait: {apex_velocity: .nan}", "gait.apex_velocity"),
    ("gait: {first_foot: .inf}", "gait.first_foot"),
    ("gait: {goal_x: -.inf}", "gait.goal_x"),
    ("robot: {com_offset: [.nan, 1.1]}", "robot.com_offset[0]"),
])
def test_non_finite_numbers_are_refused(tmp_path, text, field, small_yaml):
    data = yaml.safe_load(small_yaml.replace("&level 0", "0").replace("*level", "0"))
    section, value = next(iter(yaml.safe_load(text).items()))
    data[section].update(value)
    message = _refused(tmp_path, yaml.safe_dump(data))
    assert field in message and "finite" in message


@pytest.mark.parametrize("content,expected", [
    (b"", "empty"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00", "binary"),
    (b"\xff\xfe\xfa not utf-8", "not UTF-8"),
    (b"[1, 2, 3]", "list, not a mapping"),
    (b'"just a string"', "str, not a mapping"),
    (b"a: [unclosed", "YAML syntax error"),
    (b"a: 1\na: 2\n", "duplicate key"),
], ids=["empty", "binary", "latin", "json-array", "scalar", "syntax", "duplicate"])
def test_wrong_file_content_is_named(tmp_path, content, expected):
    assert expected in _refused(tmp_path, content)


def test_directory_and_missing_file(tmp_path):
    with pytest.raises(SpecError, match="is a directory"):
        load_problem(tmp_path)
    with pytest.raises(SpecError, match="file not found"):
        load_problem(tmp_path / "nope.yaml")


def test_json_object_spec_is_accepted(tmp_path, small_yaml):
    """JSON is YAML: a plan.json's ``spec`` block is itself a valid spec file."""
    data = yaml.safe_load(small_yaml)
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(data))
    assert load_problem(path).gait.goal_x == -0.2


@pytest.mark.parametrize("edit,field", [
    (lambda d: d.update(terrain={"generator": "rough", "x_range": [-1, 2], "spacing": 1e-9,
                                 "amplitude": 0.01, "seed": 1}), "terrain.spacing"),
    (lambda d: d.update(terrain={"generator": "stairs", "x_range": [-1, 2], "start": 0,
                                 "rise": 0.1, "run": 1e-9, "count": 10**9}), "terrain.count"),
    (lambda d: d["solver"].update(grid_step=1e-9), "solver.grid_step"),
    (lambda d: d["com_path"].update(z_samples=10**9), "com_path.z_samples"),
    (lambda d: d["solver"].update(perturbation_steps=10**12), "solver.perturbation_steps"),
], ids=["rough-spacing", "stairs-count", "grid-step", "z-samples", "perturbation-steps"])
def test_resource_limits(edit, field, small_yaml):
    data = yaml.safe_load(small_yaml)
    edit(data)
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_problem(data)
    assert time.perf_counter() - start < 1.0
    message = str(info.value)
    assert field in message and ("limit" in message or "<=" in message), message


# -- devices ---------------------------------------------------------------------------------
@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_endless_device_is_refused_fast():
    start = time.perf_counter()
    with pytest.raises(SpecError, match="not a regular file"):
        load_problem("/dev/zero")
    assert time.perf_counter() - start < 2.0
