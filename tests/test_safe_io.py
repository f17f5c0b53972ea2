"""Safe input and output: hostile YAML refused fast, wrong file kinds named, outputs written
whole or not at all, and plan.json reproducible byte for byte on request."""

from __future__ import annotations

import json
import os
import stat
import time
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from planner import SpecError, load_problem, solve
from planner.spec import bounds as spec_module
from planner.cli.main import main
from planner.results.io import atomic_target, write_atomic

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = json.loads((ROOT / "planner" / "plan.schema.json").read_text())

SMALL = """\
terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: &level 0}
  waypoints: [{x: 0.6, heading: *level}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: -0.2, max_steps: 5}
solver: {foot_search: grid, grid_step: 0.01}
"""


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
    assert "expands to more than" in message and "aliases" in message


def test_recursive_alias_is_refused(tmp_path):
    message = _refused(tmp_path, "terrain: &t [1, *t]\n")
    assert "recursive alias" in message


def test_deep_nesting_is_refused(tmp_path):
    message = _refused(tmp_path, "terrain: " + "[" * 5000 + "]" * 5000 + "\n")
    assert f"deeper than {spec_module.MAX_YAML_DEPTH}" in message


def test_a_few_aliases_are_fine(tmp_path):
    path = tmp_path / "anchors.yaml"
    path.write_text(SMALL)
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
def test_non_finite_numbers_are_refused(tmp_path, text, field):
    data = yaml.safe_load(SMALL.replace("&level 0", "0").replace("*level", "0"))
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


def test_json_object_spec_is_accepted(tmp_path):
    """JSON is YAML: a plan.json's ``spec`` block is itself a valid spec file."""
    data = yaml.safe_load(SMALL)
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
def test_resource_limits(edit, field):
    data = yaml.safe_load(SMALL)
    edit(data)
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_problem(data)
    assert time.perf_counter() - start < 1.0
    message = str(info.value)
    assert field in message and ("limit" in message or "<=" in message), message


# -- atomic output ---------------------------------------------------------------------------
def test_write_atomic_keeps_the_old_file_on_failure(tmp_path):
    target = tmp_path / "plan.json"
    write_atomic(target, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_target(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_write_atomic_uses_the_usual_permissions(tmp_path):
    target = write_atomic(tmp_path / "x.json", "{}\n")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask


def test_nan_plan_is_never_written(tmp_path):
    from dataclasses import replace
    problem = load_problem(yaml.safe_load(SMALL))
    plan = solve(problem)
    target = tmp_path / "plan.json"
    plan.save(target)
    before = target.read_bytes()
    bad = replace(plan, steps=(replace(plan.steps[0], cost=float("nan")),) + plan.steps[1:])
    with pytest.raises(ValueError):
        bad.save(target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_failed_figure_leaves_nothing_behind(tmp_path, monkeypatch):
    import matplotlib.figure

    from planner.viz.plots import save_plan_figures
    plan = solve(load_problem(yaml.safe_load(SMALL)))

    def broken(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG half")
        raise OSError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken)
    with pytest.raises(OSError):
        save_plan_figures(plan, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_cli_leaves_no_temporary_files(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL)
    out = tmp_path / "out"
    assert main(["solve", str(spec), "--out", str(out), "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["landscapes.png", "phase.png", "plan.json", "plan.png"]


# -- reproducible plan.json ------------------------------------------------------------------
def _timings(obj, key=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _timings(v, k if k == "seconds" or k.endswith("_seconds") else key)
    elif isinstance(obj, list):
        for v in obj:
            yield from _timings(v, key)
    elif key and isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield obj


def test_reproducible_cli_runs_are_byte_identical(tmp_path, capsys):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL.replace("foot_search: grid", "foot_search: nlp"))
    outs = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        assert main(["solve", str(spec), "--out", str(out), "--quiet", "--no-figures",
                     "--reproducible"]) == 0
        outs.append((out / "plan.json").read_bytes())
    assert outs[0] == outs[1]
    data = json.loads(outs[0])
    jsonschema.validate(data, SCHEMA)
    assert "timings" not in data and data["verification"]["ok"] is True
    values = list(_timings(data))
    assert values and all(v == 0.0 for v in values)
    assert all("seconds" in s["grid"] and "seconds" in s["nlp"] for s in data["steps"])


def test_default_plan_json_keeps_the_timings(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL)
    assert main(["solve", str(spec), "--out", str(tmp_path), "--quiet", "--no-figures"]) == 0
    data = json.loads((tmp_path / "plan.json").read_text())
    jsonschema.validate(data, SCHEMA)
    assert data["timings"]["total"] > 0 and any(v > 0 for v in _timings(data))


def test_reproducible_dict_leaves_the_plan_alone():
    plan = solve(load_problem(yaml.safe_load(SMALL))).verify()
    plain = plan.to_dict()
    quiet = plan.to_dict(reproducible=True)
    assert "timings" in plain and "timings" not in quiet
    assert plan.timings["total"] > 0 and plan.verification["seconds"] > 0
    assert quiet["verification"]["seconds"] == 0.0
    assert quiet["footholds"] == plain["footholds"]
    assert np.isclose(quiet["total_cost"], plain["total_cost"], rtol=0, atol=0)
    assert plan.to_json(reproducible=True) == plan.to_json(reproducible=True)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_endless_device_is_refused_fast():
    start = time.perf_counter()
    with pytest.raises(SpecError, match="byte limit"):
        load_problem("/dev/zero")
    assert time.perf_counter() - start < 2.0


def test_default_out_dir_stays_under_out(tmp_path, monkeypatch):
    """A spec name such as "../../x" or "/abs" cannot send the default output elsewhere."""
    monkeypatch.chdir(tmp_path)
    for k, name in enumerate(["../../escape", "/abs/path", ".."]):
        spec = tmp_path / f"s{k}.yaml"
        spec.write_text(f"name: {json.dumps(name)}\n" + SMALL)
        assert main(["solve", str(spec), "--quiet", "--no-figures"]) == 0
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("plan.json"))
    assert written == ["out/_.._escape/plan.json", "out/_abs_path/plan.json",
                       "out/problem/plan.json"]
