"""Energy cost landscapes: the strain energy S for every candidate front foot (docs/math.md section 5).

Everything is vectorised over the candidates; each infeasible candidate keeps its reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import limits
from ..phase.energy import strain_energy_from_curves
from ..geometry.path import ComPath
from ..phase.curves import OK, PhaseCurves, phase_curve, propagate_sigma
from ..phase.transition import STEP_REASONS, Transitions, step_transitions

# Reason codes of the limits (beyond the phase and transition ones).
STEP_WINDOW, LEG_LENGTH, UNILATERAL, FRICTION, NO_STEP = 20, 21, 22, 23, 24
LANDSCAPE_REASONS = dict(STEP_REASONS)
LANDSCAPE_REASONS.update({STEP_WINDOW: "outside the step-length window",
                          LEG_LENGTH: "leg length exceeded during the stance",
                          UNILATERAL: "contact would pull on the ground (negative normal force)",
                          FRICTION: "friction cone exceeded",
                          NO_STEP: "foothold in a no-step zone"})


@dataclass(frozen=True)
class StepModel:
    """How a step is evaluated: phase and transition methods, their resolution, the limits.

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

    def phase_options(self) -> dict:
        if self.phase == "exact":
            return {"nodes": self.nodes, "subdivide": self.subdivide}
        return {"steps": self.perturbation_steps}


@dataclass(frozen=True, eq=False)
class Landscape:
    """S for each candidate front foot; NaN and a reason where infeasible."""

    back: np.ndarray          # (2,) [m]
    feet: np.ndarray          # (B, 2) [m]
    cost: np.ndarray          # (B,) S, NaN where infeasible
    reason: np.ndarray        # (B,) codes, see LANDSCAPE_REASONS
    transitions: Transitions
    back_stance: PhaseCurves = field(repr=False)   # back foot's curve on [p1, x_tp]
    front_stance: PhaseCurves = field(repr=False)  # front foot's curve on [x_tp, p2]

    @property
    def feasible(self) -> np.ndarray:
        return self.reason == OK

    def reasons(self) -> list[str]:
        return [LANDSCAPE_REASONS[int(r)] for r in self.reason]

    def reason_counts(self) -> dict[str, int]:
        codes, counts = np.unique(self.reason, return_counts=True)
        return {LANDSCAPE_REASONS[int(c)]: int(n) for c, n in zip(codes, counts)}


def _stance_excess(curves: PhaseCurves, model: StepModel, slope) -> dict[int, np.ndarray]:
    """Worst excess of each limit over the nodes of one stance (B,)."""
    px, pz = curves.foot[:, 0:1], curves.foot[:, 1:2]
    out = {}
    valid = curves.valid
    worst = lambda e: np.max(np.where(valid, e, -np.inf), axis=1)
    if model.leg_length is not None:
        out[LEG_LENGTH] = worst(limits.leg_length_excess(curves.x, curves.z, px, pz, model.leg_length))
    if model.friction is not None or model.unilateral:
        normal, tangential = limits.contact_force_components(
            curves.x, curves.z, px, pz, curves.zdd, slope[:, None])
        out[UNILATERAL] = worst(limits.unilateral_excess(normal))
        if model.friction is not None:
            out[FRICTION] = worst(limits.friction_excess(normal, tangential, model.friction))
    return out


def cost_landscape(path: ComPath, back, feet, v_back: float, v_front: float,
                   model: StepModel = StepModel(), back_slope: float = 0.0,
                   front_slopes=None, allowed=None) -> Landscape:
    """The strain-energy landscape for a back foot (2,) and candidate front feet (B, 2).

    Parameters
    ----------
    v_back, v_front
        Apex velocities [m/s] over the back and front foot.
    back_slope, front_slopes
        Terrain slopes at the feet (friction cone orientation).
    allowed
        Optional (B,) bool: False marks a candidate in a no-step zone.
    """
    feet = np.atleast_2d(np.asarray(feet, dtype=float))
    back = np.asarray(back, dtype=float).reshape(2)
    B = len(feet)
    opts = model.phase_options()
    tr = step_transitions(path, back, feet, v_back, v_front, method=model.transition,
                          phase=model.phase, **opts)
    reason = tr.reason.copy()
    lo, hi = limits.step_window_excess(back[0], feet[:, 0], *model.step_length)
    reason[(reason == OK) & ((lo > 1e-12) | (hi > 1e-12))] = STEP_WINDOW
    if allowed is not None:
        reason[(reason == OK) & ~np.asarray(allowed, bool)] = NO_STEP
    backs = np.broadcast_to(back, feet.shape)
    # The stance curves end at the transition (the energy's quadrature splits there); an
    # infeasible candidate gets the mid-step instead, its cost is discarded below.
    if model.phase == "exact":   # the σ of the feet and of the transition are known already
        sig_b, sig_f = tr.sigma_back, tr.sigma_front
        sig_tp = np.where(reason == OK, tr.sigma, 0.5 * (sig_b + sig_f))
        c1 = propagate_sigma(path, backs, v_back, sig_b, sig_tp, **opts)
        c2 = propagate_sigma(path, feet, v_front, sig_f, sig_tp, **opts)
    else:
        x_tp = np.where(reason == OK, tr.x, 0.5 * (back[0] + feet[:, 0]))
        c1 = phase_curve(path, backs, v_back, x_tp, method=model.phase, **opts)
        c2 = phase_curve(path, feet, v_front, x_tp, method=model.phase, **opts)
    cost = strain_energy_from_curves(c1, c2, backs[:, 0], feet[:, 0])
    slopes_front = np.zeros(B) if front_slopes is None else np.broadcast_to(front_slopes, (B,))
    excess_back = _stance_excess(c1, model, np.full(B, back_slope))
    excess_front = _stance_excess(c2, model, np.asarray(slopes_front, float))
    for code in (LEG_LENGTH, UNILATERAL, FRICTION):
        if code in excess_back:
            bad = (excess_back[code] > 0) | (excess_front[code] > 0)
            reason[(reason == OK) & bad] = code
    bad_curve = ~(c1.valid.all(axis=1) & c2.valid.all(axis=1))
    first = np.where(c1.reason != OK, c1.reason, c2.reason)
    reason = np.where((reason == OK) & bad_curve, np.where(first != OK, first, 1), reason)
    cost = np.where(reason == OK, cost, np.nan)
    return Landscape(back, feet, cost, reason, tr, c1, c2)
