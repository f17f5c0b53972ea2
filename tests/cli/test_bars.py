"""Progress bars (tqdm) on a terminal only, lines or nothing in a pipe: the sweep's runs, the
animation's frames and the simulated seconds."""

from __future__ import annotations

import io

import pytest

from planner.cli.progress import Bar, FrameProgress
from planner.sweep.progress import Progress


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_sweep_progress_is_a_bar_on_a_terminal_and_lines_in_a_pipe():
    tty, pipe = Terminal(), io.StringIO()
    for stream in (tty, pipe):
        p = Progress(10, skipped=2, stream=stream, every=0.0)
        for status in ("ok", "error", "ok"):
            p.update(status)
        p.show(final=True)
    assert "%|" in tty.getvalue() and "5/10" in tty.getvalue() and "failed=1" in tty.getvalue()
    lines = pipe.getvalue().splitlines()
    assert "%|" not in pipe.getvalue() and lines[-1].startswith("[") and "5/10" in lines[-1]
    assert "failed 1" in lines[-1] and "\r" not in pipe.getvalue()


def test_bar_moves_on_a_terminal_only():
    tty, pipe = Terminal(), io.StringIO()
    for stream in (tty, pipe):
        bar = Bar("simulating", "s", stream=stream)
        for t in (0.5, 1.0, 2.0):
            bar.update_to(t, 2.0)
        if stream is tty:
            assert bar.bar.n == pytest.approx(2.0) and bar.bar.total == pytest.approx(2.0)
        else:
            assert bar.bar is None
        bar.close()
    assert "simulating" in tty.getvalue() and "%|" in tty.getvalue()
    assert pipe.getvalue() == ""
    quiet = Terminal()
    bar = Bar("simulating", "s", quiet=True, stream=quiet)
    bar.update_to(1.0, 2.0)
    bar.close()
    assert quiet.getvalue() == ""


def test_frame_progress_bar_or_lines():
    tty, pipe = Terminal(), io.StringIO()
    on, off = FrameProgress("a.gif", stream=tty), FrameProgress("a.gif", stream=pipe)
    assert off.frame is None and callable(on.frame)
    for i in range(1, 5):
        on.frame(i, 4)
    assert on.bar.bar.n == 4 and on.bar.bar.total == 4
    on.close()
    off("  rendering a.gif: frame 4/4 (100 %)")
    assert "rendering a.gif" in tty.getvalue() and "frame" in tty.getvalue()
    assert pipe.getvalue().strip() == "rendering a.gif: frame 4/4 (100 %)"


@pytest.mark.slow
def test_animate_tells_a_bar_every_frame(tmp_path, shipped_plan):
    from planner.viz.animate import animate_plan
    seen = []

    class Frames:
        def __call__(self, line):
            raise AssertionError("a bar gets no lines")

        def frame(self, done, total):
            seen.append((done, total))

    animate_plan(shipped_plan("paper_fig5a"), tmp_path / "a.gif", fps=2, max_frames=4,
                 progress=Frames())
    total = seen[-1][1]
    assert [d for d, _ in seen][-total:] == list(range(1, total + 1))


def test_simulation_reports_its_time(shipped_plan):
    from planner.sim.run import simulate
    seen = []
    result = simulate(shipped_plan("flat"), "point", progress=lambda t, end: seen.append((t, end)))
    ts = [t for t, _ in seen]
    assert len(ts) > 10 and ts == sorted(ts)
    assert seen[-1][1] == pytest.approx(result.duration, rel=0.05)
    assert ts[-1] <= seen[-1][1] and ts[-1] > 0.9 * seen[-1][1]
