"""The plan figures drawn by a process started before planning (planner/viz/background.py): the
files are those drawn here, byte for byte; they appear only once the certified plan is handed
over; a stop before leaves neither figures nor temporary files, and a drawing process that fails
or a plan that cannot be sent leaves the figures to this process."""

from __future__ import annotations

import os
from dataclasses import replace

import matplotlib

matplotlib.use("Agg")
import pytest  # noqa: E402

from planner.cli import certifier  # noqa: E402
from planner.viz import background, plots  # noqa: E402
from planner.viz.processes import can_fork  # noqa: E402

pytestmark = [pytest.mark.forks,
              pytest.mark.skipif(not can_fork(), reason="figures drawn by forked processes")]


@pytest.fixture(autouse=True)
def one_thread():
    """These tests need the drawing process: planner forks only while one thread runs (the
    ``forks`` marker runs them first in a session)."""
    assert can_fork(), "another thread runs in this process: no drawing process is started"


@pytest.fixture
def two_cpus(monkeypatch):
    """Two CPUs for both of ``planner solve``'s processes: the drawing and the certifying."""
    monkeypatch.setattr(background, "cpus", lambda: 2)
    monkeypatch.setattr(certifier, "cpus", lambda: 2)


def _drawn_here(plan, folder, monkeypatch):
    """The figures of ``plan`` as one process draws them with the command line's settings."""
    monkeypatch.setattr(plots, "FIGURE_PROCESSES", 1)
    written = background.save_plan_figures(plan, folder)
    monkeypatch.undo()
    return written


def _gone(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def _files(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def test_the_figures_are_those_drawn_here(tmp_path, shipped_plan, monkeypatch, two_cpus):
    plan = shipped_plan("paper_fig5a")
    drawing = background.start(tmp_path / "bg")
    assert drawing is not None and drawing.pid is not None
    pid = drawing.pid
    drawing.planned(plan)
    assert _files(tmp_path / "bg") == [] or all(".tmp" in n for n in _files(tmp_path / "bg"))
    written = drawing.certified(plan)
    assert _gone(pid)
    here = _drawn_here(plan, tmp_path / "here", monkeypatch)
    assert [p.name for p in written] == [p.name for p in here]
    assert _files(tmp_path / "bg") == sorted(p.name for p in here)       # no temporary file
    for one, two in zip(written, here):
        assert one.read_bytes() == two.read_bytes(), one.name


def test_the_plan_figure_shows_the_certified_status(tmp_path, shipped_plan, monkeypatch,
                                                    two_cpus):
    """The plan figure (its title has the status) is drawn from the plan handed over last."""
    plan = shipped_plan("paper_fig5a")
    failed = replace(plan, status="infeasible", message="the plan fails its certificate")
    drawing = background.start(tmp_path / "bg")
    drawing.planned(plan)
    written = {p.name: p for p in drawing.certified(failed)}
    here = {p.name: p for p in _drawn_here(failed, tmp_path / "here", monkeypatch)}
    ok = {p.name: p for p in _drawn_here(plan, tmp_path / "ok", monkeypatch)}
    assert written["plan.png"].read_bytes() == here["plan.png"].read_bytes()
    assert written["plan.png"].read_bytes() != ok["plan.png"].read_bytes()
    assert written["phase.png"].read_bytes() == here["phase.png"].read_bytes()


@pytest.mark.parametrize("when", ["before the plan", "while drawing"])
def test_a_stop_leaves_nothing(tmp_path, shipped_plan, when, two_cpus):
    plan = shipped_plan("paper_fig5d")
    out = tmp_path / "out"
    out.mkdir()
    drawing = background.start(out)
    pid = drawing.pid
    if when == "while drawing":
        drawing.planned(plan)
    drawing.close()
    assert _gone(pid)
    assert _files(out) == []
    drawing.close()                                    # twice: nothing more


def test_a_plan_that_does_not_pickle_is_drawn_here(tmp_path, shipped_plan, two_cpus):
    plan = replace(shipped_plan("flat"), limits=(lambda x: x,))
    drawing = background.start(tmp_path)
    pid = drawing.pid
    drawing.planned(plan)
    assert drawing.pid is None and _gone(pid)          # stopped: the figures are drawn here
    names = [p.name for p in drawing.certified(plan)]
    assert names[0] == "plan.png" and _files(tmp_path) == sorted(names)


def test_a_failed_drawing_process_leaves_the_figures_here(tmp_path, shipped_plan, monkeypatch,
                                                          two_cpus):
    parent = os.getpid()
    real = plots.plan_figure_jobs

    def jobs(*args, **kwargs):
        if os.getpid() != parent:
            raise RuntimeError("the drawing process fails")
        return real(*args, **kwargs)

    monkeypatch.setattr(plots, "plan_figure_jobs", jobs)
    plan = shipped_plan("flat")
    drawing = background.start(tmp_path)
    drawing.planned(plan)
    names = [p.name for p in drawing.certified(plan)]
    assert _files(tmp_path) == sorted(names) and "timeline.png" in names


def test_no_drawing_process_on_one_cpu(tmp_path, monkeypatch):
    monkeypatch.setattr(background, "cpus", lambda: 1)
    assert background.start(tmp_path) is None
    assert _files(tmp_path) == []


def test_solve_stopped_while_certifying_writes_no_figure(tmp_path, monkeypatch, two_cpus):
    """``planner solve`` stopped after the plan is known, before it is written: the drawing
    and certifying processes are stopped, and no figure, plan.json or temporary file is
    left."""
    from planner.cli import solve as solve_cli
    from planner.cli.main import main

    def stopped(plan, certifier=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(solve_cli, "certified", stopped)
    out = tmp_path / "out"
    assert main(["solve", "flat", "--out", str(out), "--quiet"]) == 130   # interrupted
    assert _files(out) == []
    with pytest.raises(ChildProcessError):           # both processes were waited for
        os.waitpid(-1, os.WNOHANG)
