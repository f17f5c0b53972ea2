"""The records of a replan's new steps, refined together (docs/replanning.md).

A replan chooses each new step on its first evaluation (the search landscape's row at the
model's resolution) and defers the step's record: once every new step is chosen, the records
are refined together, one landscape per resolution for all of them
(:func:`~planner.planners.common.refined_records`, as the whole-sequence planners do), each
double support's Newton started from the coarser resolution's solution. A step whose refined
record is not usable (or whose support switch falls before the state, for the first) makes the
replan choose its steps again one record at a time (:class:`~planner.planners.replan.Replanner`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..results.records import LandscapeSummary, StepRecord
from ..step.contact import step_contact
from ..step.grid import GridResult
from ..step.landscape import Landscape, cost_landscape
from .common import double_support_state, refined_records, transition_state, usable
from .greedy import grid_summary


@dataclass(frozen=True, eq=False)
class Pending:
    """A chosen new step whose record is not made yet."""

    index: int              # the step's number in the new plan (1-based)
    back: np.ndarray        # (2,) [m]
    front: np.ndarray       # (2,) [m]
    v_back: float           # [m/s]
    v_front: float          # [m/s]
    first: Landscape        # its one-candidate evaluation at the model's resolution
    grid: GridResult | None  # the search of a new foothold; None: an old foothold re-joined


def switch_x(land) -> np.ndarray:
    """[m] where each candidate's front foot lands: its double support's touchdown ``x_td``,
    or the transition with the instant switch (a replan from a measured state needs it ahead
    of the CoM)."""
    return land.transitions.x if land.support is None else land.support.x_td


def usable_after(land, after: float | None) -> bool:
    """A one-candidate landscape is usable, its support switch past ``after`` [m] (if given)."""
    return usable(land) and (after is None or float(switch_x(land)[0]) > after)


def records(pending: list[Pending], path, terrain, model, after: float | None
            ) -> list[StepRecord] | None:
    """The StepRecords of ``pending`` (in order), refined together from their first
    evaluations with ``model`` (the exact phase and root transition); None when one of them is
    not usable at the finer resolution (``after``: the first step's bound on its switch)."""
    if not pending:
        return []
    backs = np.array([p.back for p in pending], float)
    feet = np.array([p.front for p in pending], float)
    v1 = np.array([p.v_back for p in pending], float)
    v2 = np.array([p.v_front for p in pending], float)
    back_slopes = np.asarray(terrain.slope(backs[:, 0]), float).reshape(-1)
    front_slopes = np.asarray(terrain.slope(feet[:, 0]), float).reshape(-1)
    allowed = np.asarray(terrain.allowed(feet[:, 0]), bool).reshape(-1)
    latest = [p.first for p in pending]

    def at(rows: np.ndarray, subdivide: int) -> Landscape:
        rows = np.asarray(rows, int)
        supports = [latest[i].support for i in rows]
        guess = None
        if all(s is not None for s in supports):
            guess = (np.array([float(s.sig_td[0]) for s in supports]),
                     np.array([float(s.sig_lo[0]) for s in supports]))
        land = cost_landscape(path, backs[rows], feet[rows], v1[rows], v2[rows],
                              replace(model, subdivide=subdivide),
                              back_slope=back_slopes[rows], front_slopes=front_slopes[rows],
                              allowed=allowed[rows], support_guess=guess)
        for j, i in enumerate(rows):
            latest[i] = land if len(rows) == 1 else land.take([j])
        return land

    finals = refined_records(list(latest), at, model.subdivide)
    out = []
    for p, final in zip(pending, finals):
        if not usable_after(final, after if p is pending[0] else None):
            return None
        contact, ds = step_contact(final, terrain), double_support_state(final)
        if p.grid is None:
            out.append(StepRecord(p.index, p.back.copy(), p.front.copy(), float(final.cost[0]),
                                  transition_state(final), p.v_back, p.v_front,
                                  contact=contact, double_support=ds))
        else:
            grid_land = p.grid.landscape
            out.append(StepRecord(p.index, p.back.copy(), p.front.copy(), float(final.cost[0]),
                                  transition_state(final), p.v_back, p.v_front,
                                  grid_summary(p.grid), None, LandscapeSummary.of(grid_land),
                                  (), contact, ds))
    return out
