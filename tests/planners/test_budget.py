"""Work and memory budgets: specs past them are refused before any work, in one line naming
the field; the shipped problems fit; the estimate is close above a measured peak."""

import copy
import tracemalloc
import warnings

import numpy as np
import pytest
import yaml

from planner import solve
from planner.cli.main import main
from planner.errors import SpecError
from planner.planners.budget import ACCURACY, BASE_BYTES, GIB, estimate
from planner.planners.budget import load_problem
from planner.spec.loader import SolverOptions
from planner.problems import shipped_problems

BASE = {
    "terrain": {"points": [[-1.0, 0.0], [2.5, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 2.2, "z": 0.95, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5},
    "solver": {"planner": "greedy"},      # the paper's loop; the whole-sequence search below
}


def spec(**sections) -> dict:
    """BASE with ``section__key`` entries (or whole sections) replaced."""
    out = copy.deepcopy(BASE)
    for key, value in sections.items():
        if "__" in key:
            sec, sub = key.split("__")
            out[sec][sub] = value
        else:
            out[key] = value
    if "planner" not in out["solver"]:
        out["solver"]["planner"] = "greedy"
    return out


FREE = [{"x": 0.5, "heading": 0}, {"x": 1.0, "heading": 0}, {"x": 2.2, "z": 0.95, "heading": 0}]

# The cases measured to exhaust a 24 GiB machine or take days, and the field each must name.
REFUSED = {
    # 100k grid points and ~8k terrain vertices in a window: it asked for a 7.45 GiB matrix
    # before the candidates were merged in linear memory; its landscapes (108k candidates x 40
    # nodes, about 2 GiB) are still over a 2 GiB budget.
    "grid_step_on_dense_terrain": (spec(
        terrain={"generator": "rough", "x_range": [-1.0, 2.5], "spacing": 3.6e-5,
                 "amplitude": 0.0, "seed": 1},
        robot__step_length=[0.1, 0.399],
        solver={"grid_step": 3e-6, "memory_budget": 2.0}), "solver.grid_step"),
    "perturbation_steps_maximum": (spec(
        solver={"phase": "perturbation", "perturbation_steps": 1_000_000}),
        "solver.perturbation_steps"),
    "z_samples_maximum": (spec(com_path={**BASE["com_path"], "waypoints": FREE,
                                         "z_samples": 1001}), "com_path.z_samples"),
    "many_free_waypoints": (spec(com_path={**BASE["com_path"], "waypoints": [
        {"x": float(x), "heading": 0} for x in np.linspace(-0.7, 2.2, 10_000)]}),
        "com_path.waypoints"),
    "max_steps_maximum": (spec(robot__step_length=[0.0, 0.3], gait__max_steps=100_000,
                               solver__grid_step=3e-6), "gait.max_steps"),
    "max_steps_at_default_grid": (spec(robot__step_length=[0.0, 0.3], gait__max_steps=100_000),
                                  "gait.max_steps"),
    "goal_out_of_reach": (spec(gait__max_steps=3), "gait.max_steps"),
}


@pytest.mark.parametrize("name", list(REFUSED))
def test_refused_up_front_naming_the_field(name):
    """Refused while loading (before any grid is allocated: the peak stays far below what the
    refused run would need), in one line naming the field and the fix. (How fast is for
    ``planner bench``, not for a test.)"""
    raw, field = REFUSED[name]
    tracemalloc.start()
    try:
        with pytest.raises(SpecError) as info:
            load_problem(raw)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = str(info.value)
    assert peak < 64e6, peak
    assert "\n" not in message and f": {field}: " in message, message
    assert "; " in message, f"no fix named: {message}"
    if name != "goal_out_of_reach":
        assert "budget" in message and "null" in message, message


def test_unreachable_goal_says_how_many_steps():
    with pytest.raises(SpecError, match=r"gait.max_steps: .*at least 6 or move gait.goal_x back"):
        load_problem(spec(gait__max_steps=3))
    load_problem(spec(gait__max_steps=6))                      # 6 x 0.4 m covers 2.1 m


def test_cli_refuses_with_exit_2_before_planning(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(REFUSED["z_samples_maximum"][0]))
    status = main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet",
                   "--no-figures"])
    err = capsys.readouterr().err
    assert status == 2, err
    assert len(err.strip().splitlines()) == 1 and "com_path.z_samples" in err
    assert not (tmp_path / "out" / "plan.json").exists()


@pytest.mark.parametrize("name", list(shipped_problems()))
def test_shipped_problems_fit_the_default_budgets(name):
    problem = load_problem(shipped_problems()[name])
    est = estimate(problem)
    assert problem.solver.memory_budget == SolverOptions().memory_budget
    assert est.peak_bytes < 0.1 * problem.solver.memory_budget * GIB
    assert est.seconds < 0.1 * problem.solver.work_budget


@pytest.mark.parametrize("budget", [{"memory_budget": None}, {"memory_budget": 8}])
def test_a_raised_or_null_memory_budget_lets_a_big_spec_through(budget):
    raw = copy.deepcopy(REFUSED["z_samples_maximum"][0])
    raw["solver"].update(budget)
    problem = load_problem(raw)
    assert problem.solver.memory_budget == budget["memory_budget"]
    assert estimate(problem).peak_bytes > SolverOptions().memory_budget * GIB


def test_a_null_work_budget_lets_a_long_spec_through():
    raw = copy.deepcopy(REFUSED["max_steps_at_default_grid"][0])
    raw["solver"]["work_budget"] = None
    problem = load_problem(raw)
    assert estimate(problem).seconds > SolverOptions().work_budget
    # a tighter budget refuses more
    with pytest.raises(SpecError, match="solver.work_budget = 1 s"):
        load_problem(spec(solver__work_budget=1.0, solver__grid_step=1e-4))


@pytest.mark.parametrize("key, value", [("memory_budget", 0), ("work_budget", -1.0),
                                        ("memory_budget", "2 GiB"), ("work_budget", True)])
def test_a_bad_budget_is_refused(key, value):
    with pytest.raises(SpecError, match=f"solver.{key}"):
        load_problem(spec(**{f"solver__{key}": value}))


def test_budgets_round_trip():
    problem = load_problem(spec(solver={"memory_budget": None, "work_budget": 42.0}))
    assert load_problem(problem.to_dict()) == problem


def test_estimate_is_close_above_a_measured_peak():
    """A mid-size run (601 candidates a step), measured with tracemalloc: the estimate (less
    the interpreter's base) lies between the peak and ACCURACY times it (measured: 1.9)."""
    problem = load_problem(spec(solver={"grid_step": 0.0005, "foot_search": "grid",
                                        "path_search": "family"}))
    est = estimate(problem)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        tracemalloc.start()
        try:
            solve(problem)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert peak <= est.peak_bytes - BASE_BYTES <= ACCURACY * peak, (peak, est.summary())


@pytest.mark.parametrize("solver, field", [
    ({"planner": "dp", "grid_step": 2e-5}, "solver.grid_step"),
    ({"planner": "nlp", "grid_step": 2e-5}, "solver.grid_step"),
    ({"planner": "dp", "velocity_levels": 101, "grid_step": 1e-3}, "solver.velocity_levels"),
])
def test_the_whole_sequence_search_counts_every_state(solver, field):
    """dp searches every (foothold, velocity) state of the walk: far more work than greedy."""
    gait = {"apex_velocity": [0.7, 1.3], "max_velocity_change": None} \
        if "velocity_levels" in solver else {}
    raw = spec(solver=solver, gait={**BASE["gait"], **gait})
    with pytest.raises(SpecError) as info:
        load_problem(raw)
    assert info.value.field == field and "whole-sequence search" in str(info.value)
    greedy = copy.deepcopy(raw)
    greedy["solver"]["planner"] = "greedy"
    if "velocity_levels" not in solver:
        load_problem(greedy)             # the same grid is fine for the paper's loop


def test_the_whole_sequence_batches_are_the_estimates():
    """The memory estimate of the whole-sequence search assumes the planners' batch size."""
    from planner.planners import common
    from planner.planners import budget
    assert budget.BATCH_ROWS == common.BATCH_ROWS
