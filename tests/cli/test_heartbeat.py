"""The progress line of a whole-sequence planner's search (planner.cli.heartbeat)."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest

from planner.cli import heartbeat
from planner.cli.heartbeat import Heartbeat


def _problem(planner: str):
    solver = SimpleNamespace(planner=planner, phase="perturbation", transition="polyfit")
    return SimpleNamespace(solver=solver)


@pytest.fixture
def no_estimate(monkeypatch):
    monkeypatch.setattr(heartbeat, "_expected", lambda problem: 12.5)


def test_lines_until_stopped(no_estimate):
    lines, got = [], threading.Event()

    def write(line):
        lines.append(line)
        if len(lines) >= 2:
            got.set()
    with Heartbeat(_problem("dp"), write, interval=0.01) as beat:
        assert got.wait(30.0)
        beat.stop()
        count = len(lines)
        time.sleep(0.05)
    assert len(lines) == count >= 2       # nothing after stop
    assert all(line.startswith("  dp: ") and "12.5 s estimated" in line
               and "phase perturbation" in line for line in lines)


@pytest.mark.parametrize("planner", ["greedy", "sequence"])
def test_no_lines_for_planners_that_report_each_step(no_estimate, planner):
    lines = []
    with Heartbeat(_problem(planner), lines.append, interval=0.001):
        time.sleep(0.05)
    assert lines == []


def test_the_waits_grow_to_the_longest(no_estimate, monkeypatch):
    waits = []

    class Done:
        def wait(self, seconds):
            waits.append(seconds)
            return len(waits) > 6

        def set(self):
            pass
    beat = Heartbeat(_problem("nlp"), lambda line: None, interval=2.0)
    beat._done = Done()
    beat._run()
    assert waits == [2.0, 4.0, 8.0, heartbeat.LONGEST, heartbeat.LONGEST, heartbeat.LONGEST,
                     heartbeat.LONGEST]
