"""The largest double-support duration a failing step accommodates: named in the message of
a plan that no step of ``gait.double_support`` seconds fits (docs/double_support.md)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..step.grid import grid_search

#: Bisection steps on the duration: the value found is within ``T / 2**BISECTIONS`` of the
#: largest feasible one on the step's grid.
BISECTIONS = 12


def largest_double_support(ctx, back, v_back: float, v_front: float) -> float | None:
    """The largest double-support duration [s] (below ``gait.double_support``) for which some
    candidate of the step from ``back`` is feasible on the grid, or None when even the instant
    switch (0) is not (another limit binds)."""
    model, spacing = ctx.model, ctx.problem.solver.grid_step

    def feasible(t: float) -> bool:
        grid = grid_search(ctx.path, ctx.terrain, np.asarray(back, float), v_back, v_front,
                           replace(model, double_support=t), spacing)
        return grid.index is not None

    if not feasible(0.0):
        return None
    lo, hi = 0.0, float(model.double_support)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo


def double_support_note(ctx, back, v_back, v_front, reasons) -> str:
    """A sentence for the message of a step that failed with double-support reasons among
    ``reasons`` (message -> count): the largest duration found for it; '' otherwise.
    Velocities None: the gait's (the slowest of a range, where a double support fits best)."""
    if ctx.model.double_support <= 0 or not any("double support" in str(r) for r in reasons):
        return ""
    gait = ctx.problem.gait
    if v_back is None:
        v_back = v_front = (float(gait.velocity_range[0]) if gait.velocity_range is not None
                            else float(gait.apex_velocity_at(len(ctx.steps))))
    t = largest_double_support(ctx, back, v_back, v_front)
    if t is None:
        return ""
    return (f"; the largest gait.double_support found feasible for this step (from x="
            f"{float(back[0]):.4f} m) is {t:.4f} s (gait.double_support is "
            f"{ctx.model.double_support:g} s)")
