"""Kinematic and physical limits of a footstep: one small function per formula, one class per
limit (docs/math.md section 6).

Every formula works elementwise on numpy arrays and on CasADi expressions alike, so that the
grid search, the foothold NLP and the certificate see exactly the same feasibility. Each returns
an *excess*: the limit holds where the excess is <= 0.

A limit is a :class:`Limit`. Three kinds exist:

- a *candidate* limit decides from the foothold alone (the step window, no-step zones); the
  landscape applies it to every candidate, and the foothold NLP keeps it through the bounds of
  what it searches: the terrain pieces in the window minus no-step zones, cut by a user's
  candidate limits into the runs of grid candidates they accept (see
  :func:`planner.step.refine.searched_pieces`); the landscape re-checks every NLP optimum;
- a *stance* limit bounds a quantity at every node of both stance phases of a step (leg length,
  unilateral contact, friction); the landscape takes its worst node per candidate, the NLP
  imposes it at every node, with its numeric values as NLP parameters;
- a *step* limit decides from the step's two feet and its transition (the transition window);
  the landscape applies it once the transitions are known, the NLP as one constraint per step.

A user's limit subclasses :class:`StanceLimit` or :class:`CandidateLimit` (see docs/guide.md,
"Extending") and plugs in with ``planner.solve(problem, limits=[...])``; nothing else changes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .dynamics import G
from .reasons import FIRST_USER_CODE, Reason, ReasonInfo


# -- the formulas ------------------------------------------------------------------------------

def step_window_excess(back_x, front_x, step_min: float, step_max: float):
    """How far the horizontal step length lies outside [step_min, step_max] [m] (two excesses)."""
    length = front_x - back_x
    return step_min - length, length - step_max


def transition_window_excess(back_x, front_x, transition_x, a: float, b: float):
    """How far the transition lies outside ``[a, b]`` of the way from the back foot to the front
    foot [m] (two excesses)."""
    length = front_x - back_x
    return back_x + a * length - transition_x, transition_x - (back_x + b * length)


def double_support_points(limit, x_td, x_lo) -> tuple:
    """Where a step limit is evaluated over a double support ``[x_td, x_lo]`` [m]: the
    transition window at its middle, where each leg carries half the load (the handover, as
    the instant switch's transition is; ``T -> 0`` gives ``x_tp``), every other step limit
    at both ends."""
    if isinstance(limit, TransitionWindow):
        return (0.5 * (x_td + x_lo),)
    return (x_td, x_lo)


def leg_length_excess(x, z, px, pz, leg_length):
    """Squared foot-to-CoM distance minus the squared leg length [m^2] at each CoM node."""
    return (x - px) ** 2 + (z - pz) ** 2 - leg_length**2


def contact_force_components(x, z, px, pz, zdd, terrain_slope):
    """Normal and tangential contact force per unit mass [m/s^2] on a terrain of slope ``m``.

    For the point-mass pendulum the force points along the leg (eq. (5) has no moment about the
    contact): ``F = (zdd + G)/(z - p_z) * (x - p_x, z - p_z)``.
    """
    scale = (zdd + G) / (z - pz)
    fx, fz = scale * (x - px), scale * (z - pz)
    norm = (1.0 + terrain_slope**2) ** 0.5
    normal = (fz - terrain_slope * fx) / norm
    tangential = (fx + terrain_slope * fz) / norm
    return normal, tangential


def unilateral_excess(normal):
    """The contact must push: excess -f_n [m/s^2] (<= 0 when the foot pushes on the ground)."""
    return -normal


def friction_excess(normal, tangential, mu):
    """Coulomb cone as a smooth excess: f_t^2 - mu^2 f_n^2 [m^2/s^4] (with f_n >= 0 separately)."""
    return tangential**2 - (mu * normal) ** 2


# -- what a limit sees -------------------------------------------------------------------------

class Stance:
    """The nodes of one stance phase, numeric (arrays, one row per candidate) or symbolic.

    ``x, z`` CoM [m]; ``px, pz`` the stance foot [m]; ``w = xd^2`` [m^2/s^2]; ``zdd`` [m/s^2];
    ``slope`` the terrain slope under the foot [-]. The contact force components are computed
    once, on first use, for every limit that needs them.
    """

    def __init__(self, x, z, px, pz, w, zdd, slope):
        self.x, self.z, self.px, self.pz = x, z, px, pz
        self.w, self.zdd, self.slope = w, zdd, slope
        self._force = None

    @property
    def force(self):
        """(normal, tangential) contact force per unit mass [m/s^2]."""
        if self._force is None:
            self._force = contact_force_components(self.x, self.z, self.px, self.pz, self.zdd,
                                                   self.slope)
        return self._force


@dataclass(frozen=True, eq=False)
class Candidates:
    """The candidate front feet of one step, for the candidate limits.

    ``back`` (2,) and ``feet`` (B, 2) [m]; ``allowed`` (B,) bool marks feet outside no-step zones
    (None: the caller's candidates are all allowed).
    """

    back: np.ndarray
    feet: np.ndarray
    allowed: np.ndarray | None = None


# -- the interface -----------------------------------------------------------------------------

class Limit(ABC):
    """One limit of a step: a :class:`StanceLimit` or a :class:`CandidateLimit`.

    ``reason`` is a :class:`~planner.model.reasons.Reason` for the built-in limits; a user's limit
    leaves it None and sets ``message`` and ``hint`` instead (it is given a code of its own).
    """

    reason: ClassVar[Reason | None] = None
    message: ClassVar[str] = "user limit violated"
    hint: ClassVar[str] = "relax the limit"
    #: True for limits decided per node of the stance phases (see the module docstring).
    stance: ClassVar[bool] = True
    #: Excess the certificate accepts between the planner's nodes (in the excess's unit).
    tolerance: ClassVar[float] = 1e-6

    def values(self) -> tuple[float, ...]:
        """The limit's numbers (the foothold NLP takes them as parameters, in this order)."""
        return ()

    def info(self, code: int) -> ReasonInfo:
        """Message and hint reported for candidates this limit rejects."""
        if self.reason is not None:
            return ReasonInfo(int(self.reason), self.reason.message, self.reason.hint)
        return ReasonInfo(code, self.message, self.hint)


class StanceLimit(Limit):
    """A limit on a quantity at every node of both stance phases of a step."""

    stance: ClassVar[bool] = True

    @abstractmethod
    def stance_excess(self, stance: Stance, values) -> Any:
        """Excess at every node of ``stance`` (<= 0 where the limit holds), for numeric or
        symbolic nodes; ``values`` are :meth:`values` or their NLP symbols."""


class CandidateLimit(Limit):
    """A limit decided by the foothold alone (numeric only; the NLP keeps it by its bounds)."""

    stance: ClassVar[bool] = False

    @abstractmethod
    def candidate_ok(self, candidates: Candidates) -> np.ndarray:
        """(B,) bool: which candidates the limit allows."""


class StepLimit(Limit):
    """A limit decided by a step's feet and its transition (numeric and symbolic)."""

    stance: ClassVar[bool] = False

    @abstractmethod
    def step_excess(self, back_x, front_x, transition_x, values) -> tuple:
        """Excesses (<= 0 where the limit holds) for the back and front foot x and the
        transition x [m], arrays or CasADi expressions; ``values`` as for a stance limit."""


@dataclass(frozen=True)
class StepWindow(CandidateLimit):
    """The horizontal step length lies in [step_min, step_max] [m]."""

    step_min: float
    step_max: float
    reason: ClassVar[Reason] = Reason.STEP_WINDOW

    def values(self) -> tuple[float, ...]:
        return (self.step_min, self.step_max)

    def candidate_ok(self, candidates: Candidates) -> np.ndarray:
        lo, hi = step_window_excess(candidates.back[0], candidates.feet[:, 0], self.step_min,
                                    self.step_max)
        return ~((lo > 1e-12) | (hi > 1e-12))


@dataclass(frozen=True)
class NoStep(CandidateLimit):
    """No foothold strictly inside a terrain's no-step zone (``Candidates.allowed``)."""

    reason: ClassVar[Reason] = Reason.NO_STEP

    def candidate_ok(self, candidates: Candidates) -> np.ndarray:
        if candidates.allowed is None:
            return np.ones(len(candidates.feet), bool)
        return np.asarray(candidates.allowed, bool)


@dataclass(frozen=True)
class TransitionWindow(StepLimit):
    """The transition lies between ``a`` and ``b`` of the way from the back foot to the front
    foot [-] (``gait.transition_window``)."""

    a: float
    b: float
    reason: ClassVar[Reason] = Reason.TRANSITION_WINDOW

    def values(self) -> tuple[float, ...]:
        return (self.a, self.b)

    def step_excess(self, back_x, front_x, transition_x, values):
        a, b = values
        return transition_window_excess(back_x, front_x, transition_x, a, b)


@dataclass(frozen=True)
class LegLength(StanceLimit):
    """The foot-to-CoM distance stays within ``length`` [m] during the stance."""

    length: float
    reason: ClassVar[Reason] = Reason.LEG_LENGTH

    def values(self) -> tuple[float, ...]:
        return (self.length,)

    def stance_excess(self, stance: Stance, values):
        (length,) = values
        return leg_length_excess(stance.x, stance.z, stance.px, stance.pz, length)


@dataclass(frozen=True)
class Unilateral(StanceLimit):
    """A point foot can only push: the normal contact force stays >= 0."""

    reason: ClassVar[Reason] = Reason.UNILATERAL

    def stance_excess(self, stance: Stance, values):
        return unilateral_excess(stance.force[0])


@dataclass(frozen=True)
class Friction(StanceLimit):
    """The contact force stays inside the Coulomb cone of coefficient ``mu`` [-]."""

    mu: float
    reason: ClassVar[Reason] = Reason.FRICTION

    def values(self) -> tuple[float, ...]:
        return (self.mu,)

    def stance_excess(self, stance: Stance, values):
        (mu,) = values
        normal, tangential = stance.force
        return friction_excess(normal, tangential, mu)


def numbered(limits) -> list[int]:
    """The reason code of each limit in ``limits``: its :class:`Reason` for a built-in limit; a
    user's limits are numbered from :data:`~planner.model.reasons.FIRST_USER_CODE` in order."""
    codes, user = [], FIRST_USER_CODE
    for limit in limits:
        if limit.reason is None:
            codes.append(user)
            user += 1
        else:
            codes.append(int(limit.reason))
    return codes


def limit_codes(limits) -> dict[int, ReasonInfo]:
    """Reason code -> message and hint of every limit in ``limits`` (see :func:`numbered`)."""
    return {code: limit.info(code) for code, limit in zip(numbered(limits), limits)}
