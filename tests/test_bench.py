"""``planner bench --quick`` runs and writes its report (a smoke test: no timing is asserted)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner import bench, load_problem
from planner.bench import analytic_energy, analytic_transition, ivp_candidate, straight_case
from planner.cli.main import main
from planner.spec import shipped


@pytest.mark.slow
def test_bench_quick_writes_report(tmp_path, capsys):
    target = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--json", str(target)]) == 0
    report = json.loads(target.read_text())
    assert {"machine", "rows", "accuracy", "scaling", "plan", "nlp"} <= set(report)
    assert {"platform", "cpu_count", "python", "numpy", "casadi"} <= set(report["machine"])
    for row in report["rows"]:
        assert {"name", "median", "minimum", "repeats", "target", "ratio", "verdict"} <= set(row)
        assert row["median"] > 0 and row["minimum"] <= row["median"]
    assert {"landscape_candidates", "landscape_nodes", "plan_steps"} <= set(report["scaling"])
    assert "median" in capsys.readouterr().out


def test_baseline_agrees_with_closed_form():
    """The solve_ivp + brentq baseline computes the same transition and energy as the closed
    form of the straight case (rtol 1e-10 in the integrator; 1e-8 asserted on both)."""
    feet = np.array([[0.3, 0.01], [0.7, -0.03]])
    x_ref = analytic_transition(feet)
    S_ref = analytic_energy(feet, x_ref)
    for foot, x, S in zip(feet, x_ref, S_ref):
        x_ivp, S_ivp = ivp_candidate(straight_case(), foot)
        assert abs(x_ivp - x) < 1e-8
        assert abs(S_ivp / S - 1.0) < 1e-8


def test_bench_plans_the_shipped_problems():
    """The rough-terrain plans come from the shipped spec, wherever the package is installed."""
    assert bench.PROBLEMS_DIR == shipped.PROBLEMS_DIR
    problem = bench.rough_problem(goal_x=0.0)
    shipped_rough = load_problem(shipped.shipped_problem("rough"))
    assert problem.gait.goal_x == 0.0 and problem.robot == shipped_rough.robot
    np.testing.assert_array_equal(problem.terrain.vertices_x, shipped_rough.terrain.vertices_x)
