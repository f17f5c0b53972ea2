"""The progress of a solve while it runs: one line as each phase starts and ends (CoM path,
landscapes and dp, whole-sequence NLP, certificate) with its time, a line per step of the greedy
planner as it is chosen, and on a terminal a tqdm bar per phase (none in a pipe or a file).

The planners tell where they are through :func:`planner.planners.common.notify`; only the
footholds that the plan keeps are printed (a whole-sequence plan's dp warm start is counted,
not listed, so no line shows a foothold that plan.json does not hold).
"""

from __future__ import annotations

import sys
import time

from .signals import raise_if_signalled


def tqdm(*args, **kwargs):
    """A ``tqdm.tqdm`` bar: tqdm (which loads importlib.metadata) is imported with the first
    bar, on a terminal only; a pipe, a file or ``--quiet`` never loads it."""
    from tqdm import tqdm as bar    # noqa: PLC0415 (a terminal's first bar)
    bar.monitor_interval = 0        # no monitor thread: drawing and certifying processes fork
    return bar(*args, **kwargs)


def _write(text: str, stream) -> None:
    """``tqdm.write``: a line printed above the bars."""
    from tqdm import tqdm as bar    # noqa: PLC0415 (loaded with the bars already)
    bar.write(text, file=stream)

#: The phase whose steps are the plan's own, printed one line each as they are chosen.
LIVE_STEPS = "steps"


def use_bars(stream) -> bool:
    """Bars on a terminal only: a pipe or a file gets the plain lines."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class SolveProgress:
    """The ``progress`` of :func:`planner.solve` (``progress(i, step)`` and ``.phase``); it
    also raises again a Ctrl-C or SIGTERM that a solver swallowed
    (:func:`planner.cli.signals.raise_if_signalled`), so that planning stops at the next step
    or phase."""

    def __init__(self, quiet: bool = False, stream=None, bars: bool | None = None) -> None:
        self.quiet = quiet
        self.stream = sys.stderr if stream is None else stream
        self.bars = use_bars(self.stream) if bars is None else bars
        self.started = time.perf_counter()
        self.phases: list[list] = []           # [name, start time, bar, steps counted]

    def _line(self, text: str) -> None:
        if self.phases and self.phases[-1][2] is not None:
            _write(text, self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def __call__(self, i, step) -> None:
        raise_if_signalled()
        if self.quiet:
            return
        if self.phases:
            self.phases[-1][3] += 1
        if not self.phases or self.phases[-1][0] == LIVE_STEPS:
            self._line(f"  step {i:3d}: foot x={step.front[0]:+.4f} z={step.front[1]:+.4f}  "
                       f"cost={step.cost:.4g}  ({time.perf_counter() - self.started:.2f} s)")

    def phase(self, name: str, event: str, value: float | None = None) -> None:
        raise_if_signalled()
        if self.quiet:
            return
        if event == "start":
            bar = None
            if self.bars:
                bar = tqdm(total=100, desc=f"  {name}", file=self.stream, leave=False,
                           bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}")
            else:
                print(f"  {name} ...", file=self.stream, flush=True)
            self.phases.append([name, time.perf_counter(), bar, 0])
        elif event == "advance" and self.phases and self.phases[-1][0] == name:
            bar = self.phases[-1][2]
            if bar is not None and value is not None:
                bar.update(max(0.0, 100.0 * value - bar.n))
        elif event == "end" and self.phases and self.phases[-1][0] == name:
            self._end(self.phases.pop())

    def _end(self, entry, how: str = "done") -> None:
        name, t0, bar, steps = entry
        if bar is not None:
            bar.close()
        counted = f", {steps} step{'' if steps == 1 else 's'}" if steps and name != LIVE_STEPS \
            else ""
        print(f"  {name}: {how}{counted} in {time.perf_counter() - t0:.2f} s "
              f"(at {time.perf_counter() - self.started:.2f} s)", file=self.stream, flush=True)

    def close(self, how: str = "stopped") -> None:
        """End the phases still open (planning stopped inside them)."""
        while self.phases:
            entry = self.phases.pop()
            if not self.quiet:
                self._end(entry, how)


class Bar:
    """A tqdm bar on a terminal for a long loop (frames rendered, simulated seconds); nothing
    in a pipe, a file or with ``quiet``. ``update_to(done, total)`` moves it."""

    def __init__(self, desc: str, unit: str, quiet: bool = False, stream=None,
                 bars: bool | None = None) -> None:
        stream = sys.stderr if stream is None else stream
        on = (use_bars(stream) if bars is None else bars) and not quiet
        self.desc, self.unit, self.stream, self.bar = desc, unit, stream, None
        self.on = on

    def update_to(self, done: float, total: float) -> None:
        if not self.on:
            return
        if self.bar is None:
            self.bar = tqdm(total=round(float(total), 3), desc=f"  {self.desc}", unit=self.unit,
                            file=self.stream, leave=False)
        if self.bar.total != round(float(total), 3):
            self.bar.total = round(float(total), 3)
        self.bar.update(max(0.0, round(float(done), 3) - self.bar.n))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class FrameProgress:
    """The ``progress`` of :func:`planner.viz.animate.animate_plan`: a bar of the frames on a
    terminal (``frame``), else its lines at every 10 % (``__call__``)."""

    def __init__(self, name: str, quiet: bool = False, stream=None,
                 bars: bool | None = None) -> None:
        self.quiet = quiet
        self.stream = sys.stderr if stream is None else stream
        self.bar = Bar(f"rendering {name}", "frame", quiet, self.stream, bars)
        if not self.bar.on:
            self.frame = None         # no bar: the lines

    def __call__(self, line: str) -> None:
        if not self.quiet:
            print(line, file=self.stream, flush=True)

    def frame(self, done: int, total: int) -> None:   # replaced by None without a bar
        self.bar.update_to(done, total)

    def close(self) -> None:
        self.bar.close()
