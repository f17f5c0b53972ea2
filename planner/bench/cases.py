"""The analytic reference case of the landscape benchmarks and its baselines: the straight path
of docs/math.md sections 3-4 (transition and energy in closed form), a curved bump, the landscape's
accuracy and time, scipy ``solve_ivp`` + ``brentq`` candidate by candidate (the naive reference),
and the perturbation method's Euler step count for a given accuracy."""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre as L
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..geometry.hermite import HermiteSegment
from ..geometry.path import ComPath
from ..model.dynamics import G, dw_dx
from ..phase.energy import FIT_DEGREE, legendre_weighted_sums, strain_energy_from_moments
from ..phase.transition import step_transitions
from ..step.landscape import cost_landscape
from ..step.model import StepModel
from .timing import measure

SLOPE, OFFSET = 0.1, 1.0            # path z = SLOPE x + OFFSET [m] on [-0.5, 2.0] m
BACK = np.array([0.0, 0.02])        # back foot [m]
V_BACK, V_FRONT = 0.9, 1.0          # apex velocities [m/s]
TRANSITION_TARGET = 1e-6            # [m] transition accuracy the timed landscapes must reach
BENCH_NODES = 12                    # Chebyshev nodes per panel for the 1e-6 m landscape


def _feet(count: int) -> np.ndarray:
    xs = np.linspace(0.15, 0.9, count)
    return np.stack([xs, 0.05 * np.sin(9.0 * xs)], axis=1)


def straight_case():
    """The straight path z = SLOPE x + OFFSET: w_i = v_i^2 + omega_i^2 (x - p_i)^2 (docs/math.md section 3)."""
    p0, p1 = np.array([-0.5, SLOPE * -0.5 + OFFSET]), np.array([2.0, SLOPE * 2.0 + OFFSET])
    return ComPath((HermiteSegment.make(p0, p1, p1 - p0, p1 - p0),))


def bump_case():
    """A single concave OGH (the tests' ``bump_path``): a curved case without closed form."""
    p0, control, p1 = np.array([-0.5, 1.0]), np.array([0.7, 1.25]), np.array([1.9, 0.95])
    return ComPath((HermiteSegment.make(p0, p1, 2 * (control - p0), 2 * (p1 - control)),))


def analytic_transition(feet: np.ndarray) -> np.ndarray:
    """Root in (p1, p2) of w1 = w2 for the straight case (docs/math.md section 4), cancellation-free."""
    o1 = G / (SLOPE * BACK[0] + OFFSET - BACK[1])
    o2 = G / (SLOPE * feet[:, 0] + OFFSET - feet[:, 1])
    a = o1 - o2
    b = -2.0 * (o1 * BACK[0] - o2 * feet[:, 0])
    c = o1 * BACK[0] ** 2 - o2 * feet[:, 0] ** 2 + V_BACK**2 - V_FRONT**2
    q = -0.5 * (b + np.sign(b) * np.sqrt(b * b - 4.0 * a * c))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.stack([q / a, c / q], axis=1)
    inside = (roots > BACK[0]) & (roots < feet[:, :1])
    return np.where(inside[:, 0], roots[:, 0], roots[:, 1])


def analytic_energy(feet: np.ndarray, x_tp: np.ndarray, points: int = 200) -> np.ndarray:
    """S of the straight case from the closed-form h = slope * xd, Gauss-Legendre on each side."""
    t, wts = L.leggauss(points)
    x1, x2 = BACK[0], feet[:, 0]
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments = 0.0
    for (a, b), (px, pz), v in (((x1, x_tp), (BACK[0], BACK[1]), V_BACK),
                                ((x_tp, x2), (feet[:, 0], feet[:, 1]), V_FRONT)):
        a, b = np.broadcast_to(a, x2.shape), np.broadcast_to(b, x2.shape)
        x = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * t
        px, pz = np.broadcast_to(px, x2.shape)[:, None], np.broadcast_to(pz, x2.shape)[:, None]
        omega2 = G / (SLOPE * px + OFFSET - pz)
        h = SLOPE * np.sqrt(v**2 + omega2 * (x - px) ** 2)
        quad = 0.5 * (b - a)[:, None] * wts * h
        moments = moments + legendre_weighted_sums((x - mid[:, None]) / half[:, None], quad)
    return strain_energy_from_moments(moments, half)



# -- 1. the landscape and its accuracy -----------------------------------------------------------
def landscape_accuracy(nodes: int, count: int = 200) -> dict:
    """Transition error [m] vs the closed form, and energy errors (relative) of the landscape."""
    feet = _feet(count)
    land = cost_landscape(straight_case(), BACK, feet, V_BACK, V_FRONT, StepModel(nodes=nodes))
    x_ref = analytic_transition(feet)
    S_ref = analytic_energy(feet, x_ref)
    bump = bump_case()
    curved = cost_landscape(bump, BACK, feet, V_BACK, V_FRONT, StepModel(nodes=nodes))
    fine = cost_landscape(bump, BACK, feet, V_BACK, V_FRONT, StepModel(nodes=40, subdivide=4))
    return {"nodes": nodes,
            "transition_error_m": float(np.nanmax(np.abs(land.transitions.x - x_ref))),
            "energy_rel_error": float(np.nanmax(np.abs(land.cost / S_ref - 1.0))),
            "curved_transition_error_m": float(np.nanmax(np.abs(curved.transitions.x
                                                                 - fine.transitions.x))),
            "curved_energy_rel_error": float(np.nanmax(np.abs(curved.cost / fine.cost - 1.0)))}


def time_landscape(count: int, nodes: int, repeats: int) -> np.ndarray:
    path, feet, model = straight_case(), _feet(count), StepModel(nodes=nodes)
    return measure(lambda: cost_landscape(path, BACK, feet, V_BACK, V_FRONT, model), repeats)


# -- 2. baselines --------------------------------------------------------------------------------
def ivp_candidate(path, foot, rtol: float = 1e-10) -> tuple[float, float]:
    """Transition x and S for one front foot: solve_ivp on dw/dx, brentq, the same energy."""
    def curve(px, pz, v, x_end):
        def rhs(x, w):
            g, dg, d2g = (float(val) for val in path.derivatives(x))
            return [dw_dx(x, w[0], g, dg, d2g, px, pz)]
        return solve_ivp(rhs, (px, x_end), [v**2], method="DOP853", rtol=rtol,
                         atol=rtol * 1e-2, dense_output=True).sol

    x1, x2 = float(BACK[0]), float(foot[0])
    w1 = curve(x1, float(BACK[1]), V_BACK, x2)
    w2 = curve(x2, float(foot[1]), V_FRONT, x1)
    x_tp = brentq(lambda x: w1(x)[0] - w2(x)[0], x1, x2, xtol=1e-14, rtol=1e-15)
    t, wts = L.leggauss(32)
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments = np.zeros(FIT_DEGREE + 1)
    for a, b, w in ((x1, x_tp, w1), (x_tp, x2, w2)):
        x = 0.5 * (a + b) + 0.5 * (b - a) * t
        h = path.derivatives(x)[1] * np.sqrt(w(x)[0])
        moments += legendre_weighted_sums((x - mid) / half, 0.5 * (b - a) * wts * h)
    return x_tp, float(strain_energy_from_moments(moments, half))


def ivp_landscape(feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    path = straight_case()
    out = np.array([ivp_candidate(path, f) for f in feet])
    return out[:, 0], out[:, 1]


def perturbation_steps_for(target: float, count: int, start: int = 1000,
                           most: int = 2**22) -> tuple[int, float]:
    """Euler steps per curve reaching ``target`` [m] transition error on the straight case, by
    doubling; returns (steps, error)."""
    feet = _feet(count)
    x_ref = analytic_transition(feet)
    steps = start
    while True:
        tr = step_transitions(straight_case(), BACK, feet, V_BACK, V_FRONT, phase="perturbation",
                              steps=steps)
        err = float(np.nanmax(np.abs(tr.x - x_ref)))
        if err <= target or steps >= most:
            return steps, err
        steps *= 2

