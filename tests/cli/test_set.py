"""``--set KEY=VALUE`` on ``planner solve`` and ``planner compare``: overrides applied to the spec
file's mapping before validation, shown in plan.json's spec, every mistake one line (exit 2)."""

from __future__ import annotations

import json

import jsonschema
import pytest

from planner.cli.main import build_parser, main
from planner.planners.base import PLANNERS, register_planner
from planner.planners.greedy import GreedyPlanner


def _solve(spec, out, *sets, extra=()):
    argv = ["solve", str(spec), "--out", str(out), "--no-figures", "--quiet", *extra]
    for item in sets:
        argv += ["--set", item]
    return main(argv)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_set_solver_planner_greedy_is_what_plan_json_says(tmp_path, small_spec, schema):
    out = tmp_path / "o"
    assert _solve(small_spec, out, "solver.planner=greedy") == 0
    plan = json.loads((out / "plan.json").read_text())
    jsonschema.validate(plan, schema)
    assert plan["planner"] == "greedy" and plan["spec"]["solver"]["planner"] == "greedy"


def test_set_chooses_another_registered_planner(tmp_path, small_spec):
    class Copy(GreedyPlanner):
        name = "greedy-copy"

    assert Copy.name not in PLANNERS
    register_planner(Copy)
    try:
        assert _solve(small_spec, tmp_path / "o", "solver.planner=greedy-copy") == 0
    finally:
        PLANNERS.pop(Copy.name)
    plan = json.loads((tmp_path / "o" / "plan.json").read_text())
    assert plan["planner"] == "greedy-copy" and plan["spec"]["solver"]["planner"] == "greedy-copy"


def test_overrides_show_in_plan_json_spec_and_the_name_stays_the_files(tmp_path, small_spec,
                                                                       capsys):
    out = tmp_path / "o"
    assert main(["solve", str(small_spec), "--out", str(out), "--no-figures",
                 "--set", "solver.grid_step=0.02", "--set", "gait.goal_x=-0.3",
                 "--set", "robot.friction=null", "--set", "gait.goal_x=-0.25",
                 "--set", "com_path.start.z=0.96"]) == 0
    plan = json.loads((out / "plan.json").read_text())
    spec = plan["spec"]
    assert spec["solver"]["grid_step"] == 0.02
    assert spec["gait"]["goal_x"] == -0.25                 # the later --set wins
    assert spec["robot"]["friction"] is None
    assert spec["com_path"]["start"]["z"] == 0.96
    assert plan["problem"] == "spec" == spec["name"]        # the file's stem
    assert plan["footholds"][-1][0] >= -0.25 - 1e-12
    err = capsys.readouterr().err
    assert "--set solver.grid_step=0.02" in err.splitlines()[0]


def test_an_override_can_add_a_key_to_an_existing_section(tmp_path, small_spec):
    assert _solve(small_spec, tmp_path / "o", "robot.leg_length=1.5",
                  "gait.progress_weight=0.1") == 0
    spec = json.loads((tmp_path / "o" / "plan.json").read_text())["spec"]
    assert spec["robot"]["leg_length"] == 1.5 and spec["gait"]["progress_weight"] == 0.1


def test_default_out_dir_is_the_files_name(tmp_path, monkeypatch, small_spec):
    monkeypatch.chdir(tmp_path)
    assert main(["solve", str(small_spec), "--no-figures", "--quiet",
                 "--set", "name=renamed"]) == 0
    assert (tmp_path / "out" / "renamed" / "plan.json").exists()
    assert main(["solve", str(small_spec), "--no-figures", "--quiet",
                 "--set", "solver.grid_step=0.02"]) == 0
    assert (tmp_path / "out" / "spec" / "plan.json").exists()


def test_set_on_a_shipped_problem(tmp_path, capsys):
    assert _solve("step_up", tmp_path / "o", "solver.foot_search=grid", "solver.grid_step=0.02",
                  "gait.goal_x=-0.3") == 0
    plan = json.loads((tmp_path / "o" / "plan.json").read_text())
    assert plan["problem"] == "step_up" and plan["spec"]["gait"]["goal_x"] == -0.3


@pytest.mark.parametrize("item,starts,says", [
    ("solver.planner", "--set: ", "has no '='"),
    ("=greedy", "--set: ", "has an empty key"),
    ("solver..planner=greedy", "--set: ", "empty part"),
])
def test_a_malformed_set_exits_2_with_one_line_naming_set_and_the_fix(tmp_path, small_spec,
                                                                      capsys, item, starts, says):
    assert _solve(small_spec, tmp_path / "o", item) == 2
    err = _one_line_error(capsys)
    assert err.startswith(starts) and says in err and "write KEY=VALUE" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("item,field,says", [
    ("solver.plannr=dp", "solver.plannr", "unknown key"),
    ("robot.wings=2", "robot.wings", "unknown key"),
    ("gait.apex_velocity=-1", "gait.apex_velocity", "must be > 0"),
    ("gait.apex_velocity=[1.3, 0.7]", "gait.apex_velocity", "0 < v_min < v_max"),
    ("com_path.waypoints[0].heading=95", "com_path.waypoints[0].heading", "(-90, 90)"),
    ("solver.planner=nosuch", "solver.planner", "unknown planner"),
])
def test_a_bad_override_is_named_in_the_files_message(tmp_path, small_spec, capsys, item, field,
                                                      says):
    assert _solve(small_spec, tmp_path / "o", item) == 2
    err = _one_line_error(capsys)
    assert err.startswith(f"{small_spec}: {field}: ") and says in err
    if "unknown planner" not in err:      # known when planning starts, not at loading
        assert err.endswith(f"(from --set {item})")


@pytest.mark.parametrize("item,says", [
    ("gait.goal_x=010", "leading zero"),
    ("gait.goal_x=1:30", "base-60"),
    ("gait={<<: {goal_x: 1}}", "merge keys"),
    ("gait.goal_x=" + "9" * 5000, "digits"),
    ("gait.apex_velocity.low=1", "not a mapping"),
    ("com_path.waypoints[3].z=1", "no [3]"),
])
def test_values_and_paths_refused_like_a_files(tmp_path, small_spec, capsys, item, says):
    assert _solve(small_spec, tmp_path / "o", item) == 2
    err = _one_line_error(capsys)
    assert err.startswith(f"--set: {item.partition('=')[0]}: ") and says in err
    assert len(err) < 400


def test_a_huge_number_from_set_is_refused_by_the_field_check(tmp_path, small_spec, capsys):
    assert _solve(small_spec, tmp_path / "o", "gait.goal_x=1e300") == 2
    assert "within +-1e+06" in _one_line_error(capsys)


def test_set_on_a_spec_that_is_no_mapping_says_what_the_file_is(tmp_path, capsys):
    spec = tmp_path / "empty.yaml"
    spec.write_text("")
    assert _solve(spec, tmp_path / "o", "gait.goal_x=1") == 2
    assert "the spec is empty" in _one_line_error(capsys)


def test_set_is_repeatable_on_solve_and_compare():
    parser = build_parser()
    for command in ("solve", "compare"):
        args = parser.parse_args([command, "x", "--set", "a.b=1", "--set", "c=[1, 2]"])
        assert args.overrides == ["a.b=1", "c=[1, 2]"]
        assert parser.parse_args([command, "x"]).overrides == []


def test_compare_takes_set_and_records_the_spec(tmp_path, small_spec, monkeypatch, capsys):
    import planner.cli.compare as compare_cli
    from planner.planners.compare import Variant
    monkeypatch.setattr(compare_cli, "VARIANTS", (Variant("greedy-grid", "greedy", "grid"),))
    out = tmp_path / "c"
    assert main(["compare", str(small_spec), "--out", str(out), "--quiet",
                 "--set", "solver.grid_step=0.02", "--set", "gait.goal_x=-0.3"]) == 0
    document = json.loads((out / "compare.json").read_text())
    assert document["spec"]["solver"]["grid_step"] == 0.02
    assert document["spec"]["gait"]["goal_x"] == -0.3 and document["problem"] == "spec"
    assert main(["compare", str(small_spec), "--out", str(out), "--set", "gait.goal_x"]) == 2
    assert _one_line_error(capsys).startswith("--set: ")
