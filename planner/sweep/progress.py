"""The sweep's progress: done / failed / remaining, the rate and an ETA.

On a terminal a tqdm bar (redrawn in place); into a file or a pipe, a line is printed every
``every`` seconds and at the end, so that logs stay short.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Any, TextIO

from tqdm import tqdm

tqdm.monitor_interval = 0   # no monitor thread (a thread running forbids the forked processes)


def duration(seconds: float) -> str:
    """``seconds`` as 42s, 3m05s or 2h07m."""
    if seconds != seconds or seconds == float("inf"):
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"


@dataclass
class Progress:
    """Counts of one sweep's runs; :meth:`update` after each finished run."""

    total: int                       # runs in the sweep
    skipped: int = 0                 # finished before this invocation (resumed)
    stream: TextIO | None = None
    every: float = 10.0              # [s] between lines when not on a terminal
    done: int = 0                    # finished now, whatever their status
    failed: int = 0                  # finished now with a status other than ok
    started: float = field(default_factory=time.perf_counter)
    _shown: float = 0.0
    _shown_done: int = -1
    _bar: Any = None

    @property
    def remaining(self) -> int:
        return self.total - self.skipped - self.done

    def line(self) -> str:
        elapsed = time.perf_counter() - self.started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = self.remaining / rate if rate > 0 else float("inf")
        finished = self.skipped + self.done
        width = 24
        filled = int(width * finished / self.total) if self.total else width
        bar = "#" * filled + "." * (width - filled)
        return (f"[{bar}] {finished}/{self.total}  done {self.done}  failed {self.failed}  "
                f"remaining {self.remaining}  {rate:.2f} runs/s  "
                f"elapsed {duration(elapsed)}  ETA {duration(eta) if self.remaining else '0s'}")

    def restart(self) -> None:
        """Start the clock now (when the first run is submitted: the rate and ETA leave out
        the cluster's start)."""
        self.started = time.perf_counter()

    def update(self, status: str) -> None:
        self.done += 1
        self.failed += status != "ok"
        self.show()

    def show(self, final: bool = False) -> None:
        stream = self.stream
        if stream is None:
            return
        now = time.perf_counter()
        tty = getattr(stream, "isatty", lambda: False)()
        if tty:
            self._draw_bar(final)
            return
        if not final and now - self._shown < self.every:
            return
        if final and not tty and self._shown_done == self.done:
            return                      # the last line shown says it already
        self._shown, self._shown_done = now, self.done
        stream.write(self.line() + "\n")
        stream.flush()

    def _draw_bar(self, final: bool) -> None:
        """The tqdm bar on a terminal: the runs finished (resumed ones included), the failed."""
        if self._bar is None:
            self._bar = tqdm(total=self.total, initial=self.skipped, unit="run",
                             file=self.stream, dynamic_ncols=True)
        self._bar.update(self.skipped + self.done - self._bar.n)
        self._bar.set_postfix(failed=self.failed, refresh=False)
        if final:
            self._bar.close()


def stderr_progress(total: int, skipped: int, quiet: bool) -> Progress:
    """A progress line on stderr (none when ``quiet``)."""
    return Progress(total, skipped, None if quiet else sys.stderr)
