"""What the walker's controller follows at each instant: the plan's CoM, its support feet, the
per-leg share of the ground force and the swing foot, read once from the plan.

:class:`WalkerReference` samples ``plan.trajectory(dt)`` once and answers
:meth:`~WalkerReference.at` with a :class:`WalkerTarget`. A plan with double support
(``steps[k].double_support``, the trajectory columns ``stance2, fx1, fz1, fx2, fz2``) is read
as planned. A plan with the instant switch (``gait.double_support: 0``) can be given a double
support by the reference itself, ``double_support=T`` seconds centred on each transition,
capped at :data:`DS_SHARE` of the step before it: both feet are down over
``[T_k - T/2, T_k + T/2]``, the plan's total force is shared as ``(1 - s) F`` on the back leg
and ``s F`` on the front one with ``s`` the smoothstep ``3u^2 - 2u^3`` of the time through the
window, and each swing keeps the plan's footholds and lift but is retimed to fit between the
windows. A planned double support that leaves some swing shorter than :data:`MIN_SWING` is
read the same way (``shortened``): the instant switch at each planned window's middle, the
window capped at :data:`DS_SHARE` of the step. Every swing, planned or retimed, runs on the plan's swing profile (:class:`GentleSwing`).
The CoM reference is the plan's in both cases; only the support and the load share change.

Before the first transition the plan does not say where the free foot (leg 1) is: the walker
starts with it in the air, :data:`START_LIFT` above the middle of F0 and F1, and lowers it onto
F1 with a minimum-jerk motion; when F1's touchdown comes sooner than :data:`START_MIN_AIR` (a
short first step) it starts on F1 instead, both feet down. After the last transition the foot
that lifts off rises by the same height and stays there.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, replace

import numpy as np

from ..model.dynamics import G
from ..results.swing import needed_lift

#: Height [m] of the free foot above F0-F1's midpoint at the start, and of the last swing foot.
START_LIFT = 0.05
#: A synthesised double support takes at most this share of the step before it [-] (short,
#: quick steps keep most of their time for the swing).
DS_SHARE = 0.12
#: The free foot starts on F1 (both feet down) when F1's touchdown comes sooner than this [s].
START_MIN_AIR = 0.15
#: A plan whose planned double support leaves a swing shorter than this [s] has its double
#: supports shortened (:class:`WalkerReference`): 0.05-0.07 s swings of 30 cm, as 0.1 s double
#: supports leave in 0.15 m steps at 1 m/s, are beyond the walker's legs.
MIN_SWING = 0.12
#: Sampling step of the plan's trajectory [s] (linear interpolation between samples).
SAMPLE_DT = 0.001
#: Grid step [s] of the foot paths' tables (:func:`path_state`): on the engine's 1 ms steps, so
#: that a control tick reads a table entry, not an interpolation.
TABLE_DT = 0.001
#: Grid points per table chunk, evaluated in one vectorised call when first needed.
TABLE_CHUNK = 256


def _smoothstep(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def _min_jerk(u):
    """Minimum-jerk ramp, its rate and its second rate in u (clipped to [0, 1])."""
    u = min(1.0, max(0.0, u))
    return (10 * u**3 - 15 * u**4 + 6 * u**5, 30 * u**2 - 60 * u**3 + 30 * u**4,
            60 * u - 180 * u**2 + 120 * u**3)


@dataclass(frozen=True)
class FootPath:
    """A straight minimum-jerk motion of a free foot from ``start`` to ``end`` [m] over
    ``[t0, t1]`` [s] (the start and the end of the plan, where the plan has no swing)."""

    start: tuple[float, float]
    end: tuple[float, float]
    t0: float
    t1: float

    def state(self, t: float):
        span = self.t1 - self.t0
        s, ds, dds = _min_jerk((t - self.t0) / span)
        a, b = np.asarray(self.start), np.asarray(self.end)
        return a + (b - a) * s, (b - a) * ds / span, (b - a) * dds / span**2

    def states(self, ts) -> np.ndarray:
        """:meth:`state` at the instants ``ts`` [s], one row ``(p, v, a)`` (6 numbers) each."""
        span = self.t1 - self.t0
        u = np.clip((np.asarray(ts, float) - self.t0) / span, 0.0, 1.0)[:, None]
        d = np.asarray(self.end, float) - np.asarray(self.start, float)
        s = 10 * u**3 - 15 * u**4 + 6 * u**5
        ds = 30 * u**2 - 60 * u**3 + 30 * u**4
        dds = 60 * u - 180 * u**2 + 120 * u**3
        return np.hstack([np.asarray(self.start, float) + d * s, d * ds / span,
                          d * dds / span**2])


@dataclass(frozen=True)
class GentleSwing:
    """A plan's swing (its footholds, window, lift ``H`` above the chord and rise) on the
    plan's own profile (:class:`planner.model.swing.Swing`: minimum-snap horizontally, within
    1.17x / 1.30x the minimum-jerk peaks, the lift rising while the foot moves), held at its
    ends outside its window; retimed or retargeted swings keep the profile in their new
    window."""

    swing: object

    @property
    def t0(self) -> float:
        return float(self.swing.t0)

    @property
    def t1(self) -> float:
        return float(self.swing.t1)

    def state(self, t: float):
        t = min(self.t1, max(self.t0, float(t)))
        p = np.array([float(v) for v in self.swing.position(t)])
        v = np.array([float(w) for w in self.swing.velocity(t)])
        acc = np.array([float(w) for w in self.swing.acceleration(t)])
        return p, v, acc

    def states(self, ts) -> np.ndarray:
        """:meth:`state` at the instants ``ts`` [s], one row ``(p, v, a)`` (6 numbers) each."""
        t = np.clip(np.asarray(ts, float), self.t0, self.t1)
        sw = self.swing
        return np.stack([*sw.position(t), *sw.velocity(t), *sw.acceleration(t)], axis=1)


def _hermite5(u):
    """The quintic Hermite blends that take (1, 0, 0), (0, 1, 0), (0, 0, 1) (value, rate,
    second rate at u = 0) to (0, 0, 0) at u = 1, with their first and second rates in u."""
    u2, u3, u4, u5 = u * u, u**3, u**4, u**5
    return ((1 - 10 * u3 + 15 * u4 - 6 * u5, -30 * u2 + 60 * u3 - 30 * u4,
             -60 * u + 180 * u2 - 120 * u3),
            (u - 6 * u3 + 8 * u4 - 3 * u5, 1 - 18 * u2 + 32 * u3 - 15 * u4,
             -36 * u + 96 * u2 - 60 * u3),
            (0.5 * (u2 - 3 * u3 + 3 * u4 - u5), 0.5 * (2 * u - 9 * u2 + 12 * u3 - 5 * u4),
             0.5 * (2 - 18 * u + 36 * u2 - 20 * u3)))


@dataclass(frozen=True)
class BlendedPath:
    """A foot path ``path`` plus a correction that starts at ``offset`` (position, velocity,
    acceleration differences [m, m/s, m/s^2]) at ``t0`` and fades to zero with a quintic over
    ``span`` [s]: a swing retargeted mid-air by a replan stays continuous in position,
    velocity and acceleration, and ends as ``path`` does."""

    path: object
    offset: tuple
    t0: float
    span: float

    @property
    def t1(self) -> float:
        return float(self.path.t1)

    def state(self, t: float):
        p, v, a = (np.array(x, float) for x in self.path.state(t))
        u = (t - self.t0) / self.span
        if 0.0 <= u < 1.0:
            T = self.span
            dp, dv, da = self.offset
            (h0, h0d, h0dd), (h1, h1d, h1dd), (h2, h2d, h2dd) = _hermite5(u)
            p = p + dp * h0 + dv * T * h1 + da * T * T * h2
            v = v + dp * h0d / T + dv * h1d + da * T * h2d
            a = a + dp * h0dd / T**2 + dv * h1dd / T + da * h2dd
        return p, v, a

    def states(self, ts) -> np.ndarray:
        """:meth:`state` at the instants ``ts`` [s], one row ``(p, v, a)`` (6 numbers) each."""
        ts = np.asarray(ts, float)
        out = np.array(path_states(self.path, ts), float)
        u = (ts - self.t0) / self.span
        on = (u >= 0.0) & (u < 1.0)
        if np.any(on):
            T, w = self.span, u[on][:, None]
            dp, dv, da = (np.asarray(x, float) for x in self.offset)
            (h0, h0d, h0dd), (h1, h1d, h1dd), (h2, h2d, h2dd) = _hermite5(w)
            out[on, 0:2] += dp * h0 + dv * T * h1 + da * T * T * h2
            out[on, 2:4] += dp * h0d / T + dv * h1d + da * T * h2d
            out[on, 4:6] += dp * h0dd / T**2 + dv * h1dd / T + da * h2dd
        return out


def path_states(path, ts) -> np.ndarray:
    """A foot path's ``(p, v, a)`` rows at the instants ``ts`` [s]: its vectorised
    ``states`` when it has one, else its ``state`` at each instant."""
    if hasattr(path, "states"):
        return path.states(ts)
    return np.array([np.concatenate([np.asarray(x, float) for x in path.state(float(t))])
                     for t in np.asarray(ts, float)]).reshape(-1, 6)


def path_state(path, t: float, tables: dict) -> np.ndarray:
    """A foot path's ``(p, v, a)`` (one row of 6) at ``t`` [s]. At an instant of the grid of
    :data:`TABLE_DT` (the control ticks of the 1 ms engine step) from the path's table:
    ``tables`` keeps them, per path, in chunks of :data:`TABLE_CHUNK` grid points evaluated
    in one :func:`path_states` call when first read. Off the grid (another engine step), the
    path itself at ``t``."""
    x = t / TABLE_DT
    i = round(x)
    if abs(x - i) > 1e-6:
        return path_states(path, np.array([t]))[0]
    entry = tables.get(id(path))
    if entry is None:
        entry = tables[id(path)] = (path, {})
    chunks = entry[1]
    c, j = divmod(i, TABLE_CHUNK)
    rows = chunks.get(c)
    if rows is None:
        grid = (c * TABLE_CHUNK + np.arange(TABLE_CHUNK)) * TABLE_DT
        rows = chunks[c] = path_states(path, grid)
    return rows[j]


def shortest_swing(touchdowns, liftoffs) -> float:
    """[s] the shortest time a foot spends in the air between lifting off foothold k - 2 and
    landing on foothold k (inf: no such swing)."""
    if len(touchdowns) < 3:
        return float("inf")
    return float(np.min(np.asarray(touchdowns)[2:] - np.asarray(liftoffs)[:-2]))


@dataclass(frozen=True)
class WalkerTarget:
    """The reference at one instant.

    ``com, com_vel, com_acc`` (x, z) [m, m/s, m/s^2]; ``support`` the footholds in stance
    (one, or two in double support: back foot first) and ``forces`` the force per unit mass
    [m/s^2] each carries (rows (fx, fz)); ``swing_leg`` the leg in the air (-1: none),
    ``swing_foothold`` the foothold it lands on next (-1: none), ``swing`` its position,
    velocity and acceleration [m, m/s, m/s^2].
    """

    t: float
    com: np.ndarray
    com_vel: np.ndarray
    com_acc: np.ndarray
    support: tuple[int, ...]
    forces: np.ndarray
    swing_leg: int
    swing_foothold: int
    swing: tuple[np.ndarray, np.ndarray, np.ndarray] | None


class WalkerReference:
    """The plan as the walker follows it (module docstring).

    Parameters
    ----------
    plan
        A :class:`~planner.results.plan.Plan`.
    double_support
        [s] a double support the reference inserts at each transition of a plan without one
        (0: none; ignored for a plan with double support).
    """

    def __init__(self, plan, double_support: float = 0.0, *, t0: float = 0.0,
                 first_touchdown: float | None = None):
        traj = plan.trajectory(SAMPLE_DT)
        self.plan = plan
        self.double_support = float(double_support)
        self.footholds = np.asarray(plan.footholds, float)
        self.t = np.asarray(traj.t, float) + t0
        self._t_list = self.t.tolist()
        self.duration = float(traj.duration) + t0
        self._com = np.stack([traj.x, traj.z, traj.xd, traj.zd, traj.xdd, traj.zdd], axis=1)
        self._stance = np.asarray(traj.stance, int)
        planned = getattr(traj, "stance2", None)
        self.planned_double = planned is not None and bool(np.any(np.asarray(planned) >= 0))
        contacts = plan.contacts
        self.touchdowns = np.array([c.touchdown for c in contacts]) + t0   # [s] per foothold
        self.liftoffs = np.array([c.liftoff for c in contacts]) + t0
        if first_touchdown is not None:      # a replanned plan: F0 came down before its start
            self.touchdowns[0] = float(first_touchdown)
        #: a planned double support too long for the swings between (:data:`MIN_SWING`),
        #: read as an instant switch at each window's middle with a synthesised one
        self.shortened = self.planned_double and shortest_swing(
            self.touchdowns, self.liftoffs) < MIN_SWING
        if self.shortened:
            middle = 0.5 * (self.touchdowns[1:] + self.liftoffs[:-1])
            planned_half = 0.5 * (self.liftoffs[:-1] - self.touchdowns[1:])
            self.touchdowns[1:] = self.liftoffs[:-1] = middle
            self.planned_double = False
            steps = np.diff(self.touchdowns, prepend=t0)
            self.halves = np.minimum(np.concatenate([[0.0], planned_half]), DS_SHARE * steps)
            self.halves[0] = 0.0
            self.half = float(np.max(self.halves))
            self.touchdowns[1:] -= self.halves[1:]
            self.liftoffs[:-1] += self.halves[1:]
        elif self.planned_double:
            self._stance2 = np.asarray(planned, int)
            self._legs = np.stack([traj.fx1, traj.fz1, traj.fx2, traj.fz2], axis=1)
            self.half = 0.0
            self.halves = np.zeros(len(self.touchdowns))
        else:
            self.half = 0.5 * float(double_support)
            # per transition k (onto foothold k): at most DS_SHARE of the step before it
            steps = np.diff(self.touchdowns, prepend=t0)
            self.halves = np.minimum(self.half, DS_SHARE * steps)
            self.halves[0] = 0.0
            if self.half > 0:
                self.touchdowns[1:] -= self.halves[1:]
                self.liftoffs[:-1] += self.halves[1:]
        swings = {}
        for s in plan.swings():
            k = int(s.foothold)
            if self.shortened:      # between the shortened windows
                s = replace(s, t0=float(self.liftoffs[k - 2]), t1=float(self.touchdowns[k]))
            else:
                s = replace(s, t0=float(s.t0) + t0 + self.halves[k - 1],
                            t1=float(s.t1) + t0 - self.halves[k])
            swings[int(s.foothold)] = GentleSwing(s)
        self.swings = swings
        f0, f1 = self.footholds[0], self.footholds[min(1, len(self.footholds) - 1)]
        mid = (0.5 * (f0[0] + f1[0]), 0.5 * (f0[1] + f1[1]) + START_LIFT)
        #: whether the walker starts with both feet down (F1's touchdown too soon to lower
        #: the free foot onto it gently)
        self.start_on_both = (first_touchdown is None
                              and float(self.touchdowns[1]) - t0 < START_MIN_AIR)
        if self.start_on_both:
            mid = (float(f1[0]), float(f1[1]))
            self.touchdowns[1] = t0
        self.first = FootPath(mid, (float(f1[0]), float(f1[1])), t0,
                              max(float(self.touchdowns[1]), t0 + 1e-9))
        n = len(self.footholds) - 1
        back = self.footholds[n - 1]
        t_lift = float(self.liftoffs[n - 1])
        self.last = FootPath((float(back[0]), float(back[1])),
                             (float(back[0]), float(back[1]) + START_LIFT),
                             t_lift, t_lift + 0.2)

    # -- the support at time t ------------------------------------------------------------
    def support_at(self, t: float) -> tuple[int, ...]:
        """The footholds in stance at ``t`` [s] (back first), from the touchdowns and
        lift-offs."""
        windows = self.__dict__.get("_windows")
        if windows is None or windows[0] is not self.touchdowns or windows[1] is not \
                self.liftoffs:
            downs, ups = self.touchdowns.tolist(), self.liftoffs.tolist()
            ordered = downs == sorted(downs) and ups == sorted(ups)
            windows = self._windows = (self.touchdowns, self.liftoffs, ordered, downs,
                                       [u - 1e-12 for u in ups], list(zip(downs, ups)))
        if windows[2]:      # both in order: the footholds down are one run of indices
            on = range(bisect.bisect_right(windows[4], t), bisect.bisect_right(windows[3],
                                                                               t + 1e-12))
        else:
            on = [k for k, (down, up) in enumerate(windows[5])
                  if down <= t + 1e-12 and t < up - 1e-12]
        if not on:                # the plan's end: the last foothold
            return (len(self.footholds) - 1 if t >= self.duration else 0,)
        return tuple(on[-2:])

    def _interp(self, t: float) -> np.ndarray:
        ts = self._t_list
        t = min(ts[-1], max(ts[0], t))
        i = min(max(bisect.bisect_right(ts, t) - 1, 0), len(ts) - 2)
        u = (t - ts[i]) / (ts[i + 1] - ts[i])
        if u < 1e-9:            # on a sample (a control tick on the 1 ms grid)
            return self._com[i]
        return (1.0 - u) * self._com[i] + u * self._com[i + 1]

    def at(self, t: float) -> WalkerTarget:
        """The :class:`WalkerTarget` at ``t`` [s] from the plan's start."""
        c = self._interp(t)
        _x, _z, _xd, _zd, fx, fz = c.tolist()
        fz += G                                  # the plan's total force per unit mass
        support = self.support_at(t)
        if len(support) == 2:
            if self.planned_double:
                i = min(max(bisect.bisect_right(self._t_list, t) - 1, 0), len(self.t) - 1)
                forces = self._legs[i].reshape(2, 2)
            else:
                k = support[1]
                span = 2.0 * float(self.halves[k])
                # no window (both feet down at the start, no double support): the front foot
                if span > 0:
                    u = min(1.0, max(0.0, (t - float(self.touchdowns[k])) / span))
                    s = u * u * (3.0 - 2.0 * u)      # _smoothstep
                else:
                    s = 1.0
                forces = np.array(((1.0 - s) * fx, (1.0 - s) * fz, s * fx, s * fz)).reshape(2, 2)
        else:
            forces = np.array(((fx, fz),))
        swing_leg, target, state = -1, -1, None
        n = len(self.footholds) - 1
        if len(support) == 1:
            k = support[0]
            path = None
            if k + 1 <= n and k + 1 in self.swings:
                target, path = k + 1, self.swings[k + 1]
            elif k == 0 and n >= 1:
                target, path = 1, self.first
            elif k == n:
                path = self.last
            if path is not None:
                tables = self.__dict__.get("_tables")
                if tables is None:
                    tables = self._tables = {}
                row = path_state(path, t, tables)
                state = (row[0:2], row[2:4], row[4:6])
                swing_leg = (k + 1) % 2
        return WalkerTarget(t, c[0:2], c[2:4], c[4:6], support, forces, swing_leg, target,
                            state)


#: A retargeted swing blends into its new path over this share of its remaining time [-].
BLEND_SHARE = 0.6


def splice_walker(old: WalkerReference, plan, from_foothold: int, t_now: float,
                  time_to_apex: float) -> WalkerReference:
    """``old`` before ``t_now``, then ``plan`` (replanned from foothold ``from_foothold``, its
    apex over that foothold at ``t_now + time_to_apex``), indexed by the run's footholds.

    What is already on the ground stays: the touchdowns and lift-offs before ``from_foothold``
    and its touchdown are ``old``'s, the rest the new plan's (with the double support
    synthesised as ``old``'s was, the first transition's share from the real step). The swing
    in the air (onto ``from_foothold + 1``) keeps its start and lift, lands on the new
    foothold at the new touchdown (or the old one if that is later), and is blended
    (:class:`BlendedPath`) from where the old reference had it at ``t_now``: no reference
    jump."""
    f = int(from_foothold)
    t0 = float(t_now + time_to_apex)
    raw = float(old.touchdowns[f] + old.halves[f])     # F_f's touchdown before the DS shift
    new = WalkerReference(plan, old.double_support, t0=t0, first_touchdown=raw)
    out = object.__new__(WalkerReference)
    out.__dict__.update(new.__dict__)
    out.footholds = np.vstack([old.footholds[:f], new.footholds])
    keep_old, keep_new = old.t < t_now, new.t >= t_now
    out.t = np.concatenate([old.t[keep_old], new.t[keep_new]])
    out._t_list = out.t.tolist()
    out._com = np.vstack([old._com[keep_old], new._com[keep_new]])

    def shifted(a):
        return np.where(a >= 0, a + f, a)

    out._stance = np.concatenate([old._stance[keep_old], shifted(new._stance[keep_new])])
    if out.planned_double and old.planned_double:
        out._stance2 = np.concatenate([old._stance2[keep_old], shifted(new._stance2[keep_new])])
        out._legs = np.vstack([old._legs[keep_old], new._legs[keep_new]])
    out.touchdowns = np.concatenate([old.touchdowns[:f + 1], new.touchdowns[1:]])
    out.liftoffs = np.concatenate([old.liftoffs[:f], new.liftoffs])
    out.halves = np.concatenate([old.halves[:f + 1], new.halves[1:]])
    out.start_on_both, out.first = old.start_on_both, old.first
    swings = {k: s for k, s in old.swings.items() if k <= f}
    swings.update({k + f: s for k, s in new.swings.items()})
    # the swing onto F_{f+1}: the old one retargeted, blended from the old reference's state
    end = tuple(map(float, out.footholds[f + 1])) if f + 1 < len(out.footholds) else None
    if end is not None:
        # a swing in the air lands no sooner than it was to: a replan late in a short step
        # would otherwise leave it no time to get down (the foot then lands late)
        t1 = float(out.touchdowns[f + 1])
        if f + 1 < len(old.touchdowns) and old.touchdowns[f + 1] > t_now:
            t1 = max(t1, float(old.touchdowns[f + 1]))
        out.touchdowns[f + 1] = t1
        before = old.swings.get(f + 1)
        while isinstance(before, BlendedPath):      # a swing retargeted before
            before = before.path
        if before is not None:
            s = before.swing
            lift = max(float(s.lift), needed_lift(plan.problem.terrain, s.start, end,
                                                  float(s.clearance)))
            path = GentleSwing(replace(s, end=end, t1=t1, lift=lift))
        else:       # still the first swing onto F1
            first = old.first
            while isinstance(first, BlendedPath):
                first = first.path
            path = FootPath(first.start, end, first.t0, max(t1, first.t0 + 1e-9))
        prior = old.swings.get(f + 1, old.first if f == 0 else None)
        if prior is not None and t1 > t_now:
            was = prior.state(t_now)
            now = path.state(t_now)
            offset = tuple(np.asarray(a, float) - np.asarray(b, float) for a, b in zip(was, now))
            path = BlendedPath(path, offset, float(t_now), BLEND_SHARE * (t1 - t_now))
        if f == 0:
            out.first = path
        else:
            swings[f + 1] = path
    out.swings = swings
    return out
