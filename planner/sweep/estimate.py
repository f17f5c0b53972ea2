"""A sweep's work estimated before it starts: the spec budget's estimate
(:func:`planner.planners.budget.estimate`, an upper bound) of a sample of its runs, scaled to all
of them."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import SpecError
from ..planners.budget import estimate
from ..spec.loader import load_problem
from .spec import Sweep, run_spec

__all__ = ["SweepEstimate", "estimate_sweep", "SAMPLE_RUNS"]

#: Runs whose specs are estimated, spread evenly over the sweep [-].
SAMPLE_RUNS = 16


@dataclass(frozen=True)
class SweepEstimate:
    runs: int            # runs to do
    sampled: int         # runs whose estimate was made (bad input ones left out)
    run_seconds: float   # [s] estimated per run (mean over the sample; an upper bound)

    def line(self, workers: int | None = None) -> str:
        """One line: per run, in all, and on ``workers`` (when known)."""
        total = self.runs * self.run_seconds
        on = "" if workers is None else f", {total / max(1, workers):.3g} s on {workers} worker(s)"
        return (f"estimated at most {self.run_seconds:.3g} s per run, {total:.3g} s of runs{on} "
                f"(the spec budget's estimate, an upper bound, of {self.sampled} of the "
                f"{self.runs} runs)")


def estimate_sweep(sweep: Sweep, runs: list | None = None,
                   sample: int = SAMPLE_RUNS) -> SweepEstimate | None:
    """The estimate of ``runs`` (default: every run of ``sweep``), from at most ``sample`` of
    them; None when none of the sampled specs loads."""
    runs = list(sweep.runs()) if runs is None else list(runs)
    if not runs:
        return None
    step = max(1, len(runs) // sample)
    seconds = []
    for run in runs[::step][:sample]:
        try:
            mapping, label = run_spec(sweep, run)
            seconds.append(estimate(load_problem(mapping, source=label)).seconds)
        except SpecError:
            continue
    if not seconds:
        return None
    return SweepEstimate(len(runs), len(seconds), sum(seconds) / len(seconds))
