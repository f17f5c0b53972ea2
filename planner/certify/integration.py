"""The certificate's time integration (docs/math.md section 8): the point-mass dynamics under each
foot in turn, by scipy's DOP853 (:mod:`planner.certify.ode`), in coordinates local to the
stance foot.

Independent of the phase-space code: its own graph ``g, g', g''`` of each Hermite piece (a
safeguarded Newton inversion of ``X(s) = x``) and its own explicit dynamics (6). The state is
integrated as ``(u, xd)`` with ``u = x - p_x``, so that the integrator's relative tolerance means
the same on a problem at ``x ~ 3e5`` m as at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.dynamics import G
from .ode import DenseOutput, Event, TooManyEvaluations, evaluate_many, integrate

#: [m] the length the position's relative tolerance refers to: u = x - p_x is held to
#: atol + rtol * (1 m + |u|), as x itself would be near the origin, wherever the problem lies.
_LENGTH = 1.0
_FD_STEP = 1e-3           # [s] largest step of the 5-point second differences
_FD_MIN_INTERVAL = 1e-3   # [s] integrator steps shorter than this are not differenced
_FD_MIN_LEG = 2e-4        # [s] shorter legs (a sliver before a path joint) are not differenced
_FD_FRACTIONS = (0.25, 0.5, 0.75)  # where, inside each integrator step, residuals are taken
#: The stances' samples (for the force, friction, leg and contact checks): every knot and every
#: eighth of each integrator step between them (besides the residuals' centres).
SAMPLES_PER_STEP = 8
#: Round-off gain of the 5-point second difference: sum of |weights| / 12 = 64/12, times 2 for
#: the value's own rounding and the interpolant's (the bound on round-off is this * eps * |f| / h^2).
FD_ROUNDOFF_GAIN = 2.0 * 64.0 / 12.0


#: Most right-hand-side evaluations of one leg [-]: a leg of a shipped plan takes at most about
#: 110 (``max_leg_evaluations`` in the report); a leg that needs more than this (a hostile
#: path: a piece nearly vertical, a foot almost under a singular lever) fails check
#: ``integration`` instead of running for minutes (20 000 evaluations take about 0.15 s).
MAX_LEG_EVALUATIONS = 20_000
#: And on average over the legs so far [-]: the whole integration takes at most
#: ``MAX_LEG_EVALUATIONS + MEAN_LEG_EVALUATIONS * legs`` evaluations, so that a plan of many
#: steps, each just under the cap, cannot run for minutes either.
MEAN_LEG_EVALUATIONS = 2_000
#: A double support is integrated with this times the relative tolerance: its few long steps
#: (the sliding pivot is smooth) left its dense output 1e-10 off, which the strain energy of a
#: short step (S ~ r^-3) magnifies past its tolerance.
DOUBLE_RTOL_FACTOR = 1e-2


#: A leg exceeded :data:`MAX_LEG_EVALUATIONS` (the integrator's cap on its evaluations).
_TooManyEvaluations = TooManyEvaluations


#: How far [-] beyond its ends (in its parameter s) a piece's cubic is continued.
_BEYOND = 0.5


class PieceGraph:
    """g, g', g'' of one Hermite piece at scalar x, by a safeguarded Newton solve of X(s) = x.

    Beyond the piece's ends (where the integrator's stages of a step that crosses a joint
    look, before the event there ends the leg) its cubic is continued, by Newton's method from
    the end, as far as :data:`_BEYOND` in s while X' > 0: the right-hand side stays smooth
    through the joint, and so the dense output up to the event is as accurate as elsewhere.
    Where the continuation does not hold, the graph stays at the end's values."""

    def __init__(self, coeffs: np.ndarray) -> None:
        (self.x0, self.x1, self.x2, self.x3), (self.z0, self.z1, self.z2, self.z3) = (
            [float(v) for v in coeffs[:, 0]], [float(v) for v in coeffs[:, 1]])
        self.s = 0.5

    def _beyond(self, a0: float, a1: float, a2: float, a3: float, end: float) -> float:
        """s with X(s) = x beyond the ``end`` (0 or 1) the x lies past, else ``end`` itself."""
        s = self.s if (self.s - end) * (end - 0.5) > 0.0 else end
        for _ in range(30):
            f = a0 + s * (a1 + s * (a2 + s * a3))
            df = a1 + s * (2.0 * a2 + 3.0 * s * a3)
            if not df > 0.0:
                return end
            s_new = s - f / df
            if not abs(s_new - end) <= _BEYOND or (s_new - end) * (end - 0.5) < 0.0:
                return end
            if abs(s_new - s) <= 1e-15:
                return s_new
            s = s_new
        return end

    def __call__(self, x: float) -> tuple[float, float, float]:
        a0, a1, a2, a3 = self.x0 - x, self.x1, self.x2, self.x3
        lo, hi, s = 0.0, 1.0, self.s
        if a0 > 0.0:                                # before the piece's start
            s = self._beyond(a0, a1, a2, a3, 0.0)
        elif a0 + a1 + a2 + a3 < 0.0:               # past its end
            s = self._beyond(a0, a1, a2, a3, 1.0)
        else:
            s = self._inside(a0, a1, a2, a3, min(max(s, lo), hi))
        self.s = s
        xs = a1 + s * (2.0 * a2 + 3.0 * s * a3)
        xss = 2.0 * a2 + 6.0 * s * a3
        z = self.z0 + s * (self.z1 + s * (self.z2 + s * self.z3))
        zs = self.z1 + s * (2.0 * self.z2 + 3.0 * s * self.z3)
        zss = 2.0 * self.z2 + 6.0 * s * self.z3
        return z, zs / xs, (zss * xs - zs * xss) / xs**3

    @staticmethod
    def _inside(a0: float, a1: float, a2: float, a3: float, s: float) -> float:
        """s in [0, 1] with X(s) = x: Newton's method from ``s``, bisecting where a step leaves
        the bracket."""
        lo, hi = 0.0, 1.0
        for _ in range(100):
            f = a0 + s * (a1 + s * (a2 + s * a3))
            if f < 0.0:
                lo = s
            else:
                hi = s
            df = a1 + s * (2.0 * a2 + 3.0 * s * a3)
            s_new = s - f / df if df > 0.0 else 0.5 * (lo + hi)
            if not lo <= s_new <= hi:
                s_new = 0.5 * (lo + hi)
            if abs(s_new - s) <= 1e-15:
                return s_new
            s = s_new
        return s


def second_difference(f: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Fourth-order 5-point second derivative; ``f`` has shape (m, 5) at t + (-2..2) h."""
    return (-f[:, 0] + 16 * f[:, 1] - 30 * f[:, 2] + 16 * f[:, 3] - f[:, 4]) / (12 * h**2)


@dataclass(frozen=True)
class Leg:
    """One integrated leg: under foot ``(px, pz)`` of stance ``stance``, from x0 to x1 [m]."""

    stance: int
    px: float
    pz: float
    x0: float
    x1: float
    t0: float
    t1: float
    sol: DenseOutput         # the integrator's dense output of (u, xd), u = x - px
    knots: np.ndarray        # the integrator's own steps [s]

    def state(self, t) -> np.ndarray:
        """(x, xd) at times ``t`` (shape (2, ...))."""
        y = np.asarray(self.sol(t), float)
        return np.stack([y[0] + self.px, y[1]])


class Trajectory:
    """The time integration through every stance, with each leg and its samples kept."""

    def __init__(self, path, rtol: float, atol: float) -> None:
        self.path, self.rtol, self.atol = path, rtol, atol
        self.breaks = np.asarray(path.x_breaks, float)
        self.t, self.y = 0.0, None        # y = (x, xd)
        self.evaluations = 0
        self.max_leg_evaluations = 0      # the most evaluations of one leg
        self.failure = ""
        self.legs: list[Leg] = []
        self._residual = 0.0
        self._roundoff = 0.0
        self._residual_samples = 0
        self._samples: list[tuple[int, np.ndarray, np.ndarray]] = []
        self._pending: list[Leg] = []     # legs integrated, not yet measured
        self.double_legs: list[tuple[int, Leg]] = []   # (step, leg) of each double support

    @property
    def residual(self) -> float:
        """Largest residual of eq. (5) [m/s^2] over the legs so far."""
        self._measure_pending()
        return self._residual

    @property
    def roundoff(self) -> float:
        """Largest round-off bound of that residual [m/s^2]."""
        self._measure_pending()
        return self._roundoff

    @property
    def residual_samples(self) -> int:
        """How many residuals were taken [-]."""
        self._measure_pending()
        return self._residual_samples

    @property
    def samples(self) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """Each leg's samples: (stance, t [s], (x, xd) [m, m/s]), at its knots, every
        :data:`SAMPLES_PER_STEP`-th of each step between them and the residuals' centres."""
        self._measure_pending()
        return self._samples

    def _piece(self, xa: float, xb: float) -> int:
        k = int(np.searchsorted(self.breaks, 0.5 * (xa + xb), side="right") - 1)
        return min(max(k, 0), self.path.n_segments - 1)

    def run_to(self, stance: int, foot: np.ndarray, x_stop: float) -> bool:
        """Integrate under ``foot`` until x reaches ``x_stop``, restarting at every path joint."""
        px, pz = float(foot[0]), float(foot[1])
        x_now = float(self.y[0])
        stops = [float(b) for b in self.breaks[1:-1] if x_now < b < x_stop] + [x_stop]
        for xb in stops:
            if xb - float(self.y[0]) <= 1e-15 * max(1.0, abs(xb)):
                continue
            if not self._leg(stance, px, pz, xb):
                return False
        return True

    def run_double(self, step: int, back, front, x_td: float, x_lo: float,
                   linear: bool = False) -> bool:
        """Integrate a double support from ``x_td`` (where x is now) to ``x_lo``: the pivot
        slides from ``back`` to ``front`` with the front leg's share ``3u^2 - 2u^3`` (or ``u``,
        ``linear``), ``u = (x - x_td)/(x_lo - x_td)``; restarting at every path joint. Its legs
        (``x - p_b_x`` the integrated variable, as in a stance on the back foot: no
        cancellation far from the origin) are kept in :attr:`double_legs`, not in the
        fixed-pivot residual."""
        bx, bz, fx, fz = (float(v) for v in (back[0], back[1], front[0], front[1]))
        width, start, reach = x_lo - x_td, x_td - bx, fx - bx

        def pivot(u: float) -> tuple[float, float]:
            """The pivot at ``x = p_b_x + u``: its x relative to the back foot, its z."""
            r = min(max((u - start) / width, 0.0), 1.0)
            share = r if linear else r * r * (3.0 - 2.0 * r)
            return share * reach, bz + share * (fz - bz)

        stops = [float(b) for b in self.breaks[1:-1] if float(self.y[0]) < b < x_lo] + [x_lo]
        for xb in stops:
            if xb - float(self.y[0]) <= 1e-15 * max(1.0, abs(xb)):
                continue
            if not self._leg(step, bx, bz, xb, pivot):
                return False
            leg = self.legs[-1]
            self._pending.remove(leg)
            self.double_legs.append((step, leg))
        return True

    def _leg(self, stance: int, px: float, pz: float, xb: float, pivot=None) -> bool:
        xa, xda = float(self.y[0]), float(self.y[1])
        graph = PieceGraph(self.path.coeffs[self._piece(xa, xb)])
        ub = xb - px
        cap = min(MAX_LEG_EVALUATIONS, MAX_LEG_EVALUATIONS - self.evaluations
                  + MEAN_LEG_EVALUATIONS * (len(self.legs) + 1))

        def rhs(_t, y):
            u, xd = y               # Python floats (the integrator's): the graph is scalar
            g, dg, d2g = graph(px + u)
            return [xd, u * (d2g * xd * xd + G) / (g - pz - u * dg)]

        if pivot is not None:        # a double support: the pivot slides with x = px + u
            def rhs(_t, y):         # noqa: F811
                u, xd = y
                g, dg, d2g = graph(px + u)
                qu, qz = pivot(u)
                lever = u - qu
                return [xd, lever * (d2g * xd * xd + G) / (g - qz - lever * dg)]

        reach = Event(lambda _t, y: y[0] - ub, 1.0)     # x reaches xb
        stall = Event(lambda _t, y: y[1], -1.0)         # xd falls to 0
        span = 100.0 * (1.0 + (xb - xa) / max(xda, 1e-3))   # [s] generous: an event ends it
        try:
            rtol = self.rtol if pivot is None else self.rtol * DOUBLE_RTOL_FACTOR
            sol = integrate(rhs, self.t, [xa - px, xda], self.t + span, rtol,
                            [self.atol + rtol * _LENGTH, self.atol], events=(reach, stall),
                            max_evaluations=cap)
        except _TooManyEvaluations as exc:
            self.evaluations += exc.evaluations
            self.failure = (f"stance {stance} on foot ({px:.4f}, {pz:.4f}) m did not reach "
                            f"x={xb:.6f} m within {cap} evaluations (the certificate's cap "
                            "on the integration's work)")
            return False
        self.evaluations += sol.evaluations
        self.max_leg_evaluations = max(self.max_leg_evaluations, sol.evaluations)
        if sol.event != 0:
            why = ("the CoM stopped (xd = 0)" if sol.event == 1 else
                   f"not reached in {span:.3g} s" if sol.status == "end" else sol.message)
            self.failure = (f"stance {stance} on foot ({px:.4f}, {pz:.4f}) m did not reach "
                            f"x={xb:.6f} m: {why}")
            return False
        t_end = float(sol.t_event)
        leg = Leg(stance, px, pz, xa, xb, self.t, t_end, sol.sol, sol.t)
        self.legs.append(leg)
        self._pending.append(leg)
        y_end = sol.y_event
        self.t, self.y = t_end, np.array([y_end[0] + px, y_end[1]])
        return True

    def _measure_pending(self) -> None:
        """Residual of eq. (5) by numerical differentiation of the dense output; keep samples.

        ``u = x - p_x`` is differenced (the integrator's own variable); ``z = g(x)`` is evaluated
        at ``x = p_x + u`` and carries a round-off of about ``eps * |x| * |g'|``, amplified by
        ``FD_ROUNDOFF_GAIN / h^2`` in the second difference: that bound is kept in ``roundoff``.
        Every leg integrated since the last call is measured, all in one evaluation of the path.
        """
        legs, self._pending = self._pending, []
        frac = np.asarray(_FD_FRACTIONS)
        offsets = np.arange(-2, 3)
        inner = np.arange(1, SAMPLES_PER_STEP) / SAMPLES_PER_STEP
        times, stencils, steps = [], [], []
        for leg in legs:
            ts = leg.knots
            a, b = ts[:-1], ts[1:]
            width = b - a
            keep = width >= _FD_MIN_INTERVAL
            if not np.any(keep):    # a short leg: difference it as one interval, if not too short
                a, width = ts[:1], ts[-1:] - ts[:1]
                keep = width >= _FD_MIN_LEG
            a, width = a[keep], width[keep]
            self._residual_samples += int(a.size * len(frac))
            centres = (a[:, None] + frac[None, :] * width[:, None]).ravel()
            h = np.repeat(np.minimum(_FD_STEP, width / 10.0), len(frac))
            stencils.append(centres[:, None] + h[:, None] * offsets[None, :])
            steps.append(h)
            times.append(np.unique(np.concatenate(
                [ts, (ts[:-1, None] + inner[None, :] * (ts[1:] - ts[:-1])[:, None]).ravel(),
                 centres])))
        values = evaluate_many([leg.sol for leg in legs] * 2,
                               times + [st.ravel() for st in stencils])
        rows_u, rows_h, rows_px, rows_pz = [], [], [], []
        for leg, t_all, y, st, h, ys in zip(legs, times, values, stencils, steps,
                                            values[len(legs):]):
            self._samples.append((leg.stance, t_all, np.stack([y[0] + leg.px, y[1]])))
            if st.size:
                rows_u.append(ys[0].reshape(st.shape))
                rows_h.append(h)
                rows_px.append(np.full(h.size, leg.px))
                rows_pz.append(np.full(h.size, leg.pz))
        if not rows_u:
            return
        u, h = np.concatenate(rows_u), np.concatenate(rows_h)
        px, pz = np.concatenate(rows_px), np.concatenate(rows_pz)
        x = px[:, None] + u
        g, dg, _ = self.path.derivatives(x.ravel())
        z = np.asarray(g, float).reshape(x.shape)
        slope = np.abs(np.asarray(dg, float).reshape(x.shape)[:, 2])
        udd = second_difference(u, h)
        zdd = second_difference(z, h)
        ratio = np.abs(u[:, 2] / (z[:, 2] - pz))
        res = np.abs(udd - u[:, 2] * (zdd + G) / (z[:, 2] - pz))
        scale_u = np.max(np.abs(u), axis=1)
        scale_z = np.max(np.abs(z), axis=1) + slope * np.abs(x[:, 2])   # z's, and x's via g'
        bound = FD_ROUNDOFF_GAIN * np.finfo(float).eps * (scale_u + ratio * scale_z) / h**2
        self._residual = max(self._residual, float(res.max()))
        self._roundoff = max(self._roundoff, float(bound.max()))
