"""Validation of each spec section into its dataclass, with one-line errors naming the field."""

from __future__ import annotations

import math
import numbers
from dataclasses import replace
from collections.abc import Mapping
from typing import Any

from ..errors import SpecError
from ..geometry.terrain import Terrain
from .bounds import (FOOT_SEARCHES, MAX_GRID_CANDIDATES, MAX_IPOPT_ITER, MAX_MAGNITUDE,
                     MAX_PERTURBATION_STEPS, MAX_STEPS, MIN_APEX_VELOCITY,
                     MAX_VELOCITY_LEVELS, MAX_Z_SAMPLES, PATH_SEARCHES, PHASES, PLANNER_NAMES,
                     TIE_BREAKS, TRANSITIONS)
from .model import (DEFAULT_FOOT_MARGIN, DEFAULT_FRICTION, DEFAULT_MAX_VELOCITY_CHANGE,
                    DEFAULT_SWING_CLEARANCE, FOOT_SOLVERS, DEFAULT_MASS, DEFAULT_DOUBLE_SUPPORT,
                    DOUBLE_SUPPORT_PROFILES, ComPathSpec, Gait, Robot, SolverOptions, Waypoint)
from .fields import SECTIONS
from .suggest import did_you_mean
from .yaml_io import one_line

# Tolerance [m] when testing a waypoint height against the corridor.
_CORRIDOR_TOL = 1e-12


def show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def kind(value: Any) -> str:
    return "null" if value is None else type(value).__name__


class Checker:
    """Typed readers of raw spec values; each raises a one-line :class:`SpecError`."""

    def __init__(self, source: str):
        self.source = source

    def error(self, where: str | None, message: str) -> SpecError:
        return SpecError(one_line(message), source=self.source, field=where or None)

    def mapping(self, value: Any, where: str, required: tuple[str, ...] = (),
                optional: tuple[str, ...] = (), hint: str = "") -> dict[str, Any]:
        """A mapping with exactly the ``required`` keys and some of the ``optional`` ones."""
        if not isinstance(value, Mapping):
            raise self.error(where or None, f"must be a mapping with keys "
                             f"{', '.join(required + optional)}, got {kind(value)}{hint}")
        allowed = required + optional
        unknown = [k for k in value if k not in allowed]
        if unknown:
            key = unknown[0]
            raise self.error(join(where, str(key)), f"unknown key{did_you_mean(key, allowed)}; "
                             f"allowed here: "
                             f"{', '.join(allowed)}; remove it or fix its spelling")
        for key in required:
            if key not in value:
                raise self.error(join(where, key) if where else key,
                                 f"missing required key{hint}; add it")
        return dict(value)

    def number(self, value: Any, where: str, *, gt: float | None = None,
               ge: float | None = None, unit: str = "") -> float:
        """A finite real number (bool refused), optionally ``> gt`` or ``>= ge``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise self.error(where, f"must be a number{unit and ' in ' + unit}, got "
                             f"{kind(value)} {show(value)}")
        if isinstance(value, numbers.Integral) and abs(value) > MAX_MAGNITUDE:
            # before float(): an integer of 309 digits or more overflows it
            n = abs(int(value))
            size = f"{len(str(n))} digits" if n.bit_length() <= 10_000 else "over 3000 digits"
            raise self.error(where, f"must be within +-{MAX_MAGNITUDE:g}{unit and ' ' + unit}, "
                             f"got an integer of {size}; check the units")
        try:
            out = float(value)
        except OverflowError as exc:        # a huge Fraction, say
            raise self.error(where, f"must be within +-{MAX_MAGNITUDE:g}{unit and ' ' + unit}, "
                             f"got a number too large for a float; check the units") from exc
        if not math.isfinite(out):
            raise self.error(where, f"must be a finite number, got {out}; give a finite value")
        if abs(out) > MAX_MAGNITUDE:
            raise self.error(where, f"must be within +-{MAX_MAGNITUDE:g}{unit and ' ' + unit}, "
                             f"got {out:g}; check the units")
        if gt is not None and not out > gt:
            raise self.error(where, f"must be > {gt:g}{unit and ' ' + unit}, got {out:g}")
        if ge is not None and not out >= ge:
            raise self.error(where, f"must be >= {ge:g}{unit and ' ' + unit}, got {out:g}")
        return out

    def optional_number(self, value: Any, where: str, **limits) -> float | None:
        return None if value is None else self.number(value, where, **limits)

    def integer(self, value: Any, where: str, *, ge: int, le: int | None = None) -> int:
        """An integer (bool refused) ``>= ge`` and, when given, ``<= le``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise self.error(where, f"must be an integer, got {kind(value)} {show(value)}")
        n = int(value)
        # Shown by digit count when long: str() refuses integers of more than 4300 digits.
        got = (show(n) if n.bit_length() <= 128 else
               f"an integer of {len(str(abs(n)))} digits" if n.bit_length() <= 10_000 else
               "an integer of over 3000 digits")
        if n < ge:
            raise self.error(where, f"must be an integer >= {ge}, got {got}")
        if le is not None and n > le:
            raise self.error(where, f"must be an integer <= {le}, got {got}")
        if n.bit_length() > 128:            # no bound asked for (a seed): 128 bits is plenty
            raise self.error(where, f"must be an integer of at most 128 bits (39 digits), got "
                             f"{got}; check the value")
        return n

    def sequence(self, value: Any, where: str, what: str) -> list[Any]:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise self.error(where, f"must be a list of {what}, got {kind(value)} {show(value)}")
        return list(value)

    def pair(self, value: Any, where: str, names: str = "[a, b]",
             unit: str = "m") -> tuple[float, float]:
        """Two finite numbers."""
        items = self.sequence(value, where, f"two numbers {names} in {unit}")
        if len(items) != 2:
            raise self.error(where, f"must be two numbers {names} in {unit}, "
                             f"got {len(items)} item(s)")
        return tuple(self.number(v, f"{where}[{i}]") for i, v in enumerate(items))

    def choice(self, value: Any, where: str, choices: tuple[str, ...]) -> str:
        if value not in choices or not isinstance(value, str):
            raise self.error(where, f"unknown value {show(value)}{did_you_mean(value, choices)};"
                             f" choose one of: {', '.join(choices)}")
        return value

    def identifier(self, value: Any, where: str, known: tuple[str, ...]) -> str:
        """A name like ``greedy`` (letters, digits, ``_``, ``-``): the built-in ``known`` ones or
        one a user registers in Python (checked when planning starts)."""
        if not isinstance(value, str) or not value.replace("_", "").replace("-", "").isalnum() \
                or not value.isascii():
            raise self.error(where, f"must be a name, got {kind(value)} {show(value)}; choose "
                             f"one of: {', '.join(known)}")
        return value

    def heading(self, value: Any, where: str) -> float:
        """A heading in degrees within (-90, 90), returned in radians."""
        deg = self.number(value, where, unit="deg")
        if not abs(deg) < 90:
            raise self.error(where, f"heading ({deg:g} deg) must be in (-90, 90) deg; "
                             "the CoM path must advance along +x")
        return math.radians(deg)


def join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def parse_robot(c: Checker, raw: Any) -> Robot:
    sec = c.mapping(raw, "robot", *SECTIONS["robot"].keys)
    c_min, c_max = c.pair(sec["com_offset"], "robot.com_offset", "[c_min, c_max]")
    if not c_min > 0:
        raise c.error("robot.com_offset", f"c_min ({c_min:g}) must be > 0 m; the corridor "
                      "lies above the terrain")
    if not c_min < c_max:
        raise c.error("robot.com_offset", f"c_min ({c_min:g}) must be < c_max ({c_max:g}); "
                      "swap or widen the corridor")
    s_min, s_max = c.pair(sec["step_length"], "robot.step_length", "[min, max]")
    if not s_min >= 0:
        raise c.error("robot.step_length", f"min ({s_min:g}) must be >= 0 m")
    if not s_min < s_max:
        raise c.error("robot.step_length", f"min ({s_min:g}) must be < max ({s_max:g}); "
                      "swap or widen the window")
    return Robot((c_min, c_max), (s_min, s_max),
                 c.optional_number(sec.get("leg_length"), "robot.leg_length", gt=0, unit="m"),
                 c.optional_number(sec.get("friction", DEFAULT_FRICTION), "robot.friction", gt=0),
                 c.number(sec.get("foot_margin", DEFAULT_FOOT_MARGIN), "robot.foot_margin", ge=0,
                          unit="m"),
                 c.number(sec.get("swing_clearance", DEFAULT_SWING_CLEARANCE),
                          "robot.swing_clearance", ge=0, unit="m"),
                 c.number(sec.get("mass", DEFAULT_MASS), "robot.mass", gt=0, unit="kg"),
                 c.number(sec.get("foot_radius", 0.0), "robot.foot_radius", ge=0, unit="m"))


def parse_waypoint(c: Checker, raw: Any, where: str, z_required: bool) -> Waypoint:
    sec = c.mapping(raw, where, *SECTIONS["start" if z_required else "waypoint"].keys)
    return Waypoint(c.number(sec["x"], f"{where}.x", unit="m"),
                    c.heading(sec["heading"], f"{where}.heading"),
                    c.optional_number(sec.get("z"), f"{where}.z", unit="m"))


def parse_com_path(c: Checker, raw: Any) -> ComPathSpec:
    sec = c.mapping(raw, "com_path", *SECTIONS["com_path"].keys)
    start = parse_waypoint(c, sec["start"], "com_path.start", z_required=True)
    items = c.sequence(sec["waypoints"], "com_path.waypoints", "waypoints {x, heading, z}")
    if not items:
        raise c.error("com_path.waypoints", "needs at least one waypoint; add the path's end")
    wps = tuple(parse_waypoint(c, w, f"com_path.waypoints[{i}]", z_required=False)
                for i, w in enumerate(items))
    z_samples = c.integer(sec.get("z_samples", 41), "com_path.z_samples", ge=3,
                          le=MAX_Z_SAMPLES)
    max_d2z = sec.get("max_d2z", "auto")
    if max_d2z != "auto":
        max_d2z = c.optional_number(max_d2z, "com_path.max_d2z", gt=0.0, unit="1/m (or auto)")
    return ComPathSpec(start, wps, z_samples, max_d2z)


def supported_velocity(c: Checker, v: float, where: str) -> float:
    """``v`` [m/s], refused below :data:`MIN_APEX_VELOCITY`."""
    if v < MIN_APEX_VELOCITY:
        raise c.error(where, f"{v:g} m/s is below the slowest supported apex velocity "
                      f"{MIN_APEX_VELOCITY:g} m/s (slower, the stance times grow without bound "
                      f"and the timing cannot be certified); give at least {MIN_APEX_VELOCITY:g}")
    return v


def parse_apex_velocity(c: Checker, raw: Any) -> float | tuple[float, float]:
    """A velocity [m/s] > 0, or a range ``[v_min, v_max]`` with ``0 < v_min < v_max``; none
    below :data:`MIN_APEX_VELOCITY`."""
    where = "gait.apex_velocity"
    if not isinstance(raw, (list, tuple)):
        v = c.number(raw, where, gt=0, unit="m/s (or a range [v_min, v_max])")
        return supported_velocity(c, v, where)
    lo, hi = c.pair(raw, where, "[v_min, v_max]", "m/s")
    if not 0 < lo < hi:
        raise c.error(where, f"range [{lo:g}, {hi:g}] m/s must have 0 < v_min < v_max; give a "
                      "single number for a constant apex velocity")
    return (supported_velocity(c, lo, where), hi)


def parse_transition_window(c: Checker, raw: Any):
    """``auto``, None, or ``[a, b]`` with ``0 <= a < b <= 1``."""
    if raw == "auto" or raw is None:
        return raw
    where = "gait.transition_window"
    a, b = c.pair(raw, where, "[a, b]", "fractions of the step")
    if not 0 <= a < b <= 1:
        raise c.error(where, f"[{a:g}, {b:g}] must have 0 <= a < b <= 1 (fractions of the way "
                      "from the back foot to the front foot)")
    return (a, b)


def parse_gait(c: Checker, raw: Any) -> Gait:
    sec = c.mapping(raw, "gait", *SECTIONS["gait"].keys)
    velocity = parse_apex_velocity(c, sec["apex_velocity"])
    ranged = isinstance(velocity, tuple)
    ends = {}
    for key in ("start_velocity", "end_velocity"):
        where = f"gait.{key}"
        ends[key] = c.optional_number(sec.get(key), where, gt=0, unit="m/s")
        if ends[key] is not None and not ranged:
            raise c.error(where, "needs gait.apex_velocity to be a range [v_min, v_max]; "
                          "remove it, or give the range")
        if ends[key] is not None and not velocity[0] <= ends[key] <= velocity[1]:
            raise c.error(where, f"{ends[key]:g} m/s is outside the apex velocity range "
                          f"[{velocity[0]:g}, {velocity[1]:g}] m/s")
    if ranged and sec.get("apex_velocities") is not None:
        raise c.error("gait.apex_velocities", "cannot be given with an apex velocity range: "
                      "the planner chooses them; remove one of the two")
    speeds = sec.get("apex_velocities")
    if speeds is not None:
        items = c.sequence(speeds, "gait.apex_velocities", "velocities in m/s")
        if not items:
            raise c.error("gait.apex_velocities", "is empty; give at least one velocity or "
                          "remove the key")
        speeds = tuple(supported_velocity(c, c.number(v, f"gait.apex_velocities[{i}]", gt=0,
                                                      unit="m/s"), f"gait.apex_velocities[{i}]")
                       for i, v in enumerate(items))
    return Gait(velocity,
                c.number(sec["first_foot"], "gait.first_foot", unit="m"),
                c.number(sec["goal_x"], "gait.goal_x", unit="m"),
                speeds,
                c.number(sec.get("progress_weight", 0.0), "gait.progress_weight", ge=0),
                c.integer(sec.get("max_steps", 200), "gait.max_steps", ge=1, le=MAX_STEPS),
                c.number(sec.get("step_weight", 0.0), "gait.step_weight", ge=0),
                c.optional_number(sec.get("max_velocity_change", DEFAULT_MAX_VELOCITY_CHANGE),
                                  "gait.max_velocity_change", gt=0, unit="m/s"),
                parse_transition_window(c, sec.get("transition_window", "auto")),
                ends["start_velocity"], ends["end_velocity"],
                c.number(sec.get("double_support", DEFAULT_DOUBLE_SUPPORT), "gait.double_support",
                         ge=0, unit="s"),
                c.choice(sec.get("double_support_profile", "smoothstep"),
                         "gait.double_support_profile", DOUBLE_SUPPORT_PROFILES))


def parse_solver(c: Checker, raw: Any) -> SolverOptions:
    d = SolverOptions()
    sec = c.mapping({} if raw is None else raw, "solver", *SECTIONS["solver"].keys)

    def get(key: str) -> Any:
        return sec.get(key, getattr(d, key))

    return SolverOptions(
        phase=c.choice(get("phase"), "solver.phase", PHASES),
        transition=c.choice(get("transition"), "solver.transition", TRANSITIONS),
        foot_search=c.choice(get("foot_search"), "solver.foot_search", FOOT_SEARCHES),
        foot_solver=c.choice(get("foot_solver"), "solver.foot_solver", FOOT_SOLVERS),
        grid_step=c.number(get("grid_step"), "solver.grid_step", gt=0, unit="m"),
        perturbation_steps=c.integer(get("perturbation_steps"), "solver.perturbation_steps",
                                     ge=10, le=MAX_PERTURBATION_STEPS),
        path_search=c.choice(get("path_search"), "solver.path_search", PATH_SEARCHES),
        ipopt_max_iter=c.integer(get("ipopt_max_iter"), "solver.ipopt_max_iter", ge=1,
                                 le=MAX_IPOPT_ITER),
        tie_break=c.choice(get("tie_break"), "solver.tie_break", TIE_BREAKS),
        memory_budget=c.optional_number(get("memory_budget"), "solver.memory_budget", gt=0,
                                        unit="GiB"),
        work_budget=c.optional_number(get("work_budget"), "solver.work_budget", gt=0, unit="s"),
        planner=c.identifier(get("planner"), "solver.planner", PLANNER_NAMES),
        velocity_levels=c.integer(get("velocity_levels"), "solver.velocity_levels", ge=2,
                                  le=MAX_VELOCITY_LEVELS),
    )


def paper_method(solver: SolverOptions) -> tuple[str, str, str] | None:
    """The first of the paper's methods the solver asks that knows the instant switch only,
    as ``(field, value, the method that knows double support)``; None without one."""
    if solver.phase == "perturbation":
        return "solver.phase", "perturbation", "exact"
    if solver.transition == "polyfit":
        return "solver.transition", "polyfit", "root"
    return None


def paper_default(gait: Gait, raw_gait: Any, solver: SolverOptions) -> tuple[Gait, tuple[str, ...]]:
    """``gait`` with ``double_support`` 0 when the spec leaves it unset and asks one of the
    paper's methods (:func:`paper_method`), and the information line saying so."""
    method = paper_method(solver)
    if method is None or not isinstance(raw_gait, Mapping) or "double_support" in raw_gait \
            or gait.double_support == 0:
        return gait, ()
    where, value, _ = method
    note = (f"gait.double_support: 0 (the instant switch), as {where}: {value} asks; "
            f"the default {gait.double_support:g} s needs the exact methods")
    return replace(gait, double_support=0.0), (note,)


def check_geometry(c: Checker, terrain: Terrain, robot: Robot, path: ComPathSpec,
                    gait: Gait, solver: SolverOptions) -> None:
    """Cross-section checks: lengths in metres, everything inside the terrain, the path and
    the corridor."""
    check_units(c, terrain, robot)
    if gait.double_support > 0 and paper_method(solver) is not None:
        where, value, other = paper_method(solver)
        raise c.error(where, f"{value} knows the instant switch only, and "
                      f"gait.double_support is {gait.double_support:g} s; use {where}: "
                      f"{other}, or set gait.double_support: 0")
    s_min, s_max = robot.step_length
    candidates = (s_max - s_min) / solver.grid_step
    if candidates > MAX_GRID_CANDIDATES:
        raise c.error("solver.grid_step", f"grid_step ({solver.grid_step:g} m) makes "
                      f"{candidates:.3g} candidates over the step window [{s_min:g}, "
                      f"{s_max:g}] m, over the {MAX_GRID_CANDIDATES} limit; raise grid_step")
    t_min, t_max = terrain.x_range
    c_min, c_max = robot.com_offset
    points = [("com_path.start", path.start)] + [
        (f"com_path.waypoints[{i}]", w) for i, w in enumerate(path.waypoints)]
    prev = None
    for where, w in points:
        if not t_min <= w.x <= t_max:
            raise c.error(f"{where}.x", f"x ({w.x:g}) is outside the terrain [{t_min:g}, "
                          f"{t_max:g}] m; move it inside or extend the terrain")
        if prev is not None and not w.x > prev:
            raise c.error(f"{where}.x", f"x ({w.x:g}) must be > the previous waypoint's x "
                          f"({prev:g}); waypoint x must strictly increase")
        prev = w.x
        if w.z is not None:
            h = float(terrain.height(w.x))
            lo, hi = h + c_min, h + c_max
            if w.z < lo - _CORRIDOR_TOL or w.z > hi + _CORRIDOR_TOL:
                side, miss = ("below", lo - w.z) if w.z < lo else ("above", w.z - hi)
                raise c.error(f"{where}.z", f"z ({w.z:g}) is {side} the CoM corridor "
                              f"[{lo:g}, {hi:g}] m at x={w.x:g} by {miss:.3g} m; "
                              f"give a z inside it{'' if where.endswith('start') else ' or omit z'}")
    p_min, p_max = path.start.x, path.waypoints[-1].x
    ff, goal = gait.first_foot, gait.goal_x
    if not (t_min <= ff <= t_max and p_min <= ff <= p_max):
        raise c.error("gait.first_foot", f"first_foot ({ff:g}) must lie inside the terrain "
                      f"[{t_min:g}, {t_max:g}] m and the CoM path [{p_min:g}, {p_max:g}] m; "
                      "move it")
    if not terrain.allowed(ff):
        raise c.error("gait.first_foot", f"first_foot ({ff:g}) is inside a no_step interval; "
                      "move it onto allowed ground")
    if not goal > ff:
        raise c.error("gait.goal_x", f"goal_x ({goal:g}) must be > first_foot ({ff:g}); "
                      "put the goal ahead of the first foot")
    if not goal <= p_max:
        raise c.error("gait.goal_x", f"goal_x ({goal:g}) is beyond the CoM path's end "
                      f"({p_max:g} m); extend the path or move the goal back")


#: Highest CoM above the ground of any legged robot [m]: above it, centimetres are likely.
MAX_COM_HEIGHT = 5.0
#: A step window reaching this far [m] is read as centimetres (a step of 5 cm is plausible,
#: one of 5 m is not); a lesser one that fails the checks below gets the other fix named.
CM_STEP = 5.0


def _metres(lo: float, hi: float, otherwise: str, likely: bool = True) -> str:
    """The fix of a length no robot has: "did you mean" its centimetres read as metres when
    ``likely``, else ``otherwise``."""
    if not likely:
        return otherwise
    shown = f"{lo / 100:.2f}-{hi / 100:.2f}" if lo != hi else f"{hi / 100:.2f}"
    return f"values are metres: did you mean {shown}?"


def check_units(c: Checker, terrain: Terrain, robot: Robot) -> None:
    """Lengths no legged robot has (a step longer than the terrain or than two legs, a CoM
    higher than :data:`MAX_COM_HEIGHT`, a margin longer than the leg), refused as the
    centimetres they most likely are."""
    c_min, c_max = robot.com_offset
    if c_max > MAX_COM_HEIGHT:
        raise c.error("robot.com_offset", f"a CoM {c_min:g}-{c_max:g} m above the ground is "
                      f"higher than any legged robot's ({MAX_COM_HEIGHT:g} m); "
                      + _metres(c_min, c_max, ""))
    s_min, s_max = robot.step_length
    t_min, t_max = terrain.x_range
    cm = s_max >= CM_STEP
    if s_max > t_max - t_min:
        raise c.error("robot.step_length", f"a step of up to {s_max:g} m is longer than the "
                      f"terrain ({t_max - t_min:g} m); " + _metres(
                          s_min, s_max, "shorten the step window or extend the terrain", cm))
    # Without robot.leg_length, c_max stands for the leg only against centimetres: a crouching
    # robot, or a corridor just above the ground, may have legs longer than c_max.
    given = robot.leg_length is not None
    leg, which = ((robot.leg_length, "robot.leg_length") if given
                  else (c_max, "c_max standing for robot.leg_length"))
    if s_max > 2 * leg and (given or cm):
        raise c.error("robot.step_length", f"a step of up to {s_max:g} m is longer than two "
                      f"legs (2 x {leg:g} m, {which}); " + _metres(
                          s_min, s_max, "shorten the step window, or set robot.leg_length if "
                          "the leg is longer", cm))
    for key in ("foot_margin", "swing_clearance", "foot_radius"):
        value = getattr(robot, key)
        if value > leg and (given or value >= 1.0):
            raise c.error(f"robot.{key}", f"{value:g} m is longer than the leg ({leg:g} m, "
                          f"{which}); " + _metres(value, value, "make it shorter than the leg",
                                                  value >= 1.0))
