"""The result of planning: a ``Plan`` that carries its spec, path, steps, timings and
solver reports, serialises to plan.json (docs/spec.md) and reloads from it."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..geometry.path import ComPath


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

    def to_dict(self, reproducible: bool = False) -> dict[str, Any]:
        """The plan.json mapping (docs/spec.md and plan.schema.json).

        Parameters
        ----------
        reproducible
            Write every timing [s] as 0.0 and leave out the ``timings`` block, so that the
            same spec gives the same plan.json byte for byte (the schema's ``seconds`` fields
            stay, as 0.0).
        """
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
        if reproducible:
            del out["timings"]
            out = _zero_timings(out)
        return out

    def to_json(self, reproducible: bool = False) -> str:
        """plan.json text; NaN or infinity anywhere raises ``ValueError`` (never written).

        ``reproducible``: see :meth:`to_dict`.
        """
        return json.dumps(self.to_dict(reproducible), indent=2, sort_keys=False,
                          allow_nan=False) + "\n"

    def save(self, path: str | os.PathLike, reproducible: bool = False) -> Path:
        """Write plan.json atomically (temporary file in the same folder, then rename).

        ``reproducible``: see :meth:`to_dict`.
        """
        return write_atomic(path, self.to_json(reproducible))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Plan":
        """Rebuild a plan from its plan.json mapping (the spec too, when it was saved)."""
        problem = None
        if "spec" in data:
            from ..spec.loader import load_problem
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

        from .certificate import verify_plan
        return replace(self, verification=verify_plan(self))

    def summary(self) -> str:
        """A text table of the steps."""
        from .report import plan_summary
        return plan_summary(self)

    def plot(self, **kwargs):
        """Figure of terrain, corridor, path, footholds and transitions (see planner.plots)."""
        from ..viz.plots import plot_plan
        return plot_plan(self, **kwargs)


def _is_timing(key: str) -> bool:
    return key == "seconds" or key.endswith("_seconds")


def _zero_timings(obj: Any, timing: bool = False) -> Any:
    """A copy of ``obj`` with every timing [s] (keys ``seconds``, ``*_seconds``) set to 0.0."""
    if isinstance(obj, dict):
        return {k: _zero_timings(v, timing or _is_timing(str(k))) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_zero_timings(v, timing) for v in obj]
    if timing and isinstance(obj, (int, float)) and not isinstance(obj, bool):
        return 0.0
    return obj


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed onto ``path`` on success.

    On any exception the temporary file is removed and ``path`` is left as it was, so a file
    is written whole or not at all. The file gets the usual permissions (0666 less the umask).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}",
                                dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    path = Path(path)
    with atomic_target(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    return path
