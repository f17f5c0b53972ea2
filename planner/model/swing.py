"""Swing-foot trajectories: the free foot of a biped from the foothold it leaves to the one it
lands on, clear of the terrain by ``robot.swing_clearance``, on a profile a leg can follow.

A biped alternates legs: while foothold ``F[k]`` is in stance (from its touch-down at step
``k``'s transition to its lift-off at step ``k+1``'s), the other foot travels from ``F[k-1]``
(which lifts off as ``F[k]`` touches down) to ``F[k+1]`` (which touches down as ``F[k]`` lifts
off). Swing ``k`` is that motion, for ``k = 1 .. n-1`` with ``n`` steps. Before the first
transition (F0's stance from the plan's start) and after the last (the last foothold's stance
to the plan's end) the plan does not say where the free foot is: no swing. With double support
a swing runs from the back foot's lift-off (``x_lo``) to the next touchdown (``x_td``).

The profile. With ``u = (t - t0) / (t1 - t0)`` in [0, 1], from ``A = F[k-1]`` to ``B = F[k+1]``,
``D = x_B - x_A``:

* *horizontal*: ``x = x_A + D P(u)`` with ``P(u) = 35 u^4 - 84 u^5 + 70 u^6 - 20 u^7`` the
  minimum-snap ramp (velocity, acceleration and jerk zero at both ends). It moves from the
  first instant but starts slowly (``P ~ 35 u^4``), leaving the foot time to rise before it
  moves far. Its peak speed ``(35/16) D/T`` and acceleration ``(16.8/sqrt 5) D/T^2`` are
  :data:`SPEED_RATIO` = 1.167x and :data:`ACCELERATION_RATIO` = 1.301x those of the
  minimum-jerk profile over the same distance and time (``1.875 D/T``, ``5.77 D/T^2``).
* *vertical*: ``z = chord(x) + H l(u)``, the chord from A to B at the foot's x plus a lift
  ``H`` shaped by ``l(u) = m(min(u, 1 - u) / r)`` with ``m(s) = 10 s^3 - 15 s^4 + 6 s^5`` the
  minimum-jerk ramp (clipped to 1): the foot rises over the first ``r`` (:attr:`Swing.rise`)
  of the swing while it already moves forward, is carried at ``H`` above the chord and comes
  down over the last ``r``. ``r <= 1/2``; at ``1/2`` it is one smooth arch.

Both coordinates are C2 in time (position, velocity and acceleration continuous), at rest at
lift-off and at touch-down (velocity and acceleration zero), and the foot is exactly on its
footholds there.

The clearance. Let ``e(x) = terrain(x) - chord(x)`` and ``d(x)`` the horizontal distance to the
nearer foothold. The foot keeps ``swing_clearance`` above the terrain wherever
``d(x) >= delta`` (:data:`SWING_RELIEF`, 5 mm), that is for ``x`` in
``[x_A + delta, x_B - delta]``; closer to its footholds (the first and last ``delta`` of the
way, while it lifts off and sets down) it only stays above the terrain. That is the only
relaxation. ``H >= H0 = swing_clearance + max(0, max e)`` (:func:`needed_lift`, exact at the
terrain's vertices), so wherever ``l = 1`` the clearance holds exactly, as the polyline's
height above the chord peaks at a vertex. While the foot rises (``l < 1``) the requirement
``H l(u) >= swing_clearance + e(x(u))`` (``>= e(x(u))`` within ``delta``) is enforced on
(:data:`DESIGN_SAMPLES`) instants, at every instant the foot passes over a terrain vertex and at
the two instants it crosses ``d = delta``, with :data:`DESIGN_MARGIN` to spare (the certificate
measures the curve again on its own samples and at every vertex crossing).

The design (:func:`design_lift`) picks ``(H, r)``: for each rise ``r`` of :data:`RISES` the
smallest ``H >= H0`` meeting the requirement, and among those with ``H`` at most
:data:`LIFT_SLACK` ``H0`` (and halfway to the CoM's headroom) the one with the smallest peak
vertical acceleration: a longer rise with a little more lift beats a fast rise. Times do not
enter (the design is in ``u``): the peak vertical acceleration scales as ``1/T^2``.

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

import math
from dataclasses import dataclass

import numpy as np

from .reasons import Reason

#: The minimum-jerk profile's peak speed and acceleration over distance D in time T:
#: ``1.875 D/T`` and ``(10 / sqrt(3)) D/T^2``.
MIN_JERK_SPEED = 1.875
MIN_JERK_ACCELERATION = 10.0 / math.sqrt(3.0)
#: The minimum-snap ramp's peak rate ``P'(1/2) = 35/16`` and second rate
#: ``P''((5 - sqrt 5)/10) = 16.8 / sqrt 5``.
SNAP_SPEED = 35.0 / 16.0
SNAP_ACCELERATION = 16.8 / math.sqrt(5.0)
#: The swing's horizontal peaks over the minimum-jerk profile's: 1.167 and 1.301.
SPEED_RATIO = SNAP_SPEED / MIN_JERK_SPEED
ACCELERATION_RATIO = SNAP_ACCELERATION / MIN_JERK_ACCELERATION
#: Within this horizontal distance of its footholds [m] the swing foot need only stay above the
#: terrain, not ``swing_clearance`` above it (it is lifting off or setting down).
SWING_RELIEF = 0.005
#: The lift may exceed the needed one (:func:`needed_lift`) by this factor for a gentler rise [-].
LIFT_SLACK = 1.5
#: The rises ``r`` (shares of the swing's time over which the foot rises) the design tries [-].
RISES = np.linspace(0.04, 0.5, 24)
#: Instants (uniform in ``u``) at which the design enforces the clearance while the foot rises.
DESIGN_SAMPLES = 1025
#: The design's margin over the clearance while the foot rises [m].
DESIGN_MARGIN = 1e-4
#: Samples of the CoM path over the CoM's x-range during a swing, for the height bound [-].
COM_SAMPLES = 257
#: Samples in ``u`` for a swing's peak vertical acceleration (:meth:`Swing.peaks`).
PEAK_SAMPLES = 4001


def minimum_jerk(s):
    """The minimum-jerk ramp ``10 s^3 - 15 s^4 + 6 s^5`` on [0, 1] (clipped outside)."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def minimum_jerk_rate(s):
    """d/ds of :func:`minimum_jerk`: ``30 s^2 (1 - s)^2`` (0 outside [0, 1])."""
    s = np.asarray(s, float)
    inside = (s >= 0.0) & (s <= 1.0)
    return np.where(inside, 30.0 * s**2 * (1.0 - s) ** 2, 0.0)


def minimum_jerk_rate2(s):
    """d2/ds2 of :func:`minimum_jerk`: ``60 s (1 - s) (1 - 2 s)`` (0 outside [0, 1])."""
    s = np.asarray(s, float)
    inside = (s >= 0.0) & (s <= 1.0)
    return np.where(inside, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s), 0.0)


def minimum_snap(s):
    """The minimum-snap ramp ``35 s^4 - 84 s^5 + 70 s^6 - 20 s^7`` on [0, 1] (clipped)."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    return s**4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s)))


def minimum_snap_rate(s):
    """d/ds of :func:`minimum_snap`: ``140 s^3 (1 - s)^3`` (0 outside [0, 1])."""
    s = np.asarray(s, float)
    inside = (s >= 0.0) & (s <= 1.0)
    return np.where(inside, 140.0 * s**3 * (1.0 - s) ** 3, 0.0)


def minimum_snap_rate2(s):
    """d2/ds2 of :func:`minimum_snap`: ``420 s^2 (1 - s)^2 (1 - 2 s)`` (0 outside [0, 1])."""
    s = np.asarray(s, float)
    inside = (s >= 0.0) & (s <= 1.0)
    return np.where(inside, 420.0 * s**2 * (1.0 - s) ** 2 * (1.0 - 2.0 * s), 0.0)


def lift_shape(u, rise):
    """``l(u) = m(min(u, 1 - u) / rise)`` and its first and second rates in ``u`` (module
    docstring); ``rise`` may be an array broadcasting with ``u``."""
    u = np.asarray(u, float)
    rise = np.asarray(rise, float)
    late = u > 0.5
    s = np.where(late, 1.0 - u, u) / rise
    sign = np.where(late, -1.0, 1.0)
    return (minimum_jerk(s), sign * minimum_jerk_rate(s) / rise,
            minimum_jerk_rate2(s) / rise**2)


def invert_snap(p) -> np.ndarray:
    """``u`` in [0, 1] with ``minimum_snap(u) = p`` (bisection to ~1e-16; ``P`` increases)."""
    p = np.asarray(p, float)
    lo, hi = np.zeros_like(p), np.ones_like(p)
    for _ in range(56):
        mid = 0.5 * (lo + hi)          # in [0, 1]: the ramp's polynomial, unclipped
        below = mid**4 * (35.0 + mid * (-84.0 + mid * (70.0 - 20.0 * mid))) < p
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Swing:
    """One swing of the free foot: from ``start`` (foothold ``foothold - 2``) at ``t0`` to
    ``end`` (foothold ``foothold``) at ``t1`` [m, s], ``lift`` [m] above the chord between them
    once it has risen (over the first ``rise`` of its time; module docstring).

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
    lift: float                    # [m] H: height above the chord once risen
    clearance: float               # [m] the clearance it keeps (robot.swing_clearance)
    top: float                     # [m] highest point of the foot
    headroom: float                # [m] smallest height of the CoM above the chord meanwhile
    reason: int = int(Reason.OK)
    rise: float = 0.5              # [-] share of its time over which it rises (and sets down)

    @property
    def ok(self) -> bool:
        return self.reason == Reason.OK

    @property
    def step(self) -> int:
        """The 1-based step whose front foot it lands on (``steps[foothold - 1]``)."""
        return self.foothold

    def _u(self, t):
        return (np.asarray(t, float) - self.t0) / (self.t1 - self.t0)

    def _state(self, t, order: int):
        u = self._u(t)
        span = np.asarray(self.t1, float) - self.t0
        (xa, za), (xb, zb) = self.start, self.end
        lifts = lift_shape(u, self.rise)
        if order == 0:
            p = minimum_snap(u)
            # (1 - p) a + p b: exactly a at p = 0 and b at p = 1 (the foot on its foothold)
            x = (1.0 - p) * xa + p * xb
            z = (1.0 - p) * za + p * zb + self.lift * lifts[0]
        else:
            rate = (minimum_snap_rate, minimum_snap_rate2)[order - 1](u) / span**order
            x = (xb - xa) * rate
            z = (zb - za) * rate + self.lift * lifts[order] / span**order
        outside = (u < 0.0) | (u > 1.0)
        return np.where(outside, np.nan, x), np.where(outside, np.nan, z)

    def position(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(x, z) [m] of the foot at times ``t`` [s]; NaN outside ``[t0, t1]``."""
        return self._state(t, 0)

    def velocity(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(xd, zd) [m/s] of the foot at times ``t`` [s]; NaN outside ``[t0, t1]``."""
        return self._state(t, 1)

    def acceleration(self, t) -> tuple[np.ndarray, np.ndarray]:
        """(xdd, zdd) [m/s^2] of the foot at times ``t`` [s]; NaN outside ``[t0, t1]``."""
        return self._state(t, 2)

    def peaks(self) -> dict[str, float]:
        """The horizontal peak speed [m/s] and acceleration [m/s^2] of the swing (the
        minimum-snap ramp's, exact), those of the minimum-jerk profile over the same distance
        and time, the peak vertical speed and acceleration (on :data:`PEAK_SAMPLES` instants),
        its lift [m] and rise [-]."""
        d, span = abs(self.end[0] - self.start[0]), self.t1 - self.t0
        t = np.linspace(self.t0, self.t1, PEAK_SAMPLES)
        zd, zdd = self.velocity(t)[1], self.acceleration(t)[1]
        return {"peak_speed": SNAP_SPEED * d / span,
                "peak_acceleration": SNAP_ACCELERATION * d / span**2,
                "min_jerk_speed": MIN_JERK_SPEED * d / span,
                "min_jerk_acceleration": MIN_JERK_ACCELERATION * d / span**2,
                "peak_vertical_speed": float(np.max(np.abs(zd))),
                "peak_vertical_acceleration": float(np.max(np.abs(zdd))),
                "lift": float(self.lift), "rise": float(self.rise)}

    def carry_times(self) -> tuple[float, float]:
        """[s] when the foot has risen to its lift and when it starts down."""
        span = self.t1 - self.t0
        return self.t0 + self.rise * span, self.t1 - self.rise * span


def _chord(start, end, x):
    (xa, za), (xb, zb) = start, end
    return za + (zb - za) * (np.asarray(x, float) - xa) / (xb - xa)


def _vertices_between(terrain, xa: float, xb: float) -> np.ndarray:
    vx = np.asarray(terrain.vertices_x, float)
    return vx[(vx > xa) & (vx < xb)]


def needed_lift(terrain, start, end, clearance: float) -> float:
    """``H0`` [m]: the clearance plus the largest height of the terrain above the chord from
    ``start`` to ``end`` (at the vertices between them and at the ends; exact, see the module
    docstring)."""
    xa, xb = float(start[0]), float(end[0])
    xs = np.concatenate([[xa, xb], _vertices_between(terrain, xa, xb)])
    above = np.asarray(terrain.height(xs), float).reshape(-1) - _chord(start, end, xs)
    return float(clearance + max(0.0, float(above.max())))


def mark_instants(terrain, start, end) -> np.ndarray:
    """The instants ``u`` in (0, 1) the foot passes over the terrain's vertices strictly between
    its footholds and over ``x_A + delta``, ``x_B - delta`` (:data:`SWING_RELIEF`)."""
    xa, xb = float(start[0]), float(end[0])
    d = xb - xa
    marks = list(_vertices_between(terrain, xa, xb))
    if d > 2.0 * SWING_RELIEF:
        marks += [xa + SWING_RELIEF, xb - SWING_RELIEF]
    if not marks:
        return np.zeros(0)
    u = invert_snap((np.asarray(marks, float) - xa) / d)
    return u[(u > 0.0) & (u < 1.0)]


_UNIFORM: dict[str, np.ndarray] = {}


def _uniform():
    """The design's uniform instants and the lift shapes of every rise there (computed once)."""
    if not _UNIFORM:
        u = np.linspace(0.0, 1.0, DESIGN_SAMPLES)[1:-1]
        shape, _rate, rate2 = lift_shape(u[None, :], RISES[:, None])
        _UNIFORM.update(u=u, shape=shape, rate2=rate2, snap2=minimum_snap_rate2(u))
    return _UNIFORM


def design_instants(terrain, start, end) -> np.ndarray:
    """The instants ``u`` in (0, 1) at which :func:`design_lift` enforces the clearance: a
    uniform grid (:data:`DESIGN_SAMPLES`) and :func:`mark_instants`."""
    return np.unique(np.concatenate([_uniform()["u"], mark_instants(terrain, start, end)]))


def lift_requirement(terrain, start, end, clearance: float, u) -> np.ndarray:
    """The height [m] ``H l(u)`` must reach at instants ``u`` (module docstring): clearance plus
    the terrain's height above the chord at the foot's x, plus :data:`DESIGN_MARGIN`; within
    :data:`SWING_RELIEF` of a foothold the terrain's height above the chord only (its margin
    tapering to 0 at the foothold)."""
    (xa, _za), (xb, _zb) = start, end
    x = (1.0 - minimum_snap(u)) * xa + minimum_snap(u) * xb
    e = np.asarray(terrain.height(x), float).reshape(-1) - _chord(start, end, x)
    dist = np.minimum(x - xa, xb - x)
    far = dist >= SWING_RELIEF * (1.0 - 1e-9)      # the instants on the boundary too
    return np.where(far, clearance + e + DESIGN_MARGIN,
                    e + DESIGN_MARGIN * np.clip(dist / SWING_RELIEF, 0.0, 1.0))


def design_lift(terrain, start, end, clearance: float, room: float = math.inf):
    """``(H, rise)`` of the swing from ``start`` to ``end`` (module docstring): among the rises
    of :data:`RISES`, the smallest lift meeting the clearance for each, the gentlest vertical
    motion among those within :data:`LIFT_SLACK` of :func:`needed_lift` (and halfway to the
    CoM's headroom ``room``), else the lowest lift."""
    if not float(end[0]) > float(start[0]):      # no way to go: straight up and down
        return float(clearance), 0.5
    h0 = needed_lift(terrain, start, end, clearance)
    grid, marks = _uniform(), mark_instants(terrain, start, end)
    u = np.concatenate([grid["u"], marks])
    need = lift_requirement(terrain, start, end, clearance, u)
    shape = np.concatenate([grid["shape"], lift_shape(marks[None, :], RISES[:, None])[0]], axis=1)
    active = need > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(active[None, :], need[None, :] / shape, 0.0)
    ratio = np.where(active[None, :] & (shape <= 0.0), np.inf, ratio)
    lifts = np.maximum(h0, ratio.max(axis=1))
    dz = float(end[1]) - float(start[1])
    vertical = np.abs(dz * grid["snap2"][None, :] + lifts[:, None] * grid["rate2"]).max(axis=1)
    cap = max(h0, min(LIFT_SLACK * h0, h0 + 0.5 * (room - h0)))
    fits = lifts <= cap
    i = int(np.argmin(np.where(fits, vertical, np.inf))) if fits.any() else int(np.argmin(lifts))
    return float(lifts[i]), float(RISES[i])


def make_swing(foothold: int, start, end, t0: float, t1: float, terrain, clearance: float,
               room: float = math.inf) -> Swing:
    """The swing from ``start`` at ``t0`` to ``end`` at ``t1`` on its designed lift
    (:func:`design_lift`), its reason from the CoM's headroom ``room``."""
    start = (float(start[0]), float(start[1]))
    end = (float(end[0]), float(end[1]))
    lift, rise = design_lift(terrain, start, end, clearance, room)
    u = np.linspace(0.0, 1.0, PEAK_SAMPLES)
    p = minimum_snap(u)
    top = float(np.max((1.0 - p) * start[1] + p * end[1] + lift * lift_shape(u, rise)[0]))
    reason = Reason.OK if lift < room else Reason.SWING_CLEARANCE
    return Swing(int(foothold), start, end, float(t0), float(t1), lift, float(clearance), top,
                 float(room), int(reason), rise)


def carry_clearance(swing: Swing, terrain) -> float:
    """The smallest height [m] of the foot above the terrain over ``[x_A, x_B]`` once it has
    risen (``l = 1``), exactly: at the terrain's vertices between the footholds and at the ends
    (the height is piecewise linear in x between vertices)."""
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
        # from foothold k-1's lift-off to foothold k+1's touchdown (the instant switch: foothold
        # k's touchdown and lift-off)
        out.append(make_swing(k + 1, start, end, float(contacts[k - 1].liftoff),
                              float(contacts[k + 1].touchdown), terrain, clearance,
                              float(rooms[k - 1])))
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
