r"""The minimum-length CoM path through the waypoints, inside the corridor (docs/math.md section 2).

The path runs from ``start`` through every waypoint; the segment between consecutive points is
the OGH/COH curve :func:`~planner.ogh.hermite_curve` with the points' headings, so the path is
G1 at the waypoints. Free waypoint heights are chosen inside the CoM corridor

.. math:: \mathrm{terrain}(x) + c_{min} \le z \le \mathrm{terrain}(x) + c_{max}

to minimise the total arc length, in two ways:

``family`` (the paper's)
    every free height sampled at ``z_samples`` values across its corridor interval; a segment
    candidate is rejected if it folds back in x, leaves the corridor or, when
    ``com_path.max_d2z`` is set, bends more than it (``|d2z/dx2|`` at its pieces' ends, which is
    exact for quadratic pieces); the minimum total length
    over the sampled grid is found exactly by dynamic programming along the chain (segment ``i``
    depends on ``z_i`` and ``z_{i+1}`` only).
``nlp``
    one Ipopt problem over the continuous free heights, warm-started from the family optimum;
    its result is re-checked exactly and kept only if it is feasible and not longer.

Feasibility (:func:`segment_check`, vectorised as :func:`batch_margin` for the family, and
used to re-check the NLP) is exact rather than sampled: x-monotonicity because every piece is a
quadratic (``X'`` is linear in ``s``), and the corridor margin because between two terrain
vertices the corridor bounds are linear in x, so the margin along a piece is a cubic in ``s``
whose minimum is at an end of the interval (every terrain vertex is one) or at a root of its
derivative. :meth:`PathPlan.verify` certifies the final path the same way but locates the
vertices with :meth:`~planner.path.ComPath.locate`. Heights and lengths are in metres, angles in
radians.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..errors import InfeasibleError
from ..geometry.hermite import hermite_power_coefficients
from ..geometry.ogh import Curve, hermite_curve, hermite_curve_casadi, region_margins_casadi
from ..geometry.path import ComPath

#: Corridor tolerance [m]: a margin above ``-CORRIDOR_TOL`` counts as inside.
CORRIDOR_TOL = 1e-9
#: Relative tolerance of the ``com_path.max_d2z`` check: ``|d2z/dx2| <= max_d2z (1 + D2Z_RTOL)``.
D2Z_RTOL = 1e-9
#: The NLP keeps its ``max_d2z X'^3 -+ cross`` rows at least this far from 0 (Ipopt relaxes
#: bounds by about 1e-8), so that its result passes the exact re-check.
D2Z_SLACK = 1e-7
#: The NLP keeps every region margin (ogh.region_margins_casadi) at least this far from 0.
REGION_SLACK = 1e-6
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
_GL_S, _GL_W = 0.5 * (_GL_NODES + 1.0), 0.5 * _GL_WEIGHTS
_IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


# -- feasibility of one segment (shared by the family and the NLP re-check) -------------------
class SegmentCheck(NamedTuple):
    """Feasibility of one candidate segment.

    Attributes
    ----------
    min_dx
        Smallest ``X'(s)`` over the curve [m per unit s]; must be > 0 (x-monotone).
    margin
        Smallest vertical distance to the corridor's nearer bound [m], negative when outside;
        ``-inf`` when the curve folds back (the corridor is not a function of x then).
    where
        x [m] where ``margin`` is attained.
    d2z
        Largest ``|d2z/dx2|`` over the curve [1/m] (exact: the ends of its pieces); 0 when no
        bound was asked for.
    max_d2z
        The bound on ``d2z`` [1/m] (``inf`` when there is none).
    """

    min_dx: float
    margin: float
    where: float
    d2z: float = 0.0
    max_d2z: float = math.inf

    @property
    def bends_ok(self) -> bool:
        return self.d2z <= self.max_d2z * (1.0 + D2Z_RTOL)

    @property
    def ok(self) -> bool:
        return self.min_dx > 0.0 and self.margin >= -CORRIDOR_TOL and self.bends_ok

    @property
    def reason(self) -> str:
        if self.min_dx <= 0.0:
            return f"folds back in x (min X' = {self.min_dx:.3g})"
        if self.margin < -CORRIDOR_TOL:
            return f"leaves the corridor by {-self.margin:.3g} m at x={self.where:.4f}"
        if not self.bends_ok:
            return (f"bends too sharply (|d2z/dx2| = {self.d2z:.3g} 1/m > "
                    f"com_path.max_d2z = {self.max_d2z:g} 1/m)")
        return "ok"


def min_dx_ds(curve: Curve) -> float:
    """Exact smallest ``X'(s)`` of a curve of quadratic pieces: ``X'`` is linear in ``s``."""
    return float(min(min(seg.m0[0], seg.m1[0]) for seg in curve.segments))


def end_d2z(coeffs: np.ndarray) -> np.ndarray:
    """Exact largest ``|d2z/dx2|`` [1/m] of x-monotone curves of quadratic pieces.

    ``coeffs`` are power coefficients ``(..., pieces, 4, 2)``. On a quadratic piece ``P''`` is
    constant and ``X'`` linear in ``s``, so ``g'' = cross(P', P'') / X'^3`` is monotone in ``s``
    and its extremes are at ``s = 0`` and ``s = 1``; both ends of every piece are evaluated
    (the ``s^3`` coefficient, rounding only, is kept). ``inf`` where ``X' <= 0`` at an end.
    """
    c = np.asarray(coeffs, dtype=float)
    c1, c2, c3 = c[..., 1, :], c[..., 2, :], c[..., 3, :]
    ends = [(c1, 2 * c2), (c1 + 2 * c2 + 3 * c3, 2 * c2 + 6 * c3)]     # (P', P'') at s = 0, 1
    worst = np.zeros(c.shape[:-3])
    for d1, d2 in ends:
        dx = d1[..., 0]
        cross = d2[..., 1] * dx - d1[..., 1] * d2[..., 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            g2 = np.where(dx > 0, np.abs(cross) / np.where(dx > 0, dx, 1.0) ** 3, np.inf)
        worst = np.maximum(worst, g2.max(axis=-1))
    return worst


def _solve_x(cx: np.ndarray, x) -> np.ndarray:
    """Parameters ``s`` in [0, 1] with ``X(s) = x`` on x-monotone pieces whose X power
    coefficients are ``cx`` (..., 4), broadcast against ``x``: the root of the quadratic part,
    then two Newton steps on the cubic (its ``s^3`` term is rounding only)."""
    x = np.asarray(x, dtype=float)
    c0, c1, c2, c3 = (cx[..., k] for k in range(4))
    a, b, c = c2, c1, c0 - x
    disc = np.maximum(b * b - 4 * a * c, 0.0)
    q = -0.5 * (b + np.copysign(np.sqrt(disc), b))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1, r2 = q / a, c / q
        s = np.where((r2 >= -1e-9) & (r2 <= 1 + 1e-9), r2, r1)
    s = np.clip(np.nan_to_num(s), 0.0, 1.0)
    for _ in range(2):
        fx = c0 + s * (c1 + s * (c2 + s * c3)) - x
        dfx = c1 + s * (2 * c2 + 3 * s * c3)
        s = np.clip(s - fx / np.where(dfx > 0, dfx, 1.0), 0.0, 1.0)
    return s


def _cubic(c: np.ndarray, s):
    return c[..., 0] + s * (c[..., 1] + s * (c[..., 2] + s * c[..., 3]))


def _cubic_extremes(g: np.ndarray, sa, sb):
    """Where a cubic ``g(s)`` (coefficients ``(..., 4)``) can reach its extremes on
    ``[sa, sb]``: both ends and the stationary points inside (stable quadratic roots; a
    vanishing leading coefficient is allowed). Returns ``(s, g(s))``, each ``(4, ...)``."""
    a, b, c = 3 * g[..., 3], 2 * g[..., 2], g[..., 1]        # g'(s) = a s^2 + b s + c
    disc = b * b - 4 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))
        roots = (q / a, c / q)
    cand = [sa, sb] + [np.where((disc >= 0) & (r > sa) & (r < sb), r, sa) for r in roots]
    s_all = np.stack(cand)
    return s_all, _cubic(g, s_all)


def batch_margin(coeffs: np.ndarray, terrain, c_min: float, c_max: float):
    """Exact corridor margins of many x-monotone candidates over the same x-range.

    Parameters
    ----------
    coeffs
        Power coefficients, shape ``(n, pieces, 4, 2)``: ``n`` candidates that all start and end
        at the same x (one segment's).
    terrain
        Provides ``vertices_x``, ``piece_index``, ``slopes`` and ``points`` of its polyline.
    c_min, c_max
        Corridor offsets above the terrain [m].

    Returns
    -------
    margin, where : np.ndarray
        Per candidate, ``min(z - terrain - c_min, terrain + c_max - z)`` over the curve [m]
        (negative when it leaves the corridor) and the x [m] where it is attained.

    Notes
    -----
    Between consecutive terrain vertices the bounds are linear in x, so along a piece the margin
    is a cubic in ``s`` (a quadratic up to rounding): its minimum over the sub-interval is at an
    end or at a root of its derivative. Every vertex is an interval end, so it is checked too.
    """
    coeffs = np.asarray(coeffs, dtype=float)
    n = coeffs.shape[0]
    xa, xb = float(coeffs[0, 0, 0, 0]), float(_cubic(coeffs[0, -1, :, 0], 1.0))
    vx = np.asarray(terrain.vertices_x, dtype=float)
    edges = np.concatenate([[xa], vx[(vx > xa) & (vx < xb)], [xb]])
    k = np.asarray(terrain.piece_index(0.5 * (edges[:-1] + edges[1:])))
    slopes = np.asarray(terrain.slopes, dtype=float)[k]
    icpts = terrain.points[k, 1] - slopes * terrain.points[k, 0]
    best = np.full(n, np.inf)
    where = np.full(n, xa)
    for p in range(coeffs.shape[1]):
        cx, cz = coeffs[:, p, :, 0], coeffs[:, p, :, 1]
        x0, x1 = cx[:, 0], cx.sum(axis=1)
        for j in range(len(edges) - 1):
            lo, hi = np.maximum(edges[j], x0), np.minimum(edges[j + 1], x1)
            valid = hi >= lo
            if not valid.any():
                continue
            sa, sb = _solve_x(cx, lo), _solve_x(cx, hi)
            g = cz - slopes[j] * cx
            g[:, 0] -= icpts[j]
            s_all, gv = _cubic_extremes(g, sa, sb)                 # (4, n)
            m = np.where(valid, np.minimum(gv - c_min, c_max - gv), np.inf)
            arg = np.argmin(m, axis=0)
            m_min = m[arg, np.arange(n)]
            better = m_min < best
            best = np.where(better, m_min, best)
            where = np.where(better, _cubic(cx, s_all[arg, np.arange(n)]), where)
    return best, where


def batch_length(coeffs: np.ndarray) -> np.ndarray:
    """Arc lengths [m] of candidates with power coefficients ``(n, pieces, 4, 2)``
    (16-point Gauss-Legendre per piece, as in the NLP's objective; exact to ~1e-12 for these
    quadratic pieces)."""
    s = _GL_S[:, None, None, None]
    d = coeffs[None, :, :, 1] + s * (2 * coeffs[None, :, :, 2] + 3 * s * coeffs[None, :, :, 3])
    speed = np.linalg.norm(d, axis=-1)                              # (nodes, n, pieces)
    return np.einsum("k,knp->n", _GL_W, speed)


def corridor_margin(path: ComPath, terrain, c_min: float, c_max: float) -> tuple[float, float]:
    """Exact smallest corridor margin [m] of an x-monotone path, and the x [m] where it occurs.

    The certificate of a whole path (any cubic pieces): terrain vertices are found with
    :meth:`ComPath.locate`; between them the margin is a cubic in ``s`` per piece, minimised
    exactly. :func:`batch_margin` is the same check for many candidates of one segment.

    Parameters
    ----------
    path
        The path (x-monotone).
    terrain
        Provides ``vertices_x``, ``piece_index``, ``slopes`` and ``points`` of its polyline.
    c_min, c_max
        Corridor offsets above the terrain [m].

    Returns
    -------
    tuple[float, float]
        ``(margin, x)``: ``margin = min(z - terrain - c_min, terrain + c_max - z)`` over the whole
        path, negative when it leaves the corridor.
    """
    x0, x1 = path.x_range
    vx = np.asarray(terrain.vertices_x, dtype=float)
    vx = vx[(vx > x0) & (vx < x1)]
    v_idx, v_s = path.locate(vx)
    best, where = math.inf, x0
    for i, coeffs in enumerate(path.coeffs):
        s_cuts = np.concatenate([[0.0], np.sort(v_s[v_idx == i]), [1.0]])
        sa, sb = s_cuts[:-1], s_cuts[1:]
        keep = sb > sa
        sa, sb = sa[keep], sb[keep]
        if sa.size == 0:
            continue
        smid = 0.5 * (sa + sb)
        xmid = _cubic(coeffs[:, 0], smid)
        k = np.asarray(terrain.piece_index(xmid))
        slope = np.asarray(terrain.slopes)[k]
        intercept = terrain.points[k, 1] - slope * terrain.points[k, 0]
        # g(s) = Z(s) - slope X(s) - intercept: a cubic per interval, coefficients (m, 4)
        g = coeffs[None, :, 1] - slope[:, None] * coeffs[None, :, 0]
        g[:, 0] -= intercept
        s_all, gv = _cubic_extremes(g, sa, sb)                            # (4, m)
        m = np.minimum(gv - c_min, c_max - gv)
        j = np.unravel_index(np.argmin(m), m.shape)
        if m[j] < best:
            best = float(m[j])
            where = float(_cubic(coeffs[:, 0], s_all[j]))
    return best, where


def segment_check(curve: Curve, terrain, c_min: float, c_max: float,
                  max_d2z: float | None = None) -> SegmentCheck:
    """Whether a candidate segment is x-monotone, inside the corridor and, when ``max_d2z``
    [1/m] is given, bends no more than it (exact checks)."""
    dx = min_dx_ds(curve)
    if dx <= 0.0:
        return SegmentCheck(dx, -math.inf, float(curve.segments[0].p0[0]))
    coeffs = np.stack([seg.coefficients() for seg in curve.segments])[None]
    margin, where = batch_margin(coeffs, terrain, c_min, c_max)
    if max_d2z is None:
        return SegmentCheck(dx, float(margin[0]), float(where[0]))
    return SegmentCheck(dx, float(margin[0]), float(where[0]), float(end_d2z(coeffs)[0]),
                        float(max_d2z))


# -- results ---------------------------------------------------------------------------------
class FamilyMember(NamedTuple):
    """One sampled segment candidate of the family.

    ``segment`` joins point ``segment`` and ``segment + 1`` (point 0 is the start, point ``k``
    the waypoint ``k - 1``), at heights ``z0``, ``z1`` [m]; ``length`` [m] is its arc length.
    """

    segment: int
    z0: float
    z1: float
    curve: Curve
    length: float
    accepted: bool
    reason: str


@dataclass(frozen=True, eq=False)
class PathPlan:
    """The planned CoM path and how it was found.

    Attributes
    ----------
    path
        The chosen path (all pieces in order).
    curves
        The OGH/COH curve of each segment.
    waypoint_z
        Chosen height of every waypoint [m], in the order of ``com_path.waypoints`` (the start's
        height is given).
    family_length
        Total length of the family optimum [m].
    family_z
        The family optimum's waypoint heights [m].
    nlp_length
        Total length of the NLP solution [m] (after its exact re-check), None if not run.
    method_used
        ``"family"`` or ``"nlp"``: whose path is returned.
    nlp_status
        Ipopt's return status, ``"Not_Run"``, or why the NLP result was not kept.
    seconds
        Wall time [s]: ``total``, ``family`` and ``nlp``.
    family
        Every sampled segment candidate (accepted or not, with the reason), for plotting.
    corridor
        ``(c_min, c_max)`` [m] the path was planned in.
    nlp_info
        Ipopt solves, iterations and build/solve seconds, when the NLP ran.
    """

    path: ComPath
    curves: tuple[Curve, ...]
    waypoint_z: tuple[float, ...]
    family_length: float
    family_z: tuple[float, ...]
    nlp_length: float | None
    method_used: str
    nlp_status: str
    seconds: dict = field(default_factory=dict)
    family: tuple[FamilyMember, ...] = ()
    corridor: tuple[float, float] = (0.0, 0.0)
    nlp_info: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Length of the returned path [m]."""
        return self.path.length

    def verify(self, terrain) -> dict:
        """Exact certificate: smallest corridor margin [m] and smallest ``X'(s)``."""
        margin, where = corridor_margin(self.path, terrain, *self.corridor)
        dx = float(min(min(s.m0[0], s.m1[0]) for s in self.path.segments))
        return {"ok": bool(margin >= -CORRIDOR_TOL and dx > 0), "corridor_margin": margin,
                "corridor_margin_x": where, "min_dx_ds": dx}


# -- the problem's points --------------------------------------------------------------------
@dataclass(frozen=True)
class _Chain:
    x: tuple[float, ...]
    heading: tuple[float, ...]
    z_fixed: tuple[float | None, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]

    @property
    def free(self) -> tuple[int, ...]:
        return tuple(i for i, z in enumerate(self.z_fixed) if z is None)

    def name(self, i: int) -> str:
        return "com_path.start" if i == 0 else f"com_path.waypoints[{i - 1}]"


def _chain(terrain, robot, spec) -> _Chain:
    c_min, c_max = (float(v) for v in robot.com_offset)
    points = (spec.start, *spec.waypoints)
    xs = tuple(float(p.x) for p in points)
    ground = [float(terrain.height(x)) for x in xs]
    chain = _Chain(xs, tuple(float(p.heading) for p in points),
                   tuple(None if p.z is None else float(p.z) for p in points),
                   tuple(g + c_min for g in ground), tuple(g + c_max for g in ground))
    if points[0].z is None:
        raise InfeasibleError("com_path.start needs a height z")
    for i, z in enumerate(chain.z_fixed):
        if z is not None and not chain.lo[i] - CORRIDOR_TOL <= z <= chain.hi[i] + CORRIDOR_TOL:
            miss = chain.lo[i] - z if z < chain.lo[i] else z - chain.hi[i]
            raise InfeasibleError(
                f"{chain.name(i)} (x={xs[i]:g} m): z={z:g} m is outside the CoM corridor "
                f"[{chain.lo[i]:g}, {chain.hi[i]:g}] m by {miss:.3g} m", reasons={"miss": miss})
    return chain


def _curves_at(chain: _Chain, z) -> list[Curve]:
    return [hermite_curve((chain.x[i], z[i]), (chain.x[i + 1], z[i + 1]),
                          chain.heading[i], chain.heading[i + 1]) for i in range(len(chain.x) - 1)]


def _heights(chain: _Chain, free_z) -> list[float]:
    z = list(chain.z_fixed)
    for k, i in enumerate(chain.free):
        z[i] = float(free_z[k])
    return z


# -- (a) the family --------------------------------------------------------------------------
def _family(chain: _Chain, terrain, c_min, c_max, z_samples: int,
            max_d2z: float | None = None):
    """Exact DP over the sampled heights; returns (z, length, members)."""
    cands = [np.array([z]) if z is not None else np.linspace(lo, hi, z_samples)
             for z, lo, hi in zip(chain.z_fixed, chain.lo, chain.hi)]
    members: list[FamilyMember] = []
    best = np.zeros(1)                       # the start height is fixed
    back = []
    for i in range(len(chain.x) - 1):
        pairs = [(a, b) for a in range(len(cands[i])) if math.isfinite(best[a])
                 for b in range(len(cands[i + 1]))]
        curves = [hermite_curve((chain.x[i], cands[i][a]), (chain.x[i + 1], cands[i + 1][b]),
                                chain.heading[i], chain.heading[i + 1]) for a, b in pairs]
        checks = _check_batch(curves, terrain, c_min, c_max, max_d2z)
        cost = np.full((len(cands[i]), len(cands[i + 1])), math.inf)
        for (a, b), curve, (check, length) in zip(pairs, curves, checks):
            members.append(FamilyMember(i, float(cands[i][a]), float(cands[i + 1][b]), curve,
                                        length, check.ok, check.reason))
            if check.ok:
                cost[a, b] = length
        total = best[:, None] + cost
        back.append(np.argmin(total, axis=0))
        best = total.min(axis=0)
        if not np.isfinite(best).any():
            raise _family_failure(chain, i, [c for c, _ in checks], max_d2z)
    j = int(np.argmin(best))
    idx = [j]
    for arg in reversed(back):
        idx.append(int(arg[idx[-1]]))
    idx.reverse()
    z = [float(c[k]) for c, k in zip(cands, idx)]
    return z, float(sum(c.arc_length() for c in _curves_at(chain, z))), members


def _check_batch(curves: list[Curve], terrain, c_min, c_max,
                 max_d2z: float | None = None) -> list[tuple[SegmentCheck, float]]:
    """:func:`segment_check` and arc length of many candidates of one segment, vectorised."""
    out: list = [None] * len(curves)
    groups: dict[int, list[int]] = {}
    for k, curve in enumerate(curves):
        groups.setdefault(curve.n_pieces, []).append(k)
    for ks in groups.values():
        coeffs = np.stack([np.stack([seg.coefficients() for seg in curves[k].segments])
                           for k in ks])
        dx = np.minimum(coeffs[:, :, 1, 0], coeffs[:, :, 1, 0] + 2 * coeffs[:, :, 2, 0]
                        + 3 * coeffs[:, :, 3, 0]).min(axis=1)      # X' at both piece ends
        margin, where = batch_margin(coeffs, terrain, c_min, c_max)
        lengths = batch_length(coeffs)
        bend = None if max_d2z is None else end_d2z(coeffs)
        for j, k in enumerate(ks):
            m = float(margin[j]) if dx[j] > 0 else -math.inf
            check = SegmentCheck(float(dx[j]), m, float(where[j]))
            if bend is not None:
                check = check._replace(d2z=float(bend[j]), max_d2z=float(max_d2z))
            out[k] = (check, float(lengths[j]))
    return out


def _family_failure(chain: _Chain, i: int, checks: list[SegmentCheck],
                    max_d2z: float | None = None) -> InfeasibleError:
    monotone = [c for c in checks if c.min_dx > 0.0]
    inside = [c for c in monotone if c.margin >= -CORRIDOR_TOL]
    name = chain.name(i + 1)
    head = (f"{name} (x={chain.x[i + 1]:g} m): no sampled CoM height reaches it from "
            f"{chain.name(i)} (x={chain.x[i]:g} m) inside the corridor")
    if max_d2z is not None and inside:
        flattest = min(c.d2z for c in inside)
        message = (f"{head} with |d2z/dx2| <= com_path.max_d2z = {max_d2z:g} 1/m; the flattest "
                   f"candidate inside the corridor reaches {flattest:.3g} 1/m; raise "
                   f"com_path.max_d2z or change the headings or waypoints")
        return InfeasibleError(message, reasons={"waypoint": i, "x": chain.x[i + 1], "miss": 0.0,
                                                 "candidates": len(checks), "d2z": flattest,
                                                 "max_d2z": max_d2z})
    if monotone:
        worst = max(monotone, key=lambda c: c.margin)
        miss = -worst.margin
        message = (f"{head}; the best candidate leaves the corridor by {miss:.3g} m at "
                   f"x={worst.where:.4f} m; widen com_offset or change the headings or waypoints")
    else:
        miss = math.inf
        message = (f"{head}; every candidate folds back in x; make the headings point forward "
                   f"or move the waypoints apart")
    return InfeasibleError(message, reasons={"waypoint": i, "x": chain.x[i + 1], "miss": miss,
                                             "candidates": len(checks)})


# -- (b) the NLP -----------------------------------------------------------------------------
class _Structure(NamedTuple):
    variants: tuple          # per segment: (kind, Curve.variant)
    vertices: tuple          # per terrain vertex inside the path: (x_v, segment, piece)


def _structure(curves: list[Curve], terrain) -> _Structure:
    variants = tuple((c.kind, c.variant) for c in curves)
    path = ComPath(tuple(seg for c in curves for seg in c.segments))
    x0, x1 = path.x_range
    vx = np.asarray(terrain.vertices_x, dtype=float)
    vx = vx[(vx > x0) & (vx < x1)]
    idx, _ = path.locate(vx)
    owner = np.cumsum([0] + [len(c.segments) for c in curves])
    vertices = []
    for x, k in zip(vx, idx):
        seg = int(np.searchsorted(owner, k, side="right") - 1)
        vertices.append((float(x), seg, int(k - owner[seg])))
    return _Structure(variants, tuple(vertices))


def _same_rules(a: _Structure, b: _Structure) -> bool:
    """Same pieces per segment and vertex owners (three-piece joint angles may differ)."""
    def key(s):   # "line" is built symbolically by the S rule, so it matches "S"
        return tuple(("S" if v[0] == "line" else v[0],) + tuple(v[1:3])
                     + (v[3:4] if v[0] == "three" else ()) for _, v in s.variants)
    return key(a) == key(b) and a.vertices == b.vertices


@dataclass(frozen=True, eq=False)
class PathNLP:
    """A built path NLP: Ipopt over the free heights and one ``s`` per terrain vertex.

    ``solver`` takes ``x = [free heights, vertex parameters]``; ``objective`` and
    ``constraints`` evaluate its ``f`` (total length [m]) and ``g`` at any ``x``; the corridor
    rows of ``g`` are those with ``corridor_rows`` True (their bounds are tightened when a
    re-check asks for it).
    """

    solver: ca.Function
    objective: ca.Function
    constraints: ca.Function
    n_free: int
    n_vertex: int
    lbg: np.ndarray
    ubg: np.ndarray
    corridor_rows: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    structure: _Structure


def _local_height_casadi(terrain, xa: float, xb: float):
    """Terrain height [m] as a CasADi function of x, exact on ``[xa, xb]``: the piece at ``xa``
    plus one ``max(0, x - x_k)`` kink per vertex inside (a short form of ``height_casadi``)."""
    pts = np.asarray(terrain.points, dtype=float)
    slopes = np.asarray(terrain.slopes, dtype=float)
    k0 = int(terrain.piece_index(xa))
    x0, z0, s0 = float(pts[k0, 0]), float(pts[k0, 1]), float(slopes[k0])
    kinks = [(float(pts[k, 0]), float(slopes[k] - slopes[k - 1]))
             for k in range(k0 + 1, len(slopes))
             if xa < pts[k, 0] < xb and slopes[k] != slopes[k - 1]]

    def height(x):
        expr = z0 + s0 * (x - x0)
        for xk, jump in kinks:
            expr = expr + jump * ca.fmax(0, x - xk)
        return expr
    return height


def build_path_nlp(chain: _Chain, terrain, c_min: float, c_max: float, structure: _Structure,
                   samples_per_piece: int = 16, eps: float = 1e-3, max_iter: int = 200,
                   max_d2z: float | None = None) -> PathNLP:
    """Build the min-length NLP for one structure (rules per segment, vertex owners).

    Variables: the free heights (bounded by the corridor at their x) and one ``s`` per terrain
    vertex inside the path, on the piece that holds it. Objective: total arc length by 16-point
    Gauss-Legendre on ``|P'(s)|`` per piece. Constraints: corridor at ``samples_per_piece``
    samples of every piece and at every vertex (``X(s_v) = x_v``), ``X' >= eps dx`` at both ends
    of every piece (exact for quadratic pieces), every leg ``>= eps * chord``, and the margins
    of :func:`~planner.ogh.region_margins_casadi`, so that each segment keeps its rule. With
    ``max_d2z`` = kappa [1/m], also ``kappa X'^3 -+ cross(P', P'') >= 0`` at both ends of every
    piece (exact for quadratic pieces: ``g'' = cross / X'^3`` is monotone in ``s``, and
    ``X' > 0`` there), each at least :data:`D2Z_SLACK`.
    """
    zf = ca.SX.sym("z", len(chain.free))
    sv = ca.SX.sym("s", len(structure.vertices))
    z = list(chain.z_fixed)
    for k, i in enumerate(chain.free):
        z[i] = zf[k]
    pts = [ca.vertcat(x, zi) for x, zi in zip(chain.x, z)]
    rows: list[tuple] = []          # (expr column, lb, ub, corridor?)

    def add(expr, lb: float, ub: float, corridor: bool = False) -> None:
        expr = ca.vec(expr)
        rows.append((expr, np.full(expr.numel(), lb), np.full(expr.numel(), ub),
                     np.full(expr.numel(), corridor)))

    def powers(s: np.ndarray) -> tuple:   # rows 1, s, s^2, s^3 as DM row vectors
        return tuple(ca.DM(s[None, :] ** k) for k in range(4))

    gl, w_gl = powers(_GL_S), ca.DM(_GL_W[None, :])
    length = 0
    pieces_of = []
    s_grid = np.linspace(0.0, 1.0, samples_per_piece + 1)
    inner, with_end = powers(s_grid[1:-1]), powers(s_grid[1:])
    for i, (kind, variant) in enumerate(structure.variants):
        pieces, legs = hermite_curve_casadi(pts[i], pts[i + 1], chain.heading[i],
                                            chain.heading[i + 1], kind, variant)
        chord = ca.norm_2(pts[i + 1] - pts[i])
        dx = chain.x[i + 1] - chain.x[i]
        coeffs = [hermite_power_coefficients(*pc) for pc in pieces]
        height = _local_height_casadi(terrain, chain.x[i], chain.x[i + 1])
        pieces_of.append(coeffs)
        add(ca.vertcat(*legs) - eps * chord, 0.0, math.inf)
        margins = region_margins_casadi(pts[i], pts[i + 1], chain.heading[i],
                                        chain.heading[i + 1], variant)
        if margins:                  # stay where the numeric rule is the same one
            add(ca.vertcat(*margins), REGION_SLACK, math.inf)
        for j, (c0, c1, c2, c3) in enumerate(coeffs):
            d = c1 @ gl[0] + 2 * c2 @ gl[1] + 3 * c3 @ gl[2]                  # P' at GL nodes
            length = length + ca.mtimes(ca.sqrt(ca.sum1(d * d)), w_gl.T)
            add(ca.horzcat(c1[0], c1[0] + 2 * c2[0] + 3 * c3[0]) - eps * dx, 0.0, math.inf)
            if max_d2z is not None:
                kappa = float(max_d2z)
                for d1, d2 in ((c1, 2 * c2), (c1 + 2 * c2 + 3 * c3, 2 * c2 + 6 * c3)):
                    cross = d2[1] * d1[0] - d1[1] * d2[0]
                    bound = kappa * d1[0] ** 3
                    add(ca.vertcat(bound - cross, bound + cross), D2Z_SLACK, math.inf)
            pw = inner if j == len(coeffs) - 1 else with_end
            p = c0 @ pw[0] + c1 @ pw[1] + c2 @ pw[2] + c3 @ pw[3]              # 2 x n samples
            add(p[1, :] - height(p[0, :]), c_min, c_max, True)
    for k, (xv, seg, piece) in enumerate(structure.vertices):
        c0, c1, c2, c3 = pieces_of[seg][piece]
        p = c0 + sv[k] * (c1 + sv[k] * (c2 + sv[k] * c3))
        add(p[0] - xv, 0.0, 0.0)
        add(p[1] - float(terrain.height(xv)), c_min, c_max, True)
    g = ca.vertcat(*(r[0] for r in rows))
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.max_iter": max_iter, "ipopt.tol": 1e-10}
    x = ca.vertcat(zf, sv)
    solver = ca.nlpsol("com_path", "ipopt", {"x": x, "f": length, "g": g}, opts)
    lbx = [chain.lo[i] for i in chain.free] + [0.0] * len(structure.vertices)
    ubx = [chain.hi[i] for i in chain.free] + [1.0] * len(structure.vertices)
    return PathNLP(solver, ca.Function("length", [x], [length]), ca.Function("g", [x], [g]),
                   len(chain.free), len(structure.vertices),
                   np.concatenate([r[1] for r in rows]), np.concatenate([r[2] for r in rows]),
                   np.concatenate([r[3] for r in rows]), np.array(lbx, float),
                   np.array(ubx, float), structure)


#: Built NLPs by (points, terrain, corridor, structure, options): built once, re-solved after.
_built_nlp = functools.lru_cache(maxsize=32)(build_path_nlp)


def _vertex_start(structure: _Structure, curves: list[Curve]) -> list[float]:
    out = []
    for xv, seg, piece in structure.vertices:
        sub = ComPath((curves[seg].segments[piece],))
        out.append(float(sub.locate(xv)[1]))
    return out


class _NlpOutcome(NamedTuple):
    z: list | None             # all point heights [m], None when the result is not usable
    status: str
    length: float | None       # [m]
    solves: int
    iterations: int
    build_seconds: float
    solve_seconds: float


def _nlp(chain, terrain, c_min, c_max, z_start, samples_per_piece, max_iter,
         max_resolves: int = 4, max_d2z: float | None = None) -> _NlpOutcome:
    """Solve, re-check exactly, re-solve on a structure change or a corridor miss.

    The result is the shortest solution that passed the exact re-check (None if none did).
    """
    z = list(z_start)
    curves = _curves_at(chain, z)
    structure = _structure(curves, terrain)
    tighten = 0.0
    status, iters, t_build, t_solve = "Not_Run", 0, 0.0, 0.0
    best = None                                    # (z, length) of the best certified result
    for solves in range(1, max_resolves + 1):
        t0 = time.perf_counter()
        if max_d2z is None:
            nlp = _built_nlp(chain, terrain, c_min, c_max, structure, samples_per_piece,
                             max_iter=max_iter)
        else:
            nlp = _built_nlp(chain, terrain, c_min, c_max, structure, samples_per_piece,
                             max_iter=max_iter, max_d2z=float(max_d2z))
        t1 = time.perf_counter()
        x0 = [z[i] for i in chain.free] + _vertex_start(structure, curves)
        lbg = np.where(nlp.corridor_rows, nlp.lbg + tighten, nlp.lbg)
        ubg = np.where(nlp.corridor_rows, nlp.ubg - tighten, nlp.ubg)
        try:
            sol = nlp.solver(x0=x0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=lbg, ubg=ubg)
        except RuntimeError as exc:       # a CasADi evaluation error
            status = f"Ipopt error: {exc}"
            break
        t_build, t_solve = t_build + t1 - t0, t_solve + time.perf_counter() - t1
        stats = nlp.solver.stats()
        status, iters = stats["return_status"], iters + int(stats.get("iter_count", 0))
        if status not in _IPOPT_OK:
            break
        x = np.array(sol["x"]).ravel()
        z = _heights(chain, x[:nlp.n_free])
        curves = _curves_at(chain, z)
        checks = [segment_check(c, terrain, c_min, c_max, max_d2z) for c in curves]
        worst = min(c.margin for c in checks)
        certified = (all(c.min_dx > 0 for c in checks) and worst >= -CORRIDOR_TOL
                     and all(c.bends_ok for c in checks))
        if certified:
            length = float(sum(c.arc_length() for c in curves))
            if best is None or length < best[1]:
                best = (z, length)
        new = _structure(curves, terrain) if all(c.min_dx > 0 for c in checks) else structure
        if not _same_rules(new, structure):      # a rule or a vertex owner changed: rebuild
            structure = new
            continue
        if certified:
            break
        tighten += max(-worst, 0.0) + 1e-7         # missed between samples: tighten, re-solve
    if best is None:
        return _NlpOutcome(None, f"{status}; exact re-check failed after {solves} solves", None,
                           solves, iters, t_build, t_solve)
    return _NlpOutcome(best[0], status, best[1], solves, iters, t_build, t_solve)


# -- the entry point -------------------------------------------------------------------------
def plan_com_path(terrain, robot, com_path_spec, method: str = "nlp", samples_per_piece: int = 16,
                  z_samples: int | None = None, max_iter: int = 200) -> PathPlan:
    """Plan the minimum-length CoM path through the waypoints inside the corridor.

    Parameters
    ----------
    terrain
        The terrain (``height``, ``height_casadi``, ``vertices_x``, ``piece_index``, ``slopes``,
        ``points``).
    robot
        Provides ``com_offset = (c_min, c_max)`` [m].
    com_path_spec
        ``start`` (with z), ``waypoints`` (z fixed or None), ``z_samples`` and, optionally,
        ``max_d2z`` [1/m]: the largest ``|d2z/dx2|`` allowed (None: no bound).
    method
        ``"family"`` (sampled heights only) or ``"nlp"`` (family, then Ipopt).
    samples_per_piece
        Corridor samples per curve piece in the NLP [-] (terrain vertices are constrained
        exactly on top of these).
    z_samples
        Heights sampled per free waypoint; default ``com_path_spec.z_samples``.
    max_iter
        Ipopt iteration limit [-].

    Returns
    -------
    PathPlan

    Raises
    ------
    InfeasibleError
        No sampled combination fits; the message names the waypoint (index and x) and by how
        much the best candidate misses the corridor, or, when candidates fit the corridor but
        bend more than ``max_d2z``, says to raise ``com_path.max_d2z``.
    """
    if method not in ("family", "nlp"):
        raise ValueError(f"method must be 'family' or 'nlp', got {method!r}")
    t0 = time.perf_counter()
    c_min, c_max = (float(v) for v in robot.com_offset)
    chain = _chain(terrain, robot, com_path_spec)
    n_z = int(z_samples if z_samples is not None else com_path_spec.z_samples)
    max_d2z = getattr(com_path_spec, "max_d2z", None)
    z_fam, len_fam, members = _family(chain, terrain, c_min, c_max, n_z, max_d2z)
    t1 = time.perf_counter()
    z, method_used, status, len_nlp, nlp_info = z_fam, "family", "Not_Run", None, {}
    if method == "nlp" and chain.free:
        out = _nlp(chain, terrain, c_min, c_max, z_fam, samples_per_piece, max_iter,
                   max_d2z=max_d2z)
        z_nlp, status, len_nlp = out.z, out.status, out.length
        nlp_info = {"solves": out.solves, "iterations": out.iterations,
                    "build_seconds": out.build_seconds, "solve_seconds": out.solve_seconds}
        if z_nlp is not None and len_nlp <= len_fam + 1e-12:
            z, method_used = z_nlp, "nlp"
        elif z_nlp is not None:
            status = f"{status}; longer than the family optimum, not kept"
    elif method == "nlp":
        status = "Not_Run: no free waypoint height"
    t2 = time.perf_counter()
    curves = tuple(_curves_at(chain, z))
    path = ComPath(tuple(seg for c in curves for seg in c.segments))
    return PathPlan(path, curves, tuple(z[1:]), len_fam, tuple(z_fam[1:]), len_nlp, method_used,
                    status, {"total": t2 - t0, "family": t1 - t0, "nlp": t2 - t1},
                    tuple(members), (c_min, c_max), nlp_info)
