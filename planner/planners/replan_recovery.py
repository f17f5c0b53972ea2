"""Recovery steps of a replan (docs/replanning.md, "Recovery steps"): the spec's swing time
floor cut for the steps that carry a pushed state back to the plan's apex velocity, how far a
replanned plan's speed stays from the old one's, and the warnings that say so
(:func:`planner.planners.replan.replan` with ``recovery``)."""

from __future__ import annotations

from dataclasses import replace

from ..results.plan import Plan

#: Share of ``gait.min_swing_time`` a recovery step's swing may take (``replan(...,
#: recovery=True)``): where no step that meets the spec's floor carries the state, or steers its
#: apex velocity back.
RECOVERY_SWING = 0.5
#: A replanned plan whose last apex velocity is this far from the old plan's last (relative;
#: with a velocity range, outside it) has not steered back to it.
STEERED_TOL = 0.02


def recovery_plan(plan: Plan, floor: float | None = None) -> Plan | None:
    """``plan`` with its problem's swing time floor cut to ``floor`` [s] (default
    :data:`RECOVERY_SWING` of it), or None when that cuts nothing."""
    gait = plan.problem.gait
    now = gait.swing_time_floor
    floor = RECOVERY_SWING * now if floor is None else float(floor)
    if not 0.0 <= floor < now:
        return None
    relaxed = replace(plan.problem, gait=replace(gait, min_swing_time=floor))
    return replace(plan, problem=relaxed)


def speed_left(new: Plan, plan: Plan) -> float:
    """How far [-] the new plan's last apex velocity stays from the old plan's last (with a
    velocity range: outside the range), relative."""
    if not new.steps:
        return 0.0
    v, rng = float(new.steps[-1].v_front), plan.problem.gait.velocity_range
    if rng is not None:
        return max(rng[0] - v, v - rng[1], 0.0) / rng[0]
    return abs(v / float(plan.steps[-1].v_front) - 1.0)


def recovery_note(relaxed: Plan, plan: Plan) -> str:
    """The warning of a plan made with recovery steps (``relaxed``'s floor, ``plan``'s the
    one it cut)."""
    return (f"replan: recovery steps, gait.min_swing_time "
            f"{relaxed.problem.gait.min_swing_time:g} s (the plan's "
            f"{plan.problem.gait.swing_time_floor:g} s leaves no step that carries the state "
            "back to the plan's apex velocity)")


def with_warning(plan: Plan, warning: str) -> Plan:
    """``plan`` with ``warning`` added to its warnings."""
    return replace(plan, warnings=(*plan.warnings, warning))


def kept_note(new: Plan, plan: Plan, recovery: bool) -> str:
    """The warning of a replanned plan whose apex velocity does not come back."""
    rng = plan.problem.gait.velocity_range
    wanted = (f"the plan's range is [{rng[0]:g}, {rng[1]:g}] m/s" if rng is not None else
              f"the old plan's last is {float(plan.steps[-1].v_front):.4f} m/s")
    hint = "" if recovery or not plan.problem.gait.swing_time_floor > 0 else (
        f" (gait.min_swing_time {plan.problem.gait.swing_time_floor:g} s; recovery steps may "
        "take less: replan(..., recovery=True), planner replan --recovery)")
    return (f"replan: the apex velocity comes back to {new.steps[-1].v_front:.4f} m/s only, "
            f"{wanted}: no step that changes it further meets the spec's limits{hint}")
