"""Spec overrides (``--set KEY=VALUE``): dotted keys into the raw mapping, values read by the spec
file's own safe YAML loader, every mistake one line naming the key (planner/overrides.py)."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from planner import SpecError, load_problem
from planner.overrides import apply_overrides, parse_key, parse_override
from planner.yaml_io import _Loader

PROBLEMS = Path(__file__).resolve().parents[2] / "planner" / "problems"
RAW = yaml.safe_load((PROBLEMS / "step_up.yaml").read_text())


def _refused(items, mapping=None) -> SpecError:
    with pytest.raises(SpecError) as info:
        apply_overrides(RAW if mapping is None else mapping, items)
    assert "\n" not in str(info.value)
    return info.value


# -- what is set ----------------------------------------------------------------------------------
def test_values_are_yaml_and_land_on_their_dotted_key():
    out = apply_overrides(RAW, ["solver.planner=dp", "gait.apex_velocity=[0.7,1.3]",
                                "robot.friction=null", "gait.goal_x=1.2", "gait.max_steps=0x10",
                                "name='quoted: text'", "com_path.start={x: -0.8, z: 0.9, "
                                "heading: 5}"])
    assert out["solver"] == {"planner": "dp"}          # a missing section is created
    assert out["gait"]["apex_velocity"] == [0.7, 1.3]
    assert out["robot"]["friction"] is None and "friction" in out["robot"]
    assert out["gait"]["goal_x"] == 1.2 and isinstance(out["gait"]["goal_x"], float)
    assert out["gait"]["max_steps"] == 16
    assert out["name"] == "quoted: text"
    assert out["com_path"]["start"] == {"x": -0.8, "z": 0.9, "heading": 5}


@pytest.mark.parametrize("text", ["1e-3", "-.5", "0x10", "0o10", "0b11", "1_000", "yes", "~",
                                  ".inf", "'010'", "[1, {a: 2}]", "2024-01-01", "!!float 1"])
def test_values_read_as_in_a_spec_file(text):
    value = apply_overrides(RAW, [f"gait.x={text}"])["gait"]["x"]
    assert value == yaml.load(f"x: {text}\n", Loader=_Loader)["x"]
    assert type(value) is type(yaml.load(f"x: {text}\n", Loader=_Loader)["x"])


def test_list_indices_and_nested_keys():
    out = apply_overrides(RAW, ["com_path.waypoints[0].z=1.0", "terrain.points[1]=[0.2, 0.01]",
                                "terrain.points[1][1]=0.02"])
    assert out["com_path"]["waypoints"][0] == {"x": 0.6, "heading": 0, "z": 1.0}
    assert out["terrain"]["points"][1] == [0.2, 0.02]


def test_the_input_mapping_is_not_changed():
    before = copy.deepcopy(RAW)
    apply_overrides(RAW, ["com_path.waypoints[0].z=1.0", "robot.friction=0.5",
                          "terrain.points[0][1]=0.1", "solver.phase=perturbation"])
    assert RAW == before


def test_later_items_win_and_an_empty_section_is_filled():
    out = apply_overrides({**RAW, "solver": None}, ["solver.phase=perturbation",
                                                    "solver.phase=exact"])
    assert out["solver"] == {"phase": "exact"}


def test_an_empty_value_is_null_and_the_key_is_stripped():
    out = apply_overrides(RAW, [" robot.leg_length =", "gait.goal_x= 1.3"])
    assert out["robot"]["leg_length"] is None and out["gait"]["goal_x"] == 1.3


def test_value_with_an_equals_sign_keeps_it():
    assert apply_overrides(RAW, ["name=a=b"])["name"] == "a=b"


def test_parse_key_steps():
    assert parse_key("com_path.waypoints[1].z") == ["com_path", "waypoints", 1, "z"]
    assert parse_key("terrain.points[3][0]") == ["terrain", "points", 3, 0]
    assert parse_override("gait.apex_velocity=1")[1:] == (["gait", "apex_velocity"], 1)


# -- mistakes -------------------------------------------------------------------------------------
@pytest.mark.parametrize("item,what", [
    ("solver.planner", "has no '='"),
    ("=dp", "has an empty key"),
    ("  =dp", "has an empty key"),
    ("solver..planner=dp", "empty part"),
    (".planner=dp", "empty part"),
    ("solver.=dp", "empty part"),
    ("solver.plan ner=dp", "not a name"),
    ("solver.planner[x]=dp", "not a name"),
])
def test_a_malformed_item_names_set_and_the_fix(item, what):
    message = str(_refused([item]))
    assert message.startswith("--set: ") and what in message
    assert "write KEY=VALUE" in message and "solver.planner=dp" in message


def test_a_very_long_item_is_cut_in_the_message():
    message = str(_refused(["x" * 5000]))
    assert len(message) < 400 and "..." in message


@pytest.mark.parametrize("item,what", [
    ("gait.goal_x=010", "leading zero"),
    ("gait.goal_x=1:30", "base-60"),
    ("gait={<<: {a: 1}}", "merge keys"),
    ("gait.goal_x=" + "9" * 5000, "digits"),
    ("gait.goal_x=[1", "YAML syntax error"),
    ("gait.goal_x={a: 1, a: 2}", "duplicate key"),
    ("terrain.points=" + "[" * 100 + "]" * 100, "deeper than"),
    ("name=\"\\ud800\"", "surrogate"),
])
def test_values_meet_the_spec_files_refusals(item, what):
    error = _refused([item])
    key = item.partition("=")[0]
    assert str(error).startswith(f"--set: {key}: ") and what in str(error)
    assert error.field == key and len(str(error)) < 400


def test_a_name_set_with_a_control_character_is_refused_like_a_files():
    """The name rule is the loader's, for files, overrides and mappings alike."""
    mapping = apply_overrides(RAW, ["name=\"a\\tb\""])
    with pytest.raises(SpecError) as info:
        load_problem(mapping)
    assert info.value.field == "name" and "control character \\t" in str(info.value)


def test_aliases_in_a_value_are_limited_like_a_files():
    laughs = "[" + ", ".join(["&a [1,2,3,4,5,6,7,8,9]"] + ["*a"] * 8) + "]"
    assert apply_overrides(RAW, [f"terrain.x={laughs}"])["terrain"]["x"][1] == list(range(1, 10))
    value = "&a0 [0,0,0,0,0,0,0,0,0]"
    for i in range(1, 8):
        value = f"&a{i} [" + ", ".join([value] + [f"*a{i - 1}"] * 8) + "]"
    assert "aliases that add" in str(_refused([f"terrain.x={value}"]))


@pytest.mark.parametrize("item,what", [
    ("gait.apex_velocity.low=1", "gait.apex_velocity is a float, not a mapping"),
    ("com_path.waypoints.z=1", "give an index first, such as com_path.waypoints[0].z"),
    ("com_path.waypoints[7].z=1", "has 2 item(s), so no [7]"),
    ("robot[0]=1", "robot is a dict, not a list"),
    ("solver[0]=1", "solver is missing or null, so it has no [0]"),
    ("terrain.points[0][0][0]=1", "terrain.points[0][0] is a float, not a list"),
])
def test_a_path_through_a_non_mapping_is_an_error_naming_the_key(item, what):
    error = _refused([item])
    assert error.field == item.partition("=")[0] and what in str(error)


def test_a_spec_that_is_no_mapping_cannot_be_overridden():
    assert "not a mapping" in str(_refused(["a=1"], mapping=[1, 2]))
    assert apply_overrides(None, ["a=1"]) == {"a": 1}


# -- validated like a file ------------------------------------------------------------------------
def test_the_loader_validates_the_overridden_mapping_under_the_files_name():
    path = PROBLEMS / "step_up.yaml"
    problem = load_problem(apply_overrides(RAW, ["solver.foot_search=grid",
                                                 "gait.apex_velocity=1.2"]), source=path)
    assert problem.name == "step_up" and problem.source == str(path)
    assert problem.solver.foot_search == "grid" and problem.gait.apex_velocity == 1.2
    with pytest.raises(SpecError) as info:
        load_problem(apply_overrides(RAW, ["solver.plannr=dp"]), source=path)
    assert str(info.value).startswith(f"{path}: solver.plannr: unknown key")
    with pytest.raises(SpecError) as info:
        load_problem(apply_overrides(RAW, ["robot.wings=2"]), source=path)
    assert info.value.field == "robot.wings"


def test_a_mapping_without_source_is_still_named_mapping():
    with pytest.raises(SpecError, match="^<mapping>: "):
        load_problem(apply_overrides(RAW, ["gait.goal_x=-5"]))
    assert load_problem(RAW).name == "problem"
