"""Problem specs: a YAML file (or a parsed mapping) validated by the spec's pydantic models,
then checked across sections (the corridor, the terrain's extent, lengths in metres). Every
mistake is a one-line :class:`~planner.errors.SpecError`: ``FILE[:LINE]: FIELD: what; fix``."""

import math
import os
import unicodedata
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Optional

import numpy as np
from pydantic import (BeforeValidator, TypeAdapter, ValidationError, ValidationInfo,
                      WithJsonSchema, model_validator)
from pydantic.dataclasses import dataclass

from ..errors import SpecError
from ..geometry.bridge import corridor_ground
from ..geometry.terrain import Terrain
from ..yaml_io import line_of, printable, read_yaml, refused_in_name
from .bounds import MAX_GRID_CANDIDATES
from .issues import spec_error
from .model import (CONFIG, DEFAULT_DOUBLE_SUPPORT, SPEC, ComPathSpec, Gait, Problem, Robot,
                    SolverOptions, Waypoint, bad, first, kind, show, spec_field)
from .terrain_input import parse_terrain

__all__ = ["load_problem", "Problem", "Robot", "Waypoint", "ComPathSpec", "Gait", "SolverOptions"]


def _name(value: Any) -> str:
    if not isinstance(value, str) or not value.strip() or "\n" in value:
        raise bad(f"must be a non-empty one-line string, got {show(value)}")
    ch = refused_in_name(value)
    if ch is not None:
        what = ("an unpaired surrogate" if unicodedata.category(ch) == "Cs" else
                "the control character")
        raise bad(f"holds {what} {printable(ch)}; a name is one line of printable text: "
                  "remove it")
    return value


@dataclass(frozen=True, config=CONFIG)
class Document:
    """a planning problem: terrain, robot, CoM path, gait and solver options"""
    terrain: Annotated[Any, BeforeValidator(lambda value, info: parse_terrain(
        value, info.context["base"], info.context["source"]) if info.context else value),
        WithJsonSchema({"x-ref": "#/$defs/terrain"})]
    robot: Robot
    com_path: ComPathSpec
    gait: Gait
    name: spec_field(Optional[str], _name, "the problem's name (default: the file's stem)",
                     schema={"pattern": r"^[^\n]*\S[^\n]*$"}) = None
    solver: Optional[SolverOptions] = None

    @model_validator(mode="after")
    def _across(self, info: ValidationInfo):
        """The rules across sections, once each section holds."""
        if info.context:
            check_geometry(lambda field, text: bad(text, field), self.terrain, self.robot,
                           self.com_path, self.gait, self.solver or SolverOptions())
        return self



def load_problem(spec: str | os.PathLike | Mapping[str, Any], *,
                 source: str | os.PathLike | None = None) -> Problem:
    """The problem of a YAML file's path (at most 1 MiB) or of a parsed mapping (messages
    name ``<mapping>``, or ``source``: the file it was read from, such as a spec edited by
    ``--set``, which then names the problem and is the folder of a ``terrain.csv``); raises a
    one-line :class:`SpecError`. The solve budget is :mod:`planner.planners.budget`'s."""
    if not isinstance(spec, (Mapping, str, os.PathLike)):
        raise SpecError(f"expected a path or a mapping, got {type(spec).__name__}; pass the "
                        "spec file's path")
    path = None if isinstance(spec, Mapping) else Path(spec)
    source = os.fspath(spec if path is not None else source) if (path or source) else None
    label, where = ("<mapping>", None) if source is None else (source, Path(source))
    raw = spec if path is None else read_yaml(path, label)
    if not isinstance(raw, Mapping):
        what = "empty" if raw is None else f"a {kind(raw)}, not a mapping"
        raise SpecError(f"the spec is {what}; write a mapping with the sections terrain, robot, "
                        "com_path, gait (and optionally name, solver)", source=label)
    raw, notes = paper_default(raw)
    try:
        doc = TypeAdapter(Document).validate_python(raw, context={
            **SPEC, "source": label, "base": where and where.parent})
    except ValidationError as exc:      # (a validator's SpecError comes wrapped in one)
        error = spec_error(exc, Document, label)
    else:
        # (a file name of bytes that are not UTF-8: those bytes shown as U+FFFD in the name)
        default = "problem" if where is None else os.fsencode(where.stem).decode("utf-8",
                                                                                 "replace")
        return Problem(doc.name or default, doc.terrain, doc.robot, doc.com_path, doc.gait,
                       doc.solver or SolverOptions(), source, notes + long_terrain(doc))
    line = line_of(path, error.field) if path is not None and error.field else None
    raise (error if line is None else
           SpecError(error.message, source=f"{label}:{line}", field=error.field)) from None


#: The paper's methods, which know the instant switch only: (solver key, value, the method
#: that knows double support).
PAPER_METHODS = (("phase", "perturbation", "exact"), ("transition", "polyfit", "root"))


def paper_method(solver: Mapping) -> tuple[str, str, str] | None:
    """The first of :data:`PAPER_METHODS` a solver section asks, as ``(field, value, the method
    that knows double support)``; None without one."""
    return next(((f"solver.{key}", value, exact) for key, value, exact in PAPER_METHODS
                 if solver.get(key) == value), None)


def paper_default(raw: Mapping) -> tuple[Mapping, tuple[str, ...]]:
    """``raw`` with ``gait.double_support: 0`` when it leaves the duration unset and asks one
    of the paper's methods (:func:`paper_method`), and the information line saying so."""
    gait, solver = raw.get("gait"), raw.get("solver")
    method = (paper_method(solver) if isinstance(gait, Mapping) and isinstance(solver, Mapping)
              and "double_support" not in gait and DEFAULT_DOUBLE_SUPPORT else None)
    if method is None:
        return raw, ()
    note = (f"gait.double_support: 0 (the instant switch), as {method[0]}: {method[1]} asks; "
            f"the default {DEFAULT_DOUBLE_SUPPORT:g} s needs the exact methods")
    return {**raw, "gait": {**gait, "double_support": 0.0}}, (note,)


#: Tolerance [m] when testing a waypoint height against the corridor.
_CORRIDOR_TOL = 1e-12
#: Highest CoM above the ground of any legged robot [m]: above it, centimetres are likely.
MAX_COM_HEIGHT = 5.0
#: A terrain this many times longer than its CoM path (and 20 m at least) is named as a likely
#: profile in centimetres when the path misses the corridor above it.
CM_TERRAIN = 20.0
#: A step window reaching this far [m] is read as centimetres (a step of 5 cm is plausible,
#: one of 5 m is not); a lesser one that fails the checks below gets the other fix named.
CM_STEP = 5.0
#: A step window reaching this far [m] is held to two legs even without robot.leg_length
#: (``c_max`` standing for the leg): a metre-long step over a corridor half as high is no walk.
LONG_STEP = 1.0


def terrain_spans(terrain: Terrain, path: ComPathSpec) -> tuple[float, float, bool]:
    """``(span, walk, long)``: the terrain's and the CoM path's lengths [m], and whether the
    terrain is :data:`CM_TERRAIN` times the longer (and 20 m at least): a profile in
    centimetres beside a path in metres."""
    (t_min, t_max), walk = terrain.x_range, path.waypoints[-1].x - path.start.x
    span = t_max - t_min
    return span, walk, span > CM_TERRAIN * max(walk, 1.0)


def long_terrain(doc) -> tuple[str, ...]:
    """The information line of a long terrain (:func:`terrain_spans`): its features, in
    centimetres read as metres, lie far past the path, which then plans on what lies under
    it."""
    span, walk, long = terrain_spans(doc.terrain, doc.com_path)
    if not long:
        return ()
    return (f"the terrain spans {span:g} m, {span / walk:.0f} times the CoM path ({walk:g} m): "
            "values are metres; a profile in centimetres?",)


def _cm_hint(terrain: Terrain, path: ComPathSpec) -> str:
    """What a corridor miss adds when the terrain reads as centimetres: a long terrain
    (:func:`terrain_spans`), or heights spanning more than :data:`MAX_COM_HEIGHT`."""
    span, walk, long = terrain_spans(terrain, path)
    if long:
        return (f"; the terrain spans {span:g} m, {span / walk:.0f} times the CoM path: values "
                "are metres (a profile in centimetres?)")
    heights = np.asarray(terrain.height(np.asarray(terrain.vertices_x, float)), float)
    rise = float(heights.max() - heights.min())
    return (f"; the terrain's heights span {rise:g} m: values are metres (heights in "
            "centimetres?)") if rise > MAX_COM_HEIGHT else ""


def check_geometry(err, terrain: Terrain, robot: Robot, path: ComPathSpec, gait: Gait,
                   solver: SolverOptions) -> None:
    """Cross-section checks: lengths in metres, everything inside the terrain, the path and
    the corridor."""
    check_units(err, terrain, robot)
    (s_min, s_max), (t_min, t_max) = robot.step_length, terrain.x_range
    candidates = (s_max - s_min) / solver.grid_step
    method = paper_method(vars(solver)) or ("", "", "")
    first(err, (gait.double_support > 0 and method[0] != "", method[0],
                f"{method[1]} knows the instant switch only, and gait.double_support is "
                f"{gait.double_support:g} s; use {method[0]}: {method[2]}, or set "
                "gait.double_support: 0"),
          (bool(gait.min_swing_time) and gait.double_support == 0, "gait.min_swing_time",
           f"{gait.min_swing_time or 0:g} s is a limit of the double support's steps, and "
           "gait.double_support is 0 (the instant switch, whose swing is the whole stance); "
           "set gait.double_support > 0, or remove gait.min_swing_time"),
          (candidates > MAX_GRID_CANDIDATES, "solver.grid_step", f"grid_step "
           f"({solver.grid_step:g} m) makes {candidates:.3g} candidates over the step window "
           f"[{s_min:g}, {s_max:g}] m, over the {MAX_GRID_CANDIDATES} limit; raise grid_step"))
    points = [("com_path.start", path.start)] + [
        (f"com_path.waypoints[{i}]", w) for i, w in enumerate(path.waypoints)]
    prev, ground = -math.inf, corridor_ground(terrain)
    for where, w in points:
        lo, hi = (float(ground.height(w.x)) + c for c in robot.com_offset)
        z = lo if w.z is None else w.z
        side, miss = ("below", lo - z) if z < lo else ("above", z - hi)
        outside = not lo - _CORRIDOR_TOL <= z <= hi + _CORRIDOR_TOL
        cm = _cm_hint(terrain, path) if outside else ""     # (only for a miss)
        first(err, (not t_min <= w.x <= t_max, f"{where}.x", f"x ({w.x:g}) is outside the "
                    f"terrain [{t_min:g}, {t_max:g}] m; move it inside or extend the terrain"),
              (not w.x > prev, f"{where}.x", f"x ({w.x:g}) must be > the previous waypoint's x "
               f"({prev:g}); waypoint x must strictly increase"),
              (outside, f"{where}.z", f"z ({z:g}) is "
               f"{side} the CoM corridor [{lo:g}, {hi:g}] m at x={w.x:g} by {miss:.3g} m; give "
               f"a z inside it{'' if where.endswith('start') else ' or omit z'}{cm}"))
        prev = w.x
    (p_min, p_max), ff, goal = (path.start.x, path.waypoints[-1].x), gait.first_foot, gait.goal_x
    first(err, (not (t_min <= ff <= t_max and p_min <= ff <= p_max), "gait.first_foot",
                f"first_foot ({ff:g}) must lie inside the terrain [{t_min:g}, {t_max:g}] m and "
                f"the CoM path [{p_min:g}, {p_max:g}] m; move it"),
          (not terrain.allowed(ff), "gait.first_foot", f"first_foot ({ff:g}) is inside a "
           "no_step interval; move it onto allowed ground"),
          (not goal > ff, "gait.goal_x", f"goal_x ({goal:g}) must be > first_foot ({ff:g}); "
           "put the goal ahead of the first foot"),
          (not goal <= p_max, "gait.goal_x", f"goal_x ({goal:g}) is beyond the CoM path's end "
           f"({p_max:g} m); extend the path or move the goal back"))


def _metres(lo: float, hi: float, otherwise: str, likely: bool = True) -> str:
    """"did you mean" the centimetres ``lo``-``hi`` read as metres when ``likely``."""
    if not likely:
        return otherwise
    shown = f"{lo / 100:.2f}-{hi / 100:.2f}" if lo != hi else f"{hi / 100:.2f}"
    return f"values are metres: did you mean {shown}?"


def check_units(err, terrain: Terrain, robot: Robot) -> None:
    """Lengths no legged robot has (a step longer than the terrain or two legs, a CoM higher
    than :data:`MAX_COM_HEIGHT`, a margin longer than the leg), refused as the centimetres they
    most likely are."""
    (c_min, c_max), (s_min, s_max), (t_min, t_max) = (robot.com_offset, robot.step_length,
                                                      terrain.x_range)
    cm = s_max >= CM_STEP
    # Without robot.leg_length, c_max stands for the leg only against centimetres and steps of
    # LONG_STEP or more: a crouching robot, or a corridor just above the ground, may have legs
    # longer than c_max.
    given = robot.leg_length is not None
    leg, which = ((robot.leg_length, "robot.leg_length") if given
                  else (c_max, "c_max standing for robot.leg_length"))
    first(err, (c_max > MAX_COM_HEIGHT, "robot.com_offset", f"a CoM {c_min:g}-{c_max:g} m above "
                f"the ground is higher than any legged robot's ({MAX_COM_HEIGHT:g} m); "
                + _metres(c_min, c_max, "")),
          (s_max > t_max - t_min, "robot.step_length", f"a step of up to {s_max:g} m is longer "
           f"than the terrain ({t_max - t_min:g} m); " + _metres(
               s_min, s_max, "shorten the step window or extend the terrain", cm)),
          (s_max > 2 * leg and (given or s_max >= LONG_STEP), "robot.step_length",
           f"a step of up to {s_max:g} "
           f"m is longer than two legs (2 x {leg:g} m, {which}); " + _metres(
               s_min, s_max, "shorten the step window, or set robot.leg_length if the leg is "
               "longer", cm)),
          *((value > leg and (given or value >= 1.0), f"robot.{key}", f"{value:g} m is longer "
             f"than the leg ({leg:g} m, {which}); " + _metres(
                 value, value, "make it shorter than the leg", value >= 1.0))
            for key, value in ((k, getattr(robot, k)) for k in (
                "foot_margin", "swing_clearance", "foot_radius"))))
