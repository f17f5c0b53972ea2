"""Concurrent solves: every thread builds its own solvers, and threaded plans equal sequential
ones bit for bit (a shared CasADi solver crashed the interpreter here before)."""

from __future__ import annotations

import subprocess
import sys
import threading
import textwrap

import pytest

from planner.caching import per_thread_cache

SCRIPT = textwrap.dedent("""
    import threading, warnings
    from dataclasses import replace
    import planner
    from planner.problems import shipped_problem
    warnings.simplefilter("ignore")
    base = planner.load_problem(shipped_problem("step_up"))
    problems = [replace(base, gait=replace(base.gait, apex_velocity=v)) for v in (1.0, 0.8, 1.0)]
    sequential = [planner.solve(p).to_json(reproducible=True) for p in problems]
    threaded = [None] * len(problems)
    def run(i):
        threaded[i] = planner.solve(problems[i]).to_json(reproducible=True)
    for _ in range(2):
        workers = [threading.Thread(target=run, args=(i,)) for i in range(len(problems))]
        [w.start() for w in workers]
        [w.join() for w in workers]
        assert threaded == sequential, "threaded plans differ from sequential ones"
    print("same")
""")


@pytest.mark.slow
def test_threaded_solves_equal_sequential_ones_bit_for_bit():
    # In a child process: a solver shared across threads would crash the interpreter itself.
    res = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip() == "same"


def test_per_thread_cache_keeps_one_object_per_thread_and_argument():
    @per_thread_cache(maxsize=4)
    def make(key):
        return object()

    mine = make(1)
    assert make(1) is mine and make(2) is not mine
    theirs = []
    worker = threading.Thread(target=lambda: theirs.extend([make(1), make(1)]))
    worker.start()
    worker.join()
    assert theirs[0] is theirs[1] and theirs[0] is not mine
    make.cache_clear()
    assert make(1) is not mine
