"""Shared problems and checks of the CoM path tests: a step terrain, its waypoint chain, and
an independent dense-sampling certificate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.compath.corridor import CORRIDOR_TOL
from planner.geometry.path import ComPath
from planner.geometry.terrain import Terrain
from planner.spec.loader import ComPathSpec, Robot, Waypoint

#: NLP corridor samples per piece used by these tests.
SAMPLES = 16
#: The shipped paper problem with an active curvature bound.
FIG5A = Path(__file__).resolve().parents[2] / "planner" / "problems" / "paper_fig5a.yaml"


def make_robot(c_min: float, c_max: float) -> Robot:
    return Robot(com_offset=(c_min, c_max), step_length=(0.15, 0.40))


def make_step_spec(z_samples: int = 21) -> ComPathSpec:
    return ComPathSpec(Waypoint(-0.8, 0.0, 0.95),
                       (Waypoint(-0.2, 0.0), Waypoint(0.6, 0.0), Waypoint(1.8, 0.0, 1.10)),
                       z_samples=z_samples, max_d2z=None)


def dense_margin(path: ComPath, terrain: Terrain, c_min: float, c_max: float, n: int) -> float:
    """Corridor margin [m] over ``n`` samples per piece plus every terrain vertex."""
    s = np.linspace(0.0, 1.0, n + 1)
    pts = np.concatenate([path.point(i, s) for i in range(path.n_segments)])
    x0, x1 = path.x_range
    vx = terrain.vertices_x[(terrain.vertices_x >= x0) & (terrain.vertices_x <= x1)]
    idx, sv = path.locate(vx)
    pts = np.concatenate([pts, path.point(idx, sv).reshape(-1, 2)])
    ground = terrain.height(pts[:, 0])
    return float(np.min(np.minimum(pts[:, 1] - ground - c_min, ground + c_max - pts[:, 1])))


def assert_certified(plan, terrain, c_min, c_max):
    path = plan.path
    assert path.min_dx_ds(10 * SAMPLES) > 0.0
    assert dense_margin(path, terrain, c_min, c_max, 10 * SAMPLES) >= -CORRIDOR_TOL
    cert = plan.verify(terrain)
    assert cert["ok"], cert


@pytest.fixture
def step_terrain() -> Terrain:
    """Flat ground, a 0.15 m step on [0.2, 0.3] m, then a plateau to x = 2 m."""
    return Terrain([[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]])


@pytest.fixture
def robot():
    """Factory ``robot(c_min, c_max)`` of a robot with that CoM corridor [m]."""
    return make_robot


@pytest.fixture
def step_spec():
    """Factory ``step_spec(z_samples=21)``: start, two free waypoints, a fixed end over the step."""
    return make_step_spec


@pytest.fixture
def certified():
    """``certified(plan, terrain, c_min, c_max)`` asserts x-monotone, inside the corridor on
    dense samples, and the plan's own certificate."""
    return assert_certified


@pytest.fixture
def dense():
    """``dense(path, terrain, c_min, c_max, n)``: :func:`dense_margin`."""
    return dense_margin


@pytest.fixture
def samples() -> int:
    return SAMPLES


@pytest.fixture
def fig5a() -> Path:
    return FIG5A


@pytest.fixture(scope="session")
def curve_groups():
    """Candidate curves of one segment (OGH and COH), grouped by piece count: a list of
    ``(curves, coeffs)`` with ``coeffs`` the (curves, pieces, 4, 2) power-basis stack."""
    from planner.geometry.ogh import hermite_curve

    curves = [hermite_curve((-0.8, 0.95), (0.6, z), h0, h1)
              for z in (0.9, 1.0, 1.06, 1.1) for h0, h1 in ((0.0, 0.0), (0.2, -0.1))]
    counts = sorted({c.n_pieces for c in curves})
    assert len(counts) > 1
    groups = []
    for n in counts:
        group = [c for c in curves if c.n_pieces == n]
        groups.append((group, np.stack([np.stack([s.coefficients() for s in c.segments])
                                        for c in group])))
    return groups
