"""Figures that say what happened: an infeasible plan's figure marks where it stopped and why,
the phase colour bar names every step (or a round spacing, none missing), and the comparison's
step costs keep every planner's line visible over equal costs."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from hypothesis import given, strategies as st  # noqa: E402

import planner  # noqa: E402
from planner.errors import InfeasibleError  # noqa: E402
from planner.results.records import PlannerRow  # noqa: E402
from planner.viz.compare import plot_planner_comparison  # noqa: E402
from planner.viz.marks import step_ticks  # noqa: E402
from planner.viz.plots import plot_phase, plot_plan  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"


def _partial(data) -> planner.Plan:
    with pytest.raises(InfeasibleError) as info:
        planner.solve(planner.load_problem(data))
    return info.value.partial


@pytest.fixture(scope="module")
def short_gap():
    data = yaml.safe_load((PROBLEMS / "gap.yaml").read_text())
    data["robot"]["step_length"] = [0.05, 0.12]
    # steps of at most 12 cm at ~1 m/s cannot swing for the automatic 0.2 s (with the default
    # double support the first step would already fail): these tests want the steps to the gap
    data.setdefault("gait", {})["min_swing_time"] = 0
    return _partial(data)


def _failure(fig):
    ax = fig.axes[0]
    line = [a for a in ax.get_lines() if a.get_gid() == "failure"]
    text = [t for t in ax.texts if t.get_gid() == "failure-reason"]
    assert len(line) == 1 and len(text) == 1
    return float(line[0].get_xdata()[0]), line[0].get_label(), text[0].get_text()


def test_partial_plan_figure_marks_the_last_foothold_and_the_reason(short_gap):
    x, label, reason = _failure(plot_plan(short_gap))
    assert x == short_gap.footholds[-1, 0]
    assert f"step {len(short_gap.steps) + 1} fails from here" in label
    assert " ".join(reason.split()).startswith(f"infeasible: {short_gap.message[:60]}")
    plt.close("all")


def test_path_failure_figure_marks_the_waypoint():
    spec = yaml.safe_load((PROBLEMS / "infeasible_corridor.yaml").read_text())
    plan = _partial(spec)
    x, label, reason = _failure(plot_plan(plan))
    assert x == spec["com_path"]["waypoints"][1]["x"] and "CoM path fails here" in label
    assert "com_path.waypoints[1]" in reason.replace("\n", " ")
    plt.close("all")


def test_an_ok_plan_has_no_failure_mark(shipped_plan):
    fig = plot_plan(shipped_plan("step_up"))
    assert not [a for a in fig.axes[0].get_lines() if a.get_gid() == "failure"]
    plt.close("all")


@given(st.integers(1, 5000))
def test_step_ticks_complete(n):
    ticks = step_ticks(n)
    assert ticks[0] == 1 and ticks[-1] == n and np.all(np.diff(ticks) > 0)
    assert len(ticks) <= 20
    if n <= 20:
        assert list(ticks) == list(range(1, n + 1))
    else:                                   # a round spacing between 1 and n, none missing
        inner = np.diff(ticks[1:-1])
        assert len(set(inner)) <= 1
        spacing = ticks[2] - ticks[1] if len(ticks) > 3 else ticks[1]
        assert str(spacing).strip("0") in ("1", "2", "5")
        assert ticks[1] == spacing and n - ticks[-2] >= spacing / 2


def test_phase_colour_bar_names_every_step(short_gap):
    fig = plot_phase(short_gap)
    bar = fig.axes[-1]
    ticks = [round(t) for t in bar.get_yticks()]
    assert ticks == list(range(1, len(short_gap.steps) + 1))
    plt.close("all")


def test_comparison_keeps_equal_series_visible(shipped_plan):
    plan = shipped_plan("step_up")
    feet = [tuple(map(float, f)) for f in plan.footholds]
    costs = [s.cost for s in plan.steps]
    rows = [PlannerRow(label=name, planner=name, foot_search="grid", status="ok", steps=len(costs),
                       total_cost=sum(costs), mean_speed=1.0, seconds=0.1, ratio=1.0,
                       certified=True, footholds=feet, step_costs=costs)
            for name in ("greedy-grid", "greedy-nlp", "greedy-ipopt", "dp", "nlp")]
    fig = plot_planner_comparison(plan.problem, rows, plan.path)
    bottom = fig.axes[1]
    stairs = [p for p in bottom.patches if p.get_label() in {r.label for r in rows}]
    assert [p.get_label() for p in stairs] == [r.label for r in rows]
    widths = [p.get_linewidth() for p in stairs]
    assert all(a > b for a, b in zip(widths, widths[1:]))        # each later one inside
    assert all(a < b for a, b in zip([p.get_zorder() for p in stairs],
                                     [p.get_zorder() for p in stairs][1:]))
    plt.close("all")
