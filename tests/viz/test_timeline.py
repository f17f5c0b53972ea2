"""The time-series figure (planner/viz/timeline.py): what it draws is the plan's trajectory and
contact schedule."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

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
