"""The spec's sections declared once: each section's keys, which are required, their kinds,
units, bounds and defaults. The section readers (:mod:`planner.spec.sections`,
:mod:`planner.spec.terrain_input`) take their key lists from here, and the JSON Schema
(:mod:`planner.spec.schema`) is generated from it."""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .bounds import (FOOT_SEARCHES, MAX_IPOPT_ITER, MAX_PERTURBATION_STEPS, MAX_STEPS,
                     MAX_VELOCITY_LEVELS, MAX_Z_SAMPLES, PATH_SEARCHES, PHASES, PLANNER_NAMES,
                     TIE_BREAKS, TRANSITIONS)
from .model import (DEFAULT_DOUBLE_SUPPORT, DEFAULT_FOOT_MARGIN, DEFAULT_FRICTION, DEFAULT_MASS,
                    DEFAULT_MAX_VELOCITY_CHANGE, DEFAULT_SWING_CLEARANCE,
                    DOUBLE_SUPPORT_PROFILES, FOOT_SOLVERS, SolverOptions)

#: The default of a required key.
REQUIRED = object()


@dataclass(frozen=True)
class Field:
    """One key of a section.

    ``kind``: ``number``, ``integer``, ``pair`` (two numbers), ``numbers`` (a list of them),
    ``choice`` (one of ``words``), ``name`` (an identifier, ``words`` the known ones),
    ``string``, ``velocity`` (a number or a pair), ``window`` (a pair of fractions or a word),
    or ``section:NAME`` / ``list:NAME`` (a nested section, or a list of them). A number's
    ``words`` are the strings it also accepts (``auto``); ``nullable``: null accepted.
    """

    kind: str
    doc: str
    unit: str = ""
    default: Any = REQUIRED
    gt: float | None = None
    ge: float | None = None
    le: float | None = None
    lt: float | None = None
    nullable: bool = False
    words: tuple[str, ...] = ()

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class Section:
    """A mapping of the spec: its fields in order, and what it is."""

    doc: str
    fields: dict[str, Field]

    @property
    def required(self) -> tuple[str, ...]:
        return tuple(k for k, f in self.fields.items() if f.required)

    @property
    def optional(self) -> tuple[str, ...]:
        return tuple(k for k, f in self.fields.items() if not f.required)

    @property
    def keys(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """``(required, optional)``, as :meth:`~planner.spec.sections.Checker.mapping` takes."""
        return self.required, self.optional


def _waypoint(z_required: bool) -> Section:
    return Section(
        "the CoM path's start" if z_required else "a CoM path waypoint",
        {"x": Field("number", "position along the ground", "m"),
         "z": (Field("number", "CoM height", "m") if z_required else
               Field("number", "CoM height; null: the planner chooses it", "m", None,
                     nullable=True)),
         "heading": Field("number", "path direction, counter-clockwise from +x, in (-90, 90)",
                          "deg", gt=-90, lt=90)})


_S = SolverOptions()

SECTIONS: dict[str, Section] = {
    "top": Section("a planning problem: terrain, robot, CoM path, gait and solver options", {
        "name": Field("string", "the problem's name (default: the file's stem)", default=None),
        "terrain": Field("section:terrain", "the ground profile"),
        "robot": Field("section:robot", "the robot's kinematic abstraction"),
        "com_path": Field("section:com_path", "the CoM path's start and waypoints"),
        "gait": Field("section:gait", "velocities, first foot and goal"),
        "solver": Field("section:solver", "method choices and budgets", default=None,
                        nullable=True),
    }),
    "robot": Section("the robot's kinematic abstraction", {
        "com_offset": Field("pair", "[c_min, c_max]: the CoM corridor above the ground, "
                            "0 < c_min < c_max", "m"),
        "step_length": Field("pair", "[min, max]: horizontal distance between consecutive "
                             "footholds, 0 <= min < max", "m"),
        "leg_length": Field("number", "largest foot-to-CoM distance (null: not checked)", "m",
                            None, gt=0, nullable=True),
        "friction": Field("number", "Coulomb coefficient of foot and ground (null: no cone)",
                          "", DEFAULT_FRICTION, gt=0, nullable=True),
        "foot_margin": Field("number", "distance a foothold keeps from keep-out zones", "m",
                             DEFAULT_FOOT_MARGIN, ge=0),
        "swing_clearance": Field("number", "height the swing foot keeps above the ground", "m",
                                 DEFAULT_SWING_CLEARANCE, ge=0),
        "mass": Field("number", "total mass", "kg", DEFAULT_MASS, gt=0),
        "foot_radius": Field("number", "radius of the foot's sole", "m", 0.0, ge=0),
    }),
    "start": _waypoint(z_required=True),
    "waypoint": _waypoint(z_required=False),
    "com_path": Section("the CoM path's start and waypoints", {
        "start": Field("section:start", "where the CoM starts (z required)"),
        "waypoints": Field("list:waypoint", "at least one; x strictly increasing"),
        "z_samples": Field("integer", "heights sampled per free waypoint", "", 41, ge=3,
                           le=MAX_Z_SAMPLES),
        "max_d2z": Field("number", "bound on |d2z/dx2| of the path (auto: 0.5 G / v_max^2; "
                         "null: free)", "1/m", "auto", gt=0, nullable=True, words=("auto",)),
    }),
    "gait": Section("velocities, first foot and goal", {
        "apex_velocity": Field("velocity", "horizontal CoM velocity over each foothold, or a "
                               "range [v_min, v_max] the planner chooses in", "m/s", gt=0),
        "first_foot": Field("number", "x of the first foothold F0", "m"),
        "goal_x": Field("number", "planning stops once a foothold reaches it", "m"),
        "apex_velocities": Field("numbers", "per-foothold apex velocities (greedy)", "m/s",
                                 None, gt=0, nullable=True),
        "progress_weight": Field("number", "score bonus per metre of step", "1/(m^2 s^2)", 0.0,
                                 ge=0),
        "max_steps": Field("integer", "most steps", "", 200, ge=1, le=MAX_STEPS),
        "step_weight": Field("number", "cost added per step", "1/(m s^2)", 0.0, ge=0),
        "max_velocity_change": Field("number", "bound on consecutive apex velocity changes "
                                     "(null: free)", "m/s", DEFAULT_MAX_VELOCITY_CHANGE, gt=0,
                                     nullable=True),
        "transition_window": Field("window", "[a, b], 0 <= a < b <= 1: where the transition "
                                   "lies between the feet (auto, or null: no bound)", "",
                                   "auto", ge=0, le=1, nullable=True, words=("auto",)),
        "start_velocity": Field("number", "apex velocity over F0 (with a range)", "m/s", None,
                                gt=0, nullable=True),
        "end_velocity": Field("number", "apex velocity over the last foothold (with a range)",
                              "m/s", None, gt=0, nullable=True),
        "double_support": Field("number", "seconds with both feet down per step (0: the paper's "
                                "instant switch, the default with solver.phase: perturbation or "
                                "solver.transition: polyfit)", "s",
                                DEFAULT_DOUBLE_SUPPORT, ge=0),
        "double_support_profile": Field("choice", "load-share profile over a double support",
                                        "", "smoothstep", words=DOUBLE_SUPPORT_PROFILES),
    }),
    "solver": Section("method choices and budgets (every key optional)", {
        "phase": Field("choice", "phase curves: ODE integration or the paper's eq. 9", "",
                       _S.phase, words=PHASES),
        "transition": Field("choice", "transition point: root of w1 - w2, or polynomial fits",
                            "", _S.transition, words=TRANSITIONS),
        "foot_search": Field("choice", "foothold search: grid candidates or their refinement",
                             "", _S.foot_search, words=FOOT_SEARCHES),
        "foot_solver": Field("choice", "the refinement of foot_search: nlp", "",
                             _S.foot_solver, words=FOOT_SOLVERS),
        "grid_step": Field("number", "spacing of candidate footholds", "m", _S.grid_step, gt=0),
        "perturbation_steps": Field("integer", "Euler steps per phase curve (perturbation)", "",
                                    _S.perturbation_steps, ge=10, le=MAX_PERTURBATION_STEPS),
        "path_search": Field("choice", "CoM path search: sampled family or continuous NLP", "",
                             _S.path_search, words=PATH_SEARCHES),
        "ipopt_max_iter": Field("integer", "Ipopt iteration limit", "", _S.ipopt_max_iter, ge=1,
                                le=MAX_IPOPT_ITER),
        "tie_break": Field("choice", "which foothold wins a tie", "", _S.tie_break,
                           words=TIE_BREAKS),
        "memory_budget": Field("number", "largest estimated peak memory (null: no limit)",
                               "GiB", _S.memory_budget, gt=0, nullable=True),
        "work_budget": Field("number", "largest estimated wall time (null: no limit)", "s",
                             _S.work_budget, gt=0, nullable=True),
        "planner": Field("name", "footstep planner: built-in or registered in Python", "",
                         _S.planner, words=PLANNER_NAMES),
        "velocity_levels": Field("integer", "apex velocities tried over a velocity range", "",
                                 _S.velocity_levels, ge=2, le=MAX_VELOCITY_LEVELS),
    }),
}

#: The ways to give a terrain: exactly one of these keys (``no_step`` may come with any).
TERRAIN_FORMS = ("points", "csv", "generator", "features")


#: What a generator parameter of a usual name means (the schema's hover text); a parameter
#: of another name is described by its name.
PARAMETER_DOCS = {
    "x_range": "[x_start, x_end]: the terrain's extent",
    "height": "ground height", "at": "x where the riser starts", "rise": "height of a step "
    "(< 0: down)", "riser_width": "width of each riser (0: near-vertical, 1 mm)",
    "start": "x where the feature starts", "width": "width of the feature",
    "depth": "depth of a hole below the ground (0: a no-step band only)",
    "run": "tread length", "count": "number of steps", "end": "x where the ramp ends",
    "angle_deg": "ramp angle (< 0: downhill), in (-90, 90)",
    "spacing": "distance between vertices", "amplitude": "largest height deviation",
    "seed": "random seed (deterministic)", "max_rise": "largest rise between treads",
}


def generator_fields(gen: Callable[..., Any]) -> dict[str, Field]:
    """The parameters of a terrain generator as fields, read from its signature: ``int``
    hints are integers >= 0, tuple hints ``[x_start, x_end]`` pairs, the rest numbers [m]
    (``angle_deg`` in degrees); parameters without a default are required."""
    hints = typing.get_type_hints(gen)
    out = {}
    for key, par in inspect.signature(gen).parameters.items():
        default = REQUIRED if par.default is inspect.Parameter.empty else par.default
        kind = hints.get(key)
        doc = PARAMETER_DOCS.get(key, key.replace("_", " "))
        if kind is int:
            out[key] = Field("integer", doc, "", default, ge=0)
        elif typing.get_origin(kind) is tuple:
            out[key] = Field("pair", doc, "m", default)
        else:
            out[key] = Field("number", doc, "deg" if key.endswith("_deg") else "m", default)
    return out
