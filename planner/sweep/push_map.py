"""The push-recovery map of a sweep with a ``simulate:`` section (docs/sweep.md): for each
replanning mode, a grid over push time x push magnitude of the fraction of runs that survived
(completed) and the mean speed error the survivors were left with (``final_speed_error``).

Every other varied value (plans, mass errors, frictions) is pooled into the cell: a cell holds
all the rows of its push time, magnitude and mode that reached the simulation.
:func:`push_map` prepares the data, :mod:`planner.viz.push_map` draws it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .results import Row

__all__ = ["push_map"]

_TIME, _DVX, _REPLAN = "simulate.push_time", "simulate.push_dvx", "simulate.replan"


def push_map(rows: list[Row], columns: tuple[str, ...]) -> dict[str, Any] | None:
    """``{"times", "magnitudes", "modes": {"replan"|"fixed": {"runs", "survived",
    "speed_error"}}}`` (arrays of shape (magnitudes, times); ``survived`` a fraction, NaN where
    no run was simulated; ``speed_error`` the survivors' mean, NaN without survivors), or None
    when the sweep varies no push."""
    if _TIME not in columns or _DVX not in columns:
        return None
    simulated = [r for r in rows if r.get("completed") is not None]
    times = sorted({float(r[_TIME]) for r in rows if r.get(_TIME) is not None})
    mags = sorted({float(r[_DVX]) for r in rows if r.get(_DVX) is not None})
    if not times or not mags:
        return None
    modes: dict[str, dict[str, np.ndarray]] = {}
    for name, flag in (("replan", True), ("fixed", False)):
        members = [r for r in simulated if bool(r.get(_REPLAN, True)) is flag]
        if not members and name == "fixed":
            continue
        runs = np.zeros((len(mags), len(times)), dtype=int)
        survived = np.zeros_like(runs)
        error = np.zeros((len(mags), len(times)))
        counted = np.zeros_like(runs)
        for r in members:
            i, j = mags.index(float(r[_DVX])), times.index(float(r[_TIME]))
            runs[i, j] += 1
            if r["completed"]:
                survived[i, j] += 1
                if r.get("final_speed_error") is not None:
                    error[i, j] += r["final_speed_error"]
                    counted[i, j] += 1
        with np.errstate(invalid="ignore", divide="ignore"):
            modes[name] = {"runs": runs,
                           "survived": np.where(runs > 0, survived / np.maximum(runs, 1),
                                                np.nan),
                           "speed_error": np.where(counted > 0, error / np.maximum(counted, 1),
                                                   np.nan)}
    return {"times": times, "magnitudes": mags, "modes": modes}
