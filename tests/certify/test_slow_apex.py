"""Slow apexes: a velocity below the supported minimum is refused up front (exit 2, naming the
field), and the certificate's time tolerance is relative to the half-stance durations, so a
slow plan passes its own timing check."""

from __future__ import annotations

import copy
import re

import pytest
import yaml

import planner
from planner.certify.certificate import TIME_TOL, verify_document
from planner.cli.main import main
from planner.errors import SpecError
from planner.spec.bounds import MIN_APEX_VELOCITY


@pytest.fixture(scope="module")
def slow_plan(small_yaml):
    """The small five-step problem at the slowest supported apex velocity."""
    data = yaml.safe_load(small_yaml)
    data["gait"]["apex_velocity"] = MIN_APEX_VELOCITY
    return planner.solve(planner.load_problem(data))


def test_issue_case_is_refused_before_planning(tmp_path, capsys):
    status = main(["solve", "flat", "--set", "gait.apex_velocity=1e-6", "--out",
                   str(tmp_path / "o"), "--quiet", "--no-figures"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and "\n" not in err
    assert "gait.apex_velocity: " in err and f"{MIN_APEX_VELOCITY:g}" in err
    assert not (tmp_path / "o" / "plan.json").exists()


@pytest.mark.parametrize("key, value, field", [
    ("apex_velocity", 0.5 * MIN_APEX_VELOCITY, "gait.apex_velocity"),
    ("apex_velocity", [1e-6, 1.0], "gait.apex_velocity"),
    ("apex_velocities", [1.0, 1e-3], "gait.apex_velocities[1]"),
])
def test_below_the_minimum_is_refused_naming_the_field(small_yaml, key, value, field):
    data = yaml.safe_load(small_yaml)
    data["gait"][key] = value
    pattern = rf"{re.escape(field)}: .*give at least {MIN_APEX_VELOCITY:g}"
    with pytest.raises(SpecError, match=pattern):
        planner.load_problem(data)


def test_the_minimum_plans_and_certifies(slow_plan):
    checked = slow_plan.verify()
    assert checked.ok and checked.verification["ok"]
    longest = max(max(s.transition.t_back, s.transition.t_front) for s in slow_plan.steps)
    assert longest > 1.0        # stances longer than a second: a fixed 1e-6 s is not the tolerance
    for name in ("transition_time", "contact_times"):
        assert checked.verification["checks"][name]["tolerance"] == pytest.approx(
            TIME_TOL * longest, rel=1e-12)


def test_time_tolerance_is_relative_to_the_longest_half_stance(slow_plan):
    """A planned t_back off by 1.2e-6 s passes a stance longer than 1.2 s (relative 1e-6),
    where 2 x the relative tolerance fails."""
    data = slow_plan.to_dict()
    k, longest = max(enumerate(s.transition.t_back for s in slow_plan.steps), key=lambda p: p[1])
    longest = max(longest, max(s.transition.t_front for s in slow_plan.steps))
    assert longest > 1.2
    for shift, holds in ((1.2e-6, True), (2.0 * TIME_TOL * longest, False)):
        doc = copy.deepcopy(data)
        doc["steps"][k]["transition"]["t_back"] += shift
        check = verify_document(doc)["checks"]["transition_time"]
        assert check["ok"] is holds, (shift, check)
        assert check["value"] == pytest.approx(shift, rel=1e-3)
