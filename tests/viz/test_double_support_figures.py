"""Double support in the figures: phase.png shades each step's [x_td, x_lo], marks the
touchdowns and lift-offs and draws the double-support curves; the double-support figure
(planner/viz/double_support.py) draws each leg's force, summing to the total, and every swing."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402

import planner  # noqa: E402
from planner.viz.double_support import leg_forces, plot_double_support  # noqa: E402
from planner.viz.phase_portrait import stance_ends  # noqa: E402
from planner.viz.plots import plot_phase  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=None)
def step_up(duration: float):
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    spec["gait"]["double_support"] = duration
    spec["solver"] = {"planner": "greedy", "foot_search": "grid"}
    return planner.solve(planner.load_problem(spec))


def _spans(ax):
    """(x0, x1) of the axes' shaded spans (axvspan rectangles)."""
    out = []
    for p in ax.patches:
        box = p.get_path().transformed(p.get_patch_transform()).get_extents()
        out.append((box.x0, box.x1))
    return sorted(out)


@pytest.mark.parametrize("duration", [0.0, 0.1])
def test_phase_portrait_marks_the_double_supports(duration, find_one):
    plan = step_up(duration)
    fig = plot_phase(plan)
    sagittal = fig.axes[0]
    doubles = [s.double_support for s in plan.steps if s.double_support is not None]
    assert bool(doubles) == (duration > 0)
    # shaded exactly over [x_td, x_lo] of each step
    spans = [(a, b) for a, b in _spans(sagittal)]
    want = sorted((d.x_td, d.x_lo) for d in doubles)
    assert len(spans) == len(want)
    np.testing.assert_allclose(np.array(spans).reshape(-1), np.array(want).reshape(-1),
                               atol=1e-12)
    if doubles:
        lifts = [c for c in sagittal.collections if c.get_gid() == "liftoffs"][0]
        downs = [c for c in sagittal.collections if c.get_gid() == "touchdowns"][0]
        # the markers sit at the double supports' ends (the trajectory's samples there)
        x_lo = np.array([d.x_lo for d in doubles])
        x_td = np.array([d.x_td for d in doubles])
        dx = 0.002 * max(abs(s.transition.xdot) for s in plan.steps) * 1.5
        assert np.max(np.abs(np.sort(lifts.get_offsets()[:, 0]) - np.sort(x_lo))) <= dx
        assert np.max(np.abs(np.sort(downs.get_offsets()[:, 0]) - np.sort(x_td))) <= dx
        # the stance curves end at x_td and start again at x_lo
        for s in plan.steps:
            assert stance_ends(s) == (s.double_support.x_td, s.double_support.x_lo)
        assert "double support" in sagittal.get_title()
    else:
        assert all(stance_ends(s) == (s.transition.x, s.transition.x) for s in plan.steps)
        assert not [c for c in sagittal.collections if c.get_gid() == "liftoffs"]


@pytest.mark.parametrize("duration", [0.0, 0.1])
def test_double_support_figure_draws_each_legs_force(duration):
    plan = step_up(duration)
    traj = plan.trajectory(0.002)
    even, odd = leg_forces(traj)
    np.testing.assert_allclose(even + odd, traj.fz, atol=1e-12)
    assert np.all(even >= -1e-12) and np.all(odd >= -1e-12)
    both = traj.stance2 >= 0
    # one leg in the air outside double support; both loaded inside it (but at its ends)
    assert np.all(np.minimum(even, odd)[~both] == 0.0)
    assert both.any() == (duration > 0)
    fig = plot_double_support(plan, trajectory=traj)
    foot, phase, force = fig.axes
    assert len(foot.get_lines()) >= len(plan.swings())
    assert len(_spans(phase)) == len(_spans(force)) == sum(
        s.double_support is not None for s in plan.steps)
    labels = [line.get_label() for line in force.get_lines()]
    assert any("F0, F2" in t for t in labels) and any("F1, F3" in t for t in labels)
