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
    out = animate_plan(shipped_plan("paper_fig5a"), tmp_path / "a.gif", fps=25, max_frames=8)
    assert out == tmp_path / "a.gif" and [p.name for p in tmp_path.iterdir()] == ["a.gif"]
    with Image.open(out) as im:
        assert im.n_frames == 8


def test_the_file_name_must_match_the_format(tmp_path, shipped_plan):
    plan = shipped_plan("paper_fig5a")
    for name, fmt in (("a.mp4", "gif"), ("a", None), ("a.png", None)):
        with pytest.raises(ValueError):
            animate_plan(plan, tmp_path / name, fmt=fmt, max_frames=2)
    assert list(tmp_path.iterdir()) == []


def test_gif_is_always_writable():
    assert FORMATS == ("gif", "mp4") and can_write("gif") and not can_write("avi")
