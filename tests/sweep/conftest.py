"""Sweep files on a small problem whose runs take a fraction of a second."""

from __future__ import annotations

from pathlib import Path

import pytest

#: A level problem of a few steps: greedy and dp both plan it in well under a second.
BASE = """\
terrain: {points: [[-1.0, 0.0], [0.3, 0.0], [0.5, 0.04], [2.0, 0.04]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 1.4, z: 0.99, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.6}
solver: {foot_search: grid, grid_step: 0.01, planner: greedy}
"""

SWEEP = """\
base: base.yaml
vary:
  gait.apex_velocity: [0.8, 1.2]
  solver.planner: [greedy, dp]
"""


@pytest.fixture
def sweep_dir(tmp_path) -> Path:
    """A folder with base.yaml and sweep.yaml (4 runs)."""
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    return tmp_path
