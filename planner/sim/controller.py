"""The protocol every controller of the simulation meets: the run loop (:mod:`planner.sim.run`)
drives any object with these four methods, so a user may pass their own controller."""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Controller(Protocol):
    """A controller of a MuJoCo model executing a plan.

    Attributes
    ----------
    name
        A short name, recorded in sim.json.
    """

    name: str

    def reset(self, model, data) -> None:
        """Put the robot in the plan's initial state (qpos, qvel) and prepare."""

    def control(self, model, data) -> None:
        """Set data.ctrl for data.time (read the engine, write nothing but ctrl)."""

    def commands(self) -> dict[str, float]:
        """The last commanded per-leg values (names fixed for a run), for sim.csv."""

    def set_plan(self, plan, from_foothold: int) -> None:
        """Replanning: follow `plan` (same path, new footholds) from foothold index
        `from_foothold` on, starting with the next swing."""
