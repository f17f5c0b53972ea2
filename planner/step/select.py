"""The selection rule every foothold search shares (docs/math.md section 6).

Minimise ``cost - progress_weight * step_length`` over the feasible candidates. Candidates whose
score ties the minimum (within :func:`tie_tolerance`; S is 0 everywhere on a horizontal straight
path) are broken by ``tie_break``: ``progress`` takes the longest step, ``nearest`` the
shortest. The tolerance is relative to the largest score of the candidates, not to the best
one, so that a difference below the accuracy of the method never decides the gait.
"""

from __future__ import annotations

import numpy as np

#: Absolute part of the tie tolerance [units of the score]: rounding of S on a level path.
TIE_TOL = 1e-12
#: Relative part, of the largest |score| among the candidates: the exact method computes S to
#: about 1e-11 relative (docs/math.md section 5), so score differences below 1e-9 of the
#: landscape's scale are not resolved and must not decide.
TIE_RTOL = 1e-9
TIE_BREAKS = ("progress", "nearest")


def score_scale(scores) -> float:
    """The magnitude of a step's scores: the largest finite |score| (0 when none is finite)."""
    sc = np.abs(np.asarray(scores, float))
    sc = sc[np.isfinite(sc)]
    return float(sc.max()) if sc.size else 0.0


def tie_tolerance(scores) -> float:
    """Scores within this of the best tie [units of the score]: ``TIE_TOL + TIE_RTOL * scale``
    with the scale of :func:`score_scale`."""
    return TIE_TOL + TIE_RTOL * score_scale(scores)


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
    ties = np.flatnonzero(sc <= best + tie_tolerance(sc))
    pick = np.argmax(steps[ties]) if tie_break == "progress" else np.argmin(steps[ties])
    return int(ties[pick])
