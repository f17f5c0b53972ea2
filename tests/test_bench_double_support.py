"""The double-support rows of ``planner bench`` are a registered family of the bench package,
judged against the issue's bounds (the measurements themselves are replaced: no timing here)."""

from __future__ import annotations

from planner import bench
from planner.bench import double_support as ds
from planner.bench.report import format_family


def _fake(monkeypatch, single, double, jump0, jump1):
    monkeypatch.setattr(ds, "double_support_cost", lambda repeats: {
        "case": "c", "steps": 36, "single_s": single, "double_s": double,
        "ratio": double / single, "bound_s": ds.RATIO_BOUND * single + ds.SLACK,
        "verdict": "pass" if double <= ds.RATIO_BOUND * single + ds.SLACK else "miss",
        "exit_codes": [0], "repeats": repeats})
    monkeypatch.setattr(ds, "force_jumps", lambda: {
        "instant_switch": {"max": jump0, "median": 0.05},
        "double_support": {"max": jump1, "median": 0.05}, "ratio": jump1 / jump0})


def test_double_support_is_a_registered_family():
    assert ("double_support", ds.double_support_rows) in bench.FAMILIES


def test_rows_judge_the_bounds(monkeypatch):
    _fake(monkeypatch, 2.0, 5.4, 4.0, 0.9)          # 5.4 <= 2.5 * 2 + 0.5; 0.9 <= 4 / 4
    family = bench.run_family("double_support", ds.double_support_rows, True, lambda m: None)
    verdicts = [r["verdict"] for r in family["rows"]]
    assert verdicts == ["", "pass", "", "pass"]
    assert abs(family["rows"][1]["value"] - 2.7) < 1e-12
    assert abs(family["rows"][1]["target_value"] - 2.75) < 1e-12
    text = "\n".join(format_family("double_support", family))
    assert "Double support" in text and "pass" in text
    _fake(monkeypatch, 2.0, 5.6, 4.0, 1.1)
    family = bench.run_family("double_support", ds.double_support_rows, True, lambda m: None)
    assert [r["verdict"] for r in family["rows"]] == ["", "miss", "", "miss"]
