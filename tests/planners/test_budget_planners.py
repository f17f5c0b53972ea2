"""The work budget prices each planner's own search: the whole-sequence planners (dp, and the
default nlp with its dp warm start) search every (foothold, velocity) state of the walk, and on a
terrain with many vertices each vertex is such a state. A spec over the budget under them but
within it under greedy is refused only under them, naming ``solver.planner``."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from planner.cli.main import main
from planner.errors import SpecError
from planner.planners.budget import estimate
from planner.planners.budget import load_problem
from planner.problems import shipped_problems

X_RANGE = (-1.0, 2.5)


def rough(vertices: int, planner: str = "nlp", **solver) -> dict:
    """A gently rough terrain of about ``vertices`` vertices under ``planner``."""
    spacing = (X_RANGE[1] - X_RANGE[0]) / vertices
    return {
        "terrain": {"generator": "rough", "x_range": list(X_RANGE), "spacing": spacing,
                    "amplitude": 0.2 * spacing, "seed": 1},
        "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
        "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                     "waypoints": [{"x": 2.2, "z": 0.95, "heading": 0}]},
        "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5},
        "solver": {"planner": planner, "work_budget": None, **solver},
    }


def seconds(raw: dict, planner: str, source=None) -> float:
    raw = copy.deepcopy(raw)
    raw.setdefault("solver", {})["planner"] = planner
    return estimate(load_problem(raw, source=source, budget=False)).seconds


@pytest.mark.parametrize("vertices", [300, 3000, 30000])
def test_the_whole_sequence_planners_cost_at_least_greedy(vertices):
    raw = rough(vertices)
    greedy = seconds(raw, "greedy")
    assert seconds(raw, "dp") >= greedy
    assert seconds(raw, "nlp") >= seconds(raw, "dp")


def test_the_shipped_problems_order_the_planners_the_same_way():
    for name, path in shipped_problems().items():
        raw = yaml.safe_load(path.read_text())
        greedy = seconds(raw, "greedy", path)
        assert seconds(raw, "dp", path) >= greedy, name
        assert seconds(raw, "nlp", path) >= seconds(raw, "dp", path), name


def test_every_vertex_on_the_walk_is_a_state_of_the_search():
    """The stage counts at least the walk's terrain vertices, counted here from the terrain."""
    raw = rough(3000)
    problem = load_problem(raw, budget=False)
    stage = next(s for s in estimate(problem).stages if s.name == "whole-sequence search")
    states = int(stage.size.split()[0])
    xs = np.asarray(problem.terrain.vertices_x, float)
    s_min, s_max = problem.robot.step_length
    on_walk = np.count_nonzero((xs >= problem.gait.first_foot + s_min)
                               & (xs <= problem.gait.goal_x + s_max))
    grid = math.ceil((problem.gait.goal_x + s_max - problem.gait.first_foot)
                     / problem.solver.grid_step)
    assert on_walk > grid                  # the vertices, not the grid, make this search large
    assert states >= on_walk + grid


def test_the_search_grows_faster_than_greedy_with_the_vertices():
    few, many = rough(1000), rough(10000)
    greedy_ratio = seconds(many, "greedy") / seconds(few, "greedy")
    dp_ratio = seconds(many, "dp") / seconds(few, "dp")
    assert greedy_ratio <= 10.0            # greedy: each step's window, linear at most
    assert dp_ratio > 3.0 * greedy_ratio    # states x window: both grow with the vertices


def test_greedy_prices_its_foothold_refinement_per_terrain_piece():
    """The Newton refinement (``foot_search: nlp``) works on every terrain piece of a window:
    greedy on a dense terrain costs more with it than on the grid alone."""
    raw = rough(30000, "greedy")
    grid = copy.deepcopy(raw)
    grid["solver"]["foot_search"] = "grid"
    refined = estimate(load_problem(raw, budget=False))
    stage = next(s for s in refined.stages if s.name == "foothold refinement")
    assert stage.field == "solver.foot_search"
    assert refined.seconds > 2.0 * estimate(load_problem(grid, budget=False)).seconds


def _between() -> tuple[dict, float]:
    """A spec, and a work budget between its greedy and its default-planner estimates."""
    raw = rough(10000)
    greedy, default = seconds(raw, "greedy"), seconds(raw, "nlp")
    assert default > 4.0 * greedy
    raw["solver"]["work_budget"] = math.sqrt(greedy * default)
    del raw["solver"]["planner"]                # the default planner
    return raw, raw["solver"]["work_budget"]


def test_refused_under_the_default_planner_only_naming_solver_planner():
    raw, _ = _between()
    with pytest.raises(SpecError) as info:
        load_problem(raw)
    assert info.value.field == "solver.planner"
    assert "whole-sequence search" in str(info.value) and "greedy" in str(info.value)
    for planner, refused in (("dp", True), ("greedy", False)):
        other = copy.deepcopy(raw)
        other["solver"]["planner"] = planner
        if refused:
            with pytest.raises(SpecError) as info:
                load_problem(other)
            assert info.value.field == "solver.planner"
        else:
            load_problem(other)


def test_the_command_line_refuses_it_up_front(tmp_path, capsys):
    raw, _ = _between()
    spec = tmp_path / "dense.yaml"
    spec.write_text(yaml.safe_dump(raw))
    status = main(["solve", str(spec), "--out", str(tmp_path / "out"), "--no-figures"])
    err = capsys.readouterr().err
    assert status == 2
    assert "solver.planner" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "plan.json").exists()
