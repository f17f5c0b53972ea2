"""The reference a controller tracks: the plan sampled in time once (``plan.trajectory(dt)``)
and answered at any time by :meth:`Reference.at`, a :class:`RefState`.

Between samples the CoM state is interpolated linearly (its error is ``a dt^2 / 8``, 5e-6 m at
``dt = 2 ms``); the accelerations, forces, stance feet and swing foot are interpolated within a
stance and taken from the left sample across a change of stance (at a transition the force
jumps; the sample at a transition time belongs to the stance beginning there).

The swing foot. The plan's swings (``plan.swings()``) cover every foothold's stance but the
first's and the last's. Before the first transition the free leg (leg 1) is brought to F1 on a
swing of the same family from F0, timed so that at time 0 (the apex, where the legs pass each
other) it has risen to its lift (a quarter of its time, :data:`FIRST_SHARE`, at least its
rise); after the last transition the leg that lifts off rises by ``robot.swing_clearance``
straight over its foothold and stays there. Swing velocities and accelerations are the
swings' own (:meth:`planner.results.swing.Swing.velocity`, ``acceleration``: the feed-forward
of the swing leg's servo).

Plans with double support (trajectory columns ``stance2, foot2_x, foot2_z, fx1, fz1, fx2,
fz2``) fill the second stance; other plans have ``stance2 = -1`` and the whole force on the
stance foot.

Phase indexing. The plan is a function of x as much as of time (its CoM moves forward): the
reference also answers "the plan where the CoM is" (:meth:`Reference.at_x`, the sample time
whose planned x is the measured one, :meth:`Reference.plan_time`), and its contact schedule by
x (:meth:`Reference.planned_support`: foothold ``k`` is down from ``x_touch[k]``, the front
foot's touchdown of step ``k - 1``, to ``x_lift[k]``, its lift-off at step ``k``'s transition).
A phase-indexed controller sets the reference's :class:`PhaseClock` to the measured CoM x at
each control; from then on :meth:`Reference.at` of an engine time answers the plan at that x
(the reference in effect), :attr:`Reference.duration` is the engine time at which the CoM, at
the plan's pace from where it is, reaches the plan's end, and :func:`splice` places a replanned
plan in the reference's own (plan) time. A reference whose clock is never set answers by time.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from dataclasses import dataclass, replace

import numpy as np

from ..results.swing import Swing, make_swing

#: Sampling step of the reference [s] (the run loop's default).
REFERENCE_DT = 0.002
#: Share of the first swing (F0 to F1) gone at time 0 [-]: at least its rise, so the foot is up.
FIRST_SHARE = 0.25
#: Share of the last lift-off's rise in the time from it to the plan's end [-].
LAST_RISE = 0.25
#: Video frame rate [1/s] (the run loop keeps the states drawn in sim.mp4 at this rate).
FRAME_RATE = 30.0

#: Columns of the continuous table, in order.
COLUMNS = ("t", "x", "z", "xd", "zd", "xdd", "zdd", "fx1", "fz1", "fx2", "fz2", "foot_x", "foot_z",
           "foot2_x", "foot2_z", "swing_x", "swing_z", "swing_xd", "swing_zd", "swing_xdd",
           "swing_zdd")
#: Columns of the discrete table: stance foothold, second stance foothold (-1 in single
#: support), the foothold the swing foot lands on (-1: no swing).
DISCRETE = ("stance", "stance2", "swing_to")
_STATE = 5   # t, x, z, xd, zd: interpolated across a change of stance too


@dataclass(frozen=True, slots=True)
class RefState:
    """The reference at one time (SI units; forces per unit mass, legs 1 and 2 of the stance).

    ``stance`` is the stance foothold (index in the plan's footholds), ``stance2`` the second
    one in double support (else -1), ``foot``/``foot2`` their positions, ``fx1, fz1`` and
    ``fx2, fz2`` the ground reaction force per unit mass on each ([m/s^2]; the second 0 in
    single support). ``swing_leg`` is the leg that swings (0 or 1, -1: none), ``swing_to`` the
    foothold it lands on, ``swing_pos, swing_vel, swing_acc`` its motion (NaN without a swing).
    """

    t: float
    x: float
    z: float
    xd: float
    zd: float
    xdd: float
    zdd: float
    stance: int
    stance2: int
    foot: tuple[float, float]
    foot2: tuple[float, float]
    fx1: float
    fz1: float
    fx2: float
    fz2: float
    swing_leg: int
    swing_to: int
    swing_pos: tuple[float, float]
    swing_vel: tuple[float, float]
    swing_acc: tuple[float, float]


#: A swing shorter than this [s] lifts off earlier, in the double support before it
#: (:func:`early_lifts`), which keeps at least MIN_DS_FRACTION of its duration [-].
MIN_SWING_TIME = 0.06
MIN_DS_FRACTION = 0.25
#: A run under a phase clock lasts at most this many times the plan's duration, plus
#: :data:`LATE_SECONDS` (a CoM that crawls ends the run, stopped short) [-].
MAX_STRETCH = 2.0
LATE_SECONDS = 1.0


class PhaseClock:
    """The measured CoM x at the last control, at engine time ``t`` (None: never set: the
    reference answers by time). Shared by a reference and the ones spliced from it."""

    __slots__ = ("t", "x")

    def __init__(self) -> None:
        self.t, self.x = None, math.nan

    def set(self, t: float, x: float) -> None:
        self.t, self.x = float(t), float(x)


class Reference:
    """A plan in time, answered at any time by :meth:`at` (module docstring).

    Parameters
    ----------
    table
        (samples, len(COLUMNS)) continuous columns.
    discrete
        (samples, len(DISCRETE)) integer columns.
    footholds
        (n+1, 2) the footholds the indices refer to [m].
    apex_times
        [s] when the CoM passes over each foothold (the plan's apexes).
    x_touch, x_lift
        [m] where each foothold touches down and lifts off (-inf, +inf at the ends; default:
        from the discrete table's first and last samples on it).
    clock
        The :class:`PhaseClock` (a new one by default).
    profile
        The double-support load-share profile of the plan.
    """

    def __init__(self, table: np.ndarray, discrete: np.ndarray, footholds: np.ndarray,
                 apex_times: np.ndarray, x_touch=None, x_lift=None, clock=None,
                 profile: str = "smoothstep", x_lift_plan=None, x_touch_plan=None) -> None:
        self.table = np.ascontiguousarray(table, float)
        self.discrete = np.ascontiguousarray(discrete, int)
        self.footholds = np.asarray(footholds, float)
        self.apex_times = np.asarray(apex_times, float)
        self._t = self.table[:, 0].tolist()
        self._rows = self.table.tolist()
        self._disc = self.discrete.tolist()
        first = {}
        for t, (k, k2, _swing) in zip(self._t, self._disc):
            for j in (k, k2):
                if j >= 0 and j not in first:
                    first[j] = t
        self._touchdowns = first
        self._last = None
        self.clock = PhaseClock() if clock is None else clock
        self.profile = profile
        n = len(self.footholds)
        if x_touch is None or x_lift is None:
            xs = self.table[:, 1]
            on = [(self.discrete[:, 0] == k) | (self.discrete[:, 1] == k) for k in range(n)]
            x_touch = [xs[m][0] if m.any() else math.inf for m in on]
            x_lift = [xs[m][-1] if m.any() else -math.inf for m in on]
            x_touch[0], x_lift[-1] = -math.inf, math.inf
        self.x_touch = np.asarray(x_touch, float)
        self.x_lift = np.asarray(x_lift, float)
        #: [m] the planned lift-offs and touchdowns (x_lift is earlier where a swing lifts
        #: off early, x_touch[1] -inf where F1 is down from the start: :func:`early_lifts`)
        self.x_lift_plan = self.x_lift if x_lift_plan is None else np.asarray(x_lift_plan, float)
        self.x_touch_plan = (self.x_touch if x_touch_plan is None
                             else np.asarray(x_touch_plan, float))
        self._contact_lists = (self.x_touch.tolist(), self.x_lift.tolist())
        self._support_table = None
        # the planned x by sample, forced non-decreasing for the search
        self._x = np.maximum.accumulate(self.table[:, 1]).tolist()
        self._phase = (math.nan, 0.0)

    @property
    def end_time(self) -> float:
        """[s] the reference's own time of its last sample (the apex over the last foothold)."""
        return self._t[-1]

    @property
    def duration(self) -> float:
        """[s] when the run following this reference ends: its last sample's time; under a
        set phase clock, the engine time at which the CoM reaches the plan's end at the plan's
        pace from where it is (at most :data:`MAX_STRETCH` times the plan plus
        :data:`LATE_SECONDS`)."""
        end = self._t[-1]
        clock = self.clock
        if clock.t is None:
            return end
        left = end - self.plan_time(clock.x)
        return min(clock.t + left, MAX_STRETCH * (end - self._t[0]) + self._t[0] + LATE_SECONDS)

    def plan_time(self, x: float) -> float:
        """[s] the reference's own time at which its CoM is at ``x`` (its ends outside)."""
        xs, ts = self._x, self._t
        i = bisect.bisect_right(xs, x) - 1
        if i < 0:
            return ts[0]
        if i >= len(xs) - 1:
            return ts[-1]
        span = xs[i + 1] - xs[i]
        a = 0.0 if span <= 0.0 else (x - xs[i]) / span
        return ts[i] + a * (ts[i + 1] - ts[i])

    def phase(self, t: float) -> float:
        """[s] the reference's own time in effect at engine time ``t``: ``t`` itself while the
        clock is not set; else the plan's time at the clock's x, advanced by ``t - clock.t``."""
        clock = self.clock
        if clock.t is None:
            return t
        x, tau = self._phase
        if x != clock.x:
            tau = self.plan_time(clock.x)
            self._phase = (clock.x, tau)
        return tau + (t - clock.t)

    def at_x(self, x: float) -> "RefState":
        """The plan where its CoM is at ``x`` [m]."""
        return self.at_time(self.plan_time(x))

    def planned_support(self, x: float) -> tuple[int, ...]:
        """The footholds planned on the ground at CoM position ``x`` (one, or two in double
        support), by ``x_touch <= x < x_lift``; the last foothold past the end.

        The answer changes only at the finite values of ``x_touch`` and ``x_lift``: it is
        looked up (a bisection) in a table of the answers on the intervals between them,
        each the rule's at the interval's left end (where the comparisons are the same)."""
        table = self._support_table
        if table is None:
            touch, lift = self._contact_lists
            cuts = sorted({v for v in touch + lift if math.isfinite(v)})
            table = self._support_table = (
                cuts, [self._support_rule(a) for a in [-math.inf] + cuts])
        if x != x:                                   # NaN: the rule itself
            return self._support_rule(x)
        cuts, answers = table
        return answers[bisect.bisect_right(cuts, x)]

    def _support_rule(self, x: float) -> tuple[int, ...]:
        touch, lift = self._contact_lists
        down = [k for k, (a, b) in enumerate(zip(touch, lift)) if a <= x < b]
        if down:
            return tuple(down[:2])
        started = [k for k, a in enumerate(touch) if a <= x]
        return (started[-1] if started else 0,)

    @property
    def start(self) -> float:
        return self._t[0]

    def touchdown(self, foothold: int) -> float:
        """[s] when ``foothold`` is planned to touch down (the reference's first sample on it;
        the start for the first foothold, infinity for one it never reaches)."""
        return self._touchdowns.get(foothold, math.inf)

    def apex_velocity(self, foothold: int) -> float:
        """The plan's CoM velocity [m/s] at the apex over ``foothold``."""
        return self.at_time(float(self.apex_times[foothold])).xd

    @classmethod
    def from_plan(cls, plan, dt: float = REFERENCE_DT, *, t0: float = 0.0,
                  first_index: int = 0, footholds_before=None) -> "Reference":
        """Sample ``plan`` every ``dt`` seconds (module docstring).

        ``t0`` shifts its times (its apex over F0 at ``t0``) and ``first_index`` its foothold
        indices (its F0 is foothold ``first_index`` of a longer sequence whose earlier
        footholds are ``footholds_before``): a replanned plan spliced into a run
        (:func:`splice`).
        """
        traj = plan.trajectory(dt)
        n = len(traj)
        cols = {name: np.zeros(n) for name in COLUMNS}
        for name in ("t", "x", "z", "xd", "zd", "xdd", "zdd", "foot_x", "foot_z"):
            cols[name] = np.asarray(getattr(traj, name), float).copy()
        stance = np.asarray(traj.stance, int)
        stance2 = np.asarray(getattr(traj, "stance2", np.full(n, -1)), int)
        if hasattr(traj, "fx1"):
            for name in ("fx1", "fz1", "fx2", "fz2", "foot2_x", "foot2_z"):
                cols[name] = np.nan_to_num(np.asarray(getattr(traj, name), float))
        else:
            cols["fx1"], cols["fz1"] = np.asarray(traj.fx, float), np.asarray(traj.fz, float)
        swing_to = np.full(n, -1)
        for name in ("swing_x", "swing_z", "swing_xd", "swing_zd", "swing_xdd", "swing_zdd"):
            cols[name] = np.full(n, np.nan)
        t = cols["t"]
        x_touch, x_lift = contact_x(plan)
        x_lift_plan, x_touch_plan = x_lift.copy(), x_touch.copy()
        if len(plan.contacts) > 1 and float(plan.contacts[1].touchdown) < MIN_SWING_TIME:
            x_touch[1] = -math.inf     # down from the start (:func:`early_lifts`)
        for swing in early_lifts(plan, reference_swings(plan), t, cols["x"], x_lift):
            inside = (t >= max(swing.t0, 0.0)) & (t <= swing.t1)
            # a sample at a touchdown time belongs to the stance beginning there
            inside &= ~((t == swing.t1) & ((stance == swing.foothold)
                                           | (stance2 == swing.foothold)))
            inside &= ~((t == swing.t0) & (stance2 >= 0))
            if not inside.any():
                continue
            ts = t[inside]
            px, pz = swing.position(ts)
            vx, vz = swing.velocity(ts)
            ax, az = swing.acceleration(ts)
            cols["swing_x"][inside], cols["swing_z"][inside] = px, pz
            cols["swing_xd"][inside], cols["swing_zd"][inside] = vx, vz
            cols["swing_xdd"][inside], cols["swing_zdd"][inside] = ax, az
            swing_to[inside] = swing.foothold
        table = np.column_stack([cols[name] for name in COLUMNS])
        table[:, 0] += t0
        discrete = np.column_stack([stance, stance2, swing_to])
        discrete = np.where(discrete >= 0, discrete + first_index, -1)
        feet = plan.footholds
        apex = np.array([c.apex_time for c in plan.contacts]) + t0
        if footholds_before is not None and first_index:
            feet = np.vstack([np.asarray(footholds_before, float)[:first_index], feet])
            apex = np.concatenate([np.full(first_index, np.nan), apex])
            x_touch = np.concatenate([np.full(first_index, np.nan), x_touch])
            x_lift = np.concatenate([np.full(first_index, np.nan), x_lift])
            x_lift_plan = np.concatenate([np.full(first_index, np.nan), x_lift_plan])
            x_touch_plan = np.concatenate([np.full(first_index, np.nan), x_touch_plan])
        profile = ("smoothstep" if plan.problem is None
                   else plan.problem.gait.double_support_profile)
        return cls(table, discrete, feet, apex, x_touch, x_lift, profile=profile,
                   x_lift_plan=x_lift_plan, x_touch_plan=x_touch_plan)

    def at(self, t: float) -> RefState:
        """The reference in effect at engine time ``t`` [s] (:meth:`phase`; held at its ends
        outside its time range)."""
        return self.at_time(self.phase(t))

    def at_time(self, t: float) -> RefState:
        """The reference at its own time ``t`` [s] (held at its ends outside its range)."""
        last = self._last
        if last is not None and last.t == t:
            return last
        self._last = state = self._at(t)
        return state

    def _bracket(self, t: float) -> tuple:
        """The rows and discrete parts on both sides of ``t``, the fraction ``a`` of the way
        from the first, and whether ``t`` is at (or past) the last row."""
        ts = self._t
        i = bisect.bisect_right(ts, t) - 1
        i = min(max(i, 0), len(ts) - 2)
        span = ts[i + 1] - ts[i]
        a = 0.0 if span <= 0.0 else min(max((t - ts[i]) / span, 0.0), 1.0)
        return (self._rows[i], self._rows[i + 1], self._disc[i], self._disc[i + 1], a,
                a >= 1.0 and i + 1 == len(ts) - 1)

    def _at(self, t: float) -> RefState:
        r0, r1, d0, d1, a, end = self._bracket(t)
        if end:
            r, d = r1, d1
        else:
            d = d0
            last = len(r0) if d0 == d1 else _STATE
            r = [u + a * (v - u) for u, v in zip(r0[:last], r1[:last])] + list(r0[last:])
        leg = d[2] % 2 if d[2] >= 0 else -1
        return RefState(t, r[1], r[2], r[3], r[4], r[5], r[6], d[0], d[1], (r[11], r[12]),
                        (r[13], r[14]), r[7], r[8], r[9], r[10], leg, d[2], (r[15], r[16]),
                        (r[17], r[18]), (r[19], r[20]))

    def motion_at(self, t: float) -> tuple:
        """The part of :meth:`at_time` a swing servo reads, as one tuple (no :class:`RefState`
        built): ``(xd, xdd, zdd, swing_leg, swing_to, swing_x, swing_z, swing_xd, swing_zd,
        swing_xdd, swing_zdd)`` at the reference's own time ``t``, interpolated as ``at_time``
        does."""
        r0, r1, d0, d1, a, end = self._bracket(t)
        if end:
            k = d1[2]
            return (r1[3], r1[5], r1[6], k % 2 if k >= 0 else -1, k, r1[15], r1[16], r1[17],
                    r1[18], r1[19], r1[20])
        k = d0[2]
        xd = r0[3] + a * (r1[3] - r0[3])
        if d0 != d1:
            return (xd, r0[5], r0[6], k % 2 if k >= 0 else -1, k, r0[15], r0[16], r0[17],
                    r0[18], r0[19], r0[20])
        return (xd, r0[5] + a * (r1[5] - r0[5]), r0[6] + a * (r1[6] - r0[6]),
                k % 2 if k >= 0 else -1, k,
                r0[15] + a * (r1[15] - r0[15]), r0[16] + a * (r1[16] - r0[16]),
                r0[17] + a * (r1[17] - r0[17]), r0[18] + a * (r1[18] - r0[18]),
                r0[19] + a * (r1[19] - r0[19]), r0[20] + a * (r1[20] - r0[20]))

    def follow(self, t: float, x: float) -> float:
        """Set the phase clock to the CoM at ``x`` [m] at engine time ``t`` [s]; returns the
        reference's own time in effect at ``t`` (what :meth:`phase` answers now: the plan's
        time at ``x``, :meth:`plan_time`)."""
        clock = self.clock
        clock.t = t = float(t)
        clock.x = x = float(x)
        xs, ts = self._x, self._t
        i = bisect.bisect_right(xs, x) - 1
        if i < 0:
            tau = ts[0]
        elif i >= len(xs) - 1:
            tau = ts[-1]
        else:
            span = xs[i + 1] - xs[i]
            a = 0.0 if span <= 0.0 else (x - xs[i]) / span
            tau = ts[i] + a * (ts[i + 1] - ts[i])
        self._phase = (x, tau)
        return tau + (t - clock.t)


def reference_swings(plan) -> tuple[Swing, ...]:
    """The plan's swings with the first landing (on F1) and the last lift-off added (module
    docstring); none without a terrain (a plan reloaded without its spec)."""
    if plan.problem is None or not plan.steps:
        return ()
    terrain, clearance = plan.problem.terrain, plan.problem.robot.swing_clearance
    feet, contacts = plan.footholds, plan.contacts
    out = []
    t1 = float(contacts[1].touchdown)
    f0, f1 = tuple(map(float, feet[0])), tuple(map(float, feet[1]))
    first = make_swing(1, f0, f1, 0.0, t1, terrain, clearance)
    share = max(FIRST_SHARE, first.rise)
    out.append(replace(first, t0=t1 - t1 / (1.0 - share)))
    out.extend(plan.swings())
    n = len(feet) - 1
    if n >= 1:
        t0, end = float(contacts[n].touchdown), float(contacts[n].apex_time)
        back = tuple(map(float, feet[n - 1]))
        # straight up over its foothold (no distance to go): risen by the plan's end
        span = max(end - t0, 1e-9) / LAST_RISE
        out.append(Swing(n + 1, back, back, t0, t0 + span, clearance, clearance,
                         back[1] + clearance, math.inf, rise=LAST_RISE))
    return tuple(out)


def early_lifts(plan, swings, t, x, x_lift) -> list:
    """``swings`` with each lift-off moved earlier where the plan leaves less than
    :data:`MIN_SWING_TIME` between a back foot's lift-off and the next touchdown (a short
    single support after a long double support: no foot swings in 5 ms), keeping at least
    :data:`MIN_DS_FRACTION` of that double support; ``x_lift`` (per foothold) is moved to
    the planned x at the new lift-off, in place. The load passes to the front foot over the
    shortened double support (its share's profile compressed, docs/simulation.md)."""
    contacts = plan.contacts
    out = []
    for swing in swings:
        back = swing.foothold - 2
        if back < 0 and swing.t1 < MIN_SWING_TIME:
            continue      # F1 lands right after the start: its foot starts on it, down
        if back < 0 or back + 1 >= len(contacts) or not math.isfinite(swing.t0):
            out.append(swing)
            continue
        t_td, t_lo = float(contacts[back + 1].touchdown), float(swing.t0)
        if swing.t1 - t_lo >= MIN_SWING_TIME or not t_lo > t_td:
            out.append(swing)
            continue
        t_new = max(t_td + MIN_DS_FRACTION * (t_lo - t_td), swing.t1 - MIN_SWING_TIME)
        if t_new < t_lo:
            swing = dataclasses.replace(swing, t0=t_new)
            x_lift[back] = float(np.interp(t_new, t, x))
        out.append(swing)
    return out


def contact_x(plan) -> tuple[np.ndarray, np.ndarray]:
    """[m] where each of ``plan``'s footholds touches down and lifts off: foothold ``k`` lands
    at step ``k - 1``'s front touchdown (``x_td``, the transition without a double support) and
    lifts at step ``k``'s transition (``x_lo``); -inf and +inf at the ends."""
    n = len(plan.footholds)
    touch, lift = np.full(n, -math.inf), np.full(n, math.inf)
    for k, step in enumerate(plan.steps):
        ds = getattr(step, "double_support", None)
        lift[k] = float(step.transition.x)
        touch[k + 1] = float(step.transition.x) if ds is None else float(ds.x_td)
    return touch, lift


def splice(old: Reference, plan, from_foothold: int, t_now: float, time_to_apex: float,
           dt: float = REFERENCE_DT) -> Reference:
    """``old`` before engine time ``t_now``, then ``plan`` (replanned from foothold
    ``from_foothold``), its apex over that foothold ``time_to_apex`` after ``t_now``
    (negative when the CoM is past it). Times are the reference's own (``old.phase(t_now)``
    is ``t_now`` without a phase clock); the spliced reference shares ``old``'s clock."""
    now = old.phase(t_now)
    new = Reference.from_plan(plan, dt, t0=now + time_to_apex, first_index=from_foothold,
                              footholds_before=old.footholds)
    # the new plan from its last sample at or before now, so that the state at now is its own
    times = new.table[:, 0]
    before = times[times <= now]
    first = float(before[-1]) if len(before) else float(times[0])
    keep_old = old.table[:, 0] < first
    keep_new = times >= first
    if old.clock.t is not None and keep_old.any():     # x stays increasing across the joint
        keep_new &= new.table[:, 1] > old.table[keep_old, 1].max()
    table = np.vstack([old.table[keep_old], new.table[keep_new]])
    discrete = np.vstack([old.discrete[keep_old], new.discrete[keep_new]])
    apex = np.concatenate([old.apex_times[:from_foothold], new.apex_times[from_foothold:]])
    j = from_foothold
    x_touch = np.concatenate([old.x_touch[:j + 1], new.x_touch[j + 1:]])
    x_lift = np.concatenate([old.x_lift[:j], new.x_lift[j:]])
    x_plan = np.concatenate([old.x_lift_plan[:j], new.x_lift_plan[j:]])
    x_td_plan = np.concatenate([old.x_touch_plan[:j + 1], new.x_touch_plan[j + 1:]])
    return Reference(table, discrete, new.footholds, apex, x_touch, x_lift, clock=old.clock,
                     profile=new.profile, x_lift_plan=x_plan, x_touch_plan=x_td_plan)
