"""The problem dataclasses a spec loads into: frozen, validated, in SI units (angles in radians)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.terrain import Terrain

#: The continuous refinements of a foothold (``solver.foot_solver``).
FOOT_SOLVERS = ("newton", "ipopt")
#: Coulomb friction coefficient of a spec that does not set ``robot.friction`` [-]: rubber feet
#: on dry rock or concrete reach 0.7-1, on wet or dusty ground about 0.5-0.7.
DEFAULT_FRICTION = 0.7
#: ``gait.max_velocity_change`` when the apex velocity is a range [m/s]: with the transition
#: window below, it rules out touch-and-go stances (a free apex velocity otherwise lowers S by
#: stepping off a foot millimetres after landing on it).
DEFAULT_MAX_VELOCITY_CHANGE = 0.15
#: ``gait.transition_window`` when the apex velocity is a range: the transition lies between 30%
#: and 70% of the way from the back foot to the front foot.
DEFAULT_TRANSITION_WINDOW = (0.3, 0.7)
#: Distance a foothold keeps from no-step zones and from terrain pieces steeper than the friction
#: cone [m] when the spec does not set ``robot.foot_margin``: about a foot's radius.
DEFAULT_FOOT_MARGIN = 0.02
#: Height a swing foot keeps above the terrain between two footholds of the same leg [m] when the
#: spec does not set ``robot.swing_clearance`` (planner.results.swing).
DEFAULT_SWING_CLEARANCE = 0.05
#: Total mass of the robot [kg] when the spec does not set ``robot.mass``: used by the simulation
#: (:mod:`planner.sim`) and wherever forces are reported in newtons.
DEFAULT_MASS = 30.0
#: Seconds with both feet down per step when the spec does not set ``gait.double_support``
#: (0 instead with the paper's methods, ``solver.phase: perturbation`` or
#: ``solver.transition: polyfit``, which know the instant switch only).
DEFAULT_DOUBLE_SUPPORT = 0.1
#: The load-share profiles sigma(x) over a double support (``gait.double_support_profile``).
DOUBLE_SUPPORT_PROFILES = ("smoothstep", "linear")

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
        Coulomb friction coefficient mu > 0 [-] (default :data:`DEFAULT_FRICTION`); ``None``:
        frictionless rule, no cone (the paper's).
    foot_margin
        Distance [m] a foothold keeps from no-step zones and from terrain pieces steeper than
        the friction cone (``|slope| > friction``), >= 0; default :data:`DEFAULT_FOOT_MARGIN`.
    swing_clearance
        Height [m] a swing foot keeps above the terrain between the footholds it leaves and
        lands on, >= 0; default :data:`DEFAULT_SWING_CLEARANCE` (:mod:`planner.results.swing`).
    mass
        Total mass [kg], > 0; default :data:`DEFAULT_MASS`. The plan is per unit mass; the
        simulation and the force columns in newtons use it.
    foot_radius
        Radius of a round foot [m], >= 0 (default 0: a point foot). Footholds keep this far from
        terrain vertices where the slope changes by more than 10 degrees.
    """

    com_offset: tuple[float, float]
    step_length: tuple[float, float]
    leg_length: float | None = None
    friction: float | None = DEFAULT_FRICTION
    foot_margin: float = DEFAULT_FOOT_MARGIN
    swing_clearance: float = DEFAULT_SWING_CLEARANCE
    mass: float = DEFAULT_MASS
    foot_radius: float = 0.0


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
        Bound on the path's ``|d2z/dx2|`` [1/m], > 0; ``None`` leaves it free (the paper's
        rule); ``"auto"`` (the default) follows from the gait, see
        :func:`planner.compath.planning.d2z_bound`. At horizontal speed ``v`` the CoM's vertical acceleration is
        about ``v^2 * d2z/dx2``.
    """

    start: Waypoint
    waypoints: tuple[Waypoint, ...]
    z_samples: int = 41
    max_d2z: float | str | None = "auto"


@dataclass(frozen=True)
class Gait:
    """The walking gait.

    Attributes
    ----------
    apex_velocity
        Horizontal CoM velocity when passing over each foothold [m/s], > 0; or a range
        ``(v_min, v_max)``, ``0 < v_min < v_max``: then the planner chooses each foothold's.
    first_foot
        x of the initial foothold F0 [m]; its z is the terrain's.
    goal_x
        Planning stops once a foothold reaches this x [m], ``> first_foot``.
    apex_velocities
        Optional per-foothold override [m/s]: foothold i (F0 is 0) uses
        ``apex_velocities[min(i, len - 1)]``.
    progress_weight
        Weight w >= 0 [units of the cost per m; 1/(m^2 s^2) for S]: the selection score is
        the cost minus w times the step length.
    max_steps
        Largest number of steps planned [-], >= 1.
    step_weight
        Cost added per step [units of the cost; 1/(m s^2) for S], >= 0: the whole-sequence
        planners minimise the total cost plus this times the number of steps.
    max_velocity_change
        Bound on ``|v[k+1] - v[k]|`` between consecutive apex velocities [m/s], > 0, when the
        apex velocity is a range (default :data:`DEFAULT_MAX_VELOCITY_CHANGE`); None: free.
    transition_window
        ``(a, b)``, ``0 <= a < b <= 1``: the transition lies between ``a`` and ``b`` of the way
        from the back foot to the front foot; ``"auto"`` (the default) is
        :data:`DEFAULT_TRANSITION_WINDOW` with a velocity range and no bound otherwise; None:
        no bound. See :attr:`transition_bounds`.
    start_velocity, end_velocity
        With a velocity range: the apex velocity over F0 and over the last foothold [m/s],
        inside the range; None leaves them to the planner.
    double_support
        Seconds with both feet down in every step [s], >= 0; 0 is the paper's instant switch
        of support at the transition (docs/math.md, double support).
    double_support_profile
        The load share of the front foot over a double support, rising from 0 to 1:
        ``"smoothstep"`` (3u^2 - 2u^3, the default) or ``"linear"``.
    """

    apex_velocity: float | tuple[float, float]
    first_foot: float
    goal_x: float
    apex_velocities: tuple[float, ...] | None = None
    progress_weight: float = 0.0
    max_steps: int = 200
    step_weight: float = 0.0
    max_velocity_change: float | None = DEFAULT_MAX_VELOCITY_CHANGE
    transition_window: tuple[float, float] | str | None = "auto"
    start_velocity: float | None = None
    end_velocity: float | None = None
    double_support: float = DEFAULT_DOUBLE_SUPPORT
    double_support_profile: str = "smoothstep"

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
    def max_apex_velocity(self) -> float:
        """The largest apex velocity of the gait [m/s]."""
        if self.velocity_range is not None:
            return self.velocity_range[1]
        return max((self.apex_velocity,) + tuple(self.apex_velocities or ()))

    def apex_velocity_at(self, i: int) -> float:
        """Apex velocity [m/s] over foothold ``i`` (F0 is 0) of a gait whose velocities are
        given (a range leaves them to the planner: ``ValueError``)."""
        if self.velocity_range is not None:
            raise ValueError("gait.apex_velocity is a range: the planner chooses each apex "
                             "velocity (see the plan's steps)")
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
        ``"grid"`` (terrain points) or ``"nlp"`` (the continuous refinement, warm-started from
        the grid, by ``foot_solver``).
    foot_solver
        The continuous refinement of ``foot_search: nlp``: ``"newton"`` (safeguarded Newton
        steps on the numpy step cost) or ``"ipopt"`` (the foothold NLP, the reference).
    grid_step
        Spacing of candidate footholds along the terrain [m], > 0.
    perturbation_steps
        Euler steps per phase curve for the perturbation method [-], >= 10.
    path_search
        ``"family"`` (sampled z, the paper's) or ``"nlp"`` (min-length CoM path over continuous z).
    ipopt_max_iter
        Ipopt iteration limit [-], >= 1.
    tie_break
        ``"progress"`` (the farther foothold) or ``"nearest"`` when scores tie (within 1e-12
        plus 1e-9 relative).
    memory_budget
        Largest estimated peak memory [GiB] a spec may ask for (:mod:`planner.spec.budget`),
        > 0; ``None``: no limit.
    work_budget
        Largest estimated wall time [s] a spec may ask for, > 0; ``None``: no limit.
    planner
        The registered footstep planner (``planner.planners.PLANNERS``): ``greedy`` (the
        paper's Algorithm 1), ``dp`` (the exact optimum of the total cost over the candidate
        grid) or ``nlp`` (the whole sequence refined by Ipopt from the dp plan).
    velocity_levels
        Apex velocities tried over a velocity range by the grid-based planners [-], >= 2.
    """

    phase: str = "exact"
    transition: str = "root"
    foot_search: str = "nlp"
    foot_solver: str = "newton"
    grid_step: float = 0.005
    perturbation_steps: int = 1000
    path_search: str = "nlp"
    ipopt_max_iter: int = 200
    tie_break: str = "progress"
    memory_budget: float | None = 3.0
    work_budget: float | None = 600.0
    planner: str = "nlp"
    velocity_levels: int = 9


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
    notes
        Information lines about defaults the loader chose (such as ``gait.double_support``
        0 for the paper's methods), shown by the command line. Not compared.
    """

    name: str
    terrain: Terrain
    robot: Robot
    com_path: ComPathSpec
    gait: Gait
    solver: SolverOptions = SolverOptions()
    source: str | None = field(default=None, compare=False)
    notes: tuple[str, ...] = field(default=(), compare=False)

    def corridor(self, x):
        """CoM corridor bounds ``(z_low, z_high)`` [m] at ``x`` [m]."""
        h = self.terrain.height(x)
        c_min, c_max = self.robot.com_offset
        return h + c_min, h + c_max

    def _terrain_dict(self) -> dict[str, Any]:
        """The terrain as explicit points: the polyline's own, or a TerrainModel's vertices with
        their heights (exact for linear pieces; a user class's own foothold rules, which a spec
        cannot express, are not recorded)."""
        terrain = self.terrain
        if isinstance(terrain, Terrain):
            points, no_step = terrain.points, terrain.no_step
        else:
            xs = np.asarray(terrain.vertices_x, float)
            points, no_step = np.column_stack([xs, terrain.height(xs)]), ()
        return {"points": [[float(x), float(z)] for x, z in points],
                "no_step": [list(iv) for iv in no_step]}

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
            "terrain": self._terrain_dict(),
            "robot": {**drop_none({"com_offset": list(r.com_offset),
                                   "step_length": list(r.step_length),
                                   "leg_length": r.leg_length}),
                      "friction": r.friction, "foot_margin": r.foot_margin,
                      "swing_clearance": r.swing_clearance, "mass": r.mass,
                      "foot_radius": r.foot_radius},
            "com_path": {"start": waypoint(c.start),
                         "waypoints": [waypoint(w) for w in c.waypoints],
                         "z_samples": c.z_samples, "max_d2z": c.max_d2z},
            "gait": {**drop_none({
                "apex_velocity": (g.apex_velocity if g.velocity_range is None
                                  else list(g.velocity_range)),
                "first_foot": g.first_foot, "goal_x": g.goal_x,
                "apex_velocities": None if g.apex_velocities is None else list(g.apex_velocities),
                "progress_weight": g.progress_weight, "max_steps": g.max_steps,
                "step_weight": g.step_weight, "start_velocity": g.start_velocity,
                "end_velocity": g.end_velocity}),
                "max_velocity_change": g.max_velocity_change,
                "transition_window": (list(g.transition_window)
                                      if isinstance(g.transition_window, tuple)
                                      else g.transition_window),
                "double_support": g.double_support,
                "double_support_profile": g.double_support_profile},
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
