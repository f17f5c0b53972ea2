"""A weighted whole-body QP, built apart from solved, solved through qpsolvers.

The decision vector is ``u = (qdd, f)``: the joint accelerations [rad/s^2, m/s^2] and the
contact forces [N]. Tasks are least-squares rows ``w (A u - b)``; constraints are equalities
(the unactuated rows of the equations of motion, the contacts that do not move) and
inequalities (friction cones, torque limits). :func:`build_qp` stacks them into one
``qpsolvers.Problem``

.. math::
    \\min_u \\tfrac12 u^T P u + q^T u,\\quad P = \\sum_i w_i^2 A_i^T A_i + \\epsilon I,
    \\quad q = -\\sum_i w_i^2 A_i^T b_i,\\quad G u \\le h,\\quad A u = b,

and :func:`solve_qp` solves it with a named backend and checks the solution's residuals, so
that a backend can be swapped and benchmarked (DAQP and ProxSuite solve these 9-11 variable
problems in tens of microseconds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import qpsolvers

#: Solver backend (a qpsolvers name).
DEFAULT_SOLVER = "daqp"
#: Backend tried when the first one fails or its solution fails the residual check.
FALLBACK_SOLVER = "proxqp"
#: Largest primal residual [in the constraints' units] a solution may have to be accepted.
RESIDUAL_TOL = 1e-6


@dataclass(frozen=True)
class Task:
    """Rows ``A u = b`` wanted in the least-squares sense, with weight ``weight`` [-]."""

    name: str
    A: np.ndarray
    b: np.ndarray
    weight: float


@dataclass(frozen=True)
class QPSolution:
    """A solved QP: the solution ``u``, whether it was found and passes the residual check,
    its primal residual, duality gap (NaN: not computed) and the solver's name."""

    u: np.ndarray | None
    ok: bool
    primal_residual: float
    duality_gap: float
    solver: str


def build_qp(n: int, tasks, *, eq=None, ineq=None, regularisation: float = 1e-6):
    """The ``qpsolvers.Problem`` of ``tasks`` over ``n`` variables (module docstring).

    Parameters
    ----------
    n
        Number of decision variables.
    tasks
        :class:`Task` objects.
    eq, ineq
        ``(A, b)`` of ``A u = b`` and ``(G, h)`` of ``G u <= h``, or None.
    regularisation
        ``epsilon`` of the cost [-], so that the cost is strictly convex.
    """

    P = regularisation * np.eye(n)
    q = np.zeros(n)
    for t in tasks:
        w2 = t.weight**2
        P += w2 * (t.A.T @ t.A)
        q -= w2 * (t.A.T @ t.b)
    A, b = eq if eq is not None else (None, None)
    G, h = ineq if ineq is not None else (None, None)
    return qpsolvers.Problem(P, q, G, h, A, b)


def solve_qp(problem, solver: str = DEFAULT_SOLVER) -> QPSolution:
    """Solve ``problem`` with ``solver`` and check the solution's primal residual (the largest
    violation of its equalities and inequalities) against :data:`RESIDUAL_TOL`: an infeasible
    or inaccurate solution is returned with ``ok=False``. (The residual is computed here, in a
    few microseconds; qpsolvers' own checks cost a tick's budget.)"""
    sol = qpsolvers.solve_problem(problem, solver=solver)
    if not sol.found or sol.x is None:
        return QPSolution(None, False, float("inf"), float("nan"), solver)
    u = np.asarray(sol.x, float)
    res = 0.0
    if problem.A is not None and len(problem.b):
        res = float(np.max(np.abs(problem.A @ u - problem.b)))
    if problem.G is not None and len(problem.h):
        res = max(res, float(np.max(problem.G @ u - problem.h)))
    return QPSolution(u, bool(res <= RESIDUAL_TOL), res, float("nan"), solver)
