"""``planner solve``: exit statuses, one-line errors, plan.json against its schema, outputs
written whole and reproducible on request."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from planner.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"
SCHEMA = json.loads((ROOT / "planner" / "plan.schema.json").read_text())

GOOD = yaml.safe_load((PROBLEMS / "step_up.yaml").read_text())


def _spec_with(tmp_path: Path, edit) -> Path:
    data = json.loads(json.dumps(GOOD))
    edit(data)
    target = tmp_path / "spec.yaml"
    target.write_text(yaml.safe_dump(data))
    return target


def _set(path: str, value):
    def edit(d):
        keys = path.split(".")
        node = d
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        if value is _DELETE:
            del node[last]
        else:
            node[int(last) if last.isdigit() else last] = value
    return edit


_DELETE = object()

MISTAKES = [
    ("robot.com_offset", _set("robot.com_offset", [1.2, 1.1])),
    ("robot.com_offset", _set("robot.com_offset", [-0.1, 1.1])),
    ("robot.step_length", _set("robot.step_length", [0.5, 0.4])),
    ("robot.step_length", _set("robot.step_length", "far")),
    ("robot", _set("robot.wings", 2)),
    ("terrain.points", _set("terrain.points", [[0.0, 0.0]])),
    ("terrain.points", _set("terrain.points", [[0.0, 0.0], [-1.0, 0.0], [2.0, 0.0]])),
    ("gait.apex_velocity", _set("gait.apex_velocity", -1.0)),
    ("gait.apex_velocity", _set("gait.apex_velocity", float("nan"))),
    ("gait.apex_velocity", _set("gait.apex_velocity", True)),
    ("gait.first_foot", _set("gait.first_foot", 9.0)),
    ("gait.goal_x", _set("gait.goal_x", -0.9)),
    ("gait", _set("gait.apex_velocity", _DELETE)),
    ("solver.phase", _set("solver", {"phase": "magic"})),
    ("solver.transition", _set("solver", {"transition": "guess"})),
    ("solver.foot_search", _set("solver", {"foot_search": "random"})),
    ("solver.grid_step", _set("solver", {"grid_step": 0.0})),
    ("com_path.waypoints[1].z", _set("com_path.waypoints.1.z", 3.0)),
    ("com_path.waypoints[0].heading", _set("com_path.waypoints.0.heading", 95)),
    ("com_path.start", _set("com_path.start.z", _DELETE)),
    ("color", _set("color", "red")),
]


@pytest.mark.parametrize("field,edit", MISTAKES,
                         ids=[f"{i}-{m[0]}" for i, m in enumerate(MISTAKES)])
def test_bad_spec_exits_2_with_one_line_naming_the_field(tmp_path, capsys, field, edit):
    spec = _spec_with(tmp_path, edit)
    status = main(["solve", str(spec), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert "\n" not in err and "Traceback" not in err
    assert field.split("[")[0].split(".")[0] in err
    assert field in err or field.split("[")[0] in err, err
    assert str(spec) in err
    assert not (tmp_path / "out" / "plan.json").exists()


def test_missing_file_exits_2(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "nope.yaml"), "--quiet"]) == 2
    assert "nope.yaml" in capsys.readouterr().err


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_solve_writes_schema_valid_plan_and_figures(tmp_path, capsys, reuse_shipped_plans):
    out = tmp_path / "out"
    assert main(["solve", str(PROBLEMS / "step_up.yaml"), "--out", str(out), "--quiet"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    jsonschema.validate(plan, SCHEMA)
    assert plan["status"] == "ok"
    for name in ("plan.png", "phase.png", "landscapes.png"):
        assert (out / name).stat().st_size > 1000
    text = capsys.readouterr().out
    assert "cost S" in text and "step_up" in text


def test_infeasible_exits_3_and_reports(tmp_path, capsys):
    status = main(["solve", str(PROBLEMS / "infeasible_corridor.yaml"), "--out", str(tmp_path),
                   "--quiet"])
    assert status == 3
    assert "infeasible" in capsys.readouterr().err


@pytest.mark.slow
def test_infeasible_step_keeps_partial_plan(tmp_path, capsys):
    """A step window too short to reach past a gap: step k fails, steps before it are kept."""
    data = yaml.safe_load((PROBLEMS / "gap.yaml").read_text())
    data["robot"]["step_length"] = [0.05, 0.12]
    # steps this short hold no 0.1 s double support: the instant switch, so steps before the
    # gap are found and the gap is what fails
    data["gait"]["double_support"] = 0
    spec = tmp_path / "short.yaml"
    spec.write_text(yaml.safe_dump(data))
    status = main(["solve", str(spec), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert status == 3
    assert "step" in err
    plan = json.loads((tmp_path / "out" / "plan.json").read_text())
    jsonschema.validate(plan, SCHEMA)
    assert plan["status"] == "infeasible" and plan["message"]
    assert len(plan["steps"]) >= 1


def test_unwritable_out_is_bad_input(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    status = main(["solve", str(PROBLEMS / "flat.yaml"), "--out", str(blocker), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and "--out" in err and "\n" not in err


def test_infeasible_path_still_writes_partial_plan(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["solve", str(PROBLEMS / "infeasible_corridor.yaml"), "--out", str(out),
                 "--quiet"]) == 3
    plan = json.loads((out / "plan.json").read_text())
    jsonschema.validate(plan, SCHEMA)
    assert plan["status"] == "infeasible" and "waypoints[1]" in plan["message"]
    assert plan["steps"] == [] and len(plan["footholds"]) == 1
    assert plan["com_path"]["planned"] is False


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_contact_never_pulls(tmp_path, capsys):
    """A fast CoM over a curved path: every plan that is reported solved has a pushing foot."""
    data = json.loads(json.dumps(GOOD))
    data["com_path"]["waypoints"][0] = {"x": 0.6, "heading": 5, "z": 1.05}
    data["gait"]["apex_velocity"] = 1.2
    spec = tmp_path / "pull.yaml"
    spec.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    status = main(["solve", str(spec), "--out", str(out), "--quiet", "--no-figures"])
    assert status in (0, 3)
    plan = json.loads((out / "plan.json").read_text())
    checks = plan["verification"]["checks"]
    assert checks["normal_force"]["enforced"]
    if status == 0:
        assert checks["normal_force"]["value"] >= -1e-6


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_top_level_apex_velocity_is_the_one_used_over_f0(tmp_path):
    data = json.loads(json.dumps(GOOD))
    data["gait"]["apex_velocity"] = 3.0
    data["gait"]["apex_velocities"] = [1.0]
    spec = tmp_path / "av.yaml"
    spec.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["solve", str(spec), "--out", str(out), "--quiet", "--no-figures"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    assert plan["apex_velocity"] == 1.0
    assert all(s["apex_velocity"] == [1.0, 1.0] for s in plan["steps"])


# -- outputs written whole, reproducible on request -------------------------------------------
def test_cli_leaves_no_temporary_files(tmp_path, small_spec):
    spec = small_spec
    out = tmp_path / "out"
    assert main(["solve", str(spec), "--out", str(out), "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["landscapes.png", "phase.png", "plan.json", "plan.png", "timeline.png"]


def _timings(obj, key=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _timings(v, k if k == "seconds" or k.endswith("_seconds") else key)
    elif isinstance(obj, list):
        for v in obj:
            yield from _timings(v, key)
    elif key and isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield obj


@pytest.mark.parametrize("duration", [0.1, 0.0])
def test_reproducible_cli_runs_are_byte_identical(tmp_path, capsys, small_yaml, duration):
    spec = tmp_path / "spec.yaml"
    text = small_yaml.replace("foot_search: grid", "foot_search: nlp")
    spec.write_text(text.replace("max_steps: 5", f"max_steps: 5, double_support: {duration}"))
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
    assert all("seconds" in s["grid"] for s in data["steps"])
    assert all(("double_support" in s) == (duration > 0) for s in data["steps"])
    # the foothold refinement (Newton on dp's footholds, the nlp default) runs with and
    # without double support: every step records its (zeroed) time
    assert all("seconds" in s.get("nlp", {}) for s in data["steps"])


def test_default_plan_json_keeps_the_timings(tmp_path, small_spec):
    spec = small_spec
    assert main(["solve", str(spec), "--out", str(tmp_path), "--quiet", "--no-figures"]) == 0
    data = json.loads((tmp_path / "plan.json").read_text())
    jsonschema.validate(data, SCHEMA)
    assert data["timings"]["total"] > 0 and any(v > 0 for v in _timings(data))


def test_default_out_dir_stays_under_out(tmp_path, monkeypatch, small_yaml):
    """A spec name such as "../../x" or "/abs" cannot send the default output elsewhere."""
    monkeypatch.chdir(tmp_path)
    for k, name in enumerate(["../../escape", "/abs/path", ".."]):
        spec = tmp_path / f"s{k}.yaml"
        spec.write_text(f"name: {json.dumps(name)}\n" + small_yaml)
        assert main(["solve", str(spec), "--quiet", "--no-figures"]) == 0
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("plan.json"))
    assert written == ["out/_.._escape/plan.json", "out/_abs_path/plan.json",
                       "out/problem/plan.json"]
