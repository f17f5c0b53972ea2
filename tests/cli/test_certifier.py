"""``planner solve``'s certifying process (planner.cli.certifier): the certificate it sends back is
the one computed in this process (every check, every number to 1e-13), a tampered plan is
refused as here, a process that died leaves the plan certified here, a failed start leaves
nothing open, the process holds no end of the drawing process's pipes, and ``planner solve``
itself never imports scipy.integrate (the certifying process does, while the plan is planned)."""

from __future__ import annotations

import gc
import json
import math
import os
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.cli import certifier
from planner.results.plan import Plan
from planner.results.uncertified import certified_or_infeasible
from planner.viz import background
from planner.viz import processes
from planner.viz.processes import can_fork, cpus, exit_status

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"

#: Where a certifying process can be forked at all (Linux, two CPUs); a thread left running by
#: another test would refuse it too, which the ``forks`` marker rules out (tests/conftest.py).
needs_fork = pytest.mark.skipif(not (sys.platform.startswith("linux") and hasattr(os, "fork"))
                                or cpus() < 2, reason="the certificate is computed in process here")
@pytest.fixture
def one_thread():
    """These tests need the certifying process: planner forks only while one thread runs."""
    assert can_fork(), "another thread runs in this process: no certifying process is started"


def _start(others=()):
    """A certifying process (the test's ``one_thread`` fixture made sure one can be forked)."""
    job = certifier.start(others)
    assert job is not None and job.pid is not None
    return job


def _plan(name: str, double_support: float):
    problem = planner.load_problem(PROBLEMS / f"{name}.yaml")
    problem = replace(problem, gait=replace(problem.gait, double_support=double_support))
    return planner.solve(problem, planner="greedy")


#: How far two processes' certificate numbers may differ: some come from BLAS calls (the
#: matmuls of the consistency and energy checks, DOP853's dot products) whose last bits depend on
#: the kernel and thread pool; residuals at rounding level (1e-16 of quantities of order 1 in
#: SI units) are compared to the absolute tolerance.
RTOL, ATOL = 1e-13, 1e-15


def _same(a, b, where=""):
    """Equal reports, but for the certificate's own time (``seconds``): strings, bools and
    integers exactly, floats to :data:`RTOL` (:data:`ATOL` near zero)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), where
        for key in a:
            if key != "seconds":
                _same(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, (list, tuple)) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert isinstance(a, float) and isinstance(b, float), where
        if np.isnan(a):
            assert np.isnan(b), where
        else:
            assert math.isclose(a, b, rel_tol=RTOL, abs_tol=ATOL), (where, a, b)
    else:
        assert type(a) is type(b) and a == b, where


@needs_fork
@pytest.mark.forks
@pytest.mark.usefixtures("one_thread")
@pytest.mark.parametrize("double_support", [0.0, 0.1])
@pytest.mark.parametrize("name", ["step_up", "stairs", "rough"])
def test_the_certifying_process_sends_the_certificate_computed_here(name, double_support):
    plan = _plan(name, double_support)
    here = certified_or_infeasible(plan)
    job = _start()
    there = job.certified(plan)
    assert job.pid is None                       # done, and waited for
    assert there.status == here.status and there.message == here.message
    _same(there.verification, here.verification)
    assert there.verification["ok"]


@needs_fork
@pytest.mark.forks
@pytest.mark.usefixtures("one_thread")
def test_a_tampered_plan_is_refused_by_the_certifying_process():
    document = _plan("step_up", 0.1).to_dict()
    document["footholds"][3][0] += 0.01          # a foothold moved by 1 cm after planning
    bad = Plan.from_dict(document)
    here = certified_or_infeasible(bad)
    there = certifier.certified(bad, _start())
    assert here.status == there.status == "infeasible"
    assert there.message == here.message and "certificate" in there.message
    _same(there.verification, here.verification)


@needs_fork
@pytest.mark.forks
@pytest.mark.usefixtures("one_thread")
def test_a_certifying_process_that_died_leaves_the_plan_certified_here():
    plan = _plan("flat", 0.1)
    job = _start()
    os.kill(job.pid, signal.SIGKILL)
    there = job.certified(plan)
    here = certified_or_infeasible(plan)
    assert there.verification is not None and there.status == here.status == "ok"
    _same(there.verification, here.verification)


@needs_fork
@pytest.mark.forks
@pytest.mark.usefixtures("one_thread")
def test_the_certifying_process_collects_its_garbage(monkeypatch):
    """The collector, off in a forked child (planner.viz.processes.fork), is on again in the
    certifying process while it certifies."""
    real = certifier.certificate.verify_plan
    monkeypatch.setattr(certifier.certificate, "verify_plan",
                        lambda plan: {**real(plan), "collecting": gc.isenabled()})
    there = _start().certified(_plan("flat", 0.1))
    assert there.verification["collecting"] is True and there.status == "ok"


def _alarm(signum, frame):
    raise TimeoutError("the drawing process never saw the end of its commands")


@needs_fork
@pytest.mark.forks
@pytest.mark.usefixtures("one_thread")
def test_the_certifying_process_holds_no_end_of_the_drawings_pipes(tmp_path):
    """Started after the drawing process, as by ``planner solve``: with this process's end of
    the drawing's commands closed (as by its death), the drawing process sees their end and
    exits, while the certifying process still waits for its plan."""
    drawing = background.start(tmp_path)
    assert drawing is not None and drawing.pid is not None
    job = _start(drawing.ends())
    previous = signal.signal(signal.SIGALRM, _alarm)
    try:
        os.close(drawing._commands)
        drawing._commands = None
        signal.alarm(60)             # a guard against hanging forever, not a measure
        status, drawing.pid = exit_status(drawing.pid), None
        signal.alarm(0)
        assert status == 1                                   # "no plan sent"
        assert os.waitpid(job.pid, os.WNOHANG) == (0, 0)     # still running
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        drawing.close()
        job.close()


def test_without_a_process_the_plan_is_certified_here():
    plan = _plan("flat", 0.0)
    _same(certifier.certified(plan, None).verification,
          certified_or_infeasible(plan).verification)


# runs the command line in this interpreter, then says whether it loaded scipy's integrators
_PROBE = """
import json, sys
from planner.cli.main import main
status = main(sys.argv[1:])
print(json.dumps({"status": status, "scipy": sorted(m for m in sys.modules
                                                    if m.split(".")[0] == "scipy")[:3]}))
"""


@needs_fork
@pytest.mark.slow   # a whole process, about 2 s
def test_solve_itself_never_imports_scipy(tmp_path):
    res = subprocess.run([sys.executable, "-c", _PROBE, "solve", str(PROBLEMS / "flat.yaml"),
                          "--out", str(tmp_path), "--no-figures", "--quiet"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out == {"status": 0, "scipy": []}
    report = json.loads((tmp_path / "plan.json").read_text())["verification"]
    assert report["ok"] and report["integrator"]["method"] == "scipy DOP853"


@pytest.mark.parametrize("fails", ["the second pipe", "the fork"])
def test_a_failed_start_leaves_no_file_open(monkeypatch, fails):
    """The second pipe refused, or the fork failing with a non-OSError: no pipe, no
    temporary file left open, the failure raised."""
    opened = set(os.listdir("/proc/self/fd"))
    real_pipe, calls = os.pipe, []

    def pipe():
        calls.append(1)
        if fails == "the second pipe" and len(calls) == 2:
            raise OSError("no pipe")
        return real_pipe()

    def fork(body):
        raise RuntimeError("no fork")

    monkeypatch.setattr(os, "pipe", pipe)
    monkeypatch.setattr(processes, "fork", fork)
    with pytest.raises(OSError if fails == "the second pipe" else RuntimeError):
        certifier.Certifier()
    assert set(os.listdir("/proc/self/fd")) <= opened
