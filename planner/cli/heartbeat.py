"""A progress line while a whole-sequence planner searches: ``dp`` (and ``nlp``, which starts
from dp's plan) evaluates every (foothold, velocity) state of the walk before the first step is
known, which with the paper's methods takes a while. After :data:`INTERVAL` seconds, then after
waits doubling up to :data:`LONGEST`, until the first step's line (or the end of planning), a
line says how long the search has run against the
budget's estimate (:func:`planner.planners.budget.estimate`), so that a long search is never silent.
"""

from __future__ import annotations

import sys
import threading
import time

from ..planners.budget import estimate

__all__ = ["INTERVAL", "LONGEST", "Heartbeat", "WHOLE_SEQUENCE"]

#: Seconds before the first line; each wait after is twice the last, up to :data:`LONGEST`.
INTERVAL = 2.0
LONGEST = 10.0
#: The planners that search the whole walk before their first step.
WHOLE_SEQUENCE = ("dp", "nlp")


class Heartbeat:
    """``with Heartbeat(problem, write):`` prints through ``write`` (one line each) after
    ``interval`` seconds, then after each wait doubled (up to :data:`LONGEST`), until
    :meth:`stop` (the first step's progress) or the block's end."""

    def __init__(self, problem, write=None, interval: float = INTERVAL) -> None:
        self.planner = problem.solver.planner
        self.methods = f"phase {problem.solver.phase}, transition {problem.solver.transition}"
        self.expected = _expected(problem)
        self.write = write or (lambda line: print(line, file=sys.stderr, flush=True))
        self.interval = interval
        self._done = threading.Event()
        self._thread: threading.Thread | None = None
        self.lines = 0

    def line(self, elapsed: float) -> str:
        about = "" if self.expected is None else f" of about {self.expected:.3g} s estimated"
        return (f"  {self.planner}: searching every foothold and velocity of the walk "
                f"({self.methods}): {elapsed:.1f} s{about}")

    def _run(self) -> None:
        started, wait = time.perf_counter(), self.interval
        while not self._done.wait(wait):
            self.write(self.line(time.perf_counter() - started))
            self.lines += 1
            wait = min(2.0 * wait, max(LONGEST, self.interval))

    def start(self) -> Heartbeat:
        if self.planner in WHOLE_SEQUENCE and self._thread is None:
            self._thread = threading.Thread(target=self._run, name="planner-heartbeat",
                                            daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        self._done.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()

    def __enter__(self) -> Heartbeat:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _expected(problem) -> float | None:
    """The budget's estimate of the whole run [s] (None if it cannot be made)."""
    try:
        return float(estimate(problem).seconds)
    except Exception:  # noqa: BLE001 - the progress line goes on without an estimate
        return None
