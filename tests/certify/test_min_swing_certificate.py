"""The certificate's ``min_swing_time`` check (docs/min_swing.md): every stance between two
double supports keeps its foot alone on the ground for ``gait.min_swing_time`` at least, by
the certificate's own integrated times and by the plan's; a touchdown moved to shorten it
fails naming the field."""

from __future__ import annotations

import copy
from functools import lru_cache
from pathlib import Path

import yaml

import planner
from planner.certify.certificate import verify_document
from planner.spec.model import DEFAULT_MIN_SWING_TIME

ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=None)
def document(duration: float = 0.1):
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    spec["gait"].update(double_support=duration)
    spec["solver"] = {"planner": "greedy", "foot_search": "grid"}
    return planner.solve(planner.load_problem(spec)).to_dict()


def swings(doc) -> list[float]:
    """Stance k's single support [s], k = 1 .. N-1: the previous step's lift-off to this
    step's touchdown (the steps' double supports)."""
    st = doc["steps"]
    return [st[k]["double_support"]["t_td"] - st[k - 1]["double_support"]["t_lo"]
            for k in range(1, len(st))]


def test_the_plan_holds_and_the_check_measures_its_shortest_swing():
    doc = copy.deepcopy(document())
    report = verify_document(doc)
    assert report["ok"], [k for k, c in report["checks"].items() if not c["ok"]]
    c = report["checks"]["min_swing_time"]
    assert c["enforced"] and c["ok"]
    assert doc["spec"]["gait"]["min_swing_time"] is None     # automatic
    floor = DEFAULT_MIN_SWING_TIME
    # the check's value: the floor minus the shortest single support, to the time tolerance
    assert abs(c["value"] - (floor - min(swings(doc)))) < 1e-6


def test_a_touchdown_moved_to_shorten_a_swing_fails_naming_it():
    doc = copy.deepcopy(document())
    gaps = swings(doc)
    k = 1 + gaps.index(min(gaps))
    # earlier by what leaves the stance 10 ms short of the floor
    doc["steps"][k]["double_support"]["t_td"] -= gaps[k - 1] - DEFAULT_MIN_SWING_TIME + 0.01
    report = verify_document(doc)
    assert not report["ok"]
    c = report["checks"]["min_swing_time"]
    assert not c["ok"] and c["field"] == f"steps[{k}].double_support.t_td"
    assert abs(c["value"] - 0.01) < 1e-6


def test_a_spec_asking_more_than_the_plan_has_fails():
    doc = copy.deepcopy(document())
    doc["spec"]["gait"]["min_swing_time"] = min(swings(doc)) + 0.05
    report = verify_document(doc)
    c = report["checks"]["min_swing_time"]
    assert not c["ok"] and c["field"].endswith("double_support.t_td")
    assert not report["ok"]


def test_without_double_support_the_check_is_not_enforced():
    report = verify_document(copy.deepcopy(document(0.0)))
    assert report["ok"]
    c = report["checks"].get("min_swing_time")
    assert c is None or not c["enforced"]
