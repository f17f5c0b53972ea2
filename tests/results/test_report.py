"""The text tables (planner/results/report.py) print clean numbers: rounding noise as 0, never
"-0.0000", and counts that agree with their nouns."""

from __future__ import annotations

from dataclasses import replace

from planner.results.report import NOISE, clean, num, plan_summary, plural


def test_numbers_print_clean():
    assert num(-1e-17) == "0.0000" and num(-0.00001) == "0.0000" and num(-0.5) == "-0.5000"
    assert num(1e-31, ".6g") == "0" and num(2.5e-9, ".6g") == "2.5e-09"
    assert num(None) == "-" and clean(-NOISE / 2) == 0.0 and clean(3.0) == 3.0
    assert plural(1, "piece") == "1 piece" and plural(2, "piece") == "2 pieces"
    assert plural(0, "step") == "0 steps"


def test_plan_summary_has_no_noise_or_negative_zero(shipped_plan):
    plan = shipped_plan("flat")
    steps = tuple(replace(s, cost=1e-31) for s in plan.steps)
    text = plan_summary(replace(plan, steps=steps))
    assert "e-31" not in text and "-0.0000" not in text
    assert "total cost 0," in text
    n = len(plan.path.segments)
    assert f"{n} piece{'s' if n != 1 else ''}," in text
    assert "cost S [1/(m s^2)]" in text and "to x [m]" in text
