"""The planner interface: a planner turns a planning context into a :class:`~planner.results.plan.Plan`.

Planners register by name (:func:`register_planner`); :func:`planner.solve` looks the name up
(``planner=`` argument, default ``greedy``), plans the CoM path, builds the step model and the
foothold NLP, and hands the planner a :class:`~planner.planners.common.Context`. A new planner
is one class in its own module; nothing else changes (see docs/guide.md, "Extending").
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

from ..errors import PlannerError, did_you_mean
from ..results.plan import Plan
from .common import Context


class Planner(ABC):
    """A footstep planner over a planned CoM path."""

    #: The name it registers under.
    name: ClassVar[str]
    #: Whether it uses the foothold NLP (built once per run when ``solver.foot_search: nlp``).
    uses_foothold_nlp: ClassVar[bool] = True

    @abstractmethod
    def plan(self, ctx: Context) -> Plan:
        """Plan the footholds; raise ``ctx.fail(...)`` (an InfeasibleError holding the partial
        plan) when a step cannot be planned."""


class UnknownPlannerError(PlannerError, ValueError):
    """No planner is registered under the name asked for."""


PLANNERS: dict[str, type[Planner]] = {}


def register_planner(cls: type[Planner]) -> type[Planner]:
    """Register a planner class under its ``name`` (usable as a class decorator)."""
    PLANNERS[cls.name] = cls
    return cls


def get_planner(name: str) -> Planner:
    """A new instance of the planner registered as ``name``."""
    try:
        return PLANNERS[name]()
    except KeyError:
        raise UnknownPlannerError(f"unknown planner {name!r}{did_you_mean(name, PLANNERS)}; "
                                  "use one of "
                                  f"{', '.join(sorted(PLANNERS))}") from None
