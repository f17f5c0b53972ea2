"""The benchmark suite's files, and the random_stairs generator its random stairs use."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import planner
from planner.geometry.generators import random_stairs
from planner.problems import PROBLEMS_DIR, shipped_problems
from planner.sweep.spec import load_sweep, run_spec

SUITE = PROBLEMS_DIR / "suite.yaml"


def test_suite_expands_to_every_terrain_velocity_and_planner():
    sweep = load_sweep(SUITE)
    runs = list(sweep.runs())
    assert len(sweep) == len(runs) == (6 + 5 + 10 * 5) * 3 * 3
    names = {r.values["name"] for r in runs}
    assert {"flat", "block", "deep_block", "stairs", "gap", "slope", "random_stairs"} <= names
    assert len([n for n in names if n.startswith("rough_")]) == 10
    assert {r.values["solver.planner"] for r in runs} == {"greedy", "dp", "nlp"}
    assert sweep.group_by == ("name", "solver.planner")
    assert len(load_sweep(PROBLEMS_DIR / "suite_1000.yaml")) == 1000


def test_every_suite_run_spec_is_a_valid_problem():
    sweep = load_sweep(SUITE)
    seen = set()
    for run in sweep.runs():
        mapping, label = run_spec(sweep, run)
        key = (run.base, str(mapping["terrain"]))
        if key in seen:
            continue
        seen.add(key)
        problem = planner.load_problem(mapping, source=label)
        assert problem.name == run.values["name"]


def test_sweep_files_are_not_listed_as_problems():
    names = shipped_problems()
    assert "suite" not in names and "suite_1000" not in names and "step_up" in names


def test_random_stairs_are_seeded_and_bounded():
    a = random_stairs((-1.0, 3.0), 0.3, 0.35, 0.2, 5, 3, 0.03)
    b = random_stairs((-1.0, 3.0), 0.3, 0.35, 0.2, 5, 3, 0.03)
    c = random_stairs((-1.0, 3.0), 0.3, 0.35, 0.2, 5, 4, 0.03)
    assert np.array_equal(a.points, b.points) and not np.array_equal(a.points, c.points)
    treads = a.points[1:-1:2, 1]               # the height at the foot of each riser
    rises = np.diff(np.append(treads, a.points[-1, 1]))
    assert len(rises) == 5 and np.all(np.abs(rises) <= 0.2) and np.any(rises != 0)
    assert np.all(np.diff(a.points[:, 0]) > 0)


@pytest.mark.parametrize("kwargs, words", [
    ({"count": 0}, "count"), ({"max_rise": -0.1}, "max_rise"), ({"run": 0.01}, "run"),
    ({"seed": -1}, "seed"), ({"start": 2.9}, "inside x_range")])
def test_random_stairs_refuse_bad_parameters(kwargs, words):
    args = dict(x_range=(-1.0, 3.0), start=0.3, run=0.35, max_rise=0.2, count=5, seed=1,
                riser_width=0.03)
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        random_stairs(**args)


def test_suite_files_live_in_the_package():
    assert Path(PROBLEMS_DIR / "suite" / "rough.yaml").is_file()
