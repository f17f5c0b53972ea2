"""One run of a sweep, as a worker process executes it: build the run's spec, plan, certify, and
return its row and its plan.json text. Whatever happens, the run ends in a row: a bad spec is
``bad_input``, an infeasible problem ``infeasible`` (its partial plan kept), an unexpected
exception ``error``; nothing a run does can stop the sweep.

The function and its arguments are plain picklable data, so that any Dask worker (a local
process, or a machine of a cluster that has the package installed) can run it; the plan comes
back as text and the sweep's own process writes it, so workers need no shared file system.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

from ..errors import InfeasibleError, PlannerError, SpecError
from ..planners import solve
from ..planners.compare import plan_measures
from ..results.uncertified import certified_or_infeasible
from ..planners.budget import load_problem
from ..yaml_io import one_line
from .spec import spec_hash

__all__ = ["Task", "Outcome", "execute", "row_fields", "STATUSES"]

#: The statuses of a row: ok, infeasible (the problem, or the plan's certificate), bad_input
#: (the run's spec), error (an internal error; ``planner sweep --retry-errors`` runs it again).
STATUSES = ("ok", "infeasible", "bad_input", "error")


@dataclass(frozen=True)
class Task:
    """What a worker needs for one run."""

    run_id: str
    spec: dict[str, Any]            # the run's spec mapping: its base with its overrides
    label: str                      # the base's file, for messages
    values: dict[str, Any]          # the run's varied keys and values, for messages


@dataclass(frozen=True)
class Outcome:
    """A finished run: its row's fields (without the varied keys) and its plan.json text."""

    fields: dict[str, Any]
    plan_json: str | None


def _finite(value) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def row_fields(status: str, message: str, seconds: float | None, spec_hash: str, plan=None,
            verified: bool | None = None) -> dict[str, Any]:
    """A row's fields but the varied keys, ``plan`` and ``run_id`` (numbers from ``plan``,
    none without one)."""
    measures = plan_measures(plan) if plan is not None else {}
    return {"status": status, "message": one_line(message),
            "steps": measures.get("steps"),
            "total_cost": _finite(measures.get("total_cost")),
            "length": _finite(plan.path.length) if plan is not None else None,
            "mean_speed": _finite(measures.get("mean_speed")),
            "seconds": seconds, "verified": verified, "spec_hash": spec_hash}


def _where(values: dict[str, Any]) -> str:
    shown = ", ".join(f"{k}={v!r}" for k, v in values.items())
    return f" (run with {shown})" if shown else ""


def execute(task: Task) -> Outcome:
    """Run ``task``: the row fields and the plan's JSON text (None without a plan)."""
    started = time.perf_counter()

    def seconds() -> float:
        return time.perf_counter() - started

    digest = spec_hash(task.spec)
    try:
        problem = load_problem(task.spec, source=task.label)
    except SpecError as exc:
        return Outcome(row_fields("bad_input", f"{exc}{_where(task.values)}", seconds(),
                               digest), None)
    try:
        plan, status, message = solve(problem), "ok", ""
    except InfeasibleError as exc:
        if exc.partial is None:
            return Outcome(row_fields("infeasible", str(exc), seconds(), digest), None)
        plan, status, message = exc.partial, "infeasible", str(exc)
    except PlannerError as exc:
        # a spec the planner refuses (dp with per-foothold apex velocities, say)
        return Outcome(row_fields("bad_input", f"{exc}{_where(task.values)}", seconds(),
                               digest), None)
    except Exception as exc:                # noqa: BLE001 - a run never stops the sweep
        return Outcome(row_fields("error", f"{type(exc).__name__}: {exc}", seconds(), digest),
                       None)
    try:
        plan = certified_or_infeasible(plan)
        if status == "ok" and not plan.ok:
            status, message = "infeasible", plan.message
        verified = bool(plan.verification.get("ok", False))
        text = plan.to_json()
    except Exception as exc:                # noqa: BLE001
        return Outcome(row_fields("error", f"{type(exc).__name__}: {exc}", seconds(), digest,
                               plan), None)
    return Outcome(row_fields(status, message, seconds(), digest, plan, verified), text)
