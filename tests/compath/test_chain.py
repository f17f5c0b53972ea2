"""The chain of path points: fixed heights must lie in their corridor interval."""

from __future__ import annotations

import pytest

from planner.compath.planning import plan_com_path
from planner.errors import InfeasibleError
from planner.spec.loader import ComPathSpec, Waypoint


def test_fixed_height_outside_the_corridor_is_infeasible(step_terrain, robot):
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(1.8, 0.0, 1.5),), z_samples=5,
                       max_d2z=None)
    with pytest.raises(InfeasibleError, match=r"com_path.waypoints\[0\] \(x=1.8 m\).*outside"):
        plan_com_path(step_terrain, robot(0.85, 1.10), spec)
