"""Shared reference problems: a few named CoM paths and an independent phase-curve integrator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from planner.model.dynamics import dw_dx
from planner.geometry.hermite import HermiteSegment
from planner.geometry.path import ComPath


def straight_path(x0: float, x1: float, slope: float, offset: float) -> ComPath:
    """z = slope * x + offset [m] on [x0, x1], one uniform-speed piece."""
    p0 = np.array([x0, slope * x0 + offset])
    p1 = np.array([x1, slope * x1 + offset])
    return ComPath((HermiteSegment.make(p0, p1, p1 - p0, p1 - p0),))


def ogh_path(p0, control, p1) -> ComPath:
    """A single OGH: the quadratic Bezier (p0, control, p1) in Hermite form."""
    p0, control, p1 = (np.asarray(v, float) for v in (p0, control, p1))
    return ComPath((HermiteSegment.make(p0, p1, 2 * (control - p0), 2 * (p1 - control)),))


@pytest.fixture
def straight():
    """Factory of straight paths: ``straight(x0, x1, slope, offset)``."""
    return straight_path


@pytest.fixture
def ogh():
    """Factory of single-OGH paths: ``ogh(p0, control, p1)``."""
    return ogh_path


@pytest.fixture
def flat_path() -> ComPath:
    """Horizontal path z = 1 m on [-1, 2] m: the vertical phase vanishes (S = 0)."""
    return straight_path(-1.0, 2.0, 0.0, 1.0)


@pytest.fixture
def bump_path() -> ComPath:
    """A single concave OGH bump about 1.1 m high on [-0.5, 1.9] m."""
    return ogh_path((-0.5, 1.0), (0.7, 1.25), (1.9, 0.95))


@pytest.fixture
def dip_path() -> ComPath:
    """A single convex OGH dip on [-0.5, 1.9] m."""
    return ogh_path((-0.5, 1.1), (0.6, 0.85), (1.9, 1.15))


@pytest.fixture
def two_piece_path() -> ComPath:
    """Two G1 cubic pieces with tangents (1, 0.1) / (1, -0.2) / (1, 0.1), joint at x = 0.5 m."""
    pm = (0.5, 1.02)
    return ComPath((HermiteSegment.make((-0.5, 1.0), pm, (1.0, 0.1), (1.0, -0.2)),
                    HermiteSegment.make(pm, (1.5, 0.95), (1.0, -0.2), (1.0, 0.1))))


@pytest.fixture
def curved_paths(bump_path, dip_path, two_piece_path) -> dict[str, ComPath]:
    return {"bump": bump_path, "dip": dip_path, "two_piece": two_piece_path}


def reference_w(path: ComPath, foot, v_apex: float, x_eval) -> np.ndarray:
    """w = xd^2 at ``x_eval`` (all on one side of the foot) by scipy's DOP853 on dw/dx.

    Independent of the spectral scheme: adaptive Runge-Kutta in x, restarted at every path
    joint the curve crosses (g'' jumps there, so each leg sees one piece only),
    rtol = atol = 1e-12.
    """
    px, pz = float(foot[0]), float(foot[1])
    x_eval = np.atleast_1d(np.asarray(x_eval, float))
    forward = bool(np.all(x_eval >= px))
    if not forward and not np.all(x_eval <= px):
        raise ValueError("x_eval must lie on one side of the foot")
    x_end = float(x_eval.max() if forward else x_eval.min())
    breaks = path.x_breaks
    lo_x, hi_x = min(px, x_end), max(px, x_end)
    cuts = [lo_x] + [float(b) for b in breaks[1:-1] if lo_x < b < hi_x] + [hi_x]
    legs = list(zip(cuts[:-1], cuts[1:]))
    if not forward:
        legs = [(b, a) for a, b in reversed(legs)]
    out = np.full(x_eval.shape, np.nan)
    w0 = v_apex**2
    for a, b in legs:
        k = int(np.clip(np.searchsorted(breaks, 0.5 * (a + b)) - 1, 0, path.n_segments - 1))
        piece = ComPath((path.segments[k],))

        def rhs(x, w, piece=piece):
            g, dg, d2g = (float(v) for v in piece.derivatives(x))
            return [dw_dx(x, w[0], g, dg, d2g, px, pz)]

        inside = (x_eval >= min(a, b)) & (x_eval <= max(a, b))
        pts = np.unique(np.append(x_eval[inside], b))
        if not forward:
            pts = pts[::-1]
        sol = solve_ivp(rhs, (a, b), [w0], method="DOP853", rtol=1e-12, atol=1e-12, t_eval=pts)
        out[inside] = np.interp(x_eval[inside], sol.t[::1 if forward else -1],
                                sol.y[0][::1 if forward else -1])
        w0 = float(sol.y[0, -1])
    return out


@pytest.fixture
def ivp_w():
    """The independent integrator :func:`reference_w`."""
    return reference_w



# -- shipped problems and their plans, planned once per test session ------------------------------

PROBLEMS_DIR = Path(__file__).resolve().parents[1] / "planner" / "problems"


class _PlanCache:
    """Plans of the shipped problems, each solved on first use and kept for the session: with
    the spec's planner, or ``planner`` (e.g. ``"greedy"`` for the paper's loop and its
    per-step grid/NLP records), and the spec's ``gait.double_support`` or ``double_support``."""

    def __init__(self):
        self._plans: dict[tuple, object] = {}

    def __call__(self, name: str, planner_name: str | None = None,
                 double_support: float | None = None):
        import dataclasses

        import planner
        key = (name, planner_name, double_support)
        if key not in self._plans:
            problem = planner.load_problem(PROBLEMS_DIR / f"{name}.yaml")
            if double_support is not None:
                problem = dataclasses.replace(problem, gait=dataclasses.replace(
                    problem.gait, double_support=double_support))
            self._plans[key] = planner.solve(problem, planner=planner_name)
        return self._plans[key]


@pytest.fixture(scope="session")
def shipped_plan():
    """``shipped_plan(name[, planner][, double_support=T])``: the plan of shipped problem
    ``name`` (solved once per session)."""
    return _PlanCache()


@pytest.fixture
def propagations(monkeypatch):
    """A one-item list counting the calls of the double-support propagation
    (``planner.phase.double_support.propagate_double``) from now on; set it to 0 to restart."""
    import planner.phase.double_support as pds
    calls = [0]
    original = pds.propagate_double

    def counted(*args, **kwargs):
        calls[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(pds, "propagate_double", counted)
    return calls


# -- a small spec that plans in a fraction of a second ------------------------------------------

#: A five-step problem on flat ground with a grid search: plans in a fraction of a second.
SMALL = """\
terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: &level 0}
  waypoints: [{x: 0.6, heading: *level}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: -0.2, max_steps: 5}
solver: {foot_search: grid, grid_step: 0.01, planner: greedy}
"""


@pytest.fixture(scope="session")
def small_yaml() -> str:
    """The text of :data:`SMALL`."""
    return SMALL


@pytest.fixture
def small_spec(tmp_path) -> Path:
    """:data:`SMALL` written to ``tmp_path/spec.yaml``."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(SMALL)
    return spec


def pytest_collection_modifyitems(config, items):
    """Tests marked ``forks`` check figures drawn by forked processes, which planner forks only
    while this process runs one thread; a Dask cluster's tests leave threads behind for the
    rest of the session, so the marked tests run first (the order is otherwise kept)."""
    items.sort(key=lambda item: item.get_closest_marker("forks") is None)
