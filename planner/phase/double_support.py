r"""Double support: both feet down between two stances (docs/math.md section 8).

With the back foot ``p_b`` and the front foot ``p_f`` down, each leg pushes along itself and the
sum is a force along ``c - p(s)`` from the virtual pivot ``p(s) = (1 - s) p_b + s p_f``, where
the load share ``s = λ_f / Λ`` of the front leg rises from 0 at the front foot's touchdown
``x_td`` to 1 at the back foot's lift-off ``x_lo``: ``s = 3u^2 - 2u^3`` (``smoothstep``) or
``s = u`` (``linear``), ``u = (x - x_td)/(x_lo - x_td)``. On the path the phase equation of
section 3 holds with the sliding pivot, still linear in ``w = xd^2``:

.. math:: \frac{dw}{dx} = \frac{2 (x - p_x(x)) (g'' w + G)}{D(x)}, \qquad
          D = g - p_z(x) - (x - p_x(x)) g'.

A step's double support solves two conditions for ``x_td < x_lo``: (i) the curve started on
the back foot's forward curve at ``x_td`` meets the front foot's backward curve at ``x_lo``;
(ii) it lasts ``T`` seconds, :math:`\int_{x_{td}}^{x_{lo}} dx/\sqrt{w} = T`. They are solved in
the path parameter σ by Newton's method (the Jacobian by forward differences, then Broyden's update), from the
instant switch ``x_tp`` widened by ``T xd_tp``.

The curve is sampled on two Chebyshev-Lobatto panels in σ per step, split at the path's joint
when the interval holds one (no panel straddles a joint: g'' jumps there), so the integrals
are spectrally accurate like the stance curves'. A double support over two joints (path pieces
shorter than it, ~0.1 m; the shipped problems' are 0.35 m or longer) is refused
(``DOUBLE_SUPPORT``): its second panel would run on the first joint's piece past that piece's
end, off the path. Pure numpy; the certificate keeps its own, independent integration
(:mod:`planner.certify.double_support`).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ..geometry import graph
from ..geometry.path import ComPath
from ..model.dynamics import G, contact_lever
from ..model.reasons import Reason
from . import ode
from .curves import OK, PhaseCurves, batched, interpolate_exact, nan_to_num
from .panels import piece_geometry, points_at
from .spectral import cumulative, panel

PROFILES = ("smoothstep", "linear")
DOUBLE_SUPPORT = int(Reason.DOUBLE_SUPPORT)
#: Newton iterations of :func:`solve_double_support` at most, and its tolerances: on the
#: meeting of the two curves (relative in w) and on the duration [s].
MAX_NEWTON = 30
W_TOL = 1e-13
T_TOL = 1e-13
#: A row stops iterating once its residuals are within this many tolerances (Newton's last
#: step has then squared them far below; the feasibility test allows 1e3).
DONE = 100
#: Forward-difference step of the Jacobian, in σ (relative to the double support's width).
FD_STEP = 1e-7
#: The back foot lifts off this far [in σ] before the front foot's apex at least: the front
#: foot's stance, from the transition to its apex, is not empty.
LIFTOFF_GAP = 1e-9
#: Iterations between two Jacobians by differences (Broyden's update in between).
REFRESH = 4
#: Halvings of a Newton step at most (a step that would leave the feet's bounds).
MAX_HALVINGS = 30
#: Nodes per panel of the double-support curve (two panels per step): 10 agree with 32 to
#: about 1e-14 m on x_td and x_lo.
DS_NODES = 10


def load_share(u, profile: str = "smoothstep"):
    """The front leg's load share ``s(u)`` on ``u`` in [0, 1] (numpy or CasADi)."""
    if profile == "smoothstep":
        return u * u * (3 - 2 * u)
    if profile == "linear":
        return u
    raise ValueError(f"unknown double-support profile {profile!r}; use one of {PROFILES}")


@dataclass(frozen=True, eq=False)
class DoubleSupportCurves:
    """The double-support phase curves of a batch of steps.

    ``curve`` holds the nodes over [σ_td, σ_lo] (x ascending; ``foot`` is the back foot, the
    pivot is :attr:`pivot`); its times run from 0 at ``x_td``. ``share`` (B, M) is the front
    leg's load share at each node.
    """

    curve: PhaseCurves
    back: np.ndarray      # (B, 2) [m]
    front: np.ndarray     # (B, 2) [m]
    share: np.ndarray     # (B, M) [-]
    x_td: np.ndarray      # (B,) [m]
    x_lo: np.ndarray      # (B,) [m]

    @property
    def pivot(self) -> tuple[np.ndarray, np.ndarray]:
        """The virtual pivot ``(p_x, p_z)`` (B, M) [m]."""
        s = self.share
        return ((1 - s) * self.back[:, 0:1] + s * self.front[:, 0:1],
                (1 - s) * self.back[:, 1:2] + s * self.front[:, 1:2])

    @property
    def total(self) -> np.ndarray:
        """Λ = (g'' w + G) / D (B, M) [1/s^2]: the total force is Λ (c - p)."""
        c = self.curve
        return (c.d2z * c.w + G) / c.lever

    @property
    def xdd(self) -> np.ndarray:
        px, _ = self.pivot
        return (self.curve.x - px) * self.total

    @property
    def zdd(self) -> np.ndarray:
        c = self.curve
        return c.d2z * c.w + c.dz * self.xdd

    def leg_forces(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        """Per-leg force per unit mass ``((fx_b, fz_b), (fx_f, fz_f))`` (B, M) [m/s^2]:
        ``λ_b = (1 - s) Λ`` along ``c - p_b``, ``λ_f = s Λ`` along ``c - p_f``."""
        c, lam = self.curve, self.total
        lb, lf = (1 - self.share) * lam, self.share * lam
        return ((lb * (c.x - self.back[:, 0:1]), lb * (c.z - self.back[:, 1:2])),
                (lf * (c.x - self.front[:, 0:1]), lf * (c.z - self.front[:, 1:2])))

    def leg_zdd(self) -> tuple[np.ndarray, np.ndarray]:
        """Each leg's share of the force as the vertical acceleration a stance on that foot
        alone would have with it, ``λ_i (z - p_iz) - G`` (B, M): what the stance limits see
        (:class:`~planner.model.limits.Stance`, whose force is ``(zdd + G)/(z - p_z)`` along
        the leg)."""
        c, lam = self.curve, self.total
        return ((1 - self.share) * lam * (c.z - self.back[:, 1:2]) - G,
                self.share * lam * (c.z - self.front[:, 1:2]) - G)

    @property
    def duration(self) -> np.ndarray:
        """[s] (B,): the time from ``x_td`` to ``x_lo``."""
        return self.curve.t[:, -1]

    def take(self, rows) -> DoubleSupportCurves:
        return DoubleSupportCurves(self.curve.take(rows), self.back[rows], self.front[rows],
                                   self.share[rows], self.x_td[rows], self.x_lo[rows])


def _breaks(path: ComPath, sig_td: np.ndarray, sig_lo: np.ndarray):
    """Two panels per step over [σ_td, σ_lo]: split at the first joint inside, else halved."""
    k = np.floor(sig_td) + 1.0
    inside = (k < sig_lo) & (k > sig_td) & (k < path.n_segments)
    mid = np.where(inside, k, 0.5 * (sig_td + sig_lo))
    start = np.stack([sig_td, mid], axis=1)
    end = np.stack([mid, sig_lo], axis=1)
    piece = np.minimum(np.maximum(np.floor(0.5 * (start + end)), 0),
                       path.n_segments - 1).astype(int)
    return start, end, piece


def _breaks_lean(path: ComPath, sig_td: np.ndarray, sig_lo: np.ndarray):
    """:func:`_breaks` (the same numbers) in fewer array operations."""
    B = len(sig_td)
    k = np.floor(sig_td) + 1.0
    inside = (k < sig_lo) & (k > sig_td) & (k < path.n_segments)
    mid = np.where(inside, k, 0.5 * (sig_td + sig_lo))
    start, end = np.empty((B, 2)), np.empty((B, 2))
    start[:, 0], start[:, 1], end[:, 0], end[:, 1] = sig_td, mid, mid, sig_lo
    piece = np.minimum(np.maximum(np.floor(0.5 * (start + end)), 0),
                       path.n_segments - 1).astype(int)
    return start, end, piece


def propagate_double(path: ComPath, back, front, w_td, sig_td, sig_lo,
                     profile: str = "smoothstep", nodes: int = DS_NODES,
                     lean: bool = False) -> DoubleSupportCurves:
    """The double-support curves of steps ``back`` -> ``front`` (B, 2) from σ_td (where
    ``w = w_td``) to σ_lo, the load share rising over that interval (module docstring).

    ``lean``: the ends ``x_td``, ``x_lo`` read off the first and last node (the path there by
    the nodes' own evaluation, not a second one: the same to rounding) and the panels made in
    fewer operations; a few array operations less per call, for the replanner's Newton
    (:mod:`planner.phase.double_support_newton`)."""
    back = np.atleast_2d(np.asarray(back, float))
    front = batched(front, back.shape)
    B = len(back)
    sig_td, sig_lo, w_td = (batched(a, (B,)) for a in (sig_td, sig_lo, w_td))
    pan = panel(nodes)
    start, end, piece = (_breaks_lean if lean else _breaks)(path, sig_td, sig_lo)
    widths = end - start
    sigma = start[..., None] + pan.unit * widths[..., None]               # (B, 2, n)
    s = sigma - piece[..., None]
    (x, z), (xs, zs), (xss, zss) = piece_geometry(path, piece, s)
    if lean:
        x_td, x_lo = x[:, 0, 0], x[:, -1, -1]
    else:
        ends = points_at(path, np.stack([sig_td, sig_lo], axis=1))
        x_td, x_lo = ends[:, 0, 0], ends[:, 1, 0]
    span = (x_lo - x_td)[:, None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.minimum(np.maximum((x - x_td[:, None, None]) / np.where(span > 0, span, 1.0),
                                  0.0), 1.0)
        share = load_share(u, profile)
        px = (1 - share) * back[:, 0, None, None] + share * front[:, 0, None, None]
        pz = (1 - share) * back[:, 1, None, None] + share * front[:, 1, None, None]
        dz, d2z = graph.derivatives(xs, zs, xss, zss)
        lever = contact_lever(x, z, dz, px, pz)
        ok_geo = (lever > 0) & (xs > 0)
        coef = ode.factor(xs, x, px, np.where(ok_geo, lever, 1.0))
        coef = np.where(ok_geo, coef, 0.0)
        half = 0.5 * widths[..., None]
        A = cumulative(ode.rate(coef, d2z), widths, pan, half)
        E = np.exp(-A)
        C = cumulative(ode.forcing(coef, E), widths, pan, half)
        w = ode.closed_form(w_td[:, None, None], E, C)
        valid = ok_geo & (w > 0)
        inv_xd = np.where(valid, xs / np.sqrt(np.where(valid, w, 1.0)), 0.0)
        t = cumulative(inv_xd, widths, pan, half)
    M = 2 * nodes
    flat = lambda a: a.reshape(B, M)
    valid_row = valid.reshape(B, M).all(axis=1)
    # (a second joint inside [σ_td, σ_lo]: the two panels cannot keep to the path; refused)
    second = np.floor(sig_td) + 2.0
    reason = np.where(valid_row & ~((second < sig_lo) & (second < path.n_segments)), OK,
                      DOUBLE_SUPPORT)
    t = flat(t)
    w = flat(w)
    w = np.where(valid.reshape(B, M), w, np.nan)
    t = np.where(valid.reshape(B, M), t, np.nan)
    curve = PhaseCurves("exact", back, flat(sigma), flat(x), flat(z), flat(dz), w, t,
                        valid.reshape(B, M), reason, flat(xs), flat(d2z), (2, nodes), widths,
                        flat(lever), 0)
    return DoubleSupportCurves(curve, back, front, flat(share), x_td, x_lo)


def _gathered(parts, B: int):
    """``(r1, r2, curves)`` of all ``B`` rows from parts ``(rows, r1, r2, curves)`` that
    cover each row once: each row's own numbers (a row's propagation does not depend on the
    rest of its batch), in row order."""
    if len(parts) == 1:
        return parts[0][1:]
    rows = np.concatenate([p[0] for p in parts])
    order = np.argsort(rows, kind="stable")
    cat = lambda arrays: np.concatenate(arrays)[order]
    r1, r2 = cat([p[1] for p in parts]), cat([p[2] for p in parts])
    ds = [p[3] for p in parts]
    cs = [d.curve for d in ds]
    c0 = cs[0]
    fields = ("foot", "sigma", "x", "z", "dz", "w", "times", "valid", "reason", "dx_dsigma",
              "d2z")
    arrays = {f: cat([getattr(c, f) for c in cs]) for f in fields}
    curve = PhaseCurves(c0.method, arrays["foot"], arrays["sigma"], arrays["x"], arrays["z"],
                        arrays["dz"], arrays["w"], arrays["times"], arrays["valid"],
                        arrays["reason"], arrays["dx_dsigma"], arrays["d2z"], c0.panel_shape,
                        cat([c.widths for c in cs]), cat([c.lever for c in cs]), c0.grade)
    curves = DoubleSupportCurves(curve, *(cat([getattr(d, f) for d in ds])
                                          for f in ("back", "front", "share", "x_td", "x_lo")))
    return r1, r2, curves


@dataclass(frozen=True, eq=False)
class DoubleSupportSolution:
    """The solved double supports of a batch of steps (NaN where infeasible)."""

    sig_td: np.ndarray    # (B,) path parameter σ at the front foot's touchdown
    sig_lo: np.ndarray    # (B,) σ at the back foot's lift-off
    reason: np.ndarray    # (B,) OK or DOUBLE_SUPPORT
    curves: DoubleSupportCurves

    @property
    def x_td(self) -> np.ndarray:
        return np.where(self.reason == OK, self.curves.x_td, np.nan)

    @property
    def x_lo(self) -> np.ndarray:
        return np.where(self.reason == OK, self.curves.x_lo, np.nan)

    def take(self, rows) -> DoubleSupportSolution:
        return DoubleSupportSolution(self.sig_td[rows], self.sig_lo[rows], self.reason[rows],
                                     self.curves.take(rows))


def solve_double_support(path: ComPath, back_curves: PhaseCurves, front_curves: PhaseCurves,
                         sig_tp, xd_tp, duration: float, profile: str = "smoothstep",
                         nodes: int = DS_NODES, guess=None) -> DoubleSupportSolution:
    """Solve (i)-(ii) of the module docstring for each step of a batch.

    Parameters
    ----------
    back_curves, front_curves
        The back foot's forward curves and the front foot's backward ones over each step's
        whole span (ascending, as :func:`planner.phase.transition.pair_curves` gives them):
        ``w`` is interpolated on them at σ_td and σ_lo.
    sig_tp, xd_tp
        The instant switch's σ and velocity [m/s] (B,): the starting guess.
    duration
        ``T`` [s] > 0.
    guess
        Optional ``(σ_td, σ_lo)`` (B,) to start Newton from instead (a row's NaN: that row
        starts from the instant switch): the solution of the same step at another resolution,
        or of a nearby step. The same root to the tolerances, in fewer iterations.

    A step is infeasible (``DOUBLE_SUPPORT``) where Newton leaves p_b_x <= x_td < x_lo <=
    p_f_x, a curve becomes invalid (D <= 0, w <= 0), or (i)-(ii) are not met to the
    tolerances.
    """
    back, front = back_curves.foot, front_curves.foot
    B = len(back)
    sig_b, sig_f = back_curves.sigma[:, 0], front_curves.sigma[:, -1]
    w_b, w_f = nan_to_num(back_curves.w), nan_to_num(front_curves.w)
    lo_bound, hi_bound = sig_b, sig_f
    a, b = starting_support(path, sig_tp, xd_tp, duration, lo_bound, hi_bound, guess)

    def residual(rows, a, b):
        # (the interpolation reads the nodes' σ and the panels only: no copy of the curves)
        bc = SimpleNamespace(sigma=back_curves.sigma[rows], panel_shape=back_curves.panel_shape)
        fc = SimpleNamespace(sigma=front_curves.sigma[rows],
                             panel_shape=front_curves.panel_shape)
        w0 = interpolate_exact(bc, w_b[rows], a)
        ds = propagate_double(path, back[rows], front[rows], w0, a, b, profile, nodes)
        return support_residuals(ds, interpolate_exact(fc, w_f[rows], b), duration)

    # Newton on the rows not yet converged only (each row is its own 2x2 system): the
    # Jacobian by differences first (and every REFRESH-th iteration), Broyden's update between
    active = np.arange(B)
    solved = []        # (rows, r1, r2, curves) of the rows done, as evaluated at their (a, b)
    stuck = np.zeros(B, int)
    J = np.zeros((4, B))                   # j11, j12, j21, j22 of each row
    prev = np.zeros((4, B))                # a, b, r1, r2 at the previous iterate
    for it in range(MAX_NEWTON):
        if not active.size:
            break
        ra, rb = a[active], b[active]
        r1, r2, ds = residual(active, ra, rb)
        done = (np.abs(r1) <= W_TOL * DONE) & (np.abs(r2) <= T_TOL * DONE) & (rb > ra)
        if done.any():     # (a, b) stay: the final evaluation is this one, kept
            solved.append((active[done], r1[done], r2[done],
                           ds if done.all() else ds.take(np.flatnonzero(done))))
        active, ra, rb, r1, r2 = (v[~done] for v in (active, ra, rb, r1, r2))
        if not active.size:
            break
        lo, hi = lo_bound[active], hi_bound[active]
        if it % REFRESH == 0:
            # differences towards the inside of the curves (past a foot they are not defined)
            h = FD_STEP * np.maximum(rb - ra, 1e-6)
            hb = np.where(rb + h > hi, -h, h)
            n = len(active)         # both differences in one propagation
            r1d, r2d, _ = residual(np.concatenate([active, active]),
                                   np.concatenate([ra + h, ra]), np.concatenate([rb, rb + hb]))
            r1a, r2a, r1b, r2b = r1d[:n], r2d[:n], r1d[n:], r2d[n:]
            J[:, active] = ((r1a - r1) / h, (r1b - r1) / hb, (r2a - r2) / h, (r2b - r2) / hb)
        else:        # Broyden: the rank-one change that maps the last step to its change in r
            da_, db_ = ra - prev[0, active], rb - prev[1, active]
            dr1, dr2 = r1 - prev[2, active], r2 - prev[3, active]
            j11, j12, j21, j22 = J[:, active]
            norm = da_ * da_ + db_ * db_
            norm = np.where(norm > 0, norm, 1.0)
            e1, e2 = dr1 - (j11 * da_ + j12 * db_), dr2 - (j21 * da_ + j22 * db_)
            J[:, active] = (j11 + e1 * da_ / norm, j12 + e1 * db_ / norm,
                            j21 + e2 * da_ / norm, j22 + e2 * db_ / norm)
        prev[:, active] = (ra, rb, r1, r2)
        active = newton_move(a, b, stuck, active, ra, rb, J[:, active], r1, r2, lo, hi)
    return finished(solved, residual, a, b, lo_bound, hi_bound)


def support_residuals(ds: DoubleSupportCurves, wf: np.ndarray, duration: float):
    """``(r1, r2, ds)`` of the double supports ``ds`` (module docstring): (i) their end's w
    against the front curves' ``wf`` there, relative; (ii) their duration against
    ``duration`` [s]; NaN as 0 (an invalid curve is judged by its reason)."""
    r1 = (ds.curve.w[:, -1] - wf) / np.maximum(wf, 1e-12)
    r2 = ds.curve.t[:, -1] - duration
    return nan_to_num(r1), nan_to_num(r2), ds


def starting_support(path: ComPath, sig_tp, xd_tp, duration: float, lo_bound, hi_bound,
                     guess=None) -> tuple[np.ndarray, np.ndarray]:
    """Newton's start ``(σ_td, σ_lo)`` (B,): the instant switch widened by ``T xd_tp``, within
    the bounds, or ``guess`` where it is finite, ordered and within them."""
    sig_tp = nan_to_num(np.asarray(sig_tp, float))
    xd_tp = nan_to_num(np.asarray(xd_tp, float))
    dxs = points_at(path, sig_tp, 1)[:, 0]
    half = 0.5 * duration * xd_tp / np.where(dxs > 0, dxs, 1.0)
    a = np.minimum(np.maximum(sig_tp - half, lo_bound), hi_bound)
    b = np.minimum(np.maximum(sig_tp + half, lo_bound), hi_bound)
    if guess is not None:
        ga, gb = (batched(np.asarray(g, float), a.shape) for g in guess)
        use = np.isfinite(ga) & np.isfinite(gb) & (ga >= lo_bound) & (gb <= hi_bound) & (gb > ga)
        a, b = np.where(use, ga, a), np.where(use, gb, b)
    return a, b


def newton_move(a, b, stuck, active, ra, rb, jacobian, r1, r2, lo, hi, scale=None):
    """One Newton step of rows ``active`` (each its own 2x2 system, ``jacobian`` = (j11, j12,
    j21, j22)) from ``(ra, rb)``, written into ``a``, ``b`` (in place): halved from ``scale``
    (default 1) while it would cross the feet's bounds ``lo``, ``hi`` or leave the double
    support narrower than 0.02 of its width, at most to 2^-:data:`MAX_HALVINGS`; a row that
    needed a scale under 1e-3 four times running (``stuck``, in place) has no solution inside,
    nor has one whose system is singular or whose step is not finite (it stops at once).
    Returns the rows still iterating."""
    j11, j12, j21, j22 = jacobian
    det = j11 * j22 - j12 * j21
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        da = -(j22 * r1 - j12 * r2) / det
        db = -(-j21 * r1 + j11 * r2) / det
    # a singular or overflowing system: no step, and the row stops (finished judges it)
    broken = ~(np.isfinite(da) & np.isfinite(db))
    if broken.any():
        da, db = np.where(broken, 0.0, da), np.where(broken, 0.0, db)
    width = rb - ra
    scale = np.ones(len(active)) if scale is None else scale(ra, rb, da, db, lo, hi, width)
    floor = 2.0 ** -MAX_HALVINGS
    for _halve in range(MAX_HALVINGS):
        na, nb = ra + scale * da, rb + scale * db
        bad = ((na < lo) | (nb > hi) | (nb - na <= 0.02 * width)) & (scale > floor)
        if not bad.any():
            break
        scale = np.where(bad, 0.5 * scale, scale)
    stuck[active] = np.where(broken, 4, np.where(scale < 1e-3, stuck[active] + 1, 0))
    a[active] = np.minimum(np.maximum(ra + scale * da, lo), hi)
    b[active] = np.minimum(np.maximum(rb + scale * db, lo), hi)
    return active[stuck[active] < 4]


def finished(solved, residual, a, b, lo_bound, hi_bound) -> DoubleSupportSolution:
    """The solution from ``solved`` (``(rows, r1, r2, curves)`` of the rows done, as evaluated
    at their ``(a, b)``), the other rows evaluated at their last iterate, and the verdict."""
    B = len(a)
    left = np.ones(B, bool)
    for rows, *_ in solved:
        left[rows] = False
    left = np.flatnonzero(left)
    if left.size:          # the rows not done at their last iterate: evaluated there
        solved.append((left,) + residual(left, a[left], b[left]))
    r1, r2, ds = _gathered(solved, B)
    ok = ((np.abs(r1) <= W_TOL * 1e3) & (np.abs(r2) <= T_TOL * 1e3) & (b > a)
          & (ds.curve.reason == OK) & (a >= lo_bound) & (b < hi_bound - LIFTOFF_GAP))
    reason = np.where(ok, OK, DOUBLE_SUPPORT)
    return DoubleSupportSolution(np.where(ok, a, np.nan), np.where(ok, b, np.nan), reason, ds)
