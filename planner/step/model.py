"""How a step is evaluated: the phase and transition methods, their resolution, the cost and
the limits (docs/math.md sections 3-6)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..model.limits import (CandidateLimit, Friction, LegLength, Limit, NoStep, StanceLimit,
                            StepLimit, StepWindow, TransitionWindow, Unilateral, limit_codes,
                            numbered)
from ..model.reasons import ReasonInfo
from .costs import StepCost, StrainEnergy


#: The solvers of ``StepModel.double_support_solver`` (planner.step.double_support.SOLVERS).
DOUBLE_SUPPORT_SOLVERS = ("broyden", "newton")


@dataclass(frozen=True)
class StepModel:
    """How a step is evaluated: phase and transition methods, their resolution, cost, limits.

    Parameters
    ----------
    phase, transition
        ``exact`` | ``perturbation`` and ``root`` | ``polyfit``.
    nodes, subdivide
        Chebyshev-Lobatto nodes per panel and panels per path piece (exact method). Measured on
        the straight-path closed form and a curved OGH (``planner bench``): 20 nodes give S to
        ~1e-11 relative and the transition to ~1e-15 m; 12 nodes keep the transition at
        ~1e-15 m but S only to ~2e-7 relative, in about 60% of the time; 8 nodes leave S
        wrong by a few percent.
    perturbation_steps
        Euler steps per curve (perturbation method).
    step_length
        (min, max) horizontal step [m].
    leg_length
        Max foot-to-CoM distance [m], or None.
    friction
        Coulomb coefficient, or None (no friction cone).
    unilateral
        The contact must push (normal force >= 0); on by default, as a point foot cannot pull.
    transition_window
        ``(a, b)`` [-]: the transition lies between ``a`` and ``b`` of the way from the back
        foot to the front foot; None: anywhere between them.
    cost
        What the searches minimise (:class:`~planner.step.costs.StepCost`); the strain energy
        by default.
    extra_limits
        A user's limits (:class:`~planner.model.limits.Limit`), applied after the built-in ones.
    double_support
        Seconds with both feet down per step (docs/math.md section 8); 0: the instant switch
        at the transition (sections 3-4), by the same code as before double support existed.
    double_support_profile
        The front leg's load share over the double support: ``smoothstep`` | ``linear``.
    min_swing_time
        Shortest single support of a stance [s] (``gait.min_swing_time``, docs/min_swing.md),
        with double support only: each step keeps at least half of it on the back stance
        (apex to touchdown) and on the front stance (lift-off to apex).
    double_support_solver
        How each candidate's double support is solved: ``broyden`` (the Jacobian by
        differences every few iterations, Broyden's update between: the planners') or
        ``newton`` (the Jacobian by differences at every iterate, in the iterate's own
        propagation: fewer propagations for a few candidates, the replanner's; the same root
        to the solver's tolerances).
    """

    phase: str = "exact"
    transition: str = "root"
    nodes: int = 20
    subdivide: int = 1
    perturbation_steps: int = 1000
    step_length: tuple[float, float] = (0.0, np.inf)
    leg_length: float | None = None
    friction: float | None = None
    unilateral: bool = True
    transition_window: tuple[float, float] | None = None
    cost: StepCost = StrainEnergy()
    extra_limits: tuple[Limit, ...] = ()
    double_support: float = 0.0
    double_support_profile: str = "smoothstep"
    min_swing_time: float = 0.0
    double_support_solver: str = "broyden"

    def __post_init__(self) -> None:
        if self.double_support_solver not in DOUBLE_SUPPORT_SOLVERS:
            raise ValueError(f"unknown double_support_solver {self.double_support_solver!r}; "
                             f"use one of {DOUBLE_SUPPORT_SOLVERS}")
        for lim in self.extra_limits:
            if not isinstance(lim, (StanceLimit, CandidateLimit, StepLimit)):
                raise TypeError(f"{type(lim).__name__} is not a limit: subclass "
                                "planner.StanceLimit, planner.CandidateLimit or "
                                "planner.StepLimit")

    def phase_options(self) -> dict:
        if self.phase == "exact":
            return {"nodes": self.nodes, "subdivide": self.subdivide}
        return {"steps": self.perturbation_steps}

    @cached_property
    def limits(self) -> tuple[Limit, ...]:
        """Every limit of a step, in the order a candidate's first failure is reported (built
        once per model: the limits are immutable, like the model)."""
        built_in: list[Limit] = [StepWindow(*self.step_length), NoStep()]
        if self.leg_length is not None:
            built_in.append(LegLength(self.leg_length))
        if self.unilateral:
            built_in.append(Unilateral())
        if self.friction is not None:
            built_in.append(Friction(self.friction))
        if self.transition_window is not None:
            built_in.append(TransitionWindow(*self.transition_window))
        return tuple(built_in) + tuple(self.extra_limits)

    @cached_property
    def coded_limits(self) -> tuple[tuple[Limit, int], ...]:
        """Every limit with its reason code (:func:`~planner.model.limits.numbered`), in the
        order of :attr:`limits`."""
        return tuple(zip(self.limits, numbered(self.limits)))

    @property
    def stance_limits(self) -> tuple[Limit, ...]:
        """The limits imposed at every node of the stance phases (the NLP's node constraints)."""
        return tuple(lim for lim in self.limits if lim.stance)

    @property
    def nlp_limits(self) -> tuple[Limit, ...]:
        """The limits the foothold NLP imposes as constraints, with their numbers as parameters:
        the stance limits and the step limits."""
        return tuple(lim for lim in self.limits if lim.stance or isinstance(lim, StepLimit))

    def reason_codes(self) -> dict[int, ReasonInfo]:
        """Message and hint of every limit's reason code (user limits included)."""
        return limit_codes(self.limits)
