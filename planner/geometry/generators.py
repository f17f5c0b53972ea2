"""Generators for the usual test terrains; each returns a :class:`~planner.geometry.terrain.Terrain`.

Every length is in metres. A terrain is a function z(x), so a vertical riser cannot be
represented: ``riser_width=0`` stands for a near-vertical riser :data:`VERTICAL_RISER` wide
(and so do two spec points at one x).
Generators raise ``ValueError`` with a one-line message that starts with the bad parameter's
name (a spec error names its field by it), and refuse parameters that would make more than
:data:`~planner.geometry.terrain.MAX_TERRAIN_POINTS` vertices before making any.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .terrain import MAX_TERRAIN_POINTS, Terrain

#: Width [m] of the riser used when ``riser_width`` is 0 (a near-vertical riser).
VERTICAL_RISER = 1e-3


def _range(x_range: tuple[float, float]) -> tuple[float, float]:
    x0, x1 = (float(v) for v in x_range)
    if not x0 < x1:
        raise ValueError(f"x_range must be [x_start, x_end] with x_start < x_end, got {x_range!r}")
    return x0, x1


def _inside(name: str, lo: float, hi: float, x0: float, x1: float) -> None:
    if not (x0 < lo and hi < x1):
        raise ValueError(f"{name} [{lo:g}, {hi:g}] must lie strictly inside x_range "
                         f"[{x0:g}, {x1:g}]; move it or widen x_range")


def _riser(riser_width: float) -> float:
    if riser_width < 0:
        raise ValueError(f"riser_width must be >= 0 m, got {riser_width!r}")
    return riser_width if riser_width > 0 else VERTICAL_RISER


def flat(x_range: tuple[float, float], height: float = 0.0) -> Terrain:
    """Flat ground at ``height`` [m] over ``x_range`` [m]."""
    x0, x1 = _range(x_range)
    return Terrain(np.array([[x0, height], [x1, height]]))


def step(x_range: tuple[float, float], at: float, rise: float,
         riser_width: float = 0.0) -> Terrain:
    """Flat ground at 0 m with one step of ``rise`` [m] (negative: down) starting at ``at``.

    The riser spans ``[at, at + riser_width]`` [m].
    """
    x0, x1 = _range(x_range)
    w = _riser(riser_width)
    _inside("step riser", at, at + w, x0, x1)
    return Terrain(np.array([[x0, 0.0], [at, 0.0], [at + w, rise], [x1, rise]]))


def block(x_range: tuple[float, float], start: float, width: float, height: float,
          riser_width: float = 0.0) -> Terrain:
    """Flat ground at 0 m with a block of ``height`` [m] (negative: a trench) on
    ``[start, start + width]`` [m]; both risers are ``riser_width`` [m] wide, inside the block.
    """
    x0, x1 = _range(x_range)
    w = _riser(riser_width)
    if not width > 2 * w:
        raise ValueError(f"width ({width!r}) must exceed twice the riser width ({w:g}); "
                         "widen the block or narrow its risers")
    _inside("block", start, start + width, x0, x1)
    pts = [[x0, 0.0], [start, 0.0], [start + w, height],
           [start + width - w, height], [start + width, 0.0], [x1, 0.0]]
    return Terrain(np.array(pts))


def stairs(x_range: tuple[float, float], start: float, rise: float, run: float, count: int,
           riser_width: float = 0.0) -> Terrain:
    """Flat ground at 0 m, then ``count`` steps of ``rise`` [m] (negative: down) every ``run`` [m].

    Step i's riser spans ``[start + i run, start + i run + riser_width]``; the top tread runs to
    the end of ``x_range``.
    """
    x0, x1 = _range(x_range)
    w = _riser(riser_width)
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    if 2 * count + 2 > MAX_TERRAIN_POINTS:
        raise ValueError(f"count ({count}) makes {2 * count + 2} vertices, over the "
                         f"{MAX_TERRAIN_POINTS} limit; use fewer steps")
    if not run > w:
        raise ValueError(f"run ({run!r}) must exceed the riser width ({w:g}); lengthen the run")
    last = start + (count - 1) * run + w
    _inside("stairs", start, last, x0, x1)
    pts = [[x0, 0.0]]
    for i in range(int(count)):
        xi = start + i * run
        pts += [[xi, i * rise], [xi + w, (i + 1) * rise]]
    pts.append([x1, count * rise])
    return Terrain(np.array(pts))


def gap(x_range: tuple[float, float], start: float, width: float,
        height: float = 0.0, depth: float = 0.0) -> Terrain:
    """Flat ground at ``height`` [m] with no foothold allowed inside ``(start, start + width)`` [m].

    With ``depth`` > 0 [m] the gap is a hole: its floor lies ``depth`` below the ground, between
    near-vertical walls :data:`VERTICAL_RISER` wide inside the gap (the CoM corridor
    bridges it along the rims' line: :mod:`planner.geometry.bridge`). The gap edges are
    vertices, so they are always foothold candidates.
    """
    x0, x1 = _range(x_range)
    if not width > 0:
        raise ValueError(f"width must be > 0 m, got {width!r}")
    if not depth >= 0:
        raise ValueError(f"depth must be >= 0 m, got {depth!r}")
    _inside("gap", start, start + width, x0, x1)
    end = start + width
    if depth > 0:
        w = VERTICAL_RISER
        if not width > 2 * w:
            raise ValueError(f"width ({width!r}) of a hole must exceed twice the wall width "
                             f"({w:g} m); widen the gap")
        floor = [[start + w, height - depth], [end - w, height - depth]]
    else:
        floor = []
    pts = [[x0, height], [start, height], *floor, [end, height], [x1, height]]
    return Terrain(np.array(pts), no_step=((start, end),))


def slope(x_range: tuple[float, float], start: float, end: float,
          angle_deg: float) -> Terrain:
    """Flat ground at 0 m, a ramp of ``angle_deg`` [deg] (negative: downhill) on
    ``[start, end]`` [m], then flat ground at the ramp's top.
    """
    x0, x1 = _range(x_range)
    if not start < end:
        raise ValueError(f"start ({start!r}) must be < end ({end!r}); swap them")
    if not abs(angle_deg) < 90:
        raise ValueError(f"angle_deg must be in (-90, 90) deg, got {angle_deg!r}")
    _inside("ramp", start, end, x0, x1)
    top = (end - start) * math.tan(math.radians(angle_deg))
    return Terrain(np.array([[x0, 0.0], [start, 0.0], [end, top], [x1, top]]))


def rough(x_range: tuple[float, float], spacing: float, amplitude: float, seed: int,
          height: float = 0.0) -> Terrain:
    """Random heights uniform in ``height +- amplitude`` [m] at vertices every ``spacing`` [m].

    Deterministic: the heights come from ``numpy.random.default_rng(seed)``. The last vertex is
    at the end of ``x_range`` (the last interval may be shorter than ``spacing``).
    """
    x0, x1 = _range(x_range)
    if not spacing > 0:
        raise ValueError(f"spacing must be > 0 m, got {spacing!r}")
    ratio = (x1 - x0) / spacing     # (the vertices below: floor(ratio) + 1, and x_end)
    n = math.floor(ratio + 1e-9) if ratio < 2 * MAX_TERRAIN_POINTS else None
    made = None if n is None else n + 1 + int(x1 - (x0 + spacing * n) > 1e-9)
    if made is None or made > MAX_TERRAIN_POINTS:
        made = made or f"over {2 * MAX_TERRAIN_POINTS}"
        raise ValueError(f"spacing ({spacing:g} m) makes {made} vertices over x_range, over "
                         f"the {MAX_TERRAIN_POINTS} limit; raise spacing or shorten x_range")
    if not amplitude >= 0:
        raise ValueError(f"amplitude must be >= 0 m, got {amplitude!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    xs = x0 + spacing * np.arange(n + 1)      # (n: the vertex count's, above)
    if x1 - xs[-1] > 1e-9:
        xs = np.append(xs, x1)
    else:
        xs[-1] = x1
    rng = np.random.default_rng(int(seed))
    zs = height + rng.uniform(-amplitude, amplitude, xs.size)
    return Terrain(np.column_stack([xs, zs]))


def random_stairs(x_range: tuple[float, float], start: float, run: float, max_rise: float,
                  count: int, seed: int, riser_width: float = 0.0) -> Terrain:
    """Flat ground at 0 m, then ``count`` treads of ``run`` [m], each one up or down from the
    last by a rise uniform in ``[-max_rise, max_rise]`` [m] (random stairs; the last tread
    runs to the end of ``x_range``).

    Deterministic: the rises come from ``numpy.random.default_rng(seed)``.
    """
    x0, x1 = _range(x_range)
    w = _riser(riser_width)
    if isinstance(count, bool) or int(count) != count or not 1 <= count <= 10_000:
        raise ValueError(f"count must be an integer in [1, 10000], got {count!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not max_rise >= 0:
        raise ValueError(f"max_rise must be >= 0 m, got {max_rise!r}")
    if not run > w:
        raise ValueError(f"run ({run!r}) must exceed the riser width ({w:g}); lengthen the run")
    _inside("random stairs", start, start + (count - 1) * run + w, x0, x1)
    rises = np.random.default_rng(int(seed)).uniform(-max_rise, max_rise, int(count))
    heights = np.concatenate([[0.0], np.cumsum(rises)])
    pts = [[x0, 0.0]]
    for i in range(int(count)):
        xi = start + i * run
        pts += [[xi, heights[i]], [xi + w, heights[i + 1]]]
    pts.append([x1, heights[-1]])
    return Terrain(np.array(pts))


def combine(terrains: list[Terrain]) -> Terrain:
    """The terrains' heights added, over the union of their x-ranges; each one holds its end
    height beyond its own range (so a step, then a hole further on, on one ground). The no-step
    intervals of all are kept. Exact: the sum is linear between the union of the vertices."""
    if not terrains:
        raise ValueError("combine needs at least one terrain")
    xs = np.unique(np.concatenate([t.vertices_x for t in terrains]))
    keep = np.concatenate([[True], np.diff(xs) > 1e-12])
    xs = xs[keep]
    zs = np.zeros_like(xs)
    for t in terrains:
        lo, hi = t.x_range
        zs = zs + np.asarray(t.height(np.clip(xs, lo, hi)), dtype=float)
    no_step = tuple(iv for t in terrains for iv in t.no_step)
    return Terrain(np.column_stack([xs, zs]), no_step)


#: What a generator parameter of a usual name means (the spec schema's description of it).
PARAMETER_DOCS = {
    "x_range": "[x_start, x_end]: the terrain's extent",
    "height": "ground height", "at": "x where the riser starts", "rise": "height of a step "
    "(< 0: down)", "riser_width": "width of each riser (0: near-vertical, 1 mm)",
    "start": "x where the feature starts", "width": "width of the feature",
    "depth": "depth of a hole below the ground (0: a no-step band only)",
    "run": "tread length", "count": "number of steps", "end": "x where the ramp ends",
    "angle_deg": "ramp angle (< 0: downhill), in (-90, 90)",
    "spacing": "distance between vertices", "amplitude": "largest height deviation",
    "seed": "random seed (deterministic)", "max_rise": "largest rise between treads",
}


#: Generator name (as in the YAML ``terrain.generator`` key) -> function.
GENERATORS: dict[str, Callable[..., Terrain]] = {
    "flat": flat,
    "step": step,
    "block": block,
    "stairs": stairs,
    "gap": gap,
    "slope": slope,
    "rough": rough,
    "random_stairs": random_stairs,
}
