"""The CoM path NLP: Ipopt over the continuous free heights, warm-started from the family
optimum; its result is re-checked exactly and kept only if it is feasible and not longer
(docs/math.md section 2).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..caching import per_thread_cache
from ..geometry import cubic, graph
from ..geometry.hermite import hermite_power_coefficients
from ..geometry.ogh import Curve
from ..geometry.ogh_symbolic import hermite_curve_casadi, region_margins_casadi
from ..geometry.path import ComPath
from .chain import Chain, curves_at, heights
from .corridor import CORRIDOR_TOL, segment_check
from .length import GL_S, GL_W

#: The NLP keeps its ``max_d2z X'^3 -+ cross`` rows at least this far from 0 (Ipopt relaxes
#: bounds by about 1e-8), so that its result passes the exact re-check.
D2Z_SLACK = 1e-7
#: The NLP keeps every region margin (ogh_symbolic.region_margins_casadi) at least this far from 0.
REGION_SLACK = 1e-6
_IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class Structure(NamedTuple):
    """What a built NLP is specific to: each segment's construction rule and which piece holds
    each terrain vertex inside the path."""

    variants: tuple          # per segment: (kind, Curve.variant)
    vertices: tuple          # per terrain vertex inside the path: (x_v, segment, piece)


def structure_of(curves: list[Curve], terrain) -> Structure:
    """The :class:`Structure` of the path made of ``curves`` (x-monotone) over ``terrain``."""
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
    return Structure(variants, tuple(vertices))


def same_rules(a: Structure, b: Structure) -> bool:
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
    structure: Structure


def build_path_nlp(chain: Chain, terrain, c_min: float, c_max: float, structure: Structure,
                   samples_per_piece: int = 16, eps: float = 1e-3, max_iter: int = 200,
                   max_d2z: float | None = None) -> PathNLP:
    """Build the min-length NLP for one structure (rules per segment, vertex owners).

    ``terrain`` is a :class:`~planner.geometry.terrain.TerrainModel` (its ``height`` and
    ``height_casadi``, exact on each segment's x-range).

    Variables: the free heights (bounded by the corridor at their x) and one ``s`` per terrain
    vertex inside the path, on the piece that holds it. Objective: total arc length by 16-point
    Gauss-Legendre on ``|P'(s)|`` per piece. Constraints: corridor at ``samples_per_piece``
    samples of every piece and at every vertex (``X(s_v) = x_v``), ``X' >= eps dx`` at both ends
    of every piece (exact for quadratic pieces), every leg ``>= eps * chord``, and the margins
    of :func:`~planner.geometry.ogh_symbolic.region_margins_casadi`, so that each segment keeps its rule. With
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
        return tuple(ca.DM(row) for row in cubic.power_rows(s))

    gl, w_gl = powers(GL_S), ca.DM(GL_W[None, :])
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
        pieces_of.append(coeffs)
        add(ca.vertcat(*legs) - eps * chord, 0.0, math.inf)
        margins = region_margins_casadi(pts[i], pts[i + 1], chain.heading[i],
                                        chain.heading[i + 1], variant)
        if margins:                  # stay where the numeric rule is the same one
            add(ca.vertcat(*margins), REGION_SLACK, math.inf)
        for j, (c0, c1, c2, c3) in enumerate(coeffs):
            d = cubic.first_at_powers(c0, c1, c2, c3, gl)                    # P' at GL nodes
            length = length + ca.mtimes(ca.sqrt(ca.sum1(d * d)), w_gl.T)
            (dx0, _), (dx1, _) = cubic.end_derivatives(c0[0], c1[0], c2[0], c3[0])
            add(ca.horzcat(dx0, dx1) - eps * dx, 0.0, math.inf)
            if max_d2z is not None:
                kappa = float(max_d2z)
                for d1, d2 in cubic.end_derivatives(c0, c1, c2, c3):
                    cross = graph.cross(d1[0], d1[1], d2[0], d2[1])
                    bound = kappa * d1[0] ** 3
                    add(ca.vertcat(bound - cross, bound + cross), D2Z_SLACK, math.inf)
            pw = inner if j == len(coeffs) - 1 else with_end
            p = cubic.value_at_powers(c0, c1, c2, c3, pw)                    # 2 x n samples
            ground = terrain.height_casadi(p[0, :], chain.x[i], chain.x[i + 1])   # exact here
            add(p[1, :] - ground, c_min, c_max, True)
    for k, (xv, seg, piece) in enumerate(structure.vertices):
        c0, c1, c2, c3 = pieces_of[seg][piece]
        p = cubic.value(c0, c1, c2, c3, sv[k])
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


# -- the cache of built NLPs -----------------------------------------------------------------
#: Built NLPs by (points, terrain, corridor, structure, options): built once per thread (a
#: CasADi solver must not be shared across threads), re-solved after. The only cache of the
#: CoM path planning; :func:`solve_path_nlp` reads it.
_built_nlp = per_thread_cache(maxsize=32)(build_path_nlp)


def vertex_start(structure: Structure, curves: list[Curve]) -> list[float]:
    """The parameter ``s`` of every structure vertex on its piece of ``curves`` (warm start)."""
    out = []
    for xv, seg, piece in structure.vertices:
        sub = ComPath((curves[seg].segments[piece],))
        out.append(float(sub.locate(xv)[1]))
    return out


class NlpOutcome(NamedTuple):
    """What :func:`solve_path_nlp` found, with Ipopt's counts and times [s]."""

    z: list | None             # all point heights [m], None when the result is not usable
    status: str
    length: float | None       # [m]
    solves: int
    iterations: int
    build_seconds: float
    solve_seconds: float


def solve_path_nlp(chain, terrain, c_min, c_max, z_start, samples_per_piece, max_iter,
         max_resolves: int = 4, max_d2z: float | None = None) -> NlpOutcome:
    """Solve, re-check exactly, re-solve on a structure change or a corridor miss.

    The result is the shortest solution that passed the exact re-check (None if none did).
    """
    z = list(z_start)
    curves = curves_at(chain, z)
    structure = structure_of(curves, terrain)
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
        x0 = [z[i] for i in chain.free] + vertex_start(structure, curves)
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
        z = heights(chain, x[:nlp.n_free])
        curves = curves_at(chain, z)
        checks = [segment_check(c, terrain, c_min, c_max, max_d2z) for c in curves]
        worst = min(c.margin for c in checks)
        certified = (all(c.min_dx > 0 for c in checks) and worst >= -CORRIDOR_TOL
                     and all(c.bends_ok for c in checks))
        if certified:
            length = float(sum(c.arc_length() for c in curves))
            if best is None or length < best[1]:
                best = (z, length)
        new = structure_of(curves, terrain) if all(c.min_dx > 0 for c in checks) else structure
        if not same_rules(new, structure):      # a rule or a vertex owner changed: rebuild
            structure = new
            continue
        if certified:
            break
        tighten += max(-worst, 0.0) + 1e-7         # missed between samples: tighten, re-solve
    if best is None:
        return NlpOutcome(None, f"{status}; exact re-check failed after {solves} solves", None,
                           solves, iters, t_build, t_solve)
    return NlpOutcome(best[0], status, best[1], solves, iters, t_build, t_solve)
