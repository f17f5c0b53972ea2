"""Problem specs: load a YAML file (or a parsed mapping) into frozen, validated dataclasses.

Angles are degrees in YAML and radians in the dataclasses; lengths are metres, velocities m/s.
Every mistake raises :class:`~planner.errors.SpecError` with a one-line message of the form
``FILE: FIELD: what is wrong; how to fix it``. ``docs/spec.md`` lists every field.
"""

from __future__ import annotations

import inspect
import math
import numbers
import os
import re
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..errors import SpecError
from ..geometry.terrain import Terrain
from ..geometry.generators import GENERATORS

#: Largest spec file accepted [bytes].
MAX_FILE_BYTES = 1 << 20
#: Largest magnitude of any number in a spec [m, m/s, deg, -]; far beyond any robot, and small
#: enough that squares and products stay finite.
MAX_MAGNITUDE = 1e6
#: Deepest nesting of YAML collections accepted [-] (a spec needs 5).
MAX_YAML_DEPTH = 32
#: Most values a YAML document may expand to, aliases counted at every use [-]
#: (refuses "billion laughs" documents before they are built).
MAX_YAML_NODES = 200_000
#: Most terrain vertices a generator may make [-].
MAX_TERRAIN_POINTS = 100_000
#: Most candidate footholds per step, (max - min step length) / grid_step [-].
MAX_GRID_CANDIDATES = 100_000
#: Largest ``com_path.z_samples`` [-] (the path family evaluates z_samples^2 curves per segment).
MAX_Z_SAMPLES = 1001
#: Largest ``gait.max_steps`` [-].
MAX_STEPS = 100_000
#: Largest ``solver.ipopt_max_iter`` [-].
MAX_IPOPT_ITER = 1_000_000
#: Largest ``solver.perturbation_steps`` [-].
MAX_PERTURBATION_STEPS = 1_000_000

PHASES = ("exact", "perturbation")
TRANSITIONS = ("root", "polyfit")
FOOT_SEARCHES = ("grid", "nlp")
PATH_SEARCHES = ("family", "nlp")
TIE_BREAKS = ("progress", "nearest")

# Tolerance [m] when testing a waypoint height against the corridor.
_CORRIDOR_TOL = 1e-12


# ---------------------------------------------------------------------------------------------
# The problem dataclasses
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Robot:
    """The robot's kinematic abstraction.

    Attributes
    ----------
    com_offset
        ``(c_min, c_max)`` [m]: the CoM corridor above the terrain, ``0 < c_min < c_max``.
    step_length
        ``(min, max)`` [m]: horizontal distance between consecutive footholds, ``0 <= min < max``.
    leg_length
        Largest foot-to-CoM distance over a stance [m]; ``None``: not checked.
    friction
        Coulomb friction coefficient mu > 0 [-]; ``None``: not checked.
    """

    com_offset: tuple[float, float]
    step_length: tuple[float, float]
    leg_length: float | None = None
    friction: float | None = None


@dataclass(frozen=True)
class Waypoint:
    """A CoM path waypoint.

    Attributes
    ----------
    x
        Abscissa [m].
    heading
        Path direction [rad], counter-clockwise from +x, ``|heading| < pi/2``.
    z
        Height [m]; ``None``: free, chosen inside the corridor by the path planner.
    """

    x: float
    heading: float
    z: float | None = None


@dataclass(frozen=True)
class ComPathSpec:
    """What the CoM path must pass through.

    Attributes
    ----------
    start
        First waypoint; its ``z`` is given.
    waypoints
        One or more further waypoints, x strictly increasing after ``start.x``.
    z_samples
        Heights sampled per free waypoint in the path family [-], ``>= 3``.
    max_d2z
        Optional bound on the path's ``|d2z/dx2|`` [1/m], > 0; None leaves it free. At
        horizontal speed ``v`` the CoM's vertical acceleration is about ``v^2 * d2z/dx2``.
    """

    start: Waypoint
    waypoints: tuple[Waypoint, ...]
    z_samples: int = 41
    max_d2z: float | None = None


@dataclass(frozen=True)
class Gait:
    """The walking gait.

    Attributes
    ----------
    apex_velocity
        Horizontal CoM velocity when passing over each foothold [m/s], > 0.
    first_foot
        x of the initial foothold F0 [m]; its z is the terrain's.
    goal_x
        Planning stops once a foothold reaches this x [m], ``> first_foot``.
    apex_velocities
        Optional per-foothold override [m/s]: foothold i (F0 is 0) uses
        ``apex_velocities[min(i, len - 1)]``.
    progress_weight
        Weight w >= 0 [1/m]: the selection score is the strain energy minus w times the step
        length.
    max_steps
        Largest number of steps planned [-], >= 1.
    """

    apex_velocity: float
    first_foot: float
    goal_x: float
    apex_velocities: tuple[float, ...] | None = None
    progress_weight: float = 0.0
    max_steps: int = 200

    def apex_velocity_at(self, i: int) -> float:
        """Apex velocity [m/s] over foothold ``i`` (F0 is 0)."""
        if self.apex_velocities is None:
            return self.apex_velocity
        return self.apex_velocities[min(i, len(self.apex_velocities) - 1)]


@dataclass(frozen=True)
class SolverOptions:
    """Numerical method choices.

    Attributes
    ----------
    phase
        ``"exact"`` (ODE integration) or ``"perturbation"`` (the paper's explicit Euler, eq. 9).
    transition
        ``"root"`` (exact root of w1 - w2) or ``"polyfit"`` (the paper's 6th-degree fits).
    foot_search
        ``"grid"`` (terrain points) or ``"nlp"`` (Ipopt, warm-started from the grid).
    grid_step
        Spacing of candidate footholds along the terrain [m], > 0.
    perturbation_steps
        Euler steps per phase curve for the perturbation method [-], >= 10.
    path_search
        ``"family"`` (sampled z, the paper's) or ``"nlp"`` (min-length CoM path over continuous z).
    ipopt_max_iter
        Ipopt iteration limit [-], >= 1.
    tie_break
        ``"progress"`` (the farther foothold) or ``"nearest"`` when costs tie within 1e-12.
    """

    phase: str = "exact"
    transition: str = "root"
    foot_search: str = "nlp"
    grid_step: float = 0.005
    perturbation_steps: int = 1000
    path_search: str = "nlp"
    ipopt_max_iter: int = 200
    tie_break: str = "progress"


@dataclass(frozen=True)
class Problem:
    """A complete, validated planning problem.

    Attributes
    ----------
    name
        Problem name (defaults to the spec file's stem, or ``"problem"`` for a mapping).
    terrain, robot, com_path, gait, solver
        The spec's sections.
    source
        The spec file's path, ``None`` when built from a mapping. Not compared.
    """

    name: str
    terrain: Terrain
    robot: Robot
    com_path: ComPathSpec
    gait: Gait
    solver: SolverOptions = SolverOptions()
    source: str | None = field(default=None, compare=False)

    def corridor(self, x):
        """CoM corridor bounds ``(z_low, z_high)`` [m] at ``x`` [m]."""
        h = self.terrain.height(x)
        c_min, c_max = self.robot.com_offset
        return h + c_min, h + c_max

    def to_dict(self) -> dict[str, Any]:
        """The canonical spec mapping (degrees, plain Python types, explicit terrain points).

        ``load_problem(problem.to_dict()) == problem``; the mapping can be written with
        ``yaml.safe_dump`` and reloaded.
        """
        def waypoint(w: Waypoint) -> dict[str, Any]:
            out: dict[str, Any] = {"x": w.x}
            if w.z is not None:
                out["z"] = w.z
            out["heading"] = _to_degrees(w.heading)
            return out

        def drop_none(d: dict[str, Any]) -> dict[str, Any]:
            return {k: v for k, v in d.items() if v is not None}

        r, c, g, s = self.robot, self.com_path, self.gait, self.solver
        return {
            "name": self.name,
            "terrain": {
                "points": [[float(x), float(z)] for x, z in self.terrain.points],
                "no_step": [list(iv) for iv in self.terrain.no_step],
            },
            "robot": drop_none({
                "com_offset": list(r.com_offset), "step_length": list(r.step_length),
                "leg_length": r.leg_length, "friction": r.friction}),
            "com_path": drop_none({"start": waypoint(c.start),
                                   "waypoints": [waypoint(w) for w in c.waypoints],
                                   "z_samples": c.z_samples, "max_d2z": c.max_d2z}),
            "gait": drop_none({
                "apex_velocity": g.apex_velocity, "first_foot": g.first_foot, "goal_x": g.goal_x,
                "apex_velocities": None if g.apex_velocities is None else list(g.apex_velocities),
                "progress_weight": g.progress_weight, "max_steps": g.max_steps}),
            "solver": {k: getattr(s, k) for k in s.__dataclass_fields__},
        }


def _to_degrees(rad: float) -> float:
    """Degrees that convert back to exactly ``rad``, preferring the shortest decimal."""
    deg = math.degrees(rad)
    near = [deg]
    for direction in (math.inf, -math.inf):
        d = deg
        for _ in range(4):
            d = math.nextafter(d, direction)
            near.append(d)
    exact = [d for d in [round(deg, k) for k in range(16)] + near if math.radians(d) == rad]
    return min(exact, key=lambda d: len(repr(d))) if exact else deg


# ---------------------------------------------------------------------------------------------
# YAML reading
# ---------------------------------------------------------------------------------------------

class _DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping repeats a key (plain YAML would silently keep the last value)."""


class _LimitError(yaml.constructor.ConstructorError):
    """A YAML document nests too deep or expands to too many values."""


def _expanded_size(root: yaml.Node, limit: int) -> int:
    """Number of nodes of ``root`` with every alias expanded, capped at ``limit + 1``.

    Shared nodes are counted once per use but measured once (memoised), so a document whose
    aliases multiply its size is measured in linear time. A node that contains itself counts
    as ``limit + 1``.
    """
    size: dict[int, int] = {}
    busy: set[int] = set()

    def measure(node: yaml.Node) -> int:
        key = id(node)
        if key in size:
            return size[key]
        if key in busy:                  # a recursive alias: infinite when expanded
            return limit + 1
        busy.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        for child in children:
            total = min(total + measure(child), limit + 1)
            if total > limit:
                break
        busy.discard(key)
        size[key] = total
        return total

    return measure(root)


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that also reads ``1e-3`` as a float, refuses duplicate keys and
    refuses documents nested deeper than :data:`MAX_YAML_DEPTH` or expanding (through
    aliases) to more than :data:`MAX_YAML_NODES` values."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise _LimitError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and _expanded_size(node, MAX_YAML_NODES) > MAX_YAML_NODES:
            raise _LimitError(None, None, f"expands to more than {MAX_YAML_NODES} values "
                              "(aliases of aliases, or a recursive alias)", node.start_mark)
        return node

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise _DuplicateKeyError(None, None, f"duplicate key {key!r}",
                                         key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _read_yaml(path: Path, label: str) -> Any:
    """Parse the YAML file at ``path``; every failure is a one-line :class:`SpecError`."""
    def fail(message: str, cause: BaseException | None = None):
        raise SpecError(message, source=label) from cause

    if not path.exists():
        fail("file not found; check the path")
    if path.is_dir():
        fail("is a directory, not a file; give the path of a YAML spec")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            fail(f"file is {size} bytes, over the {MAX_FILE_BYTES} byte limit; "
                 "a spec is a small text file")
        with open(path, "rb") as fh:       # bounded: a device or pipe reports size 0
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            fail(f"file is over the {MAX_FILE_BYTES} byte limit; a spec is a small text file")
    except OSError as exc:
        fail(f"cannot read the file ({_one_line(exc.strerror or exc)}); check its permissions", exc)
    try:
        if b"\x00" in raw:
            raise UnicodeDecodeError("utf-8", raw, 0, 1, "NUL byte")
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        fail("not a YAML text file (binary, or not UTF-8); give a UTF-8 YAML spec", exc)
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader: no arbitrary objects
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = _one_line(exc.problem or exc.context or "invalid YAML")
        if isinstance(exc, _DuplicateKeyError):
            fail(f"{what}{where}; keep only one", exc)
        if isinstance(exc, _LimitError):
            fail(f"YAML document {what}{where}; a spec is a small, flat mapping: write the "
                 "values out", exc)
        fail(f"YAML syntax error{where}: {what}; fix the YAML syntax", exc)
    except (yaml.YAMLError, RecursionError) as exc:
        fail(f"not valid YAML ({_one_line(exc)}); fix the file", exc)


# ---------------------------------------------------------------------------------------------
# Validation helpers
# ---------------------------------------------------------------------------------------------

def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _kind(value: Any) -> str:
    return "null" if value is None else type(value).__name__


class _Checker:
    """Typed readers of raw spec values; each raises a one-line :class:`SpecError`."""

    def __init__(self, source: str):
        self.source = source

    def error(self, where: str | None, message: str) -> SpecError:
        return SpecError(_one_line(message), source=self.source, field=where or None)

    def mapping(self, value: Any, where: str, required: tuple[str, ...] = (),
                optional: tuple[str, ...] = (), hint: str = "") -> dict[str, Any]:
        """A mapping with exactly the ``required`` keys and some of the ``optional`` ones."""
        if not isinstance(value, Mapping):
            raise self.error(where or None, f"must be a mapping with keys "
                             f"{', '.join(required + optional)}, got {_kind(value)}{hint}")
        allowed = required + optional
        unknown = [k for k in value if k not in allowed]
        if unknown:
            key = unknown[0]
            raise self.error(_join(where, str(key)), f"unknown key; allowed here: "
                             f"{', '.join(allowed)}; remove it or fix its spelling")
        for key in required:
            if key not in value:
                raise self.error(_join(where, key) if where else key,
                                 f"missing required key{hint}; add it")
        return dict(value)

    def number(self, value: Any, where: str, *, gt: float | None = None,
               ge: float | None = None, unit: str = "") -> float:
        """A finite real number (bool refused), optionally ``> gt`` or ``>= ge``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise self.error(where, f"must be a number{unit and ' in ' + unit}, got "
                             f"{_kind(value)} {_show(value)}")
        out = float(value)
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
            raise self.error(where, f"must be an integer, got {_kind(value)} {_show(value)}")
        if value < ge:
            raise self.error(where, f"must be an integer >= {ge}, got {int(value)}")
        if le is not None and value > le:
            raise self.error(where, f"must be an integer <= {le}, got {_show(int(value))}")
        return int(value)

    def sequence(self, value: Any, where: str, what: str) -> list[Any]:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise self.error(where, f"must be a list of {what}, got {_kind(value)} {_show(value)}")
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
            raise self.error(where, f"unknown value {_show(value)}; choose one of: "
                             f"{', '.join(choices)}")
        return value

    def heading(self, value: Any, where: str) -> float:
        """A heading in degrees within (-90, 90), returned in radians."""
        deg = self.number(value, where, unit="deg")
        if not abs(deg) < 90:
            raise self.error(where, f"heading ({deg:g} deg) must be in (-90, 90) deg; "
                             "the CoM path must advance along +x")
        return math.radians(deg)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


# ---------------------------------------------------------------------------------------------
# Sections
# ---------------------------------------------------------------------------------------------

def _terrain(c: _Checker, raw: Any) -> Terrain:
    hint = " (points: [[x, z], ...] or generator: NAME)"
    if isinstance(raw, Mapping) and "generator" in raw:
        return _generated_terrain(c, raw)
    sec = c.mapping(raw, "terrain", ("points",), ("no_step", "generator"), hint=hint)
    items = c.sequence(sec["points"], "terrain.points", "[x, z] pairs in m")
    if len(items) < 2:
        raise c.error("terrain.points", f"needs at least 2 points, got {len(items)}; "
                      "add points so the terrain spans the path")
    pts = [c.pair(p, f"terrain.points[{i}]", "[x, z]") for i, p in enumerate(items)]
    for i in range(1, len(pts)):
        if not pts[i][0] > pts[i - 1][0]:
            raise c.error(f"terrain.points[{i}]", f"x ({pts[i][0]:g}) must be > the previous "
                          f"point's x ({pts[i - 1][0]:g}); terrain x must strictly increase")
    no_step = []
    for i, iv in enumerate(c.sequence(sec.get("no_step", []), "terrain.no_step",
                                      "[x0, x1] intervals in m")):
        a, b = c.pair(iv, f"terrain.no_step[{i}]", "[x0, x1]")
        if not a < b:
            raise c.error(f"terrain.no_step[{i}]", f"x0 ({a:g}) must be < x1 ({b:g}); swap them")
        no_step.append((a, b))
    return Terrain(np.array(pts), tuple(no_step))


def _generated_terrain(c: _Checker, raw: Mapping) -> Terrain:
    name = raw["generator"]
    if not isinstance(name, str) or name not in GENERATORS:
        raise c.error("terrain.generator", f"unknown generator {_show(name)}; choose one of: "
                      f"{', '.join(GENERATORS)}")
    gen = GENERATORS[name]
    params = inspect.signature(gen).parameters
    hints = typing.get_type_hints(gen)
    unknown = [k for k in raw if k != "generator" and k not in params]
    if unknown:
        raise c.error(f"terrain.{unknown[0]}", f"unknown parameter for generator '{name}'; "
                      f"allowed: {', '.join(params)}; remove it or fix its spelling")
    kwargs = {}
    for key, par in params.items():
        where = f"terrain.{key}"
        if key not in raw:
            if par.default is inspect.Parameter.empty:
                raise c.error(where, f"missing parameter of generator '{name}' (needs "
                              f"{', '.join(k for k, p in params.items() if p.default is p.empty)})"
                              "; add it")
            continue
        kind = hints.get(key)
        if kind is int:
            kwargs[key] = c.integer(raw[key], where, ge=0)
        elif typing.get_origin(kind) is tuple:
            kwargs[key] = c.pair(raw[key], where, "[x_start, x_end]")
        else:
            kwargs[key] = c.number(raw[key], where)
    _check_generator_size(c, name, kwargs)
    try:
        return gen(**kwargs)
    except ValueError as exc:
        raise c.error("terrain", f"generator '{name}': {exc}") from exc


def _check_generator_size(c: _Checker, name: str, kwargs: dict[str, Any]) -> None:
    """Refuse generator parameters that would make more than MAX_TERRAIN_POINTS vertices."""
    x0, x1 = kwargs.get("x_range", (0.0, 0.0))
    if name == "rough" and kwargs.get("spacing", 0) > 0 and x1 > x0:
        n = (x1 - x0) / kwargs["spacing"]
        if n > MAX_TERRAIN_POINTS:
            raise c.error("terrain.spacing", f"spacing ({kwargs['spacing']:g} m) makes {n:.3g} "
                          f"vertices over x_range, over the {MAX_TERRAIN_POINTS} limit; "
                          "raise spacing or shorten x_range")
    if name == "stairs" and kwargs.get("count", 0) > MAX_TERRAIN_POINTS // 2:
        raise c.error("terrain.count", f"count ({kwargs['count']}) is over the "
                      f"{MAX_TERRAIN_POINTS // 2} limit; use fewer steps")


def _robot(c: _Checker, raw: Any) -> Robot:
    sec = c.mapping(raw, "robot", ("com_offset", "step_length"), ("leg_length", "friction"))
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
                 c.optional_number(sec.get("friction"), "robot.friction", gt=0))


def _waypoint(c: _Checker, raw: Any, where: str, z_required: bool) -> Waypoint:
    required = ("x", "z", "heading") if z_required else ("x", "heading")
    sec = c.mapping(raw, where, required, () if z_required else ("z",))
    return Waypoint(c.number(sec["x"], f"{where}.x", unit="m"),
                    c.heading(sec["heading"], f"{where}.heading"),
                    c.optional_number(sec.get("z"), f"{where}.z", unit="m"))


def _com_path(c: _Checker, raw: Any) -> ComPathSpec:
    sec = c.mapping(raw, "com_path", ("start", "waypoints"), ("z_samples", "max_d2z"))
    start = _waypoint(c, sec["start"], "com_path.start", z_required=True)
    items = c.sequence(sec["waypoints"], "com_path.waypoints", "waypoints {x, heading, z}")
    if not items:
        raise c.error("com_path.waypoints", "needs at least one waypoint; add the path's end")
    wps = tuple(_waypoint(c, w, f"com_path.waypoints[{i}]", z_required=False)
                for i, w in enumerate(items))
    z_samples = c.integer(sec.get("z_samples", 41), "com_path.z_samples", ge=3,
                          le=MAX_Z_SAMPLES)
    max_d2z = c.optional_number(sec.get("max_d2z"), "com_path.max_d2z", gt=0.0, unit="1/m")
    return ComPathSpec(start, wps, z_samples, max_d2z)


def _gait(c: _Checker, raw: Any) -> Gait:
    sec = c.mapping(raw, "gait", ("apex_velocity", "first_foot", "goal_x"),
                    ("apex_velocities", "progress_weight", "max_steps"))
    speeds = sec.get("apex_velocities")
    if speeds is not None:
        items = c.sequence(speeds, "gait.apex_velocities", "velocities in m/s")
        if not items:
            raise c.error("gait.apex_velocities", "is empty; give at least one velocity or "
                          "remove the key")
        speeds = tuple(c.number(v, f"gait.apex_velocities[{i}]", gt=0, unit="m/s")
                       for i, v in enumerate(items))
    return Gait(c.number(sec["apex_velocity"], "gait.apex_velocity", gt=0, unit="m/s"),
                c.number(sec["first_foot"], "gait.first_foot", unit="m"),
                c.number(sec["goal_x"], "gait.goal_x", unit="m"),
                speeds,
                c.number(sec.get("progress_weight", 0.0), "gait.progress_weight", ge=0),
                c.integer(sec.get("max_steps", 200), "gait.max_steps", ge=1, le=MAX_STEPS))


def _solver(c: _Checker, raw: Any) -> SolverOptions:
    d = SolverOptions()
    sec = c.mapping({} if raw is None else raw, "solver", (), tuple(d.__dataclass_fields__))

    def get(key: str) -> Any:
        return sec.get(key, getattr(d, key))

    return SolverOptions(
        phase=c.choice(get("phase"), "solver.phase", PHASES),
        transition=c.choice(get("transition"), "solver.transition", TRANSITIONS),
        foot_search=c.choice(get("foot_search"), "solver.foot_search", FOOT_SEARCHES),
        grid_step=c.number(get("grid_step"), "solver.grid_step", gt=0, unit="m"),
        perturbation_steps=c.integer(get("perturbation_steps"), "solver.perturbation_steps",
                                     ge=10, le=MAX_PERTURBATION_STEPS),
        path_search=c.choice(get("path_search"), "solver.path_search", PATH_SEARCHES),
        ipopt_max_iter=c.integer(get("ipopt_max_iter"), "solver.ipopt_max_iter", ge=1,
                                 le=MAX_IPOPT_ITER),
        tie_break=c.choice(get("tie_break"), "solver.tie_break", TIE_BREAKS),
    )


def _check_geometry(c: _Checker, terrain: Terrain, robot: Robot, path: ComPathSpec,
                    gait: Gait, solver: SolverOptions) -> None:
    """Cross-section checks: everything inside the terrain, the path and the corridor."""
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


# ---------------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------------

_TOP_REQUIRED = ("terrain", "robot", "com_path", "gait")
_TOP_OPTIONAL = ("name", "solver")


def load_problem(spec: str | os.PathLike | Mapping[str, Any]) -> Problem:
    """Load and validate a problem spec.

    Parameters
    ----------
    spec
        Path to a YAML file (at most 1 MiB), or an already-parsed mapping with the same layout
        (messages then name the source ``<mapping>``).

    Returns
    -------
    Problem
        The validated problem; angles converted from degrees to radians.

    Raises
    ------
    SpecError
        The spec is unreadable or invalid; the one-line message names the file, the field,
        what is wrong and how to fix it.
    """
    if isinstance(spec, Mapping):
        raw, label, source, default_name = spec, "<mapping>", None, "problem"
    elif isinstance(spec, (str, os.PathLike)):
        path = Path(spec)
        label = source = os.fspath(spec)
        raw, default_name = _read_yaml(path, label), path.stem
    else:
        raise SpecError(f"expected a path or a mapping, got {type(spec).__name__}; pass the "
                        "spec file's path")
    c = _Checker(label)
    if not isinstance(raw, Mapping):
        what = "empty" if raw is None else f"a {_kind(raw)}, not a mapping"
        raise c.error(None, f"the spec is {what}; write a mapping with the sections "
                      f"{', '.join(_TOP_REQUIRED)} (and optionally {', '.join(_TOP_OPTIONAL)})")
    top = c.mapping(raw, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = top.get("name", default_name)
    if not isinstance(name, str) or not name.strip() or "\n" in name:
        raise c.error("name", f"must be a non-empty one-line string, got {_show(name)}")
    terrain = _terrain(c, top["terrain"])
    robot = _robot(c, top["robot"])
    com_path = _com_path(c, top["com_path"])
    gait = _gait(c, top["gait"])
    solver = _solver(c, top.get("solver"))
    _check_geometry(c, terrain, robot, com_path, gait, solver)
    return Problem(name, terrain, robot, com_path, gait, solver, source)
