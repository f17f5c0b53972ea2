"""Shared by the command-line tests: the plan schema, a small fast spec, and the session's plans
of the shipped problems handed to the command line instead of planning them again."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from planner.cli import common
from planner.spec.loader import load_problem
from planner.problems import shipped_problems

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "planner" / "plan.schema.json").read_text())



@pytest.fixture(scope="session")
def schema() -> dict:
    """plan.schema.json."""
    return SCHEMA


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
