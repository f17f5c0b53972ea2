"""The certificate's time integrator: scipy's DOP853 (``scipy.integrate.solve_ivp(method="DOP853",
dense_output=True, events=...)``), with a cap on the right-hand side's evaluations and the dense
outputs of many legs evaluated in one go (docs/math.md section 8).

DOP853 is Dormand and Prince's explicit Runge-Kutta pair of order 8 with 5th- and 3rd-order
error estimators and a dense output of order 7 (Hairer, Norsett and Wanner, *Solving Ordinary
Differential Equations I*, section II.10). scipy locates each terminal event on that dense output
(Brent's method to 4 ulps of time) and ends the integration there, the last knot moved back to
the event.

On each accepted step ``[t_old, t_old + h]`` the dense output is, with ``x = (t - t_old) / h``,

.. math:: y = y_{old} + x (F_0 + (1-x) (F_1 + x (F_2 + (1-x) (F_3 + x (F_4 + (1-x) (F_5 +
          x F_6))))))

(scipy's ``Dop853DenseOutput``: ``y_old``, ``F``); :class:`DenseOutput` keeps those arrays of
every step of a leg stacked, so that :func:`evaluate_many` evaluates the polynomials of many
legs at many times in a few numpy operations (scipy's ``OdeSolution`` evaluates one step's
polynomial at a time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

__all__ = ["DenseOutput", "Event", "METHOD", "Solution", "TooManyEvaluations", "evaluate_many",
           "integrate", "load_integrator"]

#: The integrator's name in the certificate's report (``verification.integrator.method``).
METHOD = "scipy DOP853"


class _NotFinite(Exception):
    """The right-hand side returned a value that is not a finite number."""


class TooManyEvaluations(Exception):
    """The right-hand side would be evaluated more than ``max_evaluations`` times."""

    def __init__(self, evaluations: int) -> None:
        super().__init__(f"more than {evaluations} right-hand-side evaluations")
        self.evaluations = evaluations


@dataclass(frozen=True)
class Event:
    """A terminal event: the integration ends where ``fun(t, y)`` crosses zero in
    ``direction`` (+1 upward, -1 downward, 0 either way)."""

    fun: Callable[[float, Sequence[float]], float]
    direction: float = 0.0


class DenseOutput:
    """The piecewise polynomial through the accepted steps: ``y(t)`` of shape ``(n,) + t.shape``.

    Piece ``k`` covers ``[knots[k], knots[k + 1]]`` (its own step ``h[k]``, longer than the
    knots' spacing on a last step cut back at an event); times outside the knots are
    extrapolated from the first or last piece. ``coeffs[k]`` holds ``y_old, F_0 .. F_6``.
    """

    def __init__(self, knots: np.ndarray, t_old: np.ndarray, h: np.ndarray,
                 coeffs: np.ndarray) -> None:
        self.knots, self.t_old, self.h = knots, t_old, h
        self.coeffs = coeffs          # (pieces, 8, n)

    @classmethod
    def from_scipy(cls, knots: np.ndarray, interpolants) -> "DenseOutput":
        """From solve_ivp's ``sol.interpolants`` (one ``Dop853DenseOutput`` per step: its
        ``t_old``, ``h``, ``y_old`` and ``F``; tests/certify/test_ode.py checks the stacked
        polynomials against scipy's own evaluation, should those attributes change)."""
        t_old = np.array([p.t_old for p in interpolants], float)
        h = np.array([p.h for p in interpolants], float)
        coeffs = np.stack([np.concatenate([p.y_old[None, :], p.F]) for p in interpolants])
        return cls(np.asarray(knots, float), t_old, h, coeffs)

    @classmethod
    def constant(cls, t0: float, y0: np.ndarray) -> "DenseOutput":
        """``y0`` at every time (an integration that accepted no step)."""
        y0 = np.asarray(y0, float).reshape(-1)
        return cls(np.array([float(t0)]), np.array([float(t0)]), np.ones(1),
                   np.concatenate([y0[None], np.zeros((7, y0.size))])[None])

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        (y,) = evaluate_many([self], [t.reshape(-1)])
        return y.reshape(y.shape[:1] + t.shape)


def _nested(r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The nested form above at ``x`` (shape (m, 1)), ``r`` of shape (m, 8, n)."""
    x1 = 1.0 - x
    y = r[:, 7]
    for i in range(6, 0, -1):
        y = r[:, i] + (x if i % 2 == 0 else x1) * y
    return r[:, 0] + x * y


def evaluate_many(outputs: Sequence[DenseOutput], times: Sequence[np.ndarray]) -> list[np.ndarray]:
    """``[outputs[i](times[i]) for i ...]`` (1-D times), the polynomials evaluated in one go."""
    if not outputs:
        return []
    pieces, t_all = [], []
    offset = 0
    for o, t in zip(outputs, times):
        t = np.asarray(t, float).reshape(-1)
        k = np.clip(np.searchsorted(o.knots, t, side="right") - 1, 0, len(o.t_old) - 1)
        pieces.append(k + offset)
        t_all.append(t)
        offset += len(o.t_old)
    k = np.concatenate(pieces)
    t_old = np.concatenate([o.t_old for o in outputs])
    h = np.concatenate([o.h for o in outputs])
    coeffs = np.concatenate([o.coeffs for o in outputs])
    x = ((np.concatenate(t_all) - t_old[k]) / h[k])[:, None]
    y = _nested(coeffs[k], x).T
    return np.split(y, np.cumsum([t.size for t in t_all])[:-1], axis=1)


@dataclass(frozen=True)
class Solution:
    """An integration's outcome.

    ``status`` is ``"event"`` (ended by event number ``event`` at ``t_event``, ``y_event``),
    ``"end"`` (reached ``t_end`` without one) or ``"failed"`` (scipy's ``message``). ``t`` are
    the knots (every accepted step's end, the last one moved back to the event), ``y`` the
    states there (shape ``(len(t), n)``), ``sol`` the dense output and ``evaluations`` the
    right-hand side's evaluations.
    """

    t: np.ndarray
    y: np.ndarray
    sol: DenseOutput
    status: str
    event: int | None
    t_event: float | None
    y_event: np.ndarray | None
    evaluations: int
    message: str = ""


def load_integrator():
    """scipy's ``solve_ivp``, imported now (scipy.integrate's package loads every integrator,
    scipy.optimize and scipy.special: about half a second, paid by the first integration, or
    by whoever calls this ahead of it, e.g. ``planner solve``'s certifying process while the
    plan is planned: :mod:`planner.cli.certifier`)."""
    from scipy.integrate import solve_ivp   # noqa: PLC0415 (scipy.integrate: heavy, on first use)
    return solve_ivp


def _terminal(event: Event):
    def fun(t, y):
        return event.fun(t, y)
    fun.terminal, fun.direction = True, float(event.direction)
    return fun


def integrate(fun: Callable, t0: float, y0, t_end: float, rtol: float, atol,
              events: Sequence[Event] = (), max_evaluations: int | None = None) -> Solution:
    """Integrate ``y' = fun(t, y)`` from ``(t0, y0)`` towards ``t_end > t0`` by scipy's DOP853.

    Parameters
    ----------
    fun
        The right-hand side: ``fun(t, y)`` (``y`` a list of n Python floats) returns n numbers.
    rtol, atol
        Relative and absolute tolerances; ``atol`` a number or one per component.
    events
        Terminal :class:`Event` s; the first one crossed ends the integration.
    max_evaluations
        Raise :class:`TooManyEvaluations` instead of evaluating ``fun`` more often than this.

    A right-hand side that returns NaN or infinity ends the integration with status
    ``"failed"`` (scipy would shrink its step to NaN and never stop).
    """
    if not float(t_end) > float(t0):
        raise ValueError("integrate runs forward: t_end must exceed t0")
    cap = np.inf if max_evaluations is None else max_evaluations
    count = 0

    def f(t, y):
        nonlocal count
        if count >= cap:
            raise TooManyEvaluations(count)
        count += 1
        value = fun(t, y.tolist())
        if not all(math.isfinite(v) for v in value):
            raise _NotFinite(f"the right-hand side is not finite at t = {t!r}: {list(value)}")
        return value

    y0 = np.asarray(y0, float).reshape(-1)
    solve_ivp = load_integrator()
    try:
        out = solve_ivp(f, (float(t0), float(t_end)), y0, method="DOP853", rtol=rtol,
                        atol=atol, dense_output=True, events=[_terminal(e) for e in events])
    except _NotFinite as exc:
        return Solution(np.array([float(t0)]), y0[None].copy(), DenseOutput.constant(t0, y0),
                        "failed", None, None, None, count, str(exc))
    knots = np.asarray(out.t, float)
    if out.sol is not None and out.sol.interpolants:
        sol = DenseOutput.from_scipy(knots, out.sol.interpolants)
    else:                   # nothing accepted: a constant piece at the start
        sol = DenseOutput.constant(t0, y0)
    status, event, t_ev, y_ev = {1: "event", 0: "end"}.get(out.status, "failed"), None, None, None
    if out.status == 1:
        event = next(i for i, te in enumerate(out.t_events) if len(te))
        t_ev, y_ev = float(out.t_events[event][0]), np.asarray(out.y_events[event][0], float)
    return Solution(knots, out.y.T.copy(), sol, status, event, t_ev, y_ev, count,
                    "" if out.status == 1 else str(out.message))
