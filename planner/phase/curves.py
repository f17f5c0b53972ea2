"""Phase curves of the CoM on a path, from a foot and its apex velocity (docs/math.md section 3).

Two methods, vectorised over a batch of feet:

``exact``
    ``w = xd^2`` obeys the linear ODE ``dw/dσ = a(σ) w + b(σ)`` in the path parameter σ, so
    ``w = e^{A} (w_0 + \\int e^{-A} b)`` with ``A = \\int a``. Both integrals are taken
    spectrally on Chebyshev-Lobatto panels clipped to the path's pieces (no panel straddles a
    joint, where g'' jumps): error near machine precision for smooth pieces.
``perturbation``
    The paper's eqs. (7)-(9): explicit Euler on w over uniform steps in x (first order).

A curve runs *outward* from its foot: forward (to larger x) or backward. Nodes where the
contact geometry is singular (D <= 0), the path folds back, or the CoM stops (w <= 0) and every
node beyond them are marked invalid.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np

from ..arrays import every
from ..geometry import graph
from ..geometry.path import ComPath
from ..model.dynamics import (contact_lever, sagittal_acceleration_w,
                              vertical_acceleration)
from ..model.reasons import Reason
from . import ode, perturbation
from .panels import (grading, grading_levels, panel_breaks, piece_geometry, piece_range,
                     points_at, span_bounds)
from .spectral import Panel, cumulative, interpolate, panel

PHASE_METHODS = ("exact", "perturbation")

# Reason codes of invalid curves (planner.model.reasons.Reason), as plain integers for arrays.
OK, SINGULAR, STOPS, FOLDS = (int(r) for r in (Reason.OK, Reason.SINGULAR, Reason.STOPS,
                                               Reason.FOLDS))


class Deferred:
    """A value computed on first use and then kept: the time integrals of phase curves and
    transitions, which the searches never read (only the records and the figures do)."""

    __slots__ = ("_make", "_value")

    def __init__(self, make: Callable[[], object]):
        self._make, self._value = make, None

    def __call__(self):
        if self._make is not None:
            self._value, self._make = self._make(), None
        return self._value


def derived(value, change: Callable):
    """``change(value)``, deferred when ``value`` is a :class:`Deferred` (not computed yet or
    not): the row selections and flips of deferred node arrays."""
    if isinstance(value, Deferred):
        return Deferred(lambda: change(value()))
    return change(value)


def resolved(value):
    """The value of a :class:`Deferred`, or ``value`` itself."""
    return value() if isinstance(value, Deferred) else value


@dataclass(frozen=True, eq=False)
class PhaseCurves:
    """A batch of phase curves sampled at nodes ordered outward from each foot.

    Arrays have shape (B, M) for B feet and M nodes (flattened panels for the exact method).
    ``t`` is the time [s] from the apex over the foot (negative behind the foot); it is
    stored as ``times``, an array or a :class:`Deferred` one (computed when first read, the
    same numbers).
    """

    method: str
    foot: np.ndarray          # (B, 2) [m]
    sigma: np.ndarray         # (B, M) global path parameter (piece index + s)
    x: np.ndarray             # (B, M) [m]
    z: np.ndarray             # (B, M) [m]
    dz: np.ndarray            # (B, M) path slope g'(x)
    w: np.ndarray             # (B, M) xd^2 [m^2/s^2]; NaN where invalid
    times: np.ndarray | Deferred   # (B, M) [s]: ``t``
    valid: np.ndarray         # (B, M) bool
    reason: np.ndarray        # (B,) first failure code along the curve (OK if none)
    dx_dsigma: np.ndarray     # (B, M) X'(σ)
    d2z: np.ndarray           # (B, M) path curvature term g''(x) [1/m]
    panel_shape: tuple[int, int] | None = None  # (P, n) for the exact method
    widths: np.ndarray | None = None            # (B, P) signed panel widths in σ
    lever: np.ndarray | None = None             # (B, M) contact lever D [m], as propagated
    grade: int = 0                              # levels of apex grading of the panels

    def take(self, rows) -> PhaseCurves:
        """The curves of ``rows`` (an index array or a slice) of the batch."""
        pick = lambda a: None if a is None else a[rows]
        return PhaseCurves(self.method, self.foot[rows], self.sigma[rows], self.x[rows],
                           self.z[rows], self.dz[rows], self.w[rows],
                           derived(self.times, lambda t: t[rows]), self.valid[rows],
                           self.reason[rows], self.dx_dsigma[rows], self.d2z[rows],
                           self.panel_shape, pick(self.widths), pick(self.lever), self.grade)

    @property
    def t(self) -> np.ndarray:
        """Time [s] from the apex over the foot at each node (B, M), NaN where invalid."""
        return resolved(self.times)

    @cached_property
    def xd(self) -> np.ndarray:
        """Sagittal velocity [m/s] (computed once: the energy and the stance limits read it)."""
        return np.sqrt(self.w)

    @property
    def zd(self) -> np.ndarray:
        """Vertical velocity [m/s]: zd = g'(x) xd."""
        return self.dz * self.xd

    @property
    def xdd(self) -> np.ndarray:
        """Sagittal acceleration [m/s^2] from eq. (6) (with the lever D the propagation
        computed, when it kept it)."""
        px, pz = self.foot[:, 0:1], self.foot[:, 1:2]
        lever = contact_lever(self.x, self.z, self.dz, px, pz) if self.lever is None \
            else self.lever
        return sagittal_acceleration_w(self.x, self.xd**2, self.d2z, px, lever)

    @property
    def zdd(self) -> np.ndarray:
        """Vertical acceleration [m/s^2]: zdd = g'' xd^2 + g' xdd (with ``w`` for xd^2)."""
        return vertical_acceleration(self.w, self.xdd, self.dz, self.d2z)



#: The largest finite float, what :func:`nan_to_num` gives for +inf.
_FLOAT_MAX = float(np.finfo(float).max)


def codes(n: int) -> np.ndarray:
    """``n`` reason codes, each :data:`OK` (``np.full(n, OK)`` at a fraction of its cost)."""
    out = np.empty(n, int)
    out.fill(OK)
    return out


def nan_to_num(a: np.ndarray) -> np.ndarray:
    """``numpy.nan_to_num(a)`` of a float array (NaN -> 0, +-inf -> +-the largest finite
    float, every other number itself), in three operations (a fraction of numpy's cost on
    the small arrays of a step); ``a`` itself when every number is finite already (the usual
    case, one check; the callers only read the result)."""
    if every(np.isfinite(a)):
        return a
    return np.minimum(np.maximum(np.where(a == a, a, 0.0), -_FLOAT_MAX), _FLOAT_MAX)


def _first_false(ok: np.ndarray) -> np.ndarray:
    """Index of the first False along the last axis, ``ok.shape[-1] + 1`` where there is none."""
    first = np.argmin(ok, axis=-1)
    return np.where(ok.all(axis=-1), ok.shape[-1] + 1, first)


def _prefix_valid(ok: np.ndarray, first: np.ndarray | None = None) -> np.ndarray:
    """True up to (before) the first False along the last axis (``first``: its index, from
    :func:`_first_false`, when known)."""
    first = _first_false(ok) if first is None else first
    return np.arange(ok.shape[-1]) < first[..., None]


def sigma_of_x(path: ComPath, x) -> np.ndarray:
    """Global path parameter σ = piece index + s at horizontal position x."""
    idx, s = path.locate(x)
    return idx + s


def _as_batch(path, foot, v_apex, x_to):
    foot = np.atleast_2d(np.asarray(foot, dtype=float))
    batch = foot.shape[0]
    v = np.broadcast_to(np.asarray(v_apex, dtype=float), (batch,)).copy()
    x_to = np.broadcast_to(np.asarray(x_to, dtype=float), (batch,)).copy()
    return foot, v, x_to


def propagate_exact(path: ComPath, foot, v_apex, x_to, nodes: int = 20,
                    subdivide: int = 1, grade: int | None = None) -> PhaseCurves:
    """Exact phase curves from each foot (B, 2) with apex velocity ``v_apex`` [m/s] to ``x_to``.

    Parameters
    ----------
    nodes
        Chebyshev-Lobatto nodes per panel.
    subdivide
        Equal sub-panels per (clipped) path piece.
    grade
        Levels of geometric panel grading towards both ends of the span; None chooses them
        from the apex length (see :func:`grading_levels`).
    """
    foot, v, x_to = _as_batch(path, foot, v_apex, x_to)
    sig_f = sigma_of_x(path, foot[:, 0])
    sig_e = sigma_of_x(path, x_to)
    return _propagate_sigma(path, foot, v, sig_f, sig_e, panel(nodes), subdivide, grade)


def propagate_sigma(path: ComPath, foot, v_apex, sigma_from, sigma_to, nodes: int = 20,
                    subdivide: int = 1, grade: int | None = None,
                    bounds: tuple[float, float] | None = None) -> PhaseCurves:
    """Exact phase curves between path parameters (σ = piece index + s) instead of x.

    The same curves as :func:`propagate_exact` for ``sigma_from`` = σ(foot x) and
    ``sigma_to`` = σ(``x_to``), without inverting X(s) when the σ are already known (the
    transition σ, the σ of the feet of an earlier pass). ``bounds``: the lowest and the
    highest σ of the spans, when the caller has them.
    """
    foot = np.atleast_2d(np.asarray(foot, dtype=float))
    batch = (foot.shape[0],)
    v, sig_f, sig_e = (batched(a, batch) for a in (v_apex, sigma_from, sigma_to))
    return _propagate_sigma(path, foot, v, sig_f, sig_e, panel(nodes), subdivide, grade,
                            bounds)


def propagate_spans(path: ComPath, foot, sigma_from, sigma_to, rows, v_apex, nodes: int = 20,
                    subdivide: int = 1, grade: int = 0,
                    bounds: tuple[float, float] | None = None) -> PhaseCurves:
    """:func:`propagate_sigma` of the curves ``(foot[rows[i]], v_apex[i], sigma_from[rows[i]],
    sigma_to[rows[i]])``: each distinct span (foot and σ interval) propagated once, each
    velocity by the closed form (the ODE is linear in ``w``), the numbers of
    ``propagate_sigma(path, foot[rows], v_apex, sigma_from[rows], sigma_to[rows], ...)`` bit for
    bit (``grade`` that batch's levels; ``bounds`` its σ bounds, or None)."""
    foot = np.atleast_2d(np.asarray(foot, dtype=float))
    rows = np.asarray(rows, int)
    batch = (foot.shape[0],)
    sig_f, sig_e = (batched(a, batch) for a in (sigma_from, sigma_to))
    v = batched(v_apex, rows.shape)
    return _propagate_sigma(path, foot, v, sig_f, sig_e, panel(nodes), subdivide,
                            grade, bounds, rows)


def propagate_together(path: ComPath, parts, nodes: int = 20, subdivide: int = 1,
                       grade: int | None = None) -> list[PhaseCurves]:
    """:func:`propagate_sigma` of each part, together where they may be (see
    :func:`propagate_joined`)."""
    return propagate_joined(path, parts, nodes, subdivide, grade)[1]


def propagate_joined(path: ComPath, parts, nodes: int = 20, subdivide: int = 1,
                     grade: int | None = None) -> tuple[PhaseCurves | None, list[PhaseCurves]]:
    """:func:`propagate_sigma` of each part ``(foot (B, 2), v_apex, sigma_from, sigma_to)``,
    in one batch where that gives each part its own numbers, bit for bit, else one call per
    part.

    A curve's numbers depend on its own row and on what its batch shares: the panels' count
    (the pieces the batch meets) and the grading. Parts that agree on both, each with at least
    two panel rows (a product of one row rounds differently), are propagated together; the
    landscape's two stance batches (back foot to the transition, front foot to it) mostly do.

    Returns the joined batch (the parts' rows in order; None when they were propagated apart)
    and the parts' curves (row slices of the joined batch when there is one).
    """
    pan = panel(nodes)
    rows = []
    for foot, v, sig_from, sig_to in parts:
        foot = np.atleast_2d(np.asarray(foot, dtype=float))
        rows.append((foot,) + tuple(batched(a, (len(foot),)) for a in (v, sig_from, sig_to)))
    grades = [grade] * len(rows)
    if grade is None:      # grading_levels of each part, the path evaluated once for all
        pts, at = points_at(path, np.concatenate([sig for r in rows for sig in r[2:]])), 0
        for i, (foot, v, _, _) in enumerate(rows):
            n = len(foot)
            grades[i] = grading(foot, v, pts[at:at + n], pts[at + n:at + 2 * n])
            at += 2 * n
    bounds = [span_bounds(r[2], r[3]) for r in rows]
    spans = [piece_range(path, lo, hi) for lo, hi in bounds]
    panels = [((k_hi - k_lo) * subdivide + 2 * g) for (k_lo, k_hi), g in zip(spans, grades)]
    if len(rows) > 1 and len(set(grades)) == 1 and len(set(spans)) == 1 and \
            all(len(r[0]) * n >= 2 for r, n in zip(rows, panels)):
        joined = _propagate_sigma(path, *(np.concatenate(a) for a in zip(*rows)), pan,
                                  subdivide, grades[0], (min(lo for lo, _ in bounds),
                                                         max(hi for _, hi in bounds)))
        ends = np.cumsum([0] + [len(r[0]) for r in rows])
        return joined, [joined.take(slice(a, b)) for a, b in zip(ends[:-1], ends[1:])]
    return None, [_propagate_sigma(path, *r, pan, subdivide, g, b)
                  for r, g, b in zip(rows, grades, bounds)]


def batched(a, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` as a float array of ``shape``: itself when it is one, else broadcast to it (into a
    new array: ``np.broadcast_to``'s numbers at a fraction of its cost on small batches)."""
    a = np.asarray(a, dtype=float)
    if a.shape == shape:
        return a
    out = np.empty(shape)
    out[...] = a
    return out


def _propagate_sigma(path: ComPath, foot, v, sig_f, sig_e, pan: Panel, subdivide: int,
                     grade: int | None = None,
                     bounds: tuple[float, float] | None = None,
                     rows: np.ndarray | None = None) -> PhaseCurves:
    """The exact curves of the spans ``sig_f -> sig_e`` from ``foot`` (B, 2) at apex velocity
    ``v``; with ``rows`` the curves of rows ``rows`` of that batch instead, each at its own
    ``v`` (len(rows),): the ODE is linear in ``w = xd^2``, so the path geometry and both
    integrals ``E``, ``C`` (which do not depend on the apex velocity) are taken once per span
    and each curve is ``(v^2 + C) / E`` (the same numbers as its own propagation, bit for bit;
    ``grade`` must then be given)."""
    if grade is None:
        grade = grading_levels(path, foot, v, sig_f, sig_e)
    start, end, piece, one = panel_breaks(path, sig_f, sig_e, subdivide, grade, bounds)
    widths = end - start                                        # (B, P) signed
    sigma = start[..., None] + pan.unit * widths[..., None]   # (B, P, n)
    s = sigma - (piece[..., None] if one is None else one)     # (one: a number, not broadcast)
    (x, z), (xs, zs), (xss, zss) = piece_geometry(path, piece if one is None else one, s)
    px, pz = foot[:, 0, None, None], foot[:, 1, None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        dz, d2z = graph.derivatives(xs, zs, xss, zss)
        lever = contact_lever(x, z, dz, px, pz)
        lever_ok = lever > 0
        geometry_ok = lever_ok & (xs > 0)
        # The linear ODE dw/dσ = a w + b (planner.phase.ode), nothing added where D <= 0
        # (no masking needed where the whole batch is regular, the common case).
        regular = every(geometry_ok)
        coef = ode.factor(xs, x, px, lever if regular else np.where(geometry_ok, lever, 1.0))
        if not regular:
            coef[~geometry_ok] = 0.0
        half = 0.5 * widths[..., None]                         # (each integral's scale)
        A = cumulative(ode.rate(coef, d2z if regular else np.where(geometry_ok, d2z, 0.0)),
                       widths, pan, half)
        E = np.exp(-A, out=A)
        C = cumulative(ode.forcing(coef, E), widths, pan, half)
        if rows is not None:        # each span's geometry and integrals, at each row's v
            foot, widths, half, E, C, x, z, dz, d2z, xs, sigma, lever, lever_ok, \
                geometry_ok = (a[rows] for a in (foot, widths, half, E, C, x, z, dz, d2z, xs,
                                                 sigma, lever, lever_ok, geometry_ok))
        w = ode.closed_form((v ** 2)[:, None, None], E, C)
    B, P, n = x.shape
    flat = lambda arr: arr.reshape(B, P * n)
    w, x, z, dz, d2z, xs, sigma, lever = map(flat, (w, x, z, dz, d2z, xs, sigma, lever))
    w_ok = w > 0
    if regular and every(w_ok):     # every node valid (the common case): nothing to find
        valid, reason = w_ok, codes(B)
    else:
        i_sing, i_geo, i_stop = (_first_false(flat(a)) for a in (lever_ok, geometry_ok, w_ok))
        valid = _prefix_valid(w_ok, np.minimum(i_geo, i_stop))
        reason = _reason_at(i_sing, i_geo, i_stop, P * n + 1)
        w[~valid] = np.nan

    def time_integral() -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            inv_xd = np.where(valid, xs / np.sqrt(np.where(valid, w, 1.0)), 0.0)
        t = cumulative(inv_xd.reshape(B, P, n), widths, pan, half).reshape(B, P * n)
        t[~valid] = np.nan
        return t

    return PhaseCurves("exact", foot, sigma, x, z, dz, w, Deferred(time_integral), valid, reason,
                       xs, d2z, (P, n), widths, lever, grade)


def _first_reason(lever_ok, geometry_ok, w_ok) -> np.ndarray:
    """First failure along each curve (outward order)."""
    return _reason_at(*(_first_false(ok) for ok in (lever_ok, geometry_ok, w_ok)),
                      lever_ok.shape[-1] + 1)


def _reason_at(i_sing, i_geo, i_stop, big: int) -> np.ndarray:
    """First failure along each curve from the index of its first singular node (D <= 0), of
    its first node singular or folding back, and of its first stop (``big`` where none)."""
    i_fold = np.where(i_geo < i_sing, i_geo, big)
    reason = np.full(i_sing.shape, OK)
    earliest = np.minimum(np.minimum(i_sing, i_fold), i_stop)
    reason = np.where((earliest == i_stop) & (i_stop < big), STOPS, reason)
    reason = np.where((earliest == i_fold) & (i_fold < big), FOLDS, reason)
    reason = np.where((earliest == i_sing) & (i_sing < big), SINGULAR, reason)
    return reason


def propagate_perturbation(path: ComPath, foot, v_apex, x_to, steps: int = 1000) -> PhaseCurves:
    """The paper's perturbation method, eqs. (7)-(9): explicit Euler on w over x.

    ``w_{k+1} = w_k + 2 f(x_k, xd_k) (x_{k+1} - x_k)`` on ``steps`` uniform steps from the foot,
    solved over the whole batch at once (:mod:`planner.phase.perturbation`); the times are
    computed when first read.
    """
    foot, v, x_to = _as_batch(path, foot, v_apex, x_to)
    nodes = perturbation.euler_nodes(path, foot, x_to, steps)
    w = perturbation.euler_w(nodes, foot[:, 0], v**2)
    lever_ok = nodes.lever > 0
    geometry_ok = lever_ok & (nodes.xs > 0)
    w_ok = w > 0
    if every(geometry_ok) and every(w_ok):         # (the usual case: no index searches)
        valid, reason = geometry_ok, codes(len(foot))
    else:
        valid = _prefix_valid(geometry_ok) & _prefix_valid(w_ok)
        reason = _first_reason(lever_ok, geometry_ok, w_ok)
        w = np.where(valid, w, np.nan)
    dx = nodes.dx
    times = Deferred(lambda: perturbation.euler_times(w, dx))
    return PhaseCurves("perturbation", foot, nodes.sigma, nodes.x, nodes.z, nodes.dz, w, times,
                       valid, reason, nodes.xs, nodes.d2z, lever=nodes.lever)


def phase_curve(path: ComPath, foot, v_apex: float, x_to: float, method: str = "exact",
                **options) -> PhaseCurves:
    """Phase curves from ``foot`` [(x, z) m, or a (B, 2) batch] with apex velocity ``v_apex``
    [m/s] out to ``x_to`` [m] (forward if ``x_to`` > foot x, else backward).

    ``method`` is ``"exact"`` (options ``nodes``, ``subdivide``) or ``"perturbation"``
    (option ``steps``).
    """
    if method == "exact":
        return propagate_exact(path, foot, v_apex, x_to, **options)
    if method == "perturbation":
        return propagate_perturbation(path, foot, v_apex, x_to, **options)
    raise ValueError(f"unknown phase method {method!r}; use one of {PHASE_METHODS}")


def interpolate_exact(curves: PhaseCurves, values: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Spectral interpolation of node ``values`` (B, M) of exact curves at σ (B,)."""
    P, n = curves.panel_shape
    pan = panel(n)
    B = values.shape[0]
    sig = curves.sigma.reshape(B, P, n)
    start, end = sig[:, :, 0], sig[:, :, -1]
    rows = np.arange(B)
    if P == 1:        # one panel: it is the first holding σ, or the first of none
        j = np.zeros(B, int)
    else:
        lo, hi = np.minimum(start, end), np.maximum(start, end)
        inside = (sigma[:, None] >= lo - 1e-14) & (sigma[:, None] <= hi + 1e-14) & (hi > lo)
        j = np.argmax(inside, axis=1)
    width = (end - start)[rows, j]
    tloc = np.minimum(np.maximum(                                       # np.clip to [-1, 1]
        2.0 * (sigma - start[rows, j]) / np.where(width != 0, width, 1.0) - 1.0, -1.0), 1.0)
    vals = values.reshape(B, P, n)[rows, j]
    return interpolate(vals, tloc, pan)
