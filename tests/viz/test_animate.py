"""The animation (planner/viz/animate.py): its time law is the phase curves', its frames are
real time or capped, and the file is written whole."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from planner.viz.animate import (FORMATS, MAX_FRAMES, animate_plan, can_write,  # noqa: E402
                                 frame_times, plan_timeline)


def test_timeline_follows_the_phase_time_law(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    line = plan_timeline(plan)
    total = sum(s.transition.t_back + s.transition.t_front for s in plan.steps)
    assert line.duration == pytest.approx(total, rel=1e-9)
    assert np.all(np.diff(line.t) >= 0) and np.all(np.diff(line.x) >= -1e-12)
    assert line.x[0] == pytest.approx(plan.footholds[0, 0])
    assert line.x[-1] == pytest.approx(plan.footholds[-1, 0])
    # at each transition time the CoM is at the step's transition point
    t_tp = 0.0
    for s in plan.steps:
        t_tp += s.transition.t_back
        state = line.at([t_tp])
        assert state["x"][0] == pytest.approx(s.transition.x, abs=1e-6)
        assert state["xd"][0] == pytest.approx(s.transition.xdot, abs=1e-5)
        t_tp += s.transition.t_front
    np.testing.assert_allclose(line.z, plan.path.height(line.x), atol=1e-9)


def test_frame_times_real_time_or_capped():
    t, rate = frame_times(1.62, 25)
    assert len(t) == 42 and rate == 25 and t[-1] == 1.62
    t, rate = frame_times(30.0, 25)
    assert len(t) == MAX_FRAMES and rate == pytest.approx((MAX_FRAMES - 1) / 30.0)
    assert len(frame_times(0.0, 25)[0]) == 2


@pytest.mark.slow
def test_animate_plan_writes_a_gif(tmp_path, shipped_plan):
    plan = shipped_plan("paper_fig5a")
    out = animate_plan(plan, tmp_path / "a.gif", fps=25, max_frames=8)
    assert out == tmp_path / "a.gif" and [p.name for p in tmp_path.iterdir()] == ["a.gif"]
    line = plan_timeline(plan)
    expected = frame_times(line.duration, 25, 8, events=line.events)[0]
    with Image.open(out) as im:     # 8 uniform frames, and every apex and transition
        assert im.n_frames == len(expected) >= len(line.events)


def test_slow_motion_gives_more_frames_and_every_event_a_frame(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    line = plan_timeline(plan)
    assert len(line.events) == 2 * len(plan.steps) + 1
    t, rate = frame_times(line.duration, 2, speed=0.25, events=line.events)
    assert rate == 2
    for e in line.events:       # even at 2 frames per second, no apex or transition is skipped
        assert np.min(np.abs(t - e)) < 1e-12
    n_real = len(frame_times(line.duration, 25)[0])
    n_slow = len(frame_times(line.duration, 25, speed=0.25)[0])
    assert n_slow == min(MAX_FRAMES, int(np.ceil(line.duration / 0.25 * 25)) + 1) > n_real
    with pytest.raises(ValueError):
        frame_times(1.0, 25, speed=0)


def test_the_swing_foot_is_the_trajectorys(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    line = plan_timeline(plan)
    traj = plan.trajectory()
    inside = np.isfinite(traj.swing_x)
    assert inside.any() and (~inside).any()
    state = line.at(traj.t)
    np.testing.assert_allclose(state["swing_x"][inside], traj.swing_x[inside])
    assert np.isnan(state["swing_x"][~inside]).all()


@pytest.mark.slow
def test_animate_reports_progress(tmp_path, shipped_plan):
    lines = []
    animate_plan(shipped_plan("paper_fig5a"), tmp_path / "a.gif", fps=2, max_frames=4,
                 progress=lines.append)
    assert lines and lines[-1].endswith("(100 %)") and len(lines) <= 11


def test_the_file_name_must_match_the_format(tmp_path, shipped_plan):
    plan = shipped_plan("paper_fig5a")
    for name, fmt in (("a.mp4", "gif"), ("a", None), ("a.png", None)):
        with pytest.raises(ValueError):
            animate_plan(plan, tmp_path / name, fmt=fmt, max_frames=2)
    assert list(tmp_path.iterdir()) == []


def test_gif_is_always_writable():
    assert FORMATS == ("gif", "mp4") and can_write("gif") and not can_write("avi")
