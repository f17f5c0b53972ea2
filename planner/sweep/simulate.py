"""A sweep file's ``simulate:`` section: every plan of the sweep executed in the simulation,
once per combination of the section's lists (docs/sweep.md)::

    simulate:
      robot: point                       # a robot name (or a list of them)
      pushes: {time: [0.3, 0.6], dvx: [-0.3, 0.3]}   # [s] from the start, [m/s]; crossed
      mass_error: [0.0, 0.1]             # the engine's mass is robot.mass * (1 + e)
      friction: [null, 0.6]              # the ground's (null: the spec's robot.friction)
      replan: [true, false]              # replanning on, off (--no-replan)

Each entry is a value or a non-empty list of values; the lists are crossed with each other and
with the sweep's own runs, and each combination is one run with its own row, whose columns
name them ``simulate.robot``, ``simulate.push_time``, ``simulate.push_dvx``,
``simulate.mass_error``, ``simulate.friction``, ``simulate.replan``. This module only reads
and checks the section (robot names are checked against the simulation's registry where the
simulation runs: :mod:`planner.sim.sweep_runs`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..errors import SpecError
from ..yaml_io import printable

__all__ = ["PREFIX", "parse_simulate", "is_simulate_key", "settings", "SIM_METRICS",
           "plotted_columns"]

#: The run values' keys of the section start with this.
PREFIX = "simulate."
#: The simulation's row fields a sweep's summary can plot (``summary: {metric: ...}``), with a
#: simulate: section only; ``completed`` plots as the share of runs that survived.
SIM_METRICS = ("completed", "final_speed_error", "com_error_max", "foothold_error_max",
               "replans")
_KEYS = ("robot", "pushes", "mass_error", "friction", "replan")
_PUSH_KEYS = ("time", "dvx", "dvz")


def is_simulate_key(key: str) -> bool:
    """Whether a run value's key is one of the section's (not a spec key)."""
    return key.startswith(PREFIX)


def _error(source: str, field: str, message: str) -> SpecError:
    return SpecError(message, source=source, field=f"simulate.{field}")


def _listed(source: str, field: str, raw: Any, check, example: str) -> tuple[Any, ...]:
    values = raw if isinstance(raw, list) else [raw]
    if not values:
        raise _error(source, field, f"an empty list; give a value or a list, e.g. {example}")
    out = []
    for value in values:
        ok, value = check(value)
        if not ok:
            raise _error(source, field, f"{printable(repr(value))} is not valid; write e.g. "
                                        f"{example}")
        out.append(value)
    if len(set(map(repr, out))) != len(out):
        raise _error(source, field, "lists a value twice; each run must differ")
    return tuple(out)


def _number(low: float | None = None, above: bool = False, none: bool = False):
    def check(value):
        if value is None:
            return none, value
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            return False, value
        if low is not None and (value <= low if above else value < low):
            return False, value
        return True, float(value)
    return check


def _text(value):
    return isinstance(value, str) and bool(value.strip()), value


def _flag(value):
    return isinstance(value, bool), value


def parse_simulate(source: str, raw: Any) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    """The section as varied dimensions ``(("simulate.robot", ("point",)), ...)``; a
    one-line SpecError naming the field otherwise. None: no dimensions."""
    if raw is None:
        return ()
    if not isinstance(raw, Mapping):
        raise SpecError("expected a mapping (robot, pushes, mass_error, friction, replan); "
                        "write simulate: {robot: point, replan: [true, false]}",
                        source=source, field="simulate")
    unknown = [k for k in raw if k not in _KEYS]
    if unknown:
        raise _error(source, str(unknown[0]), f"unknown key; simulate has {', '.join(_KEYS)}")
    dims = [("robot", _listed(source, "robot", raw.get("robot", "point"), _text,
                              "robot: point"))]
    pushes = raw.get("pushes")
    if pushes is not None:
        if not isinstance(pushes, Mapping) or "time" not in pushes or "dvx" not in pushes:
            raise _error(source, "pushes", "expected a mapping with time and dvx lists; write "
                                           "pushes: {time: [0.3, 0.6], dvx: [-0.3, 0.3]}")
        unknown = [k for k in pushes if k not in _PUSH_KEYS]
        if unknown:
            raise _error(source, f"pushes.{unknown[0]}", "unknown key; pushes has time, dvx "
                                                         "and dvz")
        dims.append(("push_time", _listed(source, "pushes.time", pushes["time"], _number(0.0),
                                          "time: [0.3, 0.6] (seconds from the start, >= 0)")))
        dims.append(("push_dvx", _listed(source, "pushes.dvx", pushes["dvx"], _number(),
                                         "dvx: [-0.3, 0.3] (m/s)")))
        if "dvz" in pushes:
            dims.append(("push_dvz", _listed(source, "pushes.dvz", pushes["dvz"], _number(),
                                             "dvz: [0.0] (m/s)")))
    dims.append(("mass_error", _listed(source, "mass_error", raw.get("mass_error", 0.0),
                                       _number(-1.0, above=True),
                                       "mass_error: [0.0, 0.1] (> -1)")))
    dims.append(("friction", _listed(source, "friction", raw.get("friction"),
                                     _number(0.0, above=True, none=True),
                                     "friction: [null, 0.8] (> 0; null: robot.friction)")))
    dims.append(("replan", _listed(source, "replan", raw.get("replan", True), _flag,
                                   "replan: [true, false]")))
    return tuple((PREFIX + k, v) for k, v in dims)


def settings(values: Mapping[str, Any]) -> dict[str, Any] | None:
    """A run's simulation settings from its values (None when the run simulates nothing):
    ``{robot, push (time, dvx, dvz) or None, mass_error, friction, replan}``."""
    if not any(is_simulate_key(k) for k in values):
        return None
    get = {k[len(PREFIX):]: v for k, v in values.items() if is_simulate_key(k)}
    push = None
    if get.get("push_time") is not None:
        push = (float(get["push_time"]), float(get.get("push_dvx", 0.0)),
                float(get.get("push_dvz", 0.0)))
    return {"robot": get.get("robot", "point"), "push": push,
            "mass_error": float(get.get("mass_error", 0.0)), "friction": get.get("friction"),
            "replan": bool(get.get("replan", True))}


def plotted_columns(columns, vary) -> tuple[str, ...]:
    """The columns the summary figure draws a panel for: the simulation's settings only where
    they take more than one value (a single robot, mass error or friction is no axis)."""
    single = {k for k, values in vary if is_simulate_key(k) and len(values) == 1}
    return tuple(k for k in columns if k not in single)
