"""The largest double-support duration, and the largest shortest swing, a failing step
accommodates: named in the message of a plan that no step of ``gait.double_support`` seconds
fits (docs/double_support.md), or whose swings are all shorter than ``gait.min_swing_time``
(docs/min_swing.md)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..step.grid import grid_search

#: Bisection steps on the duration: the value found is within ``T / 2**BISECTIONS`` of the
#: largest feasible one on the step's grid.
BISECTIONS = 12


def _largest(ctx, back, v_back: float, v_front: float, field: str, zero: dict) -> float | None:
    """The largest value [s] of the model's ``field`` (up to its own, returned when feasible)
    for which some candidate of the step from ``back`` is feasible on the grid (the model with
    ``zero`` replaced), or None when even 0 is not (another limit binds)."""
    model, spacing = replace(ctx.model, **zero), ctx.problem.solver.grid_step

    def feasible(t: float) -> bool:
        grid = grid_search(ctx.path, ctx.terrain, np.asarray(back, float), v_back, v_front,
                           replace(model, **{field: t}), spacing)
        return grid.index is not None

    if not feasible(0.0):
        return None
    lo, hi = 0.0, float(getattr(ctx.model, field))
    if feasible(hi):         # not this limit that binds
        return hi
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo


def largest_double_support(ctx, back, v_back: float, v_front: float) -> float | None:
    """The largest double-support duration [s] (below ``gait.double_support``) for which some
    candidate of the step from ``back`` is feasible on the grid, with no shortest swing (a
    limit of its own, :func:`largest_min_swing`), or None when even the instant switch (0) is
    not (another limit binds)."""
    return _largest(ctx, back, v_back, v_front, "double_support", {"min_swing_time": 0.0})


def largest_min_swing(ctx, back, v_back: float, v_front: float) -> float | None:
    """The largest ``gait.min_swing_time`` [s] (below the model's) for which some candidate of
    the step from ``back`` is feasible on the grid with the model's double support, or None
    when even 0 is not."""
    return _largest(ctx, back, v_back, v_front, "min_swing_time", {})


def double_support_note(ctx, back, v_back, v_front, reasons) -> str:
    """A sentence for the message of a step that failed with double-support reasons among
    ``reasons`` (message -> count): the largest duration found for it; '' otherwise.
    Velocities None: the gait's (the slowest of a range, where a double support fits best)."""
    if ctx.model.double_support <= 0:
        return ""
    double = any("double support of" in str(r) for r in reasons)
    swing = ctx.model.min_swing_time > 0 and any("gait.min_swing_time" in str(r)
                                                 for r in reasons)
    if not (double or swing):
        return ""
    gait = ctx.problem.gait
    if v_back is None:
        v_back = v_front = (float(gait.velocity_range[0]) if gait.velocity_range is not None
                            else float(gait.apex_velocity_at(len(ctx.steps))))
    out = ""
    t = largest_double_support(ctx, back, v_back, v_front) if double else None
    if t is not None and t < ctx.model.double_support:
        out += (f"; the largest gait.double_support found feasible for this step (from x="
                f"{float(back[0]):.4f} m, without gait.min_swing_time) is {t:.4f} s "
                f"(gait.double_support is {ctx.model.double_support:g} s)")
    t = largest_min_swing(ctx, back, v_back, v_front) if swing else None
    if t is not None and t < ctx.model.min_swing_time:
        out += (f"; the largest gait.min_swing_time found feasible for this step (from x="
                f"{float(back[0]):.4f} m) is {t:.4f} s (gait.min_swing_time is "
                f"{ctx.model.min_swing_time:g} s)")
    return out
