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

The controller's own path, at every tick: :class:`TickQP`, one support configuration's
problem in preallocated arrays whose constant rows are written once, filled in place and
handed to DAQP directly (qpsolvers' conversions and checks cost more than the solve itself on
these problems), the inequalities active at the previous tick's solution (same support, same
rows) marked as its starting active set, solved first without the torque rows and again with
them only when its torques exceed them. qpsolvers (its import loads scipy.sparse and every
backend it knows, about 0.3 s) is imported by :func:`build_qp` and :func:`solve_qp` only, so a
simulation whose ticks all stay on DAQP's path never loads it.
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np

#: Solver backend (a qpsolvers name).
DEFAULT_SOLVER = "daqp"
#: Backend tried when the first one fails or its solution fails the residual check.
FALLBACK_SOLVER = "proxqp"
#: The cost's regularisation ``epsilon`` [-] (strictly convex).
REGULARISATION = 1e-6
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


def build_qp(n: int, tasks, *, eq=None, ineq=None, regularisation: float = REGULARISATION):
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
    import qpsolvers    # its import loads scipy.sparse and every backend: 0.3 s, for no tick
    return qpsolvers.Problem(P, q, G, h, A, b)


def solve_qp(problem, solver: str = DEFAULT_SOLVER) -> QPSolution:
    """Solve ``problem`` with ``solver`` and check the solution's primal residual (the largest
    violation of its equalities and inequalities) against :data:`RESIDUAL_TOL`: an infeasible
    or inaccurate solution is returned with ``ok=False``. (The residual is computed here, in a
    few microseconds; qpsolvers' own checks cost a tick's budget.)"""
    import qpsolvers    # (build_qp: loaded only where a QP leaves TickQP's DAQP path)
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


@dataclass(frozen=True)
class DenseQP:
    """``min 1/2 u^T P u + q^T u`` s.t. ``G u <= h``, ``A u = b`` as arrays (None: none)."""

    P: np.ndarray
    q: np.ndarray
    G: np.ndarray | None
    h: np.ndarray | None
    A: np.ndarray | None
    b: np.ndarray | None

    def problem(self):
        """The same problem as a ``qpsolvers.Problem`` (for another backend)."""
        import qpsolvers    # (build_qp: loaded only where a QP leaves TickQP's DAQP path)
        return qpsolvers.Problem(self.P, self.q, self.G, self.h, self.A, self.b)


class TickQP:
    """One support configuration's QP in preallocated arrays, filled in place at every tick
    and solved by DAQP (module docstring).

    Rows of ``C`` (DAQP's stacking): ``n_torque`` torque rows ``T u <= upper``, the same
    negated, ``n_cone`` further inequalities, then ``n_eq`` equalities (``lower = upper``);
    ``W``, ``c``: the weighted task rows ``W u = c`` (``P = W^T W + eps I``, ``q = -W^T c``;
    ``W`` ends with the rows ``sqrt(eps) I``, ``c`` with zeros there, so that ``W^T W``
    carries the regularisation). The caller writes the rows that change and leaves the
    constant ones. :meth:`solve` first solves without the torque rows and keeps that
    solution when it meets them (then it is the full problem's optimum: the same strictly
    convex cost, a feasible point of the smaller feasible set), else solves with them.
    """

    def __init__(self, n: int, n_torque: int, n_cone: int, n_eq: int, n_task: int):
        self.n, self.nt = n, n_torque
        self.mi = 2 * n_torque + n_cone
        m = self.mi + n_eq
        self.C = np.zeros((m, n))
        self.upper, self.lower = np.zeros(m), np.zeros(m)
        self.lower[:self.mi] = -1e30
        self.W, self.c = np.zeros((n_task + n, n)), np.zeros(n_task + n)
        self.W[n_task:] = np.sqrt(REGULARISATION) * np.eye(n)
        self.sense = np.zeros(m, dtype=np.intc)
        self.sense[self.mi:] = 5
        self._active = {}          # per variant: the last solve's active inequalities
        self.torque_solves = 0     # solves that needed the torque rows

    def dense(self, torque: bool = True) -> DenseQP:
        """The current problem as a :class:`DenseQP` (without the torque rows: ``torque``
        False), for another backend."""
        k = 0 if torque else 2 * self.nt
        mi = self.mi
        return DenseQP(self.W.T @ self.W, -(self.W.T @ self.c), self.C[k:mi],
                       self.upper[k:mi], self.C[mi:], self.upper[mi:])

    def _daqp(self, P, q, k: int, warm: bool):
        """DAQP on the rows from ``k`` on: its solution (None: failed)."""
        mi = self.mi - k
        sense = self.sense[k:].copy()
        active = self._active.get(k) if warm else None
        if active is not None:
            sense[:mi] = active                  # warm start: the last active set
        x, _fval, flag, info = daqp.solve(P, q, self.C[k:], self.upper[k:], self.lower[k:],
                                          sense)
        if flag < 1 or x is None:
            self._active.pop(k, None)
            return None
        self._active[k] = info["lam"][:mi] != 0.0
        return x

    def solve(self, warm: bool = True) -> QPSolution:
        """The QP's solution by DAQP, warm-started (``warm``) from the active set of this
        configuration's last solve; ``ok`` as :func:`solve_qp` decides it (the primal
        residual within :data:`RESIDUAL_TOL`)."""
        W = self.W
        P = W.T @ W
        q = W.T @ self.c
        np.negative(q, out=q)
        k = 2 * self.nt
        C, upper, lower = self.C, self.upper, self.lower
        x = self._daqp(P, q, k, warm)
        if x is not None:
            v = C @ x
            viol = np.maximum(v - upper, lower - v)      # > 0: a violated row
            res = _max(viol[k:])
            if res <= RESIDUAL_TOL and _max(viol[:k]) <= 0.0:
                return QPSolution(x, True, float(res), _NAN, DEFAULT_SOLVER)
        self.torque_solves += 1
        x = self._daqp(P, q, 0, warm)
        if x is None:
            return QPSolution(None, False, float("inf"), _NAN, DEFAULT_SOLVER)
        v = C @ x
        res = float(_max(np.maximum(v - upper, lower - v)))
        return QPSolution(x, bool(res <= RESIDUAL_TOL), res, _NAN, DEFAULT_SOLVER)


_max = np.maximum.reduce
_NAN = float("nan")
