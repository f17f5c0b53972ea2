"""The terrain: a piecewise-linear height profile z(x) over a planar world (docs/math.md
section 2).

:class:`TerrainModel` is what the planner asks of a terrain; :class:`Terrain` is the polyline
that implements it. The terrain is the polyline through its vertices ``points`` (x strictly
increasing), in metres. Outside ``[x_min, x_max]`` the end pieces are extrapolated linearly, so
that the height (and the CoM corridor built on it) is defined everywhere. ``no_step`` lists
x-intervals where no foothold may be placed (a gap, a fragile patch); over
one, the CoM corridor follows the line between its rims (:mod:`planner.geometry.bridge`).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

#: Most vertices of a terrain (points, CSV rows, a generator's) [-].
MAX_TERRAIN_POINTS = 100_000
#: Tolerance [m] under which two candidate footholds are the same point.
DEDUP_TOL = 1e-12
#: A vertex where the terrain's direction turns by more than this [degrees] keeps footholds
#: ``robot.foot_radius`` away on both sides (:func:`vertex_bands`).
VERTEX_TURN_DEG = 10.0


@runtime_checkable
class TerrainModel(Protocol):
    """What the planner calls on a terrain: a height profile made of linear pieces.

    The exact corridor checks and the NLPs rely on the pieces being linear between the
    vertices; the ground need not be stored as one polyline (a user class may sample a
    function, or add foothold rules). Every ``x`` is in metres; scalar in, Python scalar out,
    array in, array out. Users of each member (in ``planner/``): ``height`` and ``slope``
    everywhere; ``x_range``, ``vertices_x``, ``contains_point`` and ``allowed`` the
    certificate; ``allowed`` and ``candidates`` the footstep searches; ``pieces_in`` the
    foothold NLP (each terrain piece in reach) and the CoM corridor checks; ``height_casadi``
    the CoM path NLP. The built path NLPs are cached by terrain, so a terrain must be hashable
    (identity hashing is fine).
    """

    @property
    def x_range(self) -> tuple[float, float]:
        """``(x_min, x_max)`` [m]: where the terrain is given (and footholds may be)."""

    @property
    def vertices_x(self) -> np.ndarray:
        """x of every vertex [m], increasing: the ends of the linear pieces."""

    def height(self, x):
        """Terrain height z(x) [m] (end pieces extended linearly outside ``x_range``)."""

    def slope(self, x):
        """Terrain slope dz/dx [-] (the right-hand piece's at a vertex)."""

    def allowed(self, x):
        """Whether a foothold may be placed at ``x``."""

    def candidates(self, spacing: float, x_min: float, x_max: float) -> np.ndarray:
        """Candidate foothold x [m] in ``[x_min, x_max]``: a grid at ``spacing`` [m] plus every
        vertex and no-step edge in range, sorted, only allowed ones."""

    def pieces_in(self, x_min: float, x_max: float, *,
                  exclude_no_step: bool = False) -> list[tuple[float, float, float, float]]:
        """Linear pieces ``(x_a, x_b, slope, intercept)`` over ``[x_min, x_max]`` clipped to
        ``x_range`` (``z = slope x + intercept``), in increasing x, one degenerate piece for a
        window of zero width; with ``exclude_no_step`` only allowed footholds remain."""

    def contains_point(self, p, tol: float = 1e-9):
        """Whether point(s) ``(x, z)`` [m] lie on the terrain (in range, within ``tol``)."""

    def height_casadi(self, x, x_min: float | None = None, x_max: float | None = None):
        """:meth:`height` as a CasADi expression of ``x``, exact on ``[x_min, x_max]``
        (everywhere by default)."""


def _scalar_or_array(values: np.ndarray):
    """Return a Python scalar for 0-d results, the array otherwise."""
    return values.item() if values.ndim == 0 else values


@dataclass(frozen=True, eq=False)
class Terrain:
    """A piecewise-linear terrain profile.

    Parameters
    ----------
    points
        Vertices ``(x, z)`` [m], shape ``(n, 2)`` with ``n >= 2`` and x strictly increasing.
        Stored as a read-only float array.
    no_step
        Closed x-intervals ``(x0, x1)`` [m], ``x0 < x1``, whose interiors are forbidden for
        footholds. Their end points remain allowed.

    Notes
    -----
    Two terrains are equal when their vertices and ``no_step`` intervals are equal, and equal
    terrains hash alike. At an interior vertex the slope is the right-hand piece's; at the last
    vertex it is the left-hand piece's.
    """

    points: np.ndarray
    no_step: tuple[tuple[float, float], ...] = ()
    _slopes: np.ndarray = field(init=False, repr=False)
    #: The vertices' x and the pieces' slopes as Python floats: one foothold's slope or
    #: verdict without numpy's cost per call.
    _scalars: tuple[list[float], list[float], list[float]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        try:
            pts = np.array(self.points, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"terrain points must be numbers (x, z), got {self.points!r}") from exc
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ValueError(f"terrain points must have shape (n, 2) with n >= 2, got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("terrain points must be finite")
        if not np.all(np.diff(pts[:, 0]) > 0):
            k = int(np.argmin(np.diff(pts[:, 0]) > 0)) + 1
            raise ValueError(f"terrain x must be strictly increasing; point {k} has "
                             f"x={pts[k, 0]!r} after x={pts[k - 1, 0]!r}")
        pts.flags.writeable = False
        intervals = []
        for item in self.no_step:
            a, b = (float(v) for v in item)
            if not (np.isfinite(a) and np.isfinite(b) and a < b):
                raise ValueError(f"no_step interval must be finite with x0 < x1, got {item!r}")
            intervals.append((a, b))
        slopes = np.diff(pts[:, 1]) / np.diff(pts[:, 0])
        slopes.flags.writeable = False
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "no_step", tuple(intervals))
        object.__setattr__(self, "_slopes", slopes)
        object.__setattr__(self, "_scalars", (pts[:, 0].tolist(), slopes.tolist(),
                                              pts[:, 1].tolist()))

    # -- identity -------------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Terrain):
            return NotImplemented
        return bool(np.array_equal(self.points, other.points)) and self.no_step == other.no_step

    def __hash__(self) -> int:
        return hash((self.points.tobytes(), self.no_step))

    # -- geometry -------------------------------------------------------------------------

    @property
    def x_range(self) -> tuple[float, float]:
        """``(x_min, x_max)`` [m]: the x of the first and last vertex."""
        return float(self.points[0, 0]), float(self.points[-1, 0])

    @property
    def vertices_x(self) -> np.ndarray:
        """x of every vertex [m], read-only, shape ``(n,)``."""
        return self.points[:, 0]

    @property
    def slopes(self) -> np.ndarray:
        """dz/dx of every piece [-], read-only, shape ``(n - 1,)``."""
        return self._slopes

    def piece_index(self, x):
        """Index of the linear piece that holds ``x`` (right-hand piece at a vertex).

        Points left of the terrain map to piece 0, points at or right of the last vertex to
        the last piece.
        """
        xs = np.asarray(x, dtype=float)
        idx = np.searchsorted(self.vertices_x, xs, side="right") - 1
        # (np.clip as minimum(maximum()): the same indices, at less cost on small arrays)
        return _scalar_or_array(np.minimum(np.maximum(idx, 0), len(self._slopes) - 1))

    def height(self, x):
        """Terrain height z(x) [m]; end pieces extrapolated outside the range."""
        xs = np.asarray(x, dtype=float)
        k = np.asarray(self.piece_index(xs))
        z = self.points[k, 1] + self._slopes[k] * (xs - self.points[k, 0])
        return _scalar_or_array(np.asarray(z))

    def slope(self, x):
        """Terrain slope dz/dx [-], piecewise constant (right-hand piece at a vertex)."""
        if isinstance(x, float):     # (the same piece as piece_index finds, by bisection)
            xs, slopes, _ = self._scalars
            return slopes[min(max(bisect.bisect_right(xs, x) - 1, 0), len(slopes) - 1)]
        k = np.asarray(self.piece_index(x))
        return _scalar_or_array(np.asarray(self._slopes[k]))

    def height_casadi(self, x, x_min: float | None = None, x_max: float | None = None):
        """The same height as :meth:`height` for a CasADi ``SX``/``MX`` expression ``x`` [m]
        (elementwise), exact on ``[x_min, x_max]`` (everywhere by default).

        .. math::

            z(x) = z_j + s_j (x - x_j) + \\sum_{x_{min} < x_k < x_{max},\\ k > j}
                   (s_k - s_{k-1}) \\max(0, x - x_k)

        with ``j`` the piece holding ``x_min`` (0 by default): a window needs only the kinks
        inside it, so the CoM path NLP asks for each segment's own.
        """
        import casadi as ca     # symbolic: loaded with the NLPs that ask
        lo = -np.inf if x_min is None else float(x_min)
        hi = np.inf if x_max is None else float(x_max)
        j = 0 if x_min is None else int(self.piece_index(lo))
        pts, slopes = self.points, self._slopes
        x0, z0, s0 = float(pts[j, 0]), float(pts[j, 1]), float(slopes[j])
        expr = z0 + s0 * (x - x0)
        for k in range(j + 1, len(slopes)):
            if lo < pts[k, 0] < hi and slopes[k] != slopes[k - 1]:
                expr = expr + float(slopes[k] - slopes[k - 1]) * ca.fmax(0, x - float(pts[k, 0]))
        return expr

    def slope_casadi(self, x):
        """The same slope as :meth:`slope` for a CasADi ``SX``/``MX`` scalar ``x`` [-]."""
        import casadi as ca     # symbolic: loaded with the NLPs that ask
        expr = self._slopes[0] + 0 * x
        for k in range(1, len(self._slopes)):
            jump = self._slopes[k] - self._slopes[k - 1]
            if jump != 0.0:
                expr = expr + jump * ca.if_else(x >= self.points[k, 0], 1, 0)
        return expr

    def contains_point(self, p, tol: float = 1e-9):
        """Whether point(s) ``p = (x, z)`` [m], shape ``(2,)`` or ``(..., 2)``, lie on the terrain.

        A point is on the terrain when its x is in the range (within ``tol``) and its z is
        within ``tol`` of the height there.
        """
        pts = np.asarray(p, dtype=float)
        x, z = pts[..., 0], pts[..., 1]
        x_min, x_max = self.x_range
        inside = (x >= x_min - tol) & (x <= x_max + tol)
        on = np.abs(np.asarray(self.height(x)) - z) <= tol
        return _scalar_or_array(np.asarray(inside & on))

    # -- footholds ------------------------------------------------------------------------

    def allowed(self, x):
        """Whether a foothold may be placed at ``x`` [m]: in range and not inside a ``no_step``."""
        if isinstance(x, float):
            xs = self._scalars[0]
            return xs[0] <= x <= xs[-1] and not any(a < x < b for a, b in self.no_step)
        xs = np.asarray(x, dtype=float)
        x_min, x_max = self.x_range
        ok = (xs >= x_min) & (xs <= x_max)
        for a, b in self.no_step:
            ok &= ~((xs > a) & (xs < b))
        return _scalar_or_array(np.asarray(ok))

    def candidates(self, spacing: float, x_min: float, x_max: float) -> np.ndarray:
        """Candidate foothold x [m] in ``[x_min, x_max]`` intersected with the terrain range.

        A uniform grid at ``spacing`` [m] starting at the (clipped) ``x_min`` and including the
        (clipped) ``x_max``, plus every vertex and ``no_step`` edge in range; sorted,
        deduplicated within :data:`DEDUP_TOL` (vertices and edges win over grid points), and
        without points strictly inside a ``no_step`` interval.
        """
        if not spacing > 0:
            raise ValueError(f"spacing must be > 0 m, got {spacing!r}")
        t_min, t_max = self.x_range
        lo, hi = max(float(x_min), t_min), min(float(x_max), t_max)
        if lo > hi:
            return np.empty(0)
        n = int(np.floor((hi - lo) / spacing + 1e-9))
        grid = np.append(lo + spacing * np.arange(n + 1), hi)
        grid = grid[grid <= hi]
        special = np.concatenate([self.vertices_x, np.ravel(self.no_step)])
        verts = np.unique(special[(special >= lo) & (special <= hi)])
        if verts.size:     # the nearest vertex of each grid point: below or above it
            k = np.searchsorted(verts, grid)
            below = np.abs(grid - verts[np.clip(k - 1, 0, verts.size - 1)])
            above = np.abs(verts[np.clip(k, 0, verts.size - 1)] - grid)
            grid = grid[np.minimum(below, above) > DEDUP_TOL]
        xs = np.sort(np.concatenate([grid, verts]))
        keep = np.append(True, np.diff(xs) > DEDUP_TOL)
        xs = xs[keep]
        return xs[np.asarray(self.allowed(xs), dtype=bool)]

    def candidates_many(self, spacing: float, x_min, x_max) -> tuple[np.ndarray, np.ndarray]:
        """The :meth:`candidates` of many windows ``[x_min[j], x_max[j]]`` at once, the same
        numbers bit for bit: every window's candidates in turn (flat) and ``starts`` (m + 1),
        where window j's begin (``xs[starts[j]:starts[j + 1]]``)."""
        if not spacing > 0:
            raise ValueError(f"spacing must be > 0 m, got {spacing!r}")
        t_min, t_max = self.x_range
        lo = np.maximum(np.asarray(x_min, float).reshape(-1), t_min)
        hi = np.minimum(np.asarray(x_max, float).reshape(-1), t_max)
        m = len(lo)
        open_ = lo <= hi
        # The grid of each window: lo + spacing k for k = 0..n, then hi, those <= hi.
        n = np.where(open_, np.floor((hi - lo) / spacing + 1e-9), -1.0).astype(np.int64)
        sizes = n + 1 + open_
        owner = np.repeat(np.arange(m), sizes)
        first = np.cumsum(sizes) - sizes
        k = np.arange(len(owner)) - first[owner]
        grid = np.where(k <= n[owner], lo[owner] + spacing * k, hi[owner])
        keep = grid <= hi[owner]
        grid, owner = grid[keep], owner[keep]
        # Vertices and no-step edges in each window (sorted, distinct); grid points within
        # DEDUP_TOL of one of them dropped.
        special = np.unique(np.concatenate([self.vertices_x, np.ravel(self.no_step)]))
        a = np.searchsorted(special, lo, side="left")
        b = np.where(open_, np.searchsorted(special, hi, side="right"), a)
        b = np.maximum(a, b)
        if special.size and np.any(b > a):
            j = np.searchsorted(special, grid)
            a_g, b_g = a[owner], b[owner]
            has = b_g > a_g
            below = special[np.clip(np.maximum(j - 1, a_g), 0, special.size - 1)]
            above = special[np.clip(np.minimum(j, b_g - 1), 0, special.size - 1)]
            near = np.minimum(np.abs(grid - below), np.abs(above - grid))
            keep = ~has | (near > DEDUP_TOL)
            grid, owner = grid[keep], owner[keep]
            counts = b - a
            v_owner = np.repeat(np.arange(m), counts)
            v_first = np.cumsum(counts) - counts
            verts = special[a[v_owner] + np.arange(len(v_owner)) - v_first[v_owner]]
            xs = np.concatenate([grid, verts])
            owner = np.concatenate([owner, v_owner])
            order = np.lexsort((xs, owner))
            xs, owner = xs[order], owner[order]
        else:
            xs = grid
        keep = np.ones(len(xs), bool)
        keep[1:] = (owner[1:] != owner[:-1]) | (np.diff(xs) > DEDUP_TOL)
        keep &= np.asarray(self.allowed(xs), dtype=bool).reshape(-1)
        xs, owner = xs[keep], owner[keep]
        starts = np.searchsorted(owner, np.arange(m + 1))
        return xs, starts

    def pieces_in(self, x_min: float, x_max: float, *,
                  exclude_no_step: bool = False) -> list[tuple[float, float, float, float]]:
        """Linear pieces overlapping ``[x_min, x_max]`` [m], clipped to it and to the range.

        Parameters
        ----------
        x_min, x_max
            The x-window [m].
        exclude_no_step
            If true, also cut out the interiors of the ``no_step`` intervals, so that every
            returned piece holds only allowed footholds (a piece reduced to one gap-edge
            point is dropped).

        Returns
        -------
        list of (x_a, x_b, slope, intercept)
            Pieces in increasing x with ``z = slope * x + intercept`` on ``[x_a, x_b]``.
            A window of zero width gives one degenerate piece ``x_a == x_b``.
        """
        t_min, t_max = self.x_range
        lo, hi = max(float(x_min), t_min), min(float(x_max), t_max)
        if lo > hi:
            return []
        xs, slopes, zs = self._scalars        # (Python floats: numpy's numbers, each cheaper)
        # the pieces k with xs[k] < hi and xs[k + 1] > lo (the vertices ascend)
        ks = [int(self.piece_index(lo))] if lo == hi else range(
            max(bisect.bisect_right(xs, lo) - 1, 0), min(bisect.bisect_left(xs, hi), len(slopes)))
        pieces = []
        for k in ks:
            s = slopes[k]
            b = zs[k] - s * xs[k]
            spans = [(max(lo, xs[k]), min(hi, xs[k + 1]))]
            if exclude_no_step:
                spans = self._cut_no_step(spans)
            pieces.extend((a, c, s, b) for a, c in spans)
        return pieces

    def _cut_no_step(self, spans: list[tuple[float, float]]) -> list[tuple[float, float]]:
        """Remove the open ``no_step`` intervals from closed spans; drop slivers they leave."""
        for p, q in self.no_step:
            cut = []
            for a, c in spans:
                if not (a < q and c > p):
                    cut.append((a, c))
                    continue
                if a < p:
                    cut.append((a, p))
                if c > q:
                    cut.append((q, c))
            spans = cut
        return spans


def merge_intervals(intervals) -> tuple[tuple[float, float], ...]:
    """Closed x-intervals sorted and merged where they overlap or touch [m]."""
    merged: list[list[float]] = []
    for a, b in sorted((float(a), float(b)) for a, b in intervals if b > a):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return tuple((a, b) for a, b in merged)


def vertex_bands(terrain: Terrain, radius: float,
                 min_turn_deg: float = VERTEX_TURN_DEG) -> tuple[tuple[float, float], ...]:
    """The open x-intervals ``(x_v - radius, x_v + radius)`` [m] around every inner vertex
    ``x_v`` where the terrain's direction turns by more than ``min_turn_deg`` (the angle
    between the pieces either side, ``|atan(s_right) - atan(s_left)|``): a round foot of
    ``radius`` standing nearer than that to such a vertex touches the neighbouring piece (a
    riser's corner, the far side of a crest or of a hollow). None for ``radius <= 0``."""
    if radius is None or radius <= 0.0 or len(terrain.points) < 3:
        return ()
    xs = terrain.points[:, 0]
    turn = np.abs(np.diff(np.degrees(np.arctan(terrain.slopes))))
    inner = np.flatnonzero(turn > min_turn_deg) + 1
    return tuple((float(xs[k]) - radius, float(xs[k]) + radius) for k in inner)


def keep_out_intervals(terrain: Terrain, margin: float = 0.0, max_slope: float | None = None,
                       x_range: tuple[float, float] | None = None, foot_radius: float = 0.0):
    """Where a foothold may not land, as open x-intervals [m] (docs/math.md section 6).

    The terrain's ``no_step`` zones and, when ``max_slope`` is given, every piece steeper than
    it (``|slope| > max_slope``: a foot there would need a friction coefficient above
    ``max_slope`` to stand with a vertical leg), each widened by ``margin`` on both sides; and,
    when ``x_range`` is given, everything outside it (the CoM path's extent: the apex over a
    foothold must lie on the path); with ``foot_radius > 0`` the :func:`vertex_bands` of that
    radius. Sorted and merged.
    """
    zones = [(a - margin, b + margin) for a, b in terrain.no_step]
    zones += list(vertex_bands(terrain, foot_radius))
    if max_slope is not None:
        xs = terrain.points[:, 0]
        steep = np.flatnonzero(np.abs(terrain.slopes) > max_slope)
        zones += [(float(xs[k]) - margin, float(xs[k + 1]) + margin) for k in steep]
    if x_range is not None:
        t_min, t_max = terrain.x_range
        lo, hi = float(x_range[0]), float(x_range[1])
        zones += [(min(t_min, lo) - 1.0, lo), (hi, max(t_max, hi) + 1.0)]
    return merge_intervals(zones)


def foothold_terrain(terrain, margin: float = 0.0, max_slope: float | None = None,
                     x_range: tuple[float, float] | None = None, foot_radius: float = 0.0):
    """The terrain the footstep searches see: ``terrain`` with :func:`keep_out_intervals` as
    its no-step zones (heights and slopes unchanged). A :class:`TerrainModel` other than a
    :class:`Terrain` keeps its own foothold rules and is returned as it is."""
    if not isinstance(terrain, Terrain):
        return terrain
    zones = keep_out_intervals(terrain, margin, max_slope, x_range, foot_radius)
    return terrain if zones == terrain.no_step else Terrain(terrain.points, zones)


def window_candidates(terrain, spacing: float, x_min, x_max) -> tuple[np.ndarray, np.ndarray]:
    """The ``terrain.candidates(spacing, x_min[j], x_max[j])`` of many windows, one after the
    other (flat), and ``starts`` (m + 1): where window j's begin. One call for all of them on a
    :class:`Terrain` (:meth:`Terrain.candidates_many`, the same numbers), else one call per
    window (a :class:`TerrainModel` with its own foothold rules)."""
    x_min = np.asarray(x_min, float).reshape(-1)
    x_max = np.asarray(x_max, float).reshape(-1)
    if isinstance(terrain, Terrain) and type(terrain).candidates is Terrain.candidates:
        return terrain.candidates_many(spacing, x_min, x_max)
    parts = [np.asarray(terrain.candidates(spacing, float(a), float(b)), float).reshape(-1)
             for a, b in zip(x_min, x_max)]
    starts = np.cumsum([0] + [len(p) for p in parts])
    return (np.concatenate(parts) if parts else np.zeros(0)), starts
