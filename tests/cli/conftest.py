"""Shared by the command-line tests: the plan schema, a small fast spec, and the session's plans
of the shipped problems handed to the command line instead of planning them again."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from planner.cli import common
from planner.spec.loader import load_problem
from planner.spec.shipped import shipped_problems

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "planner" / "plan.schema.json").read_text())

#: A five-step problem on flat ground with a grid search: plans in a fraction of a second.
SMALL = """\
terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: &level 0}
  waypoints: [{x: 0.6, heading: *level}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: -0.2, max_steps: 5}
solver: {foot_search: grid, grid_step: 0.01}
"""


@pytest.fixture(scope="session")
def schema() -> dict:
    """plan.schema.json."""
    return SCHEMA


@pytest.fixture(scope="session")
def small_yaml() -> str:
    """The text of :data:`SMALL`."""
    return SMALL


@pytest.fixture
def small_spec(tmp_path) -> Path:
    """:data:`SMALL` written to ``tmp_path/spec.yaml``."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL)
    return spec


@pytest.fixture
def reuse_shipped_plans(monkeypatch, shipped_plan):
    """The command line takes the session's plan (``shipped_plan``) of a shipped problem left
    as shipped, instead of planning it again; any other problem is planned as usual."""
    plan_afresh = common.solve

    def solve(problem, progress=None, **kwargs):
        shipped = shipped_problems().get(problem.name)
        if shipped is not None and problem == load_problem(shipped):
            return shipped_plan(problem.name)
        return plan_afresh(problem, progress=progress, **kwargs)

    monkeypatch.setattr(common, "solve", solve)
