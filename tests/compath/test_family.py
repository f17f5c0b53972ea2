"""The family over sampled heights: its dynamic programme is exact, its failures are named."""

from __future__ import annotations

import dataclasses

import pytest

from planner.compath.planning import plan_com_path
from planner.errors import InfeasibleError
from planner.spec.loader import ComPathSpec, Waypoint


def test_plan_is_no_longer_than_any_accepted_family_combination(step_terrain, robot, step_spec):
    plan = plan_com_path(step_terrain, robot(0.88, 1.05), step_spec(11))
    by_segment: dict = {}
    for m in plan.family:
        if m.accepted:
            by_segment.setdefault(m.segment, {})[(m.z0, m.z1)] = m.length
    assert set(by_segment) == {0, 1, 2}
    totals = []
    for (a, b), la in by_segment[0].items():
        for (b2, c), lb in by_segment[1].items():
            if b2 == b and (c, 1.10) in by_segment[2]:
                totals.append(la + lb + by_segment[2][c, 1.10])
    assert totals
    assert plan.family_length == pytest.approx(min(totals), abs=1e-10)
    assert plan.family_length <= min(totals) + 1e-10
    assert plan.length <= plan.family_length + 1e-9
    rejected = [m for m in plan.family if not m.accepted]
    assert rejected and all("corridor" in m.reason or "folds" in m.reason for m in rejected)


# -- infeasibility -------------------------------------------------------------------------------
def test_too_narrow_corridor_names_the_waypoint(step_terrain, robot, step_spec):
    with pytest.raises(InfeasibleError) as info:
        plan_com_path(step_terrain, robot(0.9, 1.0), step_spec())
    message = str(info.value)
    assert "com_path.waypoints[1]" in message and "x=0.6" in message
    assert "leaves the corridor by" in message
    assert info.value.reasons["miss"] > 0


def test_backward_headings_fold_back(step_terrain, robot):
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(0.0, 2.5, 0.95),), z_samples=5,
                       max_d2z=None)
    with pytest.raises(InfeasibleError, match="folds back"):
        plan_com_path(step_terrain, robot(0.85, 1.10), spec)


def test_impossible_max_d2z_names_the_field(step_terrain, robot, step_spec):
    spec = dataclasses.replace(step_spec(), max_d2z=1e-4)
    with pytest.raises(InfeasibleError, match=r"com_path\.max_d2z") as info:
        plan_com_path(step_terrain, robot(0.88, 1.05), spec)
    assert "com_path.waypoints[" in str(info.value)
    assert info.value.reasons["max_d2z"] == 1e-4
