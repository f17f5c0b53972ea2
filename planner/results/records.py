"""Typed records of one planned step: its transition, what each search found, its landscape.

They stay typed up to the file boundary; :mod:`planner.results.serialize` alone turns them into
plan.json mappings and back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..step.contact import ContactMeasures


def _point(v) -> np.ndarray:
    out = np.array(v, dtype=float).reshape(2)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class TransitionState:
    """Where support passes from the back foot to the front foot."""

    x: float          # [m]
    z: float          # [m]
    xdot: float       # [m/s]
    zdot: float       # [m/s]
    t_back: float     # [s] from the apex over the back foot to the transition
    t_front: float    # [s] from the transition to the apex over the front foot


@dataclass(frozen=True)
class DoubleSupportState:
    """A step's double support (docs/math.md section 8): both feet down from the front
    foot's touchdown at ``x_td`` to the back foot's lift-off at ``x_lo``."""

    x_td: float       # [m]
    x_lo: float       # [m]
    t_td: float       # [s] from the apex over the back foot to the touchdown
    t_lo: float       # [s] from the apex over the back foot to the lift-off

    @property
    def duration(self) -> float:
        return self.t_lo - self.t_td


@dataclass(frozen=True, eq=False)
class GridSummary:
    """The grid search of one step: its best candidate."""

    to: np.ndarray    # (2,) [m]
    cost: float
    evaluated: int    # candidates evaluated
    seconds: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "to", _point(self.to))


@dataclass(frozen=True, eq=False)
class NlpSummary:
    """The continuous refinement of one step: the best per-terrain-piece optimum, and the
    reports of its solver (``solver``: ``newton`` or ``ipopt``)."""

    to: np.ndarray    # (2,) [m]
    cost: float
    status: str       # Ipopt status of the solve that gave ``to`` (or the best of them)
    seconds: float
    solves: int
    iterations: int
    used: bool        # the NLP foothold replaced the grid's (better, and verified)
    statuses: tuple[str, ...] = ()
    solver: str = "ipopt"   # the refinement that ran: solver.foot_solver (newton | ipopt)

    def __post_init__(self) -> None:
        object.__setattr__(self, "to", _point(self.to))
        object.__setattr__(self, "statuses", tuple(self.statuses))


@dataclass(frozen=True, eq=False)
class LandscapeSummary:
    """The cost of every grid candidate of one step (NaN where infeasible) and its reason code."""

    x: np.ndarray      # (B,) [m]
    z: np.ndarray      # (B,) [m]
    cost: np.ndarray   # (B,) NaN where infeasible
    reason: np.ndarray = field(repr=False)  # (B,) int, see planner.model.reasons

    def __post_init__(self) -> None:
        for name, kind in (("x", float), ("z", float), ("cost", float), ("reason", int)):
            arr = np.array(getattr(self, name), dtype=kind).reshape(-1)
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.x)

    @classmethod
    def of(cls, landscape) -> "LandscapeSummary":
        """The summary of a :class:`planner.step.landscape.Landscape`."""
        return cls(landscape.feet[:, 0], landscape.feet[:, 1], landscape.cost, landscape.reason)


@dataclass(frozen=True)
class PathReport:
    """What a plan reports of its CoM path beyond the pieces.

    ``source`` says where the path came from: ``"planned"`` by the path planner (all fields),
    ``"given"`` by the caller (the shape fields only), or ``"none"`` when no path fitted and
    the plan shows the straight chords through the waypoints (``planned`` False).
    """

    source: str = "planned"
    max_abs_d2z: float | None = None          # [1/m] largest |g''| (what the dynamics feel)
    max_curvature: float | None = None        # [1/m] largest curvature of the pieces
    family_length: float | None = None        # [m] the sampled family's optimum
    nlp_length: float | None = None           # [m] the path NLP's, None when it did not run
    method_used: str | None = None            # "family" or "nlp"
    nlp_status: str | None = None
    seconds: tuple[tuple[str, float], ...] = ()   # (phase, [s]) of the path planning
    waypoint_z: tuple[float, ...] = ()        # [m] chosen height of every waypoint

    @property
    def planned(self) -> bool:
        return self.source != "none"


@dataclass(frozen=True, eq=False)
class StepRecord:
    """One planned step: from the back foot to the chosen front foot."""

    index: int                       # 1-based
    back: np.ndarray                 # (2,) [m]
    front: np.ndarray                # (2,) [m]
    cost: float                      # the step cost of the chosen pair (S by default)
    transition: TransitionState
    v_back: float                    # apex velocities [m/s]
    v_front: float
    grid: GridSummary | None = None
    nlp: NlpSummary | None = None
    landscape: LandscapeSummary | None = field(default=None, repr=False)
    warnings: tuple[str, ...] = ()
    contact: ContactMeasures | None = None   # margins to the contact limits (all measured)
    double_support: DoubleSupportState | None = None   # None: the instant switch

    def __post_init__(self) -> None:
        object.__setattr__(self, "back", _point(self.back))
        object.__setattr__(self, "front", _point(self.front))
        object.__setattr__(self, "warnings", tuple(self.warnings))

    @property
    def length(self) -> float:
        """Horizontal step length [m]."""
        return float(self.front[0] - self.back[0])


@dataclass(frozen=True)
class CompareRow:
    """One step of ``planner compare``: the grid's choice against the NLP's."""

    step: int
    grid_x: float             # [m]
    grid_cost: float
    grid_seconds: float
    nlp_x: float              # [m]
    nlp_cost: float
    nlp_seconds: float
    nlp_status: str
    improvement: float        # grid cost minus NLP cost
    matching_spacing: float | None = None   # [m] grid spacing that matches the NLP, if measured
    matched: bool = False     # whether that spacing was found within the halvings tried


@dataclass(frozen=True)
class PlannerRow:
    """One planner of ``planner compare``: its plan of the problem over the shared CoM path.

    ``status`` is ``"ok"``, ``"infeasible"`` (``message`` says why; the counts are the partial
    plan's), ``"refused"`` (the planner refused the spec: ``message`` names the field),
    ``"error"`` (the planner failed with an internal error, named in ``message``) or
    ``"skipped"`` (no planner of that name is registered). The totals are None unless ok.
    """

    label: str                        # e.g. "greedy-grid"
    planner: str                      # the registered name (solver.planner)
    foot_search: str                  # solver.foot_search it ran with
    status: str
    steps: int = 0                    # steps planned (of the partial plan when infeasible)
    total_cost: float | None = None   # sum of the step costs (S: [1/(m s^2)])
    distance: float | None = None     # [m] last foothold x minus F0's
    duration: float | None = None     # [s] sum over the steps of t_back + t_front
    mean_speed: float | None = None   # [m/s] distance / duration
    seconds: float = 0.0              # [s] wall time of the planner on the shared path
    ratio: float | None = None        # total_cost / the best ok row's (None: undefined)
    certified: bool | None = None     # the plan passes its certificate (None: not ok)
    message: str = ""
    footholds: tuple[tuple[float, float], ...] = ()   # [m] F0 then each step's front foot
    step_costs: tuple[float, ...] = ()                # each step's cost

    @property
    def ok(self) -> bool:
        return self.status == "ok"
