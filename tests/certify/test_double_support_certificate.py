"""The certificate of a plan with double support (docs/double_support.md): it integrates the
sliding pivot itself, holds the planner's plan, and fails naming the field when a double
support's x_td, x_lo, t_td or t_lo is moved."""

from __future__ import annotations

import copy
import warnings
from functools import lru_cache
from pathlib import Path

import pytest
import yaml

import planner
from planner.certify.certificate import verify_document

ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=None)
def document(duration: float = 0.1, profile: str = "smoothstep"):
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    # no shortest swing (docs/min_swing.md): the double support's own checks, on short steps
    spec["gait"].update(double_support=duration, double_support_profile=profile,
                        min_swing_time=None if duration == 0 else 0)
    spec["solver"] = {"planner": "greedy", "foot_search": "grid"}
    return planner.solve(planner.load_problem(spec)).to_dict()


@pytest.mark.parametrize("profile", ["smoothstep", "linear"])
def test_the_planners_plan_holds(profile):
    report = verify_document(copy.deepcopy(document(0.1, profile)))
    assert report["ok"], [k for k, c in report["checks"].items() if not c["ok"]]
    for name in ("double_support", "double_support_liftoff", "double_support_normal_force"):
        assert report["checks"][name]["ok"]


@pytest.mark.parametrize("key, check", [("x_td", "double_support"),
                                        ("x_lo", "double_support_liftoff"),
                                        ("t_td", "double_support"),
                                        ("t_lo", "double_support")])
def test_a_moved_double_support_fails_naming_the_field(key, check):
    doc = copy.deepcopy(document())
    doc["steps"][2]["double_support"][key] += 0.01
    report = verify_document(doc)
    assert not report["ok"]
    assert report["checks"][check]["field"] == f"steps[2].double_support.{key}"


def test_a_missing_double_support_fails():
    doc = copy.deepcopy(document())
    del doc["steps"][1]["double_support"]
    report = verify_document(doc)
    assert not report["ok"]
    assert report["checks"]["double_support"]["field"] == "steps[1].double_support"


def test_greedy_with_the_default_foot_search_holds():
    """solver.foot_search nlp (the default) with double support: the footholds are refined
    by Newton on the exact landscape (the double support solved in every evaluation), no
    warning, and the certificate checks the refinement's records."""
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    spec["gait"]["double_support"] = 0.1
    spec["solver"] = {"planner": "greedy"}
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        plan = planner.solve(planner.load_problem(spec))
    assert all(s.nlp is not None and s.nlp.solver == "newton" for s in plan.steps)
    assert any(s.nlp.used for s in plan.steps)
    report = verify_document(plan.to_dict())
    assert report["ok"], [k for k, c in report["checks"].items() if not c["ok"]]


def test_dp_on_a_slope_holds_with_double_support_over_most_of_each_step():
    """Short steps whose double support spans nearly the whole step: the certificate's own
    strain energy (S ~ r^-3 magnifies its integration error) still meets the plan's."""
    spec = yaml.safe_load((ROOT / "problems" / "slope.yaml").read_text())
    spec["gait"].update(double_support=0.1, min_swing_time=0)   # (short steps allowed)
    spec["solver"] = {**spec.get("solver", {}), "planner": "dp"}
    plan = planner.solve(planner.load_problem(spec))
    spans = [(s.double_support.x_lo - s.double_support.x_td) / (s.front[0] - s.back[0])
             for s in plan.steps]
    assert max(spans) > 0.9
    report = verify_document(plan.to_dict())
    assert report["ok"], [k for k, c in report["checks"].items() if not c["ok"]]
