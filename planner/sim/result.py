"""The result of a simulation: :class:`SimResult`, its verdict and its files.

``save(dir)`` writes sim.json (the measures; docs/simulation.md lists every field), sim.csv (one
row per 2 ms tick: ``t, x, z, xd, zd`` the whole model's CoM, ``ref_x, ref_z`` the
reference in effect, ``stance, foot_x, foot_z`` the latest foothold in contact and its contact
point, ``fx, fz`` the total ground reaction force from the engine's contacts [N], then the
controller's per-leg commands) and sim.png; with ``video=True`` also sim.mp4.

The verdict: ``completed`` when the run reached the goal (it lasted the plan's duration, the CoM
ended within :data:`GOAL_TOL` of the plan's final x or beyond, every planned foothold was
touched), did not fall, and no foot slipped more than :data:`SLIP_TOL`; ``reason`` says why
not.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ..results.io import write_atomic

#: Version of sim.json's layout.
SCHEMA_VERSION = "1"
#: The CoM within this distance of the plan's final x reached the goal [m].
GOAL_TOL = 0.05
#: A completed run slipped no more than this [m].
SLIP_TOL = 0.01
#: sim.csv's leading columns (then the controller's commands, then :data:`PUSH_COLUMNS`).
CSV_COLUMNS = ("t", "x", "z", "xd", "zd", "ref_x", "ref_z", "stance", "foot_x", "foot_z", "fx",
               "fz")
#: sim.csv's last columns: a push's force on the body [N], its mean over the row's tick (0
#: but in the tick a push acts), so that Newton's law holds on the rows of a pushed run too.
PUSH_COLUMNS = ("push_fx", "push_fz")


def _optional(value) -> float | None:
    return None if value is None else float(value)


@dataclass(eq=False)
class SimResult:
    """One run of :func:`planner.simulate` (module docstring); ``to_dict()`` is sim.json.

    ``rows`` holds sim.csv (``columns`` name them), ``slip`` the largest slip so far at each
    row [m], ``frames`` the states drawn in sim.mp4, ``plan`` and ``reference`` what was
    executed (the last plan followed, and the reference with every replan spliced in).
    """

    robot: dict[str, Any]
    engine: dict[str, Any]
    plan_info: dict[str, Any]
    completed: bool
    fell: bool
    reached_goal: bool
    reason: str
    duration: float
    wall_seconds: float
    step_seconds: float
    com_error: dict[str, float]
    footholds: list[dict[str, Any]]
    foothold_error: dict[str, float | None]
    slip: dict[str, float]
    trunk_pitch: dict[str, float | None]
    max_friction_ratio: float
    max_leg_force: float
    max_joint_torque: float | None
    apexes: list[dict[str, Any]]
    pushes: list[dict[str, Any]]
    replans: list[dict[str, Any]]
    mismatch: dict[str, float]
    columns: tuple[str, ...]
    rows: np.ndarray = field(repr=False)
    slip_trace: np.ndarray = field(repr=False)
    frames: list = field(default_factory=list, repr=False)
    plan: Any = field(default=None, repr=False)
    reference: Any = field(default=None, repr=False)
    controller: str = ""
    replanning: dict[str, Any] = field(default_factory=dict)
    #: The pushes asked for that the run ended before (``{time, dvx, dvz}``).
    pushes_not_applied: list[dict[str, Any]] = field(default_factory=list)

    @classmethod
    def from_run(cls, loop, *, spec, model, plan, mass, timestep, friction, mass_error,
                 wall_seconds, step_seconds, controller, replanning=None) -> "SimResult":
        """The measures of a finished run loop (:mod:`planner.sim.run`)."""
        rows = loop.rows[:loop.count].copy()
        ref = loop.reference
        t, x, z = rows[:, 0], rows[:, 1], rows[:, 2]
        err = np.hypot(x - rows[:, 5], z - rows[:, 6])
        planned = ref.footholds
        actual = {k: (tt, px, pz) for k, tt, px, pz in loop.touchdowns}
        feet, errors = [], []
        for k, (fx, fz) in enumerate(planned.tolist()):
            hit = actual.get(k)
            e = None if hit is None else float(math.hypot(hit[1] - fx, hit[2] - fz))
            if e is not None:
                errors.append(e)
            feet.append({"planned": [fx, fz], "actual": None if hit is None else [hit[1], hit[2]],
                         "touchdown_time": None if hit is None else float(hit[0]), "error": e})
        duration = float(getattr(loop, "end_time", t[-1] + timestep if len(t) else 0.0))
        end_x = ref.at(ref.duration).x
        lasted = duration >= ref.duration - 1.5 * timestep
        reached = bool(lasted and len(x) and x[-1] >= end_x - GOAL_TOL)
        all_feet = all(f["actual"] is not None for f in feet)
        slip = float(loop.slip_max)
        if loop.fell:
            reason = loop.reason
        elif not reached:
            reason = (f"stopped short: CoM at x = {x[-1]:.3f} m at t = {duration:.3f} s, "
                      f"the plan ends at x = {end_x:.3f} m")
        elif not all_feet:
            missed = [k for k, f in enumerate(feet) if f["actual"] is None]
            reason = f"stopped short: footholds {missed} never touched"
        elif slip > SLIP_TOL:
            reason = f"slipped: a foot slid {slip:.4f} m while in contact (tolerance {SLIP_TOL} m)"
        else:
            reason = ""
        completed = reason == ""
        legs = 2.0 * float(spec.leg_mass(plan))
        return cls(
            robot={"name": spec.name, "mass": float(mass), "leg_mass": legs, "dof": int(model.nv),
                   "foot_radius": float(model.geom_size[loop.feet[0]][0]),
                   "plan_foot_radius": float(plan.problem.robot.foot_radius or 0.0)},
            engine={"name": "mujoco", "version": mujoco.__version__, "timestep": float(timestep)},
            plan_info={"problem": plan.name, "planner": plan.planner, "steps": len(plan.steps),
                       "duration": float(plan.duration), "footholds": len(plan.footholds),
                       "apex_velocity": float(plan.apex_velocity)},
            completed=completed, fell=bool(loop.fell), reached_goal=reached, reason=reason,
            duration=duration, wall_seconds=float(wall_seconds), step_seconds=float(step_seconds),
            com_error={"max": float(err.max()) if len(err) else 0.0,
                       "rms": float(np.sqrt(np.mean(err**2))) if len(err) else 0.0},
            footholds=feet, foothold_error={"max": max(errors) if errors else None},
            slip={"max": slip}, trunk_pitch={"max": _optional(getattr(loop.ctrl, "trunk_pitch_max", None))},
            max_friction_ratio=float(loop.friction_ratio), max_leg_force=float(loop.leg_force),
            max_joint_torque=_optional(loop.joint_torque),
            apexes=list(loop.apexes), pushes=list(loop.applied), replans=list(loop.replans),
            mismatch={"mass_error": float(mass_error), "friction": float(friction)},
            columns=tuple(CSV_COLUMNS) + tuple(loop.command_names) + PUSH_COLUMNS, rows=rows,
            slip_trace=loop.slip_trace[:loop.count].copy(), frames=list(loop.frames),
            plan=loop.trigger.plan if loop.trigger is not None else plan, reference=ref,
            controller=controller, replanning=dict(replanning or {}),
            pushes_not_applied=[{"time": float(p.time), "dvx": float(p.dvx), "dvz": float(p.dvz)}
                                for p in loop.pushes])

    @property
    def com_errors(self) -> np.ndarray:
        """[m] the CoM's distance to the reference at every row."""
        return np.hypot(self.rows[:, 1] - self.rows[:, 5], self.rows[:, 2] - self.rows[:, 6])

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, self.columns.index(name)]

    def to_dict(self) -> dict[str, Any]:
        """sim.json's mapping (SI units)."""
        return {
            "schema_version": SCHEMA_VERSION, "robot": dict(self.robot),
            "engine": dict(self.engine), "plan": dict(self.plan_info),
            "controller": self.controller,
            "completed": self.completed, "fell": self.fell, "reached_goal": self.reached_goal,
            "reason": self.reason, "duration": self.duration,
            "wall_seconds": self.wall_seconds,
            "seconds_per_simulated_second": (self.step_seconds / self.duration
                                             if self.duration > 0 else None),
            "com_error": dict(self.com_error), "footholds": [dict(f) for f in self.footholds],
            "foothold_error": dict(self.foothold_error), "slip": dict(self.slip),
            "trunk_pitch": dict(self.trunk_pitch), "max_friction_ratio": self.max_friction_ratio,
            "max_leg_force": self.max_leg_force, "max_joint_torque": self.max_joint_torque,
            "apexes": [dict(a) for a in self.apexes],
            "pushes": [dict(p) for p in self.pushes],
            "pushes_not_applied": [dict(p) for p in self.pushes_not_applied],
            "replans": [dict(r) for r in self.replans],
            "replanning": dict(self.replanning),
            "mismatch": dict(self.mismatch),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"

    def csv_text(self) -> str:
        """sim.csv: a header line, then one row per tick (17 significant digits)."""
        lines = [",".join(self.columns)]
        stance = self.columns.index("stance")
        for row in self.rows.tolist():
            lines.append(",".join(str(int(v)) if i == stance else
                                  ("nan" if v != v else f"{v:.17g}") for i, v in enumerate(row)))
        return "\n".join(lines) + "\n"

    def save(self, directory: str | os.PathLike, *, figure: bool = True,
             video: bool = False) -> dict[str, Path]:
        """Write sim.json, sim.csv, sim.png (``figure``) and sim.mp4 (``video``) into
        ``directory`` (created); returns the paths by name."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        paths = {"json": write_atomic(out / "sim.json", self.to_json()),
                 "csv": write_atomic(out / "sim.csv", self.csv_text())}
        if figure:
            from .figure import save_figure  # noqa: PLC0415 - matplotlib loads on first use
            paths["png"] = save_figure(self, out / "sim.png")
        if video:
            from .video import save_video  # noqa: PLC0415 - matplotlib, imageio on first use
            paths["mp4"] = save_video(self, out / "sim.mp4")
        return paths

    def summary(self) -> str:
        """One paragraph: verdict and the measures."""
        fe = self.foothold_error["max"]
        verdict = "completed" if self.completed else f"NOT completed ({self.reason})"
        return (f"{self.robot['name']} robot on {self.plan_info['problem']}: {verdict}; "
                f"{self.duration:.3f} s simulated in {self.wall_seconds:.2f} s; CoM error max "
                f"{1e3 * self.com_error['max']:.2f} mm (rms {1e3 * self.com_error['rms']:.2f}), "
                f"foothold error max {'-' if fe is None else f'{1e3 * fe:.2f} mm'}, slip max "
                f"{1e3 * self.slip['max']:.2f} mm, friction ratio max "
                f"{self.max_friction_ratio:.3f}, leg force max {self.max_leg_force:.0f} N, "
                f"{_torque(self.max_joint_torque)}"
                f"{len(self.replans)} replans")


def _torque(value) -> str:
    """The summary's joint torque clause (none for a robot without hinge actuators)."""
    return "" if value is None else f"joint torque max {value:.0f} N m, "
