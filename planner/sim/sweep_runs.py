"""Sweep runs that execute their plan in the simulation (a sweep file's ``simulate:`` section,
:mod:`planner.sweep.simulate`; docs/sweep.md): :func:`execute_simulated` is what a Dask worker
calls for each run in place of :func:`planner.sweep.run.execute`.

A run plans (and certifies) its spec as any sweep run does, then simulates the plan with its
``simulate.*`` values: robot, one push ``(time, dvx, dvz)``, mass error, friction, replanning
on or off. The row gains :data:`~planner.sweep.results.SIM_FIELDS`: ``completed``, ``fell``,
``com_error_max`` [m], ``foothold_error_max`` [m], ``final_speed_error`` [m/s] (|mean measured
apex speed - the plan's| over the last three apexes), ``replans`` (how many), and
``sim_message`` (why it did not complete, or why nothing was simulated). A simulation that
raises makes the row an ``error`` (``planner sweep --retry-errors`` runs it again). Runs that differ only
in their simulation settings solve the same spec: a worker keeps its last plans by spec hash
and solves each once (a run whose plan was kept reports the simulation's seconds only).
"""

from __future__ import annotations

import json
import time
from collections import OrderedDict
from dataclasses import replace

from ..errors import SpecError
from ..results.plan import Plan
from ..yaml_io import one_line
from ..sweep.results import SIM_FIELDS
from ..sweep.run import Outcome, Task, execute
from ..sweep.simulate import settings
from ..sweep.spec import Sweep, spec_hash
from .push_recovery import speed_error
from .robots import ROBOTS
from .run import Push, simulate

__all__ = ["execute_simulated", "check_sweep", "sim_fields"]

#: Plans a worker keeps (by spec hash) for the runs that differ in their simulation only.
KEEP = 8
_solved: OrderedDict[str, tuple[Outcome, Plan | None]] = OrderedDict()


def check_sweep(sweep: Sweep) -> None:
    """SpecError (exit 2, one line) for a robot the simulation does not know."""
    for key, values in sweep.vary:
        if key == "simulate.robot":
            for robot in values:
                if robot not in ROBOTS:
                    raise SpecError(f"unknown robot {robot!r}; choose one of "
                                    f"{', '.join(ROBOTS)}", source=sweep.source,
                                    field="simulate.robot")


def _empty(message: str) -> dict:
    return {**{k: None for k in SIM_FIELDS}, "sim_message": one_line(message)}


def sim_fields(plan: Plan, options: dict) -> dict:
    """The simulation's row fields of ``plan`` run with ``options``
    (:func:`planner.sweep.simulate.settings`)."""
    pushes = [Push(*options["push"])] if options["push"] is not None else []
    result = simulate(plan, options["robot"], friction=options["friction"],
                      mass_error=options["mass_error"], pushes=pushes,
                      replan=options["replan"])
    doc = result.to_dict()
    return {"completed": bool(doc["completed"]), "fell": bool(doc["fell"]),
            "com_error_max": doc["com_error"]["max"],
            "foothold_error_max": doc["foothold_error"]["max"],
            "final_speed_error": speed_error(result, plan), "replans": len(doc["replans"]),
            "sim_message": "" if doc["completed"] else one_line(str(doc["reason"] or ""))}


def _plan_of(task: Task) -> tuple[Outcome, Plan | None]:
    digest = spec_hash(task.spec)
    if digest in _solved:
        _solved.move_to_end(digest)
        outcome, plan = _solved[digest]
        # solved before in this process: the row counts only its simulation's time
        return replace(outcome, fields={**outcome.fields, "seconds": 0.0}), plan
    outcome = execute(task)
    plan = None
    if outcome.fields["status"] == "ok" and outcome.plan_json is not None:
        plan = Plan.from_dict(json.loads(outcome.plan_json))
    _solved[digest] = (outcome, plan)
    while len(_solved) > KEEP:
        _solved.popitem(last=False)
    return outcome, plan


def execute_simulated(task: Task) -> Outcome:
    """Plan ``task`` (:func:`planner.sweep.run.execute`, once per spec in this process) and
    simulate the plan with the task's ``simulate.*`` values; the row's ``seconds`` include the
    simulation."""
    outcome, plan = _plan_of(task)
    options = settings(task.values)
    if options is None:
        return replace(outcome, fields={**outcome.fields, **_empty("")})
    if plan is None:
        return replace(outcome, fields={**outcome.fields,
                                        **_empty(f"not simulated: the run is "
                                                 f"{outcome.fields['status']}")})
    started = time.perf_counter()
    try:
        extra = sim_fields(plan, options)
    except Exception as exc:                      # noqa: BLE001 - a run never stops the sweep
        # the settings were checked with the sweep file: whatever fails here is internal
        return replace(outcome, fields={**outcome.fields, "status": "error",
                                        "message": one_line(f"simulation: {type(exc).__name__}"
                                                            f": {exc}"),
                                        **_empty("")})
    seconds = (outcome.fields.get("seconds") or 0.0) + time.perf_counter() - started
    return replace(outcome, fields={**outcome.fields, **extra, "seconds": seconds})
