"""sim.png drawn by a process started before planning and simulating (planner/sim/drawing.py):
the same bytes as drawn here; a stop before leaves neither the figure nor a temporary file; a
drawing process that fails leaves the figure to this process; ``planner simulate`` imports no
matplotlib itself when the process draws it."""

from __future__ import annotations

import os
import subprocess
import sys
from functools import lru_cache

import pytest

import planner
from planner.problems import PROBLEMS_DIR
from planner.sim import drawing
from planner.sim.figure import save_figure
from planner.viz.processes import can_fork

pytestmark = [pytest.mark.forks,
              pytest.mark.skipif(not can_fork(), reason="the figure drawn by a forked process")]


@pytest.fixture(autouse=True)
def one_thread(monkeypatch):
    """A drawing process is forked only while one thread runs (the ``forks`` marker runs these
    first); two CPUs as if the machine had them."""
    assert can_fork(), "another thread runs in this process: no drawing process is started"
    monkeypatch.setattr(drawing, "cpus", lambda: 2)


@lru_cache(maxsize=None)
def _result():
    plan = planner.solve(planner.load_problem(PROBLEMS_DIR / "flat.yaml"))
    return planner.simulate(plan, robot="point")


def _files(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def test_the_figure_is_the_one_drawn_here(tmp_path):
    result = _result()
    here = save_figure(result, tmp_path / "here" / "sim.png")
    process = drawing.start(tmp_path / "there" / "sim.png")
    assert process is not None and process.pid is not None
    there = process.drawn(result)
    assert there == tmp_path / "there" / "sim.png"
    assert there.read_bytes() == here.read_bytes()
    assert _files(tmp_path / "there") == ["sim.png"]           # no temporary file left


def test_a_stop_before_the_result_leaves_nothing(tmp_path):
    process = drawing.start(tmp_path / "sim.png")
    pid = process.pid
    process.close()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)
    assert _files(tmp_path) == []


def test_a_failed_drawing_process_leaves_the_figure_to_this_one(tmp_path, monkeypatch):
    result = _result()
    process = drawing.start(tmp_path / "sim.png")
    os.kill(process.pid, 9)                                      # the drawing process dies
    path = process.drawn(result)
    assert path.read_bytes() == save_figure(result, tmp_path / "again.png").read_bytes()


def test_planner_simulate_draws_in_the_other_process(tmp_path):
    """The command's own process loads neither matplotlib nor scipy.integrate (the drawing
    and certifying processes do), and sim.png is written."""
    code = ("import sys; from planner.cli.entry import run; "
            f"status = run(['simulate', 'flat', '--out', {str(tmp_path)!r}, '--quiet']); "
            "print(status, 'matplotlib' in sys.modules, 'scipy.integrate' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    assert out.stdout.split() == ["0", "False", "False"], out.stderr
    assert {"sim.png", "sim.json", "sim.csv", "plan.json"} <= set(_files(tmp_path))
