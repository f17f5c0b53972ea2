"""The plan figures (planner/viz/plots.py), checked by content: the data drawn equals the
plan's numbers; and figure files written whole or not at all."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from planner.viz.plots import (plot_landscapes, plot_phase, plot_plan, save_figure,  # noqa: E402
                               save_plan_figures, stance_curves)


# -- drawn data equals the plan ----------------------------------------------------------------
def test_plot_plan_draws_the_footholds_and_transitions(shipped_plan, find_one):
    plan = shipped_plan("paper_fig5a")
    fig = plot_plan(plan)
    np.testing.assert_array_equal(find_one(fig, label="footholds").get_xydata(), plan.footholds)
    tp = np.array([[s.transition.x, s.transition.z] for s in plan.steps])
    np.testing.assert_array_equal(find_one(fig, label="transitions").get_xydata(), tp)
    plt.close(fig)


def test_plot_landscapes_draws_each_steps_costs(shipped_plan, find_lines):
    plan = shipped_plan("paper_fig5d")
    fig = plot_landscapes(plan)
    lines = find_lines(fig, label="S (grid)")
    assert len(lines) == min(len(plan.steps), 12)
    for line, step in zip(lines, plan.steps):
        np.testing.assert_array_equal(line.get_xdata(), step.landscape.x)
        np.testing.assert_array_equal(line.get_ydata(), step.landscape.cost)
    plt.close(fig)


def test_plot_phase_transitions_match_the_steps(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    fig = plot_phase(plan)
    marks = [ln.get_xydata()[0] for ln in fig.axes[0].get_lines() if ln.get_marker() == "o"]
    expected = [[s.transition.x, s.transition.xdot] for s in plan.steps]
    np.testing.assert_allclose(marks, expected)
    # the back stance ends where the front stance begins: continuous x and xd at the transition
    for c1, c2 in stance_curves(plan):
        assert c1.x[0, -1] == pytest.approx(c2.x[0, -1], abs=1e-9)
        assert c1.xd[0, -1] == pytest.approx(c2.xd[0, -1], rel=1e-6)
    plt.close(fig)


# -- files written whole or not at all ----------------------------------------------------------
def test_failed_figure_leaves_nothing_behind(tmp_path, monkeypatch, shipped_plan):
    plan = shipped_plan("flat")

    def broken(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG half")
        raise OSError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken)
    with pytest.raises(OSError):
        save_plan_figures(plan, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_save_figure_writes_a_png_and_closes_the_figure(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "line.png")
    assert path == tmp_path / "line.png" and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.fignum_exists(fig.number)
    assert [p.name for p in tmp_path.iterdir()] == ["line.png"]
