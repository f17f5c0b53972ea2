"""The nlp planner's plan carries its warm start (dp's plan) as its fallback: should the NLP's
plan fail its certificate, dp's plan, which passes, is kept with a warning saying why, in
Python and by ``planner solve``; a plan that passes keeps its own footholds."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner.certify import certificate
from planner.cli.main import main
from planner.planners.sequence import CHAIN_HEAD
from planner.results.uncertified import certified_or_infeasible


def _is_chain_plan(plan) -> bool:
    """The NLP's own plan (dp's, its fallback, has dp's message)."""
    return plan.message.startswith(CHAIN_HEAD) and "->" in plan.message


@pytest.fixture
def chain_fails(monkeypatch):
    """The certificate, with its ``chain`` check failed for the NLP's own plan only."""
    original = certificate.verify_plan

    def verify(plan):
        report = original(plan)
        if _is_chain_plan(plan):
            checks = dict(report["checks"])
            checks["chain"] = {**checks["chain"], "value": 0.5, "ok": False}
            report = {**report, "ok": False, "checks": checks}
        return report
    monkeypatch.setattr(certificate, "verify_plan", verify)


@pytest.fixture(scope="module")
def step_up_plan(shipped_plan):
    plan = shipped_plan("step_up")
    assert _is_chain_plan(plan) and plan.fallback is not None
    assert plan.total_cost <= plan.fallback.total_cost
    return plan


def test_a_plan_that_passes_keeps_its_own_footholds(step_up_plan):
    kept = certified_or_infeasible(step_up_plan)
    assert kept.ok and kept.verification["ok"]
    np.testing.assert_array_equal(kept.footholds, step_up_plan.footholds)
    assert not any("fails its certificate" in w for w in kept.warnings)


def test_a_failing_nlp_plan_falls_back_to_dp(step_up_plan, chain_fails):
    kept = certified_or_infeasible(step_up_plan)
    assert kept.ok and kept.verification["ok"]
    np.testing.assert_array_equal(kept.footholds, step_up_plan.fallback.footholds)
    (warning,) = [w for w in kept.warnings if "fails its certificate" in w]
    assert "chain 0.5" in warning and "kept its warm start's plan" in warning


def test_without_a_fallback_a_failing_plan_is_infeasible(step_up_plan, chain_fails):
    from dataclasses import replace
    out = certified_or_infeasible(replace(step_up_plan, fallback=None))
    assert out.status == "infeasible" and "chain 0.5" in out.message


@pytest.mark.forks
def test_planner_solve_writes_the_fallback(tmp_path, chain_fails, step_up_plan):
    out = tmp_path / "out"
    assert main(["solve", "step_up", "--out", str(out), "--quiet"]) == 0
    data = json.loads((out / "plan.json").read_text())
    feet = np.array(data["footholds"], float)
    np.testing.assert_allclose(feet, step_up_plan.fallback.footholds, atol=1e-12)
    assert data["verification"]["ok"]
    assert any("fails its certificate" in w for w in data.get("warnings", ()))
    assert (out / "plan.png").exists() and (out / "timeline.png").exists()
    assert main(["verify", str(out / "plan.json"), "--quiet"]) == 0


def test_a_pickled_plan_leaves_its_fallback_behind(step_up_plan):
    import pickle
    copy = pickle.loads(pickle.dumps(step_up_plan))
    assert copy.fallback is None and step_up_plan.fallback is not None
    np.testing.assert_array_equal(copy.footholds, step_up_plan.footholds)
    assert copy.message == step_up_plan.message


def test_a_far_problems_fallback_lies_where_its_plan_lies(chain_fails):
    """A problem 5 km from the origin is planned relative to its start and moved back: its
    fallback (dp's plan) is moved back too, so that the plan kept in its place lies on the
    user's terrain, under the user's spec."""
    import copy
    import yaml
    from planner.problems import PROBLEMS_DIR
    data = yaml.safe_load((PROBLEMS_DIR / "step_up.yaml").read_text())
    far = copy.deepcopy(data)
    far["terrain"]["points"] = [[x + 5000.0, z] for x, z in far["terrain"]["points"]]
    for w in [far["com_path"]["start"]] + far["com_path"]["waypoints"]:
        w["x"] += 5000.0
    far["gait"]["first_foot"] += 5000.0
    far["gait"]["goal_x"] += 5000.0
    from planner import load_problem, solve
    problem = load_problem(far)
    plan = solve(problem)
    assert plan.fallback is not None and plan.fallback.problem is problem
    assert plan.fallback.footholds[0, 0] == pytest.approx(4999.4)
    kept = certified_or_infeasible(plan)
    assert kept.ok and kept.problem is problem
    np.testing.assert_allclose(kept.footholds, plan.fallback.footholds)


@pytest.mark.filterwarnings("ignore:gait.double_support")
def test_compare_keeps_the_fallback_too(chain_fails):
    """planner compare's nlp row: dp's plan, certified, its message saying why."""
    from planner import load_problem
    from planner.planners.compare import compare_planners
    from planner.problems import PROBLEMS_DIR
    table = compare_planners(load_problem(PROBLEMS_DIR / "step_up.yaml"))
    row = next(r for r in table.rows if r.planner == "nlp")
    dp = next(r for r in table.rows if r.planner == "dp")
    assert row.ok and row.certified and "fails its certificate" in row.message
    assert row.total_cost == pytest.approx(dp.total_cost)
