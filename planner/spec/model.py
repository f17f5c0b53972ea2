"""The spec's records, frozen pydantic dataclasses in SI units (radians), checked by their
validators when a spec is loaded (context ``SPEC``: YAML values, headings in degrees); built in
Python they take their values as given. Their fields' descriptions are the JSON Schema's."""

import dataclasses
import functools
import math
import numbers
from collections.abc import Mapping
from dataclasses import field
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import (BeforeValidator, ConfigDict, Field, ValidationInfo, WithJsonSchema,
                      model_validator)
from pydantic.dataclasses import dataclass
from pydantic_core import PydanticCustomError

from ..errors import did_you_mean
from ..geometry.bridge import corridor_ground
from ..geometry.terrain import Terrain
from .bounds import (DOUBLE_SUPPORT_PROFILES, FOOT_SEARCHES, FOOT_SOLVERS, MAX_IPOPT_ITER,
                     MAX_MAGNITUDE, MAX_PERTURBATION_STEPS, MAX_STEPS, MAX_VELOCITY_LEVELS,
                     MAX_Z_SAMPLES, MIN_APEX_VELOCITY, PATH_SEARCHES, PHASES, PLANNER_NAMES,
                     TIE_BREAKS, TRANSITIONS)

#: Default ``robot.friction`` [-]: rubber on dry rock or concrete 0.7-1, on wet ground 0.5-0.7.
DEFAULT_FRICTION = 0.7
#: Default ``gait.max_velocity_change`` [m/s]: with the transition window it rules out
#: touch-and-go stances (stepping off a foot millimetres after landing on it).
DEFAULT_MAX_VELOCITY_CHANGE = 0.15
#: ``gait.transition_window`` ("auto") with a velocity range: 30% to 70% of the way between feet.
DEFAULT_TRANSITION_WINDOW = (0.3, 0.7)
#: Distance a foothold keeps from no-step zones and too steep pieces [m]: about a foot's radius.
DEFAULT_FOOT_MARGIN = 0.02
#: ``gait.double_support`` [s] unless set (0 with the paper's methods: loader.PAPER_METHODS).
DEFAULT_DOUBLE_SUPPORT = 0.1
#: The automatic ``gait.min_swing_time`` with double support [s] (Gait.swing_time_floor): with
#: it every shipped problem stays feasible at 0.1 s of double support (docs/min_swing.md); a
#: human's swing lasts ~0.35 s.
DEFAULT_MIN_SWING_TIME = 0.2
#: The validation context of a spec's values (the loader's).
SPEC = {"spec": True}
CONFIG = ConfigDict(extra="forbid", arbitrary_types_allowed=True, defer_build=True)


def bad(message: str, key: str | None = None) -> PydanticCustomError:
    """A spec error: ``message`` about the field (``key``: a part of it, such as ``[1]``)."""
    return PydanticCustomError("spec", "{message}", {"message": message, "key": key})


def show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def kind(value: Any) -> str:
    return "null" if value is None else type(value).__name__


def first(err, *rules: tuple) -> None:
    """Raise ``err(field, message)`` of the first ``(wrong, field, message)`` rule that is
    wrong; :func:`refuse` raises the spec error :func:`bad` of a ``(wrong, message)`` rule."""
    for wrong, *where, text in rules:
        if wrong:
            raise err(*where, text)


refuse = functools.partial(first, bad)


def digits(n: int) -> str:
    """A long integer by its digit count (str() refuses over 4300 digits)."""
    return (f"an integer of {len(str(abs(n)))} digits" if n.bit_length() <= 10_000 else
            "an integer of over 3000 digits")


def number(value: Any, unit: str = "", gt=None, ge=None) -> float:
    """A finite real number (bool refused) within +-MAX_MAGNITUDE, ``> gt``, ``>= ge``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise bad(f"must be a number{unit and ' in ' + unit}, got {kind(value)} {show(value)}")
    unit, limit = unit and " " + unit, f"must be within +-{MAX_MAGNITUDE:g}{unit and ' ' + unit}"
    if isinstance(value, numbers.Integral) and abs(value) > MAX_MAGNITUDE:
        raise bad(f"{limit}, got {digits(int(value))}; check the units")   # before float()
    try:
        out = float(value)
    except OverflowError:           # a huge Fraction, say
        raise bad(f"{limit}, got a number too large for a float; check the units") from None
    refuse((not math.isfinite(out), f"must be a finite number, got {out}; give a finite value"),
           (abs(out) > MAX_MAGNITUDE, f"{limit}, got {out:g}; check the units"),
           (gt is not None and not out > gt, f"must be > {gt or 0:g}{unit}, got {out:g}"),
           (ge is not None and not out >= ge, f"must be >= {ge or 0:g}{unit}, got {out:g}"))
    return out


def integer(value: Any, ge: int = 0, le: int | None = None) -> int:
    """An integer (bool refused) ``>= ge``, ``<= le``, of at most 128 bits."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise bad(f"must be an integer, got {kind(value)} {show(value)}")
    n = int(value)
    got = show(n) if n.bit_length() <= 128 else digits(n)
    refuse((n < ge, f"must be an integer >= {ge}, got {got}"),
           (le is not None and n > le, f"must be an integer <= {le}, got {got}"),
           (n.bit_length() > 128, f"must be an integer of at most 128 bits (39 digits), got "
            f"{got}; check the value"))
    return n


def items(value: Any, what: str, each=None) -> list:
    """A list (``each(item)`` of every item, errors naming its index)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
        raise bad(f"must be a list of {what}, got {kind(value)} {show(value)}")
    out = []
    for i, v in enumerate(value):
        try:
            out.append(v if each is None else each(v))
        except PydanticCustomError as exc:
            raise bad(exc.context["message"], f"[{i}]{exc.context['key'] or ''}") from None
    return out


def pair(value: Any, names: str = "[a, b]", unit: str = "m") -> tuple[float, float]:
    got = items(value, f"two numbers {names} in {unit}")
    refuse((len(got) != 2, f"must be two numbers {names} in {unit}, got {len(got)} item(s)"))
    return tuple(items(got, "", number))


def _bounds(gt=None, ge=None) -> dict[str, float]:
    out = {k: v for k, v in (("exclusiveMinimum", gt), ("minimum", ge)) if v is not None}
    return {"minimum": -MAX_MAGNITUDE, **out, "maximum": MAX_MAGNITUDE}


def spec_field(inner: Any, check, doc: str, unit: str = "", schema: dict | None = None,
               words: tuple = (), nullable: bool = False):
    """A field of type ``inner`` whose spec values go through ``check`` (its ``words`` and
    null, when accepted, as given); ``schema``: the value's JSON Schema keywords."""
    def run(value: Any, info: ValidationInfo) -> Any:
        if not info.context or (value is None and nullable) or (
                isinstance(value, str) and value in words):
            return value
        return check(value)
    inner = Union[inner, Literal[words]] if words else inner
    return Annotated[Optional[inner] if nullable else inner, BeforeValidator(run), Field(
        description=f"{doc} [{unit}]" if unit else doc, json_schema_extra=schema or None)]


def num(doc: str, unit: str = "", *, gt=None, ge=None, nullable=False, words=(), check=None,
        hint="", schema: dict | None = None):
    """A number field [unit], ``> gt`` / ``>= ge`` (``words``: the strings it also takes)."""
    def run(value):
        out = number(value, unit + hint, gt=gt, ge=ge)
        return check(out) if check else out
    return spec_field(float, run, doc, unit, _bounds(gt, ge) | (schema or {}), words, nullable)


def whole(doc: str, *, ge: int, le: int | None = None):
    return spec_field(int, lambda v: integer(v, ge, le), doc, schema={
        "minimum": ge, **({"maximum": le} if le is not None else {})})


def two(doc: str, names: str, unit: str = "m", check=None, item: dict | None = None,
        nullable=False, words=()):
    """A pair ``names`` [unit] (``item``: each number's schema bounds)."""
    one = Annotated[float, WithJsonSchema({"type": "number", **(item or _bounds())})]
    return spec_field(tuple[one, one], lambda v: (check or (lambda *p: p))(*pair(v, names, unit)),
                      doc, unit, None, words, nullable)


def one_of(doc: str, choices: tuple[str, ...]):
    def run(value):
        refuse((not isinstance(value, str) or value not in choices, f"unknown value "
                f"{show(value)}{did_you_mean(value, choices)}; choose one of: "
                f"{', '.join(choices)}"))
        return value
    return spec_field(Literal[choices], run, doc)


def _corridor(lo: float, hi: float) -> tuple[float, float]:
    refuse((not lo > 0, f"c_min ({lo:g}) must be > 0 m; the corridor lies above the terrain"),
           (not lo < hi, f"c_min ({lo:g}) must be < c_max ({hi:g}); swap or widen the corridor"))
    return lo, hi


def _window(lo: float, hi: float) -> tuple[float, float]:
    refuse((not lo >= 0, f"min ({lo:g}) must be >= 0 m"),
           (not lo < hi, f"min ({lo:g}) must be < max ({hi:g}); swap or widen the window"))
    return lo, hi


@dataclass(frozen=True, config=CONFIG)
class Robot:
    """the robot's kinematic abstraction (SI units)"""
    com_offset: two("[c_min, c_max]: the CoM corridor above the ground, 0 < c_min < c_max",
                    "[c_min, c_max]", check=_corridor, item=_bounds(gt=0))
    step_length: two("[min, max]: horizontal distance between consecutive footholds, "
                     "0 <= min < max", "[min, max]", check=_window, item=_bounds(ge=0))
    leg_length: num("largest foot-to-CoM distance (null: not checked)", "m", gt=0,
                    nullable=True) = None
    friction: num("Coulomb coefficient of foot and ground (null: no cone)", gt=0,
                  nullable=True) = DEFAULT_FRICTION
    foot_margin: num("distance a foothold keeps from keep-out zones", "m",
                     ge=0) = DEFAULT_FOOT_MARGIN
    swing_clearance: num("height the swing foot keeps above the ground", "m", ge=0) = 0.05
    mass: num("total mass", "kg", gt=0) = 30.0
    foot_radius: num("radius of the foot's sole", "m", ge=0) = 0.0


def _heading(deg: float) -> float:
    refuse((not abs(deg) < 90, f"heading ({deg:g} deg) must be in (-90, 90) deg; the CoM path "
            "must advance along +x"))
    return math.radians(deg)


@dataclass(frozen=True, config=CONFIG)
class Waypoint:
    """a CoM path waypoint (heading in degrees in a spec, radians in Python)"""
    x: num("position along the ground", "m")
    heading: num("path direction, counter-clockwise from +x, in (-90, 90)", "deg", check=_heading,
                 schema={"exclusiveMinimum": -90, "exclusiveMaximum": 90})
    z: num("CoM height; null: the planner chooses it", "m", nullable=True) = None


def _start(value: Any) -> Any:
    if isinstance(value, Mapping) and "z" not in value and {"x", "heading"} <= set(value):
        raise bad("missing required key; add it", "z")
    return value


def _waypoints(value: Any) -> list:
    out = items(value, "waypoints {x, heading, z}")
    refuse((not out, "needs at least one waypoint; add the path's end"))
    return out


@dataclass(frozen=True, config=CONFIG)
class ComPathSpec:
    """the CoM path's start and waypoints"""
    start: spec_field(Waypoint, _start, "where the CoM starts (z required)",
                      schema={"required": ["x", "heading", "z"]})
    waypoints: spec_field(tuple[Waypoint, ...], _waypoints, "at least one; x strictly increasing",
                          schema={"minItems": 1})
    z_samples: whole("heights sampled per free waypoint", ge=3, le=MAX_Z_SAMPLES) = 41
    max_d2z: num("bound on |d2z/dx2| of the path (auto: 0.5 G / v_max^2; null: free)", "1/m",
                  gt=0, nullable=True, words=("auto",), hint=" (or auto)") = "auto"


def _speed(v: float) -> float:
    refuse((v < MIN_APEX_VELOCITY, f"{v:g} m/s is below the slowest supported apex velocity "
            f"{MIN_APEX_VELOCITY:g} m/s (slower, the stance times grow without bound and the "
            f"timing cannot be certified); give at least {MIN_APEX_VELOCITY:g}"))
    return v


def _apex(value: Any) -> float | tuple[float, float]:
    if not isinstance(value, (list, tuple)):
        return _speed(number(value, "m/s (or a range [v_min, v_max])", gt=0))
    lo, hi = pair(value, "[v_min, v_max]", "m/s")
    refuse((not 0 < lo < hi, f"range [{lo:g}, {hi:g}] m/s must have 0 < v_min < v_max; give a "
            "single number for a constant apex velocity"))
    return _speed(lo), hi


def _speeds(value: Any) -> tuple[float, ...]:
    out = items(value, "velocities in m/s", lambda v: _speed(number(v, "m/s", gt=0)))
    refuse((not out, "is empty; give at least one velocity or remove the key"))
    return tuple(out)


def _fractions(a: float, b: float) -> tuple[float, float]:
    refuse((not 0 <= a < b <= 1, f"[{a:g}, {b:g}] must have 0 <= a < b <= 1 (fractions of the "
            "way from the back foot to the front foot)"))
    return a, b


_POSITIVE = {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_MAGNITUDE}


@dataclass(frozen=True, config=CONFIG)
class Gait:
    """velocities, first foot and goal"""
    apex_velocity: spec_field(Union[float, tuple[float, float]], _apex, "horizontal CoM velocity "
                              "over each foothold, or a range [v_min, v_max] the planner chooses "
                              "in", "m/s", {"anyOf": [_POSITIVE, {
                                  "type": "array", "items": _POSITIVE, "minItems": 2,
                                  "maxItems": 2}]})
    first_foot: num("x of the first foothold F0", "m")
    goal_x: num("planning stops once a foothold reaches it", "m")
    apex_velocities: spec_field(Optional[tuple[float, ...]], _speeds, "per-foothold apex "
                                "velocities (greedy)", "m/s", {"minItems": 1}, nullable=True) = None
    progress_weight: num("score bonus per metre of step", "1/(m^2 s^2)", ge=0) = 0.0
    max_steps: whole("most steps", ge=1, le=MAX_STEPS) = 200
    step_weight: num("cost added per step", "1/(m s^2)", ge=0) = 0.0
    max_velocity_change: num("bound on consecutive apex velocity changes (null: free)", "m/s",
                             gt=0, nullable=True) = DEFAULT_MAX_VELOCITY_CHANGE
    transition_window: two("[a, b], 0 <= a < b <= 1: where the transition lies between the "
                           "feet (auto, or null: no bound)", "[a, b]", "fractions of the step",
                           _fractions, {"minimum": 0, "maximum": 1}, True, ("auto",)) = "auto"
    start_velocity: num("apex velocity over F0 (with a range)", "m/s", gt=0, nullable=True) = None
    end_velocity: num("apex velocity over the last foothold (with a range)", "m/s", gt=0,
                      nullable=True) = None
    double_support: num("seconds with both feet down per step", "s", ge=0) = DEFAULT_DOUBLE_SUPPORT
    double_support_profile: one_of("load-share profile over a double support",
                                   DOUBLE_SUPPORT_PROFILES) = "smoothstep"
    min_swing_time: num("shortest single support of every stance, the other foot's swing "
                        "(null: automatic, 0 without double support, else "
                        f"{DEFAULT_MIN_SWING_TIME:g} s)", "s", ge=0, nullable=True) = None

    @model_validator(mode="after")
    def _velocities(self, info: ValidationInfo):
        lo, hi = self.velocity_range or (None, None)
        for key in ("start_velocity", "end_velocity") if info.context else ():
            v = getattr(self, key)
            if v is not None and lo is None:
                raise bad("needs gait.apex_velocity to be a range [v_min, v_max]; remove it, "
                          "or give the range", key)
            if v is not None and not lo <= v <= hi:
                raise bad(f"{v:g} m/s is outside the apex velocity range [{lo:g}, {hi:g}] m/s", key)
        if info.context and lo is not None and self.apex_velocities is not None:
            raise bad("cannot be given with an apex velocity range: the planner chooses them; "
                      "remove one of the two", "apex_velocities")
        return self

    @property
    def velocity_range(self) -> tuple[float, float] | None:
        """``(v_min, v_max)`` [m/s] when each apex velocity is a decision, else None."""
        v = self.apex_velocity
        return None if isinstance(v, (int, float)) else (float(v[0]), float(v[1]))

    @property
    def transition_bounds(self) -> tuple[float, float] | None:
        """The transition window ``(a, b)`` [-] in force (``"auto"`` resolved), or None."""
        window = self.transition_window
        if window == "auto":
            return DEFAULT_TRANSITION_WINDOW if self.velocity_range is not None else None
        return None if window is None else (float(window[0]), float(window[1]))

    @property
    def swing_time_floor(self) -> float:
        """The shortest single support [s] in force: ``gait.min_swing_time``, null resolved."""
        if self.min_swing_time is not None:
            return float(self.min_swing_time)
        return DEFAULT_MIN_SWING_TIME if self.double_support > 0 else 0.0

    @property
    def max_apex_velocity(self) -> float:
        """The largest apex velocity of the gait [m/s]."""
        rng = self.velocity_range
        return rng[1] if rng else max((self.apex_velocity, *(self.apex_velocities or ())))

    def apex_velocity_at(self, i: int) -> float:
        """Apex velocity [m/s] over foothold ``i`` (F0 is 0) of a gait whose velocities are
        given (a range leaves them to the planner: ``ValueError``)."""
        if self.velocity_range is not None:
            raise ValueError("gait.apex_velocity is a range: the planner chooses each apex "
                             "velocity (see the plan's steps)")
        given = (self.apex_velocity,) if self.apex_velocities is None else self.apex_velocities
        return given[min(i, len(given) - 1)]


def _name(value: Any) -> str:
    refuse((not isinstance(value, str) or not value.replace("_", "").replace("-", "").isalnum()
            or not value.isascii(), f"must be a name, got {kind(value)} {show(value)}; choose "
            f"one of: {', '.join(PLANNER_NAMES)}"))
    return value


@dataclass(frozen=True, config=CONFIG)
class SolverOptions:
    """method choices and budgets (every key optional)"""
    phase: one_of("phase curves: ODE integration or the paper's eq. 9", PHASES) = "exact"
    transition: one_of("transition point: root of w1 - w2, or polynomial fits",
                       TRANSITIONS) = "root"
    foot_search: one_of("foothold search: grid candidates or their refinement",
                        FOOT_SEARCHES) = "nlp"
    foot_solver: one_of("the refinement of foot_search: nlp", FOOT_SOLVERS) = "newton"
    grid_step: num("spacing of candidate footholds", "m", gt=0) = 0.005
    perturbation_steps: whole("Euler steps per phase curve (perturbation)", ge=10,
                              le=MAX_PERTURBATION_STEPS) = 1000
    path_search: one_of("CoM path search: sampled family or continuous NLP", PATH_SEARCHES) = "nlp"
    ipopt_max_iter: whole("Ipopt iteration limit", ge=1, le=MAX_IPOPT_ITER) = 200
    tie_break: one_of("which foothold wins a tie", TIE_BREAKS) = "progress"
    memory_budget: num("largest estimated peak memory (null: no limit)", "GiB", gt=0,
                       nullable=True) = 3.0
    work_budget: num("largest estimated wall time (null: no limit)", "s", gt=0,
                     nullable=True) = 600.0
    planner: spec_field(str, _name, "footstep planner: built-in or registered in Python", schema={
        "pattern": "^[A-Za-z0-9_-]+$", "examples": list(PLANNER_NAMES)}) = "nlp"
    velocity_levels: whole("apex velocities tried over a velocity range", ge=2,
                           le=MAX_VELOCITY_LEVELS) = 9


@dataclasses.dataclass(frozen=True)
class Problem:
    """A complete, validated planning problem; ``name`` defaults to the spec file's stem (or
    ``"problem"``), ``source`` is the spec file (None from a mapping; not compared), ``notes``
    the information lines about defaults the loader chose (such as ``gait.double_support`` 0
    for the paper's methods), shown by the command line and not compared."""

    name: str
    terrain: Any
    robot: Robot
    com_path: ComPathSpec
    gait: Gait
    solver: SolverOptions = field(default_factory=SolverOptions)
    source: Optional[str] = field(default=None, compare=False)
    notes: tuple[str, ...] = field(default=(), compare=False)

    def corridor(self, x):
        """CoM corridor bounds ``(z_low, z_high)`` [m] at ``x`` [m]."""
        h = corridor_ground(self.terrain).height(x)
        c_min, c_max = self.robot.com_offset
        return h + c_min, h + c_max

    def to_dict(self) -> dict[str, Any]:
        """The canonical spec mapping (degrees, plain types, a terrain's vertices as points):
        ``load_problem(problem.to_dict()) == problem``."""
        def value(key: str, v: Any) -> Any:
            return (_to_degrees(v) if key == "heading" else plain(v) if dataclasses.is_dataclass(v)
                    else [plain(w) for w in v] if key == "waypoints" else
                    list(v) if isinstance(v, tuple) else v)

        def plain(record) -> dict[str, Any]:
            return {key: value(key, v) for key, v in vars(record).items()
                    if not (v is None and key in _DROPPED)}
        t, polyline = self.terrain, isinstance(self.terrain, Terrain)
        xs = np.asarray(t.vertices_x, float)
        points = t.points if polyline else np.column_stack([xs, t.height(xs)])
        terrain = {"points": [[float(x), float(z)] for x, z in points],
                   "no_step": [list(iv) for iv in (t.no_step if polyline else ())]}
        return {"name": self.name, "terrain": terrain,
                **{k: plain(getattr(self, k)) for k in ("robot", "com_path", "gait", "solver")}}


#: The keys :meth:`Problem.to_dict` leaves out when None (their absence means None).
_DROPPED = ("leg_length", "z", "apex_velocities", "start_velocity", "end_velocity")


def _to_degrees(rad: float) -> float:
    """Degrees that convert back to exactly ``rad``, preferring the shortest decimal."""
    deg = math.degrees(rad)
    near = [round(deg, k) for k in range(16)] + [deg]
    for side in (math.inf, -math.inf):
        d = deg
        for _ in range(4):
            near.append(d := math.nextafter(d, side))
    exact = [d for d in near if math.radians(d) == rad]
    return min(exact, key=lambda d: len(repr(d))) if exact else deg
