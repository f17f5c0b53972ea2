"""The time-series figure (planner/viz/timeline.py): what it draws is the plan's trajectory and
contact schedule."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from pathlib import Path  # noqa: E402

import planner  # noqa: E402

from planner.viz.timeline import plot_timeline  # noqa: E402


def test_timeline_draws_the_trajectory_and_the_contacts(shipped_plan, find_one):
    plan = shipped_plan("paper_fig5a")
    traj = plan.trajectory(0.01)
    fig = plot_timeline(plan, trajectory=traj)
    for name in ("x", "z", "xd", "zd", "fz", "fx"):
        line = find_one(fig, gid=name)
        np.testing.assert_array_equal(line.get_xdata(), traj.t)
        np.testing.assert_array_equal(line.get_ydata(), getattr(traj, name))
    bars = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "contacts"][0]
    assert len(bars.get_paths()) == len(plan.contacts)
    for c, bar in zip(plan.contacts, bars.get_paths()):   # one per foothold, touchdown to liftoff
        box = bar.get_extents()
        assert np.isclose(box.x0, c.touchdown) and np.isclose(box.x1, c.liftoff)
        assert np.isclose((box.y0 + box.y1) / 2, c.foothold)
    for ax in fig.axes:
        assert "[" in ax.get_ylabel() and ax.get_legend() is not None
    assert fig.axes[-1].get_xlabel().startswith("t [s]")
    plt.close(fig)


def test_the_trajectory_is_computed_once_per_plan_and_step(shipped_plan):
    """Plan.trajectory keeps what it computed (a Trajectory is read-only): the timeline figure
    and the export share one; a pickled plan leaves it behind."""
    import pickle

    from planner.viz.timeline import TIMELINE_DT
    plan = shipped_plan("paper_fig5a")
    traj = plan.trajectory(TIMELINE_DT)
    assert plan.trajectory(TIMELINE_DT) is traj and not traj.x.flags.writeable
    assert plan.trajectory(2 * TIMELINE_DT) is not traj
    fig = plot_timeline(plan)
    np.testing.assert_array_equal(fig.axes[0].get_lines()[0].get_xdata(), traj.t)
    plt.close(fig)
    again = pickle.loads(pickle.dumps(plan))
    assert "_trajectories" not in again.__dict__
    np.testing.assert_array_equal(again.trajectory(TIMELINE_DT).x, traj.x)


def test_double_supports_are_shaded_with_each_legs_force():
    root = Path(__file__).resolve().parents[2]
    spec = yaml.safe_load((root / "problems" / "step_up.yaml").read_text())
    spec["gait"]["double_support"] = 0.1
    spec["solver"] = {"planner": "greedy", "foot_search": "grid"}
    plan = planner.solve(planner.load_problem(spec))
    fig = plot_timeline(plan)
    ax_f = fig.axes[4]
    gids = {line.get_gid() for line in ax_f.get_lines()}
    assert {"fz1", "fz2"} <= gids
    spans = [p for p in fig.axes[0].patches]
    assert len(spans) == len(plan.steps)
    for p, s in zip(spans, plan.steps):
        x0 = p.get_x()
        assert x0 == pytest.approx(plan.contacts[s.index].touchdown, abs=1e-12)
