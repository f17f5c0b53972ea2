"""Step transitions: where the back foot's forward sagittal phase curve meets the front foot's
backward one (docs/math.md section 4), with continuous position and velocity.

``root``
    The exact intersection of the two curves: bracketed at the nodes, then refined by
    safeguarded Newton on the spectral interpolant of ``w1 - w2`` (exact phase) or linearly
    (perturbation phase).
``polyfit``
    The paper's method: a 6th-degree polynomial fitted to each sagittal curve xd(x), the real
    root of their difference inside (p1_x, p2_x); if several, the one nearest the bracket.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..arrays import every, some
from ..geometry.path import ComPath
from ..model.reasons import Reason
from .curves import (OK, Deferred, PhaseCurves, batched, codes, derived, interpolate_exact,
                     nan_to_num, phase_curve, propagate_sigma, propagate_spans, resolved,
                     sigma_of_x)
from .panels import pair_grading_levels, points_at
from .spectral import panel, root

TRANSITION_METHODS = ("root", "polyfit")

# Reason codes beyond the phase curves' (planner.model.reasons.Reason), as plain integers.
NO_TRANSITION, OUTSIDE_PATH, ORDER = (int(r) for r in (Reason.NO_TRANSITION, Reason.OUTSIDE_PATH,
                                                       Reason.ORDER))


@dataclass(frozen=True, eq=False)
class Transitions:
    """Transition states for a batch of (back, front) foot pairs; NaN where infeasible.

    ``state`` holds ``(x, z, xd, zd)`` and ``times`` ``(t_back, t_front)``, each the arrays or
    a :class:`~planner.phase.curves.Deferred` computed when first read (the searches read
    neither; the records, limits of the transition and figures do).
    """

    sigma: np.ndarray    # global path parameter at the transition
    state: tuple[np.ndarray, ...] | Deferred           # (x, z, xd, zd), below
    times: tuple[np.ndarray, np.ndarray] | Deferred   # (t_back, t_front), below
    reason: np.ndarray   # (B,) codes, see planner.model.reasons.Reason
    back: PhaseCurves
    front: PhaseCurves   # flipped so that its nodes ascend like ``back``'s

    x = property(lambda self: resolved(self.state)[0], doc="[m] (B,)")
    z = property(lambda self: resolved(self.state)[1], doc="[m] (B,)")
    xd = property(lambda self: resolved(self.state)[2], doc="[m/s] (B,)")
    zd = property(lambda self: resolved(self.state)[3], doc="[m/s] (B,)")

    @property
    def feasible(self) -> np.ndarray:
        return self.reason == OK

    @property
    def t_back(self) -> np.ndarray:
        """[s] from the back apex to the transition (B,)."""
        return resolved(self.times)[0]

    @property
    def t_front(self) -> np.ndarray:
        """[s] from the transition to the front apex (B,)."""
        return resolved(self.times)[1]

    @property
    def sigma_back(self) -> np.ndarray:
        """Path parameter σ of each back foot (the first node of ``back``), (B,)."""
        return self.back.sigma[:, 0]

    @property
    def sigma_front(self) -> np.ndarray:
        """Path parameter σ of each front foot (the last node of the flipped ``front``), (B,)."""
        return self.front.sigma[:, -1]

    def reasons(self) -> list[str]:
        return [Reason(int(r)).message for r in self.reason]

    def take(self, rows) -> Transitions:
        """The transitions of ``rows`` (an index array or a slice) of the batch."""
        pick = lambda arrays: tuple(a[rows] for a in arrays)
        return Transitions(self.sigma[rows], derived(self.state, pick), derived(self.times, pick),
                           self.reason[rows], self.back.take(rows), self.front.take(rows))


def _flip(c: PhaseCurves, rows: slice = slice(None)) -> PhaseCurves:
    """The curves ``rows`` of ``c`` with their node order reversed (backward curves on the
    same nodes, now ascending in x)."""
    rev = lambda a: a[rows, ::-1]
    widths = None if c.widths is None else -c.widths[rows, ::-1]
    return PhaseCurves(c.method, c.foot[rows], rev(c.sigma), rev(c.x), rev(c.z), rev(c.dz),
                       rev(c.w), derived(c.times, rev), rev(c.valid), c.reason[rows],
                       rev(c.dx_dsigma), rev(c.d2z), c.panel_shape, widths,
                       None if c.lever is None else rev(c.lever), c.grade)


def pair_curves(path: ComPath, back, front, v_back, v_front, phase: str = "exact",
                **phase_options) -> tuple[PhaseCurves, PhaseCurves]:
    """Back foot's forward curves and front feet's backward curves on [p1_x, p2_x], ascending."""
    front = np.atleast_2d(np.asarray(front, dtype=float))
    back = batched(back, front.shape)
    if phase == "exact":   # invert X(s) once per foot, not once per curve end
        B = len(front)
        sig = sigma_of_x(path, np.concatenate([back[:, 0], front[:, 0]]))
        sig_back, sig_front = sig[:B], sig[B:]
        v = np.concatenate([batched(v_back, (B,)), batched(v_front, (B,))])
        # Both curves must sit on the same nodes (they are compared node by node): one grading.
        # Both curves span the same σ interval, so they share their panels: one batch of both.
        feet, ends = np.concatenate([back, front]), np.concatenate([sig_front, sig_back])
        bounds = float(sig.min()), float(sig.max())    # (of every span: its ends are sig's)
        if phase_options.get("grade") is None:     # the larger of the two curves' levels
            phase_options = dict(phase_options,
                                 grade=pair_grading_levels(path, feet, v, sig, bounds))
        distinct = distinct_curves(feet, v, ends)
        if distinct is None:
            both = propagate_sigma(path, feet, v, sig, ends, bounds=bounds, **phase_options)
        else:     # each span once (a batch over velocity levels holds each many times), each
            first, inverse = distinct      # velocity from its integrals (linear in w)
            both = propagate_spans(path, feet[first], sig[first], ends[first], inverse, v,
                                   bounds=bounds, **phase_options)
        return both.take(slice(0, B)), _flip(both, slice(B, 2 * B))
    c1 = phase_curve(path, back, v_back, front[:, 0], method=phase, **phase_options)
    c2 = phase_curve(path, front, v_front, back[:, 0], method=phase, **phase_options)
    return c1, _flip(c2)


def distinct_curves(feet: np.ndarray, v: np.ndarray, ends: np.ndarray):
    """``(first, inverse)``: the rows of the distinct spans of a batch of curves (foot (B, 2)
    and σ of the span's end (B,), whatever the apex velocity (B,)) and, for each row, its span
    among them; None when there are no repeats to share (one velocity, or every span
    distinct).

    A curve's numbers depend on its own row and on what the whole batch shares (its panels'
    count and grading, kept by the distinct rows), and its velocity enters only the closed
    form ``(v^2 + C) / E`` of the span's integrals, so each distinct span computed once and
    each row's velocity applied to it is the batch's, bit for bit
    (:func:`~planner.phase.curves.propagate_spans`).
    """
    if len(v) < 3 or not some(v != v[0]):
        return None
    first, inverse = unique_rows(np.column_stack([feet, ends]))
    if len(first) == len(v) or len(first) < 2:
        return None
    return first, inverse


def unique_rows(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(first, inverse)`` of the distinct rows of ``key`` (m, k), in lexicographic order: the
    index of each one's first occurrence, and each row's among them (``numpy.unique(key,
    axis=0, return_index=True, return_inverse=True)``'s, by a stable sort of the columns,
    several times faster)."""
    order = np.lexsort(key.T[::-1])
    ordered = key[order]
    head = np.ones(len(key), bool)
    if len(key) > 1:
        np.any(ordered[1:] != ordered[:-1], axis=1, out=head[1:])
    inverse = np.empty(len(key), int)
    inverse[order] = np.cumsum(head) - 1
    return order[head], inverse


def step_transitions(path: ComPath, back, front, v_back, v_front,
                     method: str = "root", phase: str = "exact", **phase_options) -> Transitions:
    """Transitions between a back foot (2,) and one or many front feet (B, 2), or between
    pairs: one back foot per front foot (B, 2).

    Parameters
    ----------
    v_back, v_front
        Apex velocities [m/s] over the back and front foot: numbers or one per pair (B,).
    method
        ``"root"`` or ``"polyfit"``.
    phase
        ``"exact"`` or ``"perturbation"``; ``phase_options`` go to the propagation.
    """
    if method not in TRANSITION_METHODS:
        raise ValueError(f"unknown transition method {method!r}; use one of {TRANSITION_METHODS}")
    front = np.atleast_2d(np.asarray(front, dtype=float))
    back = batched(back, front.shape)
    x0, x1 = path.x_range
    reason = codes(len(front))
    fx, bx = front[:, 0], back[:, 0]
    # (where every foot is on the path and every front ahead of its back, the usual case, no
    # mask is made; a NaN fails each test)
    if len(fx) and not (float(fx.max()) <= x1 + 1e-12 and float(fx.min()) >= x0 - 1e-12
                        and float(bx.min()) >= x0 - 1e-12 and every(fx > bx)):
        reason[(fx > x1 + 1e-12) | (fx < x0 - 1e-12) | (bx < x0 - 1e-12)] = OUTSIDE_PATH
        reason[(reason == OK) & (fx <= bx)] = ORDER
    c1, c2 = pair_curves(path, back, front, v_back, v_front, phase, **phase_options)
    d = c1.w - c2.w
    # Bracket: first node pair (k-1, k), both valid, where d goes from < 0 to >= 0.
    up = (d[:, :-1] < 0) & (d[:, 1:] >= 0)
    if not (every(c1.valid) and every(c2.valid)):     # (no masks where every node is valid)
        both = c1.valid & c2.valid
        up &= both[:, 1:] & both[:, :-1]
    k = np.argmax(up, axis=1) + 1
    rows = np.arange(len(front))
    has = up[rows, k - 1]         # (argmax is 0 on a row without a bracket)
    if not every(has):    # (where every pair meets, no reason or node index changes here)
        reason[(reason == OK) & ~has] = NO_TRANSITION
        # Which curve failed first explains a missing transition better, if any did.
        phase_fail = np.where(c1.reason != OK, c1.reason, c2.reason)
        reason = np.where((reason == NO_TRANSITION) & (phase_fail != OK), phase_fail, reason)
        k = np.where(has, k, 1)
    sig = _refine(c1, c2, d, k, rows)
    if method == "polyfit":
        sig = _polyfit_sigma(path, c1, c2, sig, back, front)
        reason[(reason == OK) & ~np.isfinite(sig)] = NO_TRANSITION
        # The state at the polyfit root is read between the nodes around that root.
        k = _bracket(c1.sigma, np.nan_to_num(sig), k)
    ok = reason == OK
    sig = np.where(ok, sig, np.nan)
    nan = lambda a: np.where(ok, a, np.nan)

    def state():
        sig_0 = nan_to_num(sig)
        pt, d1 = points_at(path, sig_0), points_at(path, sig_0, 1)
        xd_tp = np.sqrt(np.maximum(_interp_w(c1, sig_0, k, rows), 0.0))
        slope = d1[:, 1] / d1[:, 0]
        return nan(pt[:, 0]), nan(pt[:, 1]), nan(xd_tp), nan(slope * xd_tp)

    times = Deferred(lambda: tuple(nan(t) for t in _times(c1, c2, sig, k, rows)))
    return Transitions(sig, Deferred(state), times, reason, c1, c2)


def _refine(c1: PhaseCurves, c2: PhaseCurves, d, k, rows) -> np.ndarray:
    """σ of the root between nodes k-1 and k."""
    s_lo, s_hi = c1.sigma[rows, k - 1], c1.sigma[rows, k]
    if c1.method == "perturbation":
        d_lo, d_hi = d[rows, k - 1], d[rows, k]
        frac = np.where(d_hi != d_lo, -d_lo / np.where(d_hi != d_lo, d_hi - d_lo, 1.0), 0.0)
        return s_lo + frac * (s_hi - s_lo)
    P, n = c1.panel_shape
    B = d.shape[0]
    pan = panel(n)
    if P == 1:      # (every bracket lies in each row's only panel)
        same, vals, sig_panel = None, nan_to_num(d), c1.sigma
    else:
        j = k // n
        same = (k - 1) // n == j
        vals = nan_to_num(d.reshape(B, P, n)[rows, j])
        sig_panel = c1.sigma.reshape(B, P, n)[rows, j]
    start, end = sig_panel[:, 0], sig_panel[:, -1]
    width = np.where(end != start, end - start, 1.0)
    to_t = lambda sg: 2.0 * (sg - start) / width - 1.0
    # (the bracket's ends are nodes: the interpolant's values there are the nodes')
    t = root(vals, to_t(s_lo), to_t(s_hi), pan, ends=(nan_to_num(d[rows, k - 1]),
                                                       nan_to_num(d[rows, k])))
    sig = start + 0.5 * (t + 1.0) * width
    return sig if same is None else np.where(same, sig, s_hi)


def _bracket(sigma: np.ndarray, sig: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Index k of the node pair (k-1, k) whose σ span holds ``sig`` on each row (nodes ascend;
    duplicated nodes of empty panels are harmless); ``fallback`` where ``sig`` is outside."""
    k = np.count_nonzero(sigma < sig[:, None], axis=1)     # = searchsorted(row, sig, "left")
    inside = (k >= 1) & (k < sigma.shape[1])
    return np.where(inside, k, fallback)


def _interp_w(c1: PhaseCurves, sig, k, rows) -> np.ndarray:
    """w of the back curve at σ (transition state; ``sig`` finite, NaN given as 0)."""
    if c1.method == "perturbation":
        s_lo, s_hi = c1.sigma[rows, k - 1], c1.sigma[rows, k]
        w_lo, w_hi = c1.w[rows, k - 1], c1.w[rows, k]
        frac = np.where(s_hi != s_lo, (sig - s_lo) / np.where(s_hi != s_lo, s_hi - s_lo, 1.0), 0.0)
        return nan_to_num(w_lo + frac * (w_hi - w_lo))
    return interpolate_exact(c1, nan_to_num(c1.w), sig)


def _times(c1, c2, sig, k, rows):
    sig = np.nan_to_num(sig)
    if c1.method == "perturbation":
        s_lo, s_hi = c1.sigma[rows, k - 1], c1.sigma[rows, k]
        frac = np.where(s_hi != s_lo, (sig - s_lo) / np.where(s_hi != s_lo, s_hi - s_lo, 1.0), 0.0)
        lin = lambda a: a[rows, k - 1] + frac * (a[rows, k] - a[rows, k - 1])
        return lin(c1.t), -lin(c2.t)
    return (interpolate_exact(c1, np.nan_to_num(c1.t), sig),
            -interpolate_exact(c2, np.nan_to_num(c2.t), sig))


def _polyfit_sigma(path, c1, c2, sig_root, back, front) -> np.ndarray:
    """Paper's transition: degree-6 fits of xd(x) for both curves, real root in range."""
    xa, xb = back[:, 0], front[:, 0]
    mid, half = 0.5 * (xa + xb), 0.5 * (xb - xa)
    half = np.where(half > 0, half, 1.0)
    deg = 6

    powers = np.arange(deg + 1)

    def fit(c: PhaseCurves, rows=slice(None)) -> np.ndarray:
        # The normal equations of the weighted least squares from the power sums of t:
        # (V^T W V)[i, j] = sum w t^(i+j) and (V^T W y)[i] = sum w y t^i, one pass over the
        # (B, M) nodes per power instead of the (B, M, 7) Vandermonde and its product.
        t = (c.x - mid[rows, None]) / half[rows, None]
        y = np.nan_to_num(c.xd)
        wt = np.where(c.valid, 1.0, 0.0)
        t = np.where(c.valid, t, 0.0)          # (a weight-0 node adds nothing, even at NaN x)
        wty = wt * y
        moments = np.empty((len(t), 2 * deg + 1))
        rhs = np.empty((len(t), deg + 1))
        for j in range(2 * deg + 1):
            moments[:, j] = wt.sum(axis=1)
            if j <= deg:
                rhs[:, j] = wty.sum(axis=1)
                wty = wty * t
            wt = wt * t
        lhs = moments[:, powers[:, None] + powers[None, :]] + 1e-14 * np.eye(deg + 1)
        return np.linalg.solve(lhs, rhs[..., None])[..., 0]

    if c1.method == "perturbation" and c1.x.shape == c2.x.shape:
        # Both curves' Euler nodes are uniform over [p1_x, p2_x] (the back curve's outward,
        # the front's flipped), so on every row where all nodes are valid t is the same grid
        # and the fits are one projection of the difference of the curves (the same normal
        # equations, from the grid's power sums once; the rows' t agree with the grid's to
        # rounding). The other rows are fitted each with its own weights.
        diff = np.empty((len(xa), deg + 1))
        whole = c1.valid.all(axis=1) & c2.valid.all(axis=1)
        rows_w = np.flatnonzero(whole)
        if rows_w.size:       # (every node valid: xd is finite there)
            gap = c1.xd - c2.xd if rows_w.size == len(xa) else c1.xd[rows_w] - c2.xd[rows_w]
            for i, q in enumerate(uniform_projection(c1.x.shape[1], deg)):
                diff[rows_w, i] = gap @ q
        rest = np.flatnonzero(~whole)
        if rest.size:
            diff[rest] = fit(c1.take(rest), rest) - fit(c2.take(rest), rest)
    else:
        diff = fit(c1) - fit(c2)                                    # (B, 7) ascending powers
    x_guess = path.point(*_split(sig_root, path))[:, 0]
    lead = diff[:, -1]
    scale = np.abs(diff).max(axis=1)
    ok_lead = np.abs(lead) > 1e-14 * np.maximum(scale, 1e-300)
    comp = np.zeros((len(diff), deg, deg))
    comp[:, 1:, :-1] = np.eye(deg - 1)
    comp[:, :, -1] = -diff[:, :-1] / np.where(ok_lead, lead, 1.0)[:, None]
    roots = np.linalg.eigvals(comp)                                 # (B, 6) in t
    real = np.abs(roots.imag) < 1e-8
    tr = roots.real
    inside = real & (tr > -1.0) & (tr < 1.0) & ok_lead[:, None]
    xr = mid[:, None] + half[:, None] * tr
    dist = np.where(inside, np.abs(xr - x_guess[:, None]), np.inf)
    best = np.argmin(dist, axis=1)
    rows = np.arange(len(diff))
    x_root = np.where(np.isfinite(dist[rows, best]), xr[rows, best], np.nan)
    idx, s = path.locate(np.nan_to_num(x_root))
    return np.where(np.isfinite(x_root), idx + s, np.nan)


@lru_cache(maxsize=8)
def uniform_projection(nodes: int, deg: int = 6) -> np.ndarray:
    """(deg + 1, nodes): the rows taking a curve's values at ``nodes`` uniform points of
    [-1, 1] to the coefficients of its least-squares polynomial of degree ``deg`` in ascending
    powers (the normal equations with the fit's 1e-14 ridge)."""
    t = np.linspace(-1.0, 1.0, nodes)
    vander = t[:, None] ** np.arange(deg + 1)
    gram = vander.T @ vander + 1e-14 * np.eye(deg + 1)
    out = np.linalg.solve(gram, vander.T)
    out.flags.writeable = False
    return out


def _split(sig, path):
    sig = np.nan_to_num(sig)
    idx = np.clip(np.floor(sig), 0, path.n_segments - 1).astype(int)
    return idx, sig - idx
