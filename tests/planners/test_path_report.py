"""plan.json's path shape (max |g''|, max curvature) where the peak sits at a joint of two
pieces: the report reads it at the joint, so the certificate's own samples agree."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import planner
from planner.planners.common import path_report
from planner.overrides import apply_overrides
from planner.problems import PROBLEMS_DIR
from planner.yaml_io import read_yaml


def joint_peak_problem():
    """Stairs with a 15 degree heading at a waypoint: |g''| peaks at that joint, 4.9 1/m on
    the right-hand piece, 5 % more than 1.7 mm away from it."""
    path = Path(PROBLEMS_DIR / "suite" / "stairs.yaml")
    raw = apply_overrides(read_yaml(path, str(path)), [
        "com_path.waypoints=[{x: 0.4, heading: 0}, {x: 1.3, heading: 15}, {x: 2.6, heading: 0}]",
        "solver.planner=greedy"])
    return planner.load_problem(raw, source=path)


def test_peak_at_a_joint_is_reported_and_certified():
    plan = planner.solve(joint_peak_problem())
    report = path_report(plan.path)
    ends = []
    for c in plan.path.coeffs:          # |g''| at both ends of every piece, by its own formula
        for s in (0.0, 1.0):
            d1 = c[1] + s * (2 * c[2] + 3 * s * c[3])
            d2 = 2 * c[2] + 6 * s * c[3]
            ends.append(abs((d1[0] * d2[1] - d1[1] * d2[0]) / d1[0] ** 3))
    assert report.max_abs_d2z >= max(ends) * (1 - 1e-12)
    assert max(ends) > 4.0
    assert plan.verify().verification["checks"]["path_shape"]["ok"]
    assert plan.status == "ok" and np.isfinite(plan.total_cost)
