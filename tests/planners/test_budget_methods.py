"""The work budget prices the paper's methods under the whole-sequence planners: a spec whose
estimate is far past ``solver.work_budget`` is refused before anything is solved, naming the
method's option (exit 2 on the command line)."""

from __future__ import annotations

import copy

import pytest
import yaml

from planner.bench.performance_iii import PAPER_METHODS_SPEC
from planner.cli.main import main
from planner.planners.budget import estimate
from planner.errors import SpecError
from planner.planners.budget import load_problem

# the bench's paper-methods case, planned with dp
RAW = {**copy.deepcopy(PAPER_METHODS_SPEC), "name": "paper_methods", "solver": {"planner": "dp"}}


def _with(**solver) -> dict:
    raw = copy.deepcopy(RAW)
    raw["solver"].update(solver)
    return raw


def _seconds(**solver) -> float:
    return estimate(load_problem(_with(**solver), budget=False)).seconds


def test_each_method_is_priced_under_dp():
    exact = _seconds()
    assert _seconds(transition="polyfit") > exact
    assert _seconds(phase="perturbation") > _seconds(transition="polyfit")
    # the Euler method's nodes: more steps, more work, in proportion at most
    few, many = _seconds(phase="perturbation", perturbation_steps=200), \
        _seconds(phase="perturbation", perturbation_steps=2000)
    assert few < many < 10.0 * few * 1.01


@pytest.mark.parametrize("solver, field", [
    ({"phase": "perturbation", "transition": "polyfit"}, "solver.phase"),
    ({"transition": "polyfit", "grid_step": 2e-4}, "solver.transition"),
])
def test_a_method_far_past_the_budget_is_refused_naming_it(solver, field):
    raw = _with(**solver, work_budget=5.0)
    with pytest.raises(SpecError) as info:
        load_problem(raw)
    assert info.value.field == field
    assert "whole-sequence search" in str(info.value) and "work_budget" in str(info.value)
    greedy = copy.deepcopy(raw)
    greedy["solver"]["planner"] = "greedy"
    load_problem(greedy)                 # the paper's loop on the same spec is within it


def test_the_command_line_refuses_it_up_front(tmp_path, capsys):
    spec = tmp_path / "paper.yaml"
    spec.write_text(yaml.safe_dump(_with(phase="perturbation", transition="polyfit",
                                         work_budget=5.0)))
    status = main(["solve", str(spec), "--out", str(tmp_path / "out"), "--no-figures"])
    err = capsys.readouterr().err
    assert status == 2
    assert "solver.phase" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "plan.json").exists()
