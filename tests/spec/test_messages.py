"""Messages for the usual slips: "did you mean" for misspelt keys, values and problem names;
lengths given in centimetres named as such, before any budget is estimated."""

import copy

import pytest

from planner.cli.main import main
from planner.errors import SpecError
from planner.spec.loader import load_problem
from planner.problems import resolve_spec, shipped_problems
from planner.errors import did_you_mean

BASE = {
    "terrain": {"points": [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.6, "heading": 0}, {"x": 1.8, "z": 1.10, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.4},
}


def edited(section: str, key: str, value, drop: str | None = None) -> dict:
    out = copy.deepcopy(BASE)
    sec = out.setdefault(section, {}) if section else out
    if drop:
        del sec[drop]
    sec[key] = value
    return out


def message_of(raw) -> str:
    with pytest.raises(SpecError) as info:
        load_problem(raw)
    return str(info.value)


def test_did_you_mean_reads_dashes_and_case_and_stays_quiet_when_nothing_is_close():
    assert did_you_mean("step-up", ["step_up", "step_down"]) == " (did you mean 'step_up'?)"
    assert did_you_mean("Step_Lenght", ["step_length", "leg_length"]) == \
        " (did you mean 'step_length'?)"
    assert did_you_mean("zzzz", ["step_up", "flat"]) == ""
    assert did_you_mean(3, ["step_up"]) == ""


@pytest.mark.parametrize("raw, field, near", [
    (edited("robot", "step-length", [0.1, 0.4], drop="step_length"), "robot.step-length",
     "step_length"),
    (edited("gait", "goalx", 1.4, drop="goal_x"), "gait.goalx", "goal_x"),
    (edited("", "comp_path", BASE["com_path"], drop="com_path"), "comp_path", "com_path"),
    (edited("solver", "plannr", "greedy"), "solver.plannr", "planner"),
    (edited("solver", "phase", "exakt"), "solver.phase", "exact"),
    (edited("terrain", "generator", "stares", drop="points"), "terrain.generator", "stairs"),
])
def test_misspelt_keys_and_values_get_the_nearest_name(raw, field, near):
    message = message_of(raw)
    assert f": {field}: " in message and f"(did you mean '{near}'?)" in message, message
    assert "\n" not in message


def test_unrelated_key_gets_no_suggestion_but_the_allowed_list():
    message = message_of(edited("robot", "colour", "red"))
    assert "did you mean" not in message and "allowed here: com_offset" in message


def test_misspelt_problem_name(capsys):
    assert "step_up" in shipped_problems()
    with pytest.raises(SpecError, match=r"\(did you mean 'step_up'\?\)"):
        resolve_spec("step-up")
    assert main(["solve", "step-up", "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'step_up'?" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("planner", ["nlp", "greedy", "dp"])
def test_step_window_in_cm_is_named_as_cm_before_the_budget(planner):
    raw = edited("robot", "step_length", [10, 30])
    raw["solver"] = {"planner": planner, "memory_budget": 3.0}
    message = message_of(raw)
    assert ": robot.step_length: " in message, message
    assert "values are metres: did you mean 0.10-0.30?" in message
    assert "budget" not in message and "grid_step" not in message


@pytest.mark.parametrize("key, value, field, hint", [
    ("com_offset", [85, 110], "robot.com_offset", "did you mean 0.85-1.10?"),
    ("foot_margin", 2, "robot.foot_margin", "did you mean 0.02?"),
    ("swing_clearance", 5, "robot.swing_clearance", "did you mean 0.05?"),
])
def test_other_lengths_in_cm(key, value, field, hint):
    message = message_of(edited("robot", key, value))
    assert f": {field}: " in message and hint in message, message


def test_step_longer_than_two_legs_on_a_long_terrain():
    raw = edited("robot", "step_length", [10, 30])
    raw["terrain"] = {"points": [[-1.0, 0.0], [100.0, 0.0]]}
    message = message_of(raw)
    assert "longer than two legs (2 x 1.1 m, c_max standing for robot.leg_length)" in message
    assert "did you mean 0.10-0.30?" in message


@pytest.mark.parametrize("leg, window, field, fix", [
    (1.0, [0.1, 2.5], "robot.step_length", "set robot.leg_length if the leg is longer"),
    (0.5, [0.1, 1.2], "robot.step_length", "shorten the step window"),
    (None, [0.1, 3.5], "robot.step_length", "shorten the step window or extend the terrain"),
])
def test_long_steps_that_are_not_centimetres_get_another_fix(leg, window, field, fix):
    raw = edited("robot", "step_length", window)
    raw["robot"]["leg_length"] = leg
    message = message_of(raw)
    assert f": {field}: " in message and fix in message and "did you mean" not in message


def test_a_margin_longer_than_a_short_leg_is_not_read_as_centimetres():
    raw = edited("robot", "foot_margin", 0.6)
    raw["robot"]["leg_length"] = 0.5
    message = message_of(raw)
    assert "make it shorter than the leg" in message and "did you mean" not in message


def test_without_leg_length_c_max_stands_for_the_leg_only_against_centimetres():
    low = edited("robot", "com_offset", [0.001, 0.0015])      # a corridor just above ground
    low["com_path"] = {"start": {"x": -0.8, "z": 0.0012, "heading": 0},
                       "waypoints": [{"x": 0.1, "z": 0.0012, "heading": 0}]}
    low["terrain"] = {"points": [[-1.0, 0.0], [2.0, 0.0]]}
    low["gait"]["goal_x"] = 0.1
    load_problem(low)              # step 0.4 m > 2 x 0.0015 m: not refused
    low["robot"]["step_length"] = [10, 40]
    assert "did you mean 0.10-0.40?" in message_of(low)


def test_plausible_metre_values_pass():
    ok = edited("robot", "step_length", [0.10, 0.80])
    ok["robot"]["leg_length"] = 1.0
    assert load_problem(ok).robot.step_length == (0.10, 0.80)


def test_misspelt_planner_name_when_planning_starts(capsys):
    assert main(["solve", "step_up", "--set", "solver.planner=greedyy", "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "solver.planner: unknown planner 'greedyy' (did you mean 'greedy'?)" in err


def test_misspelt_override_key(capsys):
    assert main(["solve", "step_up", "--set", "gait.goalx=1.2", "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "gait.goalx: unknown key (did you mean 'goal_x'?)" in err


def test_a_metre_long_step_is_held_to_two_legs_without_leg_length():
    """A step window reaching 1 m or more beyond twice c_max is refused naming the window (it
    was left to the planner, whose steps then all failed on friction); with robot.leg_length
    long enough it passes."""
    raw = edited("robot", "step_length", [1.0, 2.9])
    message = message_of(raw)
    assert ": robot.step_length: " in message, message
    assert "longer than two legs (2 x 1.1 m, c_max standing for robot.leg_length)" in message
    assert "set robot.leg_length if the leg is longer" in message
    raw["robot"]["leg_length"] = 1.6
    assert load_problem(raw).robot.step_length == (1.0, 2.9)


def test_heights_in_centimetres_are_named_at_the_corridor():
    raw = edited("terrain", "points", [[-1.0, 0.0], [0.2, 0.0], [0.3, 15.0], [2.0, 15.0]])
    message = message_of(raw)
    assert "below the CoM corridor" in message
    assert "the terrain's heights span 15 m: values are metres (heights in centimetres?)" in \
        message


def test_a_profile_in_centimetres_beside_a_path_in_metres_is_said():
    """x and z in centimetres put the step 20-30 m out, past the 2.6 m path, which plans on the
    flat start: the problem loads, with an information line saying so."""
    raw = edited("terrain", "points", [[-100.0, 0.0], [20.0, 0.0], [30.0, 15.0], [200.0, 15.0]])
    (note,) = load_problem(raw).notes
    assert "the terrain spans 300 m, 115 times the CoM path (2.6 m)" in note
    assert "centimetres" in note
    assert load_problem(BASE).notes == ()
