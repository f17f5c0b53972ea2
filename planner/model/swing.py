"""Swing-foot trajectories: the free foot of a biped from the foothold it leaves to the one it
lands on, clear of the terrain by ``robot.swing_clearance``.

A biped alternates legs: while foothold ``F[k]`` is in stance (from its touch-down at step
``k``'s transition to its lift-off at step ``k+1``'s), the other foot travels from ``F[k-1]``
(which lifts off as ``F[k]`` touches down) to ``F[k+1]`` (which touches down as ``F[k]`` lifts
off). Swing ``k`` is that motion, for ``k = 1 .. n-1`` with ``n`` steps. Before the first
transition (F0's stance from the plan's start) and after the last (the last foothold's stance
to the plan's end) the plan does not say where the free foot is: no swing.

The family. With ``u = (t - t0) / (t1 - t0)`` in [0, 1], ``m(s) = 10 s^3 - 15 s^4 + 6 s^5`` the
minimum-jerk ramp (``m(0) = 0``, ``m(1) = 1``, zero velocity and acceleration at both ends) and
``a`` = :data:`LIFT_FRACTION`:

* *lift*, ``u`` in [0, a]: the foot rises straight up from ``A = F[k-1]`` by ``H``:
  ``x = x_A``, ``z = z_A + H m(u / a)``;
* *carry*, ``u`` in [a, 1 - a]: it moves parallel to the chord from A to B at height ``H`` above
  it: ``x = x_A + (x_B - x_A) m((u - a) / (1 - 2a))``, ``z = chord(x) + H``;
* *lowering*, ``u`` in [1 - a, 1]: straight down onto ``B = F[k+1]``: ``x = x_B``,
  ``z = z_B + H m((1 - u) / a)``.

Each coordinate is a C2 function of time (position, velocity and acceleration continuous; the
velocity is zero at lift-off, at touch-down and where the lift and the carry meet).

The lift ``H`` is exact. The terrain is a polyline, so ``terrain(x) - chord(x)`` is piecewise
linear in ``x`` with kinks only at the terrain's vertices, and its largest value over
``[x_A, x_B]`` is at a vertex inside or at an end (where it is 0, the footholds being on the
terrain). ``H = swing_clearance + max(0, max over those vertices of terrain - chord)``. During the
carry the foot's height over the ground is ``H - (terrain(x) - chord(x))``, which is therefore at
least ``swing_clearance`` at every ``x`` of ``[x_A, x_B]``; during the lift and the lowering the
foot is directly above its own foothold (``x = x_A`` or ``x_B``), never strictly between them.
So the foot keeps ``swing_clearance`` above the terrain everywhere strictly between the footholds,
with no sampling involved (:func:`carry_clearance` gives the exact smallest height; the
certificate measures the curve again on samples and at every vertex crossing).

The bound. The lift must stay below the CoM: ``H`` must be less than the CoM's height above the
same chord, ``g(x) - chord(x)``, wherever the CoM is during the swing (its x-range runs from the
transition where ``F[k]`` touches down to the one where it lifts off, strictly between ``x_A``
and ``x_B``; the path is sampled at :data:`COM_SAMPLES` points there). Then the swing foot, which
never rises more than ``H`` above the chord, stays below the CoM measured from the ground line
between its footholds: it never rises to the hip. (The bound is relative to the chord, as the
stance model is relative to the ground: on a steep ramp a foothold may lie above the CoM.) A
swing that needs more lift than that fails with
:attr:`planner.model.reasons.Reason.SWING_CLEARANCE`.

The rule is part of the model: the plan draws its swings with it and the certificate
(:mod:`planner.certify.schedule`) measures them again from the document's footholds and times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .reasons import Reason

#: Fraction of the swing's time spent lifting the foot (the same again lowering it) [-]: the
#: carry takes the rest, ``1 - 2a`` of it, so its peak horizontal speed and acceleration are
#: ``1/(1 - 2a)`` and ``1/(1 - 2a)^2`` those of the minimum-jerk profile over the whole swing
#: (2.0x and 4.0x at 0.25). The foot must rise before it moves to keep its clearance everywhere
#: strictly between the footholds, so a smaller fraction (0.09 would give 1.22x and 1.49x)
#: moves the load into the vertical lift, ``5.77 H / (a T)^2``: thousands of m/s^2 on a 0.1 s
#: swing, which the simulated point robot does not follow (docs/double_support.md).
LIFT_FRACTION = 0.25
#: The minimum-jerk profile's peak speed and acceleration over distance D in time T:
#: ``1.875 D/T`` and ``(10 / sqrt(3)) D/T^2``.
MIN_JERK_SPEED = 1.875
MIN_JERK_ACCELERATION = 10.0 / np.sqrt(3.0)
#: Samples of the CoM path over the CoM's x-range during a swing, for the height bound [-].
COM_SAMPLES = 257


def minimum_jerk(s):
    """The minimum-jerk ramp ``10 s^3 - 15 s^4 + 6 s^5`` on [0, 1] (clipped outside)."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def minimum_jerk_rate(s):
    """d/ds of :func:`minimum_jerk`: ``30 s^2 (1 - s)^2`` (0 outside [0, 1])."""
    s = np.asarray(s, float)
    inside = (s >= 0.0) & (s <= 1.0)
    return np.where(inside, 30.0 * s**2 * (1.0 - s) ** 2, 0.0)


@dataclass(frozen=True)
class Swing:
    """One swing of the free foot: from ``start`` (foothold ``foothold - 2``) at ``t0`` to
    ``end`` (foothold ``foothold``) at ``t1`` [m, s], ``lift`` [m] above the chord between them.

    ``clearance`` is the height it was designed to keep [m] (``robot.swing_clearance``),
    ``top`` its highest point [m], ``headroom`` the CoM's smallest height above the chord during
    it [m] (the bound on ``lift``) and ``reason`` :attr:`Reason.OK <planner.model.reasons.Reason.OK>` or
    :attr:`Reason.SWING_CLEARANCE <planner.model.reasons.Reason.SWING_CLEARANCE>`.
    """

    foothold: int                  # the foothold it lands on (index in plan.footholds)
    start: tuple[float, float]     # [m] the foothold it leaves
    end: tuple[float, float]       # [m] the foothold it lands on
    t0: float                      # [s] lift-off
    t1: float                      # [s] touch-down
    lift: float                    # [m] H: height above the chord during the carry
    clearance: float               # [m] the clearance it keeps (robot.swing_clearance)
    top: float                     # [m] highest point of the foot
    headroom: float                # [m] smallest height of the CoM above the chord meanwhile
    reason: int = int(Reason.OK)

    @property
    def ok(self) -> bool:
        return self.reason == Reason.OK

    @property
    def step(self) -> int:
        """The 1-based step whose front foot it lands on (``steps[foothold - 1]``)."""
        return self.foothold

    def _u(self, t):
        return (np.asarray(t, float) - self.t0) / (self.t1 - self.t0)

    def position(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(x, z) [m] of the foot at times ``t`` [s]; NaN outside ``[t0, t1]``."""
        u = self._u(t)
        a = LIFT_FRACTION
        (xa, za), (xb, zb) = self.start, self.end
        carry = minimum_jerk((u - a) / (1.0 - 2.0 * a))
        up = np.where(u <= 0.5, minimum_jerk(u / a), minimum_jerk((1.0 - u) / a))
        # (1 - c) a + c b: exactly a at c = 0 and b at c = 1 (the foot above its foothold)
        x = (1.0 - carry) * xa + carry * xb
        z = (1.0 - carry) * za + carry * zb + self.lift * up
        outside = (u < 0.0) | (u > 1.0)
        return np.where(outside, np.nan, x), np.where(outside, np.nan, z)

    def velocity(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(xd, zd) [m/s] of the foot at times ``t`` [s]; NaN outside ``[t0, t1]``."""
        u = self._u(t)
        a, span = LIFT_FRACTION, self.t1 - self.t0
        (xa, za), (xb, zb) = self.start, self.end
        carry = minimum_jerk_rate((u - a) / (1.0 - 2.0 * a)) / ((1.0 - 2.0 * a) * span)
        up = np.where(u <= 0.5, minimum_jerk_rate(u / a), -minimum_jerk_rate((1.0 - u) / a))
        xd = (xb - xa) * carry
        zd = (zb - za) * carry + self.lift * up / (a * span)
        outside = (u < 0.0) | (u > 1.0)
        return np.where(outside, np.nan, xd), np.where(outside, np.nan, zd)

    def peaks(self) -> dict[str, float]:
        """The horizontal peak speed [m/s] and acceleration [m/s^2] of the swing, and those of
        the minimum-jerk profile over the same distance and time (the carry is minimum-jerk
        over ``1 - 2a`` of the time: exact, no sampling)."""
        d, span = abs(self.end[0] - self.start[0]), self.t1 - self.t0
        carry = (1.0 - 2.0 * LIFT_FRACTION) * span
        return {"peak_speed": MIN_JERK_SPEED * d / carry,
                "peak_acceleration": MIN_JERK_ACCELERATION * d / carry**2,
                "min_jerk_speed": MIN_JERK_SPEED * d / span,
                "min_jerk_acceleration": MIN_JERK_ACCELERATION * d / span**2}

    def carry_times(self) -> tuple[float, float]:
        """[s] when the carry starts and ends (the foot leaves ``x_A``, reaches ``x_B``)."""
        span = self.t1 - self.t0
        return self.t0 + LIFT_FRACTION * span, self.t1 - LIFT_FRACTION * span


def _chord(start, end, x):
    (xa, za), (xb, zb) = start, end
    return za + (zb - za) * (np.asarray(x, float) - xa) / (xb - xa)


def _vertices_between(terrain, xa: float, xb: float) -> np.ndarray:
    vx = np.asarray(terrain.vertices_x, float)
    return vx[(vx > xa) & (vx < xb)]


def needed_lift(terrain, start, end, clearance: float) -> float:
    """``H`` [m]: the clearance plus the largest height of the terrain above the chord from
    ``start`` to ``end`` (at the vertices between them and at the ends; exact, see the module
    docstring)."""
    xa, xb = float(start[0]), float(end[0])
    xs = np.concatenate([[xa, xb], _vertices_between(terrain, xa, xb)])
    above = np.asarray(terrain.height(xs), float).reshape(-1) - _chord(start, end, xs)
    return float(clearance + max(0.0, float(above.max())))


def carry_clearance(swing: Swing, terrain) -> float:
    """The smallest height [m] of the foot above the terrain over ``[x_A, x_B]`` during the carry,
    exactly: at the terrain's vertices between the footholds and at the ends (the height is
    piecewise linear in x between vertices)."""
    xa, xb = swing.start[0], swing.end[0]
    xs = np.concatenate([[xa, xb], _vertices_between(terrain, xa, xb)])
    heights = _chord(swing.start, swing.end, xs) + swing.lift
    return float(np.min(heights - np.asarray(terrain.height(xs), float).reshape(-1)))


def headrooms(path, starts, ends, x0, x1) -> np.ndarray:
    """The smallest height [m] of the CoM path above the chord from ``starts[i]`` to ``ends[i]``
    (footholds, (swings, 2) [m]) over the CoM's x-range ``[x0[i], x1[i]]`` (:data:`COM_SAMPLES`
    samples), for every swing ``i`` at once: (swings,), the path evaluated once on a (swings,
    samples) grid."""
    bounds = np.array([np.asarray(x0, float), np.asarray(x1, float)])
    x = np.linspace(bounds.min(axis=0), bounds.max(axis=0), COM_SAMPLES, axis=1)
    start = np.asarray(starts, float).T[..., None]              # (x, z) of each, (2, swings, 1)
    end = np.asarray(ends, float).T[..., None]
    return np.min(np.asarray(path.height(x), float) - _chord(start, end, x), axis=1)


def plan_swings(footholds, contacts, transitions_x, terrain, path, clearance: float,
                touchdowns_x=None) -> tuple[Swing, ...]:
    """Every swing of a plan (module docstring): swing ``k`` lands on foothold ``k + 1``, leaving
    foothold ``k - 1`` while foothold ``k`` is in stance, for ``k = 1 .. n-1``.

    Parameters
    ----------
    footholds
        (n+1, 2) [m], F0 first.
    contacts
        The contact schedule (one per foothold, with ``touchdown`` and ``liftoff`` [s]): the
        swing of foothold ``k + 1`` spans foothold ``k``'s ``touchdown`` to ``liftoff``.
    transitions_x
        (n,) [m] the steps' transition x, where the back foot lifts off (the CoM's x-range
        during each swing starts there).
    touchdowns_x
        (n,) [m] the steps' front-foot touchdown x (with a double support before the
        transition; None: the transitions, the instant switch): each swing ends there.
    terrain, path
        The problem's terrain (vertices, heights) and the CoM path.
    clearance
        ``robot.swing_clearance`` [m].
    """
    feet = np.asarray(footholds, float)
    if len(feet) < 3:
        return ()
    xs = np.asarray(transitions_x, float)
    xt = xs if touchdowns_x is None else np.asarray(touchdowns_x, float)
    rooms = headrooms(path, feet[:-2], feet[2:], xs[:len(feet) - 2], xt[1:len(feet) - 1])
    out = []
    for k in range(1, len(feet) - 1):
        start = (float(feet[k - 1, 0]), float(feet[k - 1, 1]))
        end = (float(feet[k + 1, 0]), float(feet[k + 1, 1]))
        lift = needed_lift(terrain, start, end, clearance)
        top = max(start[1], end[1]) + lift
        room = float(rooms[k - 1])
        reason = Reason.OK if lift < room else Reason.SWING_CLEARANCE
        # from foothold k-1's lift-off to foothold k+1's touchdown (the instant switch: foothold
        # k's touchdown and lift-off)
        out.append(Swing(k + 1, start, end, float(contacts[k - 1].liftoff),
                         float(contacts[k + 1].touchdown), lift,
                         float(clearance), top, room, int(reason)))
    return tuple(out)


def swing_failures(swings) -> list[str]:
    """One line per swing that fails its bound: the step it lands, the lift it needs and the
    CoM's headroom it must stay below."""
    lines = []
    for s in swings:
        if not s.ok:
            lines.append(f"steps[{s.foothold - 1}]: {Reason(s.reason).message}: the foot must rise "
                         f"{s.lift:.4f} m above the chord between its footholds, the CoM comes "
                         f"down to {s.headroom:.4f} m above it; {Reason(s.reason).hint}")
    return lines
