"""The selection rule every foothold search shares (docs/math.md section 6).

Minimise ``cost - progress_weight * step_length`` over the feasible candidates. Candidates whose
score ties the minimum (within ``TIE_TOL`` absolute plus 1e-9 relative; S is 0 everywhere on a
horizontal straight path) are broken by ``tie_break``: ``progress`` takes the longest step,
``nearest`` the shortest.
"""

from __future__ import annotations

import numpy as np

TIE_TOL = 1e-12
TIE_BREAKS = ("progress", "nearest")


def score(cost, step, progress_weight: float):
    """Selection score: S minus the progress bonus (lower is better)."""
    return cost - progress_weight * step


def select(costs: np.ndarray, steps: np.ndarray, progress_weight: float = 0.0,
           tie_break: str = "progress") -> int | None:
    """Index of the selected candidate, or None when every cost is NaN (infeasible)."""
    if tie_break not in TIE_BREAKS:
        raise ValueError(f"unknown tie_break {tie_break!r}; use one of {TIE_BREAKS}")
    steps = np.asarray(steps, float)
    sc = score(np.asarray(costs, float), steps, progress_weight)
    if not np.isfinite(sc).any():
        return None
    best = np.nanmin(sc)
    ties = np.flatnonzero(sc <= best + TIE_TOL + 1e-9 * abs(best))
    pick = np.argmax(steps[ties]) if tie_break == "progress" else np.argmin(steps[ties])
    return int(ties[pick])
