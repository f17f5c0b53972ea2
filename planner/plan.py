"""The result of planning: a ``Plan`` that carries its spec, path, steps, timings and
solver reports, serialises to plan.json (CONTRACT.md) and reloads from it."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .path import ComPath


def _vec(v) -> list[float]:
    return [float(a) for a in np.asarray(v, float).reshape(-1)]


@dataclass(frozen=True)
class StepRecord:
    """One planned step: from the back foot to the chosen front foot."""

    index: int                       # 1-based
    back: np.ndarray                 # (2,) [m]
    front: np.ndarray                # (2,) [m]
    cost: float                      # S of the chosen pair
    transition: dict[str, float]     # x, z [m], xdot, zdot [m/s], t_back, t_front [s]
    v_back: float                    # apex velocities [m/s]
    v_front: float
    grid: dict[str, Any] | None = None
    nlp: dict[str, Any] | None = None
    landscape: dict[str, list] | None = field(default=None, repr=False)
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"index": self.index, "from": _vec(self.back), "to": _vec(self.front),
                               "cost": float(self.cost), "transition": dict(self.transition),
                               "apex_velocity": [float(self.v_back), float(self.v_front)]}
        if self.grid is not None:
            out["grid"] = self.grid
        if self.nlp is not None:
            out["nlp"] = self.nlp
        if self.landscape is not None:
            out["landscape"] = self.landscape
        if self.warnings:
            out["warnings"] = list(self.warnings)
        return out

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "StepRecord":
        v = d.get("apex_velocity", [np.nan, np.nan])
        return cls(int(d.get("index", 0)), np.array(d["from"], float), np.array(d["to"], float),
                   float(d["cost"]), dict(d["transition"]), float(v[0]), float(v[1]),
                   d.get("grid"), d.get("nlp"), d.get("landscape"), tuple(d.get("warnings", ())))


@dataclass(frozen=True, eq=False)
class Plan:
    """A footstep plan: CoM path, footholds, steps; ``status`` is "ok" or "infeasible"."""

    problem: Any                     # planner.spec.Problem, or None when reloaded without spec
    name: str
    status: str
    path: ComPath
    steps: tuple[StepRecord, ...]
    first_foot: np.ndarray
    apex_velocity: float
    message: str = ""
    path_report: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    verification: dict[str, Any] | None = None
    warnings: tuple[str, ...] = ()

    @property
    def footholds(self) -> np.ndarray:
        """F0 then one foothold per step, shape (n+1, 2) [m]."""
        return np.array([self.first_foot] + [s.front for s in self.steps], float)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def total_cost(self) -> float:
        return float(sum(s.cost for s in self.steps))

    def to_dict(self) -> dict[str, Any]:
        """The plan.json mapping (CONTRACT.md and plan.schema.json)."""
        com = self.path.to_dict()
        com.update({k: v for k, v in self.path_report.items() if k not in com})
        out: dict[str, Any] = {
            "problem": self.name,
            "status": self.status,
            "apex_velocity": float(self.apex_velocity),
            "com_path": com,
            "footholds": [_vec(f) for f in self.footholds],
            "steps": [s.to_dict() for s in self.steps],
            "total_cost": self.total_cost,
            "timings": {k: float(v) for k, v in self.timings.items()},
        }
        if self.status != "ok" or self.message:
            out["message"] = self.message
        if self.verification is not None:
            out["verification"] = self.verification
        if self.warnings:
            out["warnings"] = list(self.warnings)
        if self.problem is not None and hasattr(self.problem, "to_dict"):
            out["spec"] = self.problem.to_dict()
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=False, allow_nan=False) + "\n"

    def save(self, path: str | os.PathLike) -> Path:
        """Write plan.json atomically (temporary file in the same folder, then rename)."""
        return write_atomic(path, self.to_json())

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Plan":
        """Rebuild a plan from its plan.json mapping (the spec too, when it was saved)."""
        problem = None
        if "spec" in data:
            from .spec import load_problem
            problem = load_problem(data["spec"])
        steps = tuple(StepRecord.from_dict(d) for d in data["steps"])
        report = {k: v for k, v in data["com_path"].items() if k not in ("segments",)}
        return cls(problem, data["problem"], data["status"], ComPath.from_dict(data["com_path"]),
                   steps, np.array(data["footholds"][0], float), float(data["apex_velocity"]),
                   data.get("message", ""), report, dict(data.get("timings", {})),
                   data.get("verification"), tuple(data.get("warnings", ())))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Plan":
        with open(path, encoding="utf-8") as fh:
            return cls.from_dict(json.load(fh))

    def verify(self) -> "Plan":
        """This plan with its certificate (:func:`planner.verify.verify_plan`) attached."""
        from dataclasses import replace

        from .verify import verify_plan
        return replace(self, verification=verify_plan(self))

    def summary(self) -> str:
        """A text table of the steps."""
        from .report import plan_summary
        return plan_summary(self)

    def plot(self, **kwargs):
        """Figure of terrain, corridor, path, footholds and transitions (see planner.plots)."""
        from .plots import plot_plan
        return plot_plan(self, **kwargs)


def write_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
