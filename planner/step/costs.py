"""The cost of a step: what the foothold searches minimise (docs/math.md sections 5-6).

A cost is a :class:`StepCost`: a numeric form over the two stance phases of a batch of
candidate steps (always), and optionally a symbolic form over the same phases written as CasADi
expressions, which the foothold NLP minimises. The strain energy of the vertical phase, the
paper's cost, is one implementation; a user's cost plugs in with
``planner.solve(problem, cost=MyCost())`` and keeps the grid search, the NLP (when it has a
symbolic form), the exact re-evaluation of every chosen step, the ``Plan``, its certificate and
the plots (see docs/guide.md, "Extending").
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..errors import PlannerError
from ..phase.curves import PhaseCurves
from ..phase.energy import (strain_energy_from_curves, strain_energy_of_parts,
                            strain_energy_of_stances)

if TYPE_CHECKING:     # casadi loads only with a symbolic form's use (the Ipopt NLPs)
    from ..phase.symbolic import WindowCurve


class NoSymbolicForm(PlannerError, ValueError):
    """A cost without a symbolic form was asked for the foothold NLP."""


class StepCost(ABC):
    """The cost of one step, from the back foot's stance to the front foot's.

    ``back`` holds the back foot's phase curves from its foot forward to the transition,
    ``front`` the front foot's from its foot backward to the transition, one row per candidate
    (:class:`~planner.phase.curves.PhaseCurves`; ``x, z, xd, zd, xdd, zdd, t`` per node, NaN
    where a curve is infeasible, whose candidates are discarded anyway). ``x1``, ``x2`` (B,)
    are the back and front foot x [m]. Lower is better.
    """

    #: Short name recorded in plan.json (``"cost"`` of the plan) and shown in tables.
    name: ClassVar[str] = "cost"
    #: The unit of the cost, for tables and axes.
    unit: ClassVar[str] = ""

    @abstractmethod
    def evaluate(self, back: PhaseCurves, front: PhaseCurves, x1: np.ndarray,
                 x2: np.ndarray) -> np.ndarray:
        """The cost of each candidate step, shape (B,)."""

    def evaluate_stances(self, stances: PhaseCurves, x1: np.ndarray,
                         x2: np.ndarray) -> np.ndarray:
        """The same costs from both stances in one batch (``stances``: the back curves' rows,
        then the front curves', as the landscape propagates them when it can): by default
        :meth:`evaluate` of its two halves; a cost may evaluate the batch at once."""
        B = len(x1)
        return self.evaluate(stances.take(slice(0, B)), stances.take(slice(B, 2 * B)), x1, x2)

    def evaluate_double(self, back: PhaseCurves, double: PhaseCurves, front: PhaseCurves,
                        x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
        """The cost of each candidate step with a double support (docs/math.md section 8):
        ``back`` up to the front foot's touchdown, ``double`` over the double support (both
        feet down), ``front`` from the back foot's lift-off. A cost that does not define it
        cannot plan with ``gait.double_support`` > 0."""
        raise NoSymbolicForm(f"the cost {self.name!r} has no double-support form; set "
                             "gait.double_support: 0 or define StepCost.evaluate_double")

    def symbolic(self, back: WindowCurve, front: WindowCurve, x1, x2, nodes: int) -> Any:
        """The same cost as a CasADi expression of one step's stance phases (node expressions
        per panel, see :class:`~planner.phase.symbolic.WindowCurve`), or None when the cost has
        no symbolic form: the footholds are then chosen on the grid alone."""
        return None


class StrainEnergy(StepCost):
    """The strain energy S of the vertical phase [1/(m s^2)], eq. (10) (docs/math.md section 5)."""

    name: ClassVar[str] = "strain_energy"
    unit: ClassVar[str] = "1/(m s^2)"

    def evaluate(self, back, front, x1, x2):
        return strain_energy_from_curves(back, front, x1, x2)

    def evaluate_stances(self, stances, x1, x2):
        return strain_energy_of_stances(stances, x1, x2)

    def evaluate_double(self, back, double, front, x1, x2):
        return strain_energy_of_parts((back, double, front), x1, x2)

    def symbolic(self, back, front, x1, x2, nodes):
        from ..phase.symbolic import strain_energy_expr   # casadi: the NLPs only
        return strain_energy_expr(back, front, x1, x2, nodes)

    def __eq__(self, other: object) -> bool:
        return type(other) is StrainEnergy

    def __hash__(self) -> int:
        return hash(StrainEnergy)

    def __repr__(self) -> str:
        return "StrainEnergy()"
