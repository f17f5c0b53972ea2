"""The double support of candidate steps, as the cost landscape sees it (docs/math.md
section 8): solved per candidate, its step limits, its stance limits on both legs, and what
the records read of it.

Only used when ``StepModel.double_support`` > 0; with 0 the landscape takes the instant
switch's code path unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import every
from ..geometry.path import ComPath
from ..model.dynamics import G
from ..model.limits import Stance, StepLimit, double_support_points
from ..model.reasons import Reason
from ..phase.double_support import DoubleSupportCurves, solve_double_support
from ..phase.double_support_newton import solve_double_support_fused
from ..phase.transition import Transitions

OK = int(Reason.OK)
#: The smallest share of the force a leg is checked with over a double support [-].
SHARE_FLOOR = 1e-9
DOUBLE_SUPPORT = int(Reason.DOUBLE_SUPPORT)
MIN_SWING = int(Reason.MIN_SWING)
#: Slack on the half swing times [s] (their quadrature is exact to ~1e-12 s).
SWING_TIME_TOL = 1e-9
#: The double-support solvers by ``StepModel.double_support_solver``.
SOLVERS = {"broyden": solve_double_support, "newton": solve_double_support_fused}


@dataclass(frozen=True, eq=False)
class Support:
    """The double supports of a landscape's candidates (B,), NaN where not solved.

    ``rows`` are the candidates whose double support was solved (in order), ``curves`` their
    double-support curves (one row each). Times are filled in by :func:`with_times` from the
    stance curves: ``t_td`` [s] from the back apex to the front foot's touchdown, ``t_lo`` to
    the back foot's lift-off, ``t_front`` from the lift-off to the front apex.
    """

    x_td: np.ndarray
    x_lo: np.ndarray
    sig_td: np.ndarray
    sig_lo: np.ndarray
    duration: np.ndarray
    rows: np.ndarray
    curves: DoubleSupportCurves | None
    t_td: np.ndarray | None = None
    t_front: np.ndarray | None = None
    liftoff: tuple[np.ndarray, ...] | None = None   # (x, z, xd, zd) at the lift-off (B,)
    # (the landscape's reasons, gait.min_swing_time [s]): the swing limit needs the stance
    # times, known once the landscape propagated the stances (:func:`with_times` applies it)
    swing_limit: tuple[np.ndarray, float] | None = None

    @property
    def t_lo(self) -> np.ndarray:
        return self.t_td + self.duration

    def take(self, rows) -> Support:
        """The supports of candidates ``rows`` (an index array or a slice)."""
        idx = np.arange(len(self.x_td))[rows]
        pos = np.searchsorted(self.rows, idx)
        pos = np.minimum(pos, max(len(self.rows) - 1, 0))
        hit = (len(self.rows) > 0) & (self.rows[pos] == idx) if len(self.rows) else \
            np.zeros(len(idx), bool)
        keep = pos[hit]
        curves = None if self.curves is None or not keep.size else self.curves.take(keep)
        pick = lambda a: None if a is None else a[rows]
        lift = None if self.liftoff is None else tuple(a[rows] for a in self.liftoff)
        return Support(self.x_td[rows], self.x_lo[rows], self.sig_td[rows], self.sig_lo[rows],
                       self.duration[rows], np.flatnonzero(hit), curves, pick(self.t_td),
                       pick(self.t_front), lift)

    def aligned(self, idx: np.ndarray) -> DoubleSupportCurves | None:
        """The curves of candidates ``idx`` (each solved; None when none was)."""
        if self.curves is None or not len(self.rows):
            return None
        pos = np.minimum(np.searchsorted(self.rows, idx), len(self.rows) - 1)
        return self.curves.take(pos)


def solve_supports(path: ComPath, tr: Transitions, reason: np.ndarray, model,
                   backs: np.ndarray, feet: np.ndarray, step_limits, guess=None) -> Support:
    """Solve the double support of every candidate whose ``reason`` is still OK, mark the
    others (in ``reason``, in place) ``DOUBLE_SUPPORT``, then apply the step limits over each
    double support (:func:`~planner.model.limits.double_support_points`: the transition window
    at its middle, the others at both ends)."""
    B = len(feet)
    rows = np.flatnonzero(reason == OK)
    nan = lambda: np.full(B, np.nan)
    x_td, x_lo, sig_td, sig_lo, dur = nan(), nan(), nan(), nan(), nan()
    curves = None
    if rows.size:
        sub = tr.take(rows)
        sol = SOLVERS[model.double_support_solver](path, sub.back, sub.front, sub.sigma, sub.xd,
                     float(model.double_support), model.double_support_profile,
                     guess=None if guess is None else
                     tuple(np.broadcast_to(np.asarray(g, float), (B,))[rows] for g in guess))
        ok = sol.reason == OK
        bad = rows[~ok]
        reason[bad] = DOUBLE_SUPPORT
        x_td[rows], x_lo[rows] = sol.x_td, sol.x_lo
        sig_td[rows], sig_lo[rows] = sol.sig_td, sol.sig_lo
        dur[rows] = np.where(ok, sol.curves.duration, np.nan)
        curves = sol.curves.take(np.flatnonzero(ok))
        rows = rows[ok]
        for lim, code in step_limits:
            excess = np.max(np.array(
                [e for x in double_support_points(lim, x_td[rows], x_lo[rows])
                 for e in lim.step_excess(backs[rows, 0], feet[rows, 0], x, lim.values())],
                float), axis=0)
            fail = excess > 1e-12
            if fail.any():
                r = rows[fail]
                reason[r[reason[r] == OK]] = code
    swing = float(model.min_swing_time)
    return Support(x_td, x_lo, sig_td, sig_lo, dur, rows, curves,
                   swing_limit=(reason, swing) if swing > 0 else None)


def leg_stances(curves: DoubleSupportCurves, back_slope, front_slope) -> list[Stance]:
    """Both legs over the double support as stances of their own foot, each with its share
    of the force (:meth:`~planner.phase.double_support.DoubleSupportCurves.leg_zdd`): every
    stance limit then bounds both legs."""
    c = curves.curve
    # each leg's share kept off 0 (at its own end of the double support): the friction ratio
    # of an unloaded leg is its limit as the load vanishes, the leg's own inclination
    share = np.clip(curves.share, SHARE_FLOOR, 1.0 - SHARE_FLOOR)
    lam = curves.total
    zb = (1 - share) * lam * (c.z - curves.back[:, 1:2]) - G
    zf = share * lam * (c.z - curves.front[:, 1:2]) - G
    return [Stance(c.x, c.z, curves.back[:, 0:1], curves.back[:, 1:2], c.w, zb,
                   np.asarray(back_slope, float)[:, None]),
            Stance(c.x, c.z, curves.front[:, 0:1], curves.front[:, 1:2], c.w, zf,
                   np.asarray(front_slope, float)[:, None])]


def check_legs(support: Support, reason: np.ndarray, stance_limits, slopes_back,
               slopes_front, exceeded) -> None:
    """Mark (in ``reason``, in place) the candidates whose double support exceeds a stance
    limit on either leg."""
    rows = support.rows
    rows = rows[reason[rows] == OK] if rows.size else rows
    if not rows.size or support.curves is None:
        return
    curves = support.aligned(rows)
    shape = curves.curve.x.shape
    legs = leg_stances(curves, slopes_back[rows], slopes_front[rows])
    valid = curves.curve.valid
    for lim, code in stance_limits:
        bad = np.zeros(len(rows), bool)
        for st in legs:
            bad |= exceeded(lim.stance_excess(st, lim.values()), shape,
                            None if every(valid) else valid)
        r = rows[bad]
        reason[r[reason[r] == OK]] = code


def with_times(support: Support, c1, c2, rows: np.ndarray) -> Support:
    """``support`` with the stance times of candidates ``rows`` (the rows of the stance curves
    ``c1`` from the back foot to σ_td and ``c2`` from the front foot to σ_lo).

    With ``gait.min_swing_time`` = m > 0 it also marks (in the landscape's reasons, in place)
    ``MIN_SWING`` every feasible candidate whose back stance lasts less than m/2 from its apex
    to x_td or whose front stance lasts less than m/2 from x_lo to its apex: the two halves of
    the single supports this step shares with its neighbours. A limit of one step (a pair of
    footholds), so dp stays a search with pairwise costs; sufficient for the whole single
    support of each stance (half from each of its two steps), and conservative: a stance whose
    apex lies off the middle of its single support may be refused although its sum is m."""
    B = len(support.x_td)
    t_td, t_front = np.full(B, np.nan), np.full(B, np.nan)
    lift = tuple(np.full(B, np.nan) for _ in range(4))
    if len(rows):
        t_td[rows] = c1.t[:, -1]
        t_front[rows] = -c2.t[:, -1]
        for dest, v in zip(lift, (c2.x, c2.z, c2.xd, c2.zd)):
            dest[rows] = v[:, -1]
    if support.swing_limit is not None and len(rows):
        reason, swing = support.swing_limit
        short = np.minimum(t_td[rows], t_front[rows]) < 0.5 * swing - SWING_TIME_TOL
        r = np.asarray(rows)[short]
        reason[r[reason[r] == OK]] = MIN_SWING
    return Support(support.x_td, support.x_lo, support.sig_td, support.sig_lo,
                   support.duration, support.rows, support.curves, t_td, t_front, lift,
                   support.swing_limit)
