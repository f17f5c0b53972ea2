"""The default double support: 0.1 s with the exact methods, 0 (with an information line) when the
spec asks the paper's methods and leaves gait.double_support unset, and an explicit duration
with the paper's methods refused naming the method's field."""

from __future__ import annotations

import copy

import pytest
import yaml

from planner.cli.main import main
from planner.errors import SpecError
from planner.spec.loader import load_problem
from planner.spec.model import DEFAULT_DOUBLE_SUPPORT

BASE = {
    "name": "base",
    "terrain": {"points": [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.6, "heading": 5}, {"x": 1.8, "heading": 0, "z": 1.10}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5},
}

PAPER = [({"phase": "perturbation"}, "solver.phase"),
         ({"transition": "polyfit"}, "solver.transition"),
         ({"phase": "perturbation", "transition": "polyfit"}, "solver.phase")]


def spec(solver=None, **gait) -> dict:
    out = copy.deepcopy(BASE)
    out["gait"].update(gait)
    if solver is not None:
        out["solver"] = dict(solver)
    return out


def test_the_default_is_a_tenth_of_a_second_with_the_exact_methods():
    assert DEFAULT_DOUBLE_SUPPORT == 0.1
    for solver in (None, {"phase": "exact", "transition": "root"}):
        p = load_problem(spec(solver))
        assert p.gait.double_support == 0.1 and p.notes == ()


@pytest.mark.parametrize("solver, field", PAPER)
def test_the_papers_methods_default_to_the_instant_switch_with_a_note(solver, field):
    p = load_problem(spec(solver))
    assert p.gait.double_support == 0.0
    assert len(p.notes) == 1 and "gait.double_support: 0" in p.notes[0] and field in p.notes[0]
    # the canonical mapping writes the 0 out: reloaded, the same problem and no note
    again = load_problem(p.to_dict())
    assert again == p and again.notes == ()


@pytest.mark.parametrize("solver, field", PAPER)
def test_an_explicit_zero_with_the_papers_methods_loads_without_a_note(solver, field):
    p = load_problem(spec(solver, double_support=0))
    assert p.gait.double_support == 0.0 and p.notes == ()


@pytest.mark.parametrize("solver, field", PAPER)
@pytest.mark.parametrize("duration", [0.1, 0.02])
def test_an_explicit_duration_with_the_papers_methods_is_refused_naming_the_field(
        solver, field, duration):
    with pytest.raises(SpecError) as info:
        load_problem(spec(solver, double_support=duration))
    message = str(info.value)
    assert "\n" not in message and field in message and "gait.double_support: 0" in message
    assert info.value.field == field


def test_the_command_line_shows_the_note_and_refuses_an_explicit_duration(tmp_path, capsys):
    target = tmp_path / "paper.yaml"
    target.write_text(yaml.safe_dump(spec({"phase": "perturbation", "planner": "greedy"})))
    assert main(["solve", str(target), "--no-figures", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err
    assert "info: gait.double_support: 0" in err and "solver.phase" in err
    target.write_text(yaml.safe_dump(spec({"phase": "perturbation", "planner": "greedy"},
                                          double_support=0.1)))
    assert main(["solve", str(target), "--no-figures", "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "solver.phase" in err[0] and "gait.double_support: 0" in err[0]
