"""Holes deeper than the CoM band: over a no-step zone the corridor follows the rims' line (or
the ground where that is higher), so the path bridges the hole; the feet stay off it and the
CoM keeps at least c_min above its floor."""

import numpy as np
import pytest

from planner import load_problem, solve
from planner.compath.corridor import corridor_margin
from planner.geometry.bridge import corridor_ground
from planner.geometry.generators import gap
from planner.geometry.terrain import Terrain

C_MIN, C_MAX = 0.85, 1.10
HOLE = (0.5, 0.75)          # 0.25 m wide
DEPTH = 0.3                 # deeper than c_max - c_min = 0.25 m


def _reference(terrain: Terrain, xs: np.ndarray) -> np.ndarray:
    """max(rim line, ground) on every no-step zone, the ground elsewhere, by np.interp."""
    z = np.interp(xs, terrain.points[:, 0], terrain.points[:, 1])
    for a, b in terrain.no_step:
        za, zb = np.interp([a, b], terrain.points[:, 0], terrain.points[:, 1])
        inside = (xs >= a) & (xs <= b)
        line = za + (zb - za) * (xs[inside] - a) / (b - a)
        z[inside] = np.maximum(z[inside], line)
    return z


@pytest.mark.parametrize("seed", range(6))
def test_corridor_ground_is_the_rim_line_or_the_ground_on_random_terrains(seed):
    rng = np.random.default_rng(seed)
    xs = np.sort(rng.uniform(0.0, 4.0, 25))
    pts = np.column_stack([xs, rng.normal(0.0, 0.2, xs.size)])
    cuts = np.sort(rng.uniform(xs[0], xs[-1], 4))
    terrain = Terrain(pts, ((cuts[0], cuts[1]), (cuts[2], cuts[3])))
    ground = corridor_ground(terrain)
    grid = np.union1d(np.linspace(xs[0], xs[-1], 4001), ground.vertices_x)
    np.testing.assert_allclose(ground.height(grid), _reference(terrain, grid), atol=1e-12)
    assert np.all(ground.height(grid) >= terrain.height(grid) - 1e-12)
    assert ground.no_step == terrain.no_step


def test_terrain_without_a_dip_under_a_rim_line_keeps_its_corridor():
    flat_band = gap((-1.0, 2.5), 0.3, 0.2)                 # a no-step band, no hole
    assert corridor_ground(flat_band) is flat_band
    plain = Terrain(np.array([[0.0, 0.0], [1.0, 0.3]]))
    assert corridor_ground(plain) is plain


def _hole_spec(planner: str, double_support: float) -> dict:
    return {"terrain": {"features": [{"generator": "gap", "x_range": [-1.0, 2.5],
                                      "start": HOLE[0], "width": HOLE[1] - HOLE[0],
                                      "depth": DEPTH}]},
            # step_length to 0.5: greedy steps myopically up to the hole, then needs one long step
            "robot": {"com_offset": [C_MIN, C_MAX], "step_length": [0.10, 0.50]},
            "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                         "waypoints": [{"x": 2.0, "heading": 0}]},
            "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5,
                     "double_support": double_support},
            "solver": {"planner": planner}}


@pytest.mark.filterwarnings("ignore:gait.double_support")
@pytest.mark.parametrize("double_support", [0.0, 0.1])
@pytest.mark.parametrize("planner", ["greedy", "dp"])
def test_hole_deeper_than_the_band_is_bridged_and_certified(planner, double_support):
    problem = load_problem(_hole_spec(planner, double_support))
    terrain = problem.terrain
    assert terrain.height(np.mean(HOLE)) == pytest.approx(-DEPTH)
    plan = solve(problem).verify()
    assert plan.ok and plan.verification["ok"], plan.message
    feet = plan.footholds[:, 0]
    margin = problem.robot.foot_margin
    assert not np.any((feet > HOLE[0] - margin + 1e-9) & (feet < HOLE[1] + margin - 1e-9)), feet
    assert feet[0] < HOLE[0] < HOLE[1] < feet[-1]          # it crossed the hole
    pts = plan.path.sample(400)
    band = pts[:, 1] - corridor_ground(terrain).height(pts[:, 0])
    assert band.min() >= C_MIN - 1e-9 and band.max() <= C_MAX + 1e-9
    above_floor = pts[:, 1] - terrain.height(pts[:, 0])
    assert above_floor.min() >= C_MIN - 1e-9
    over = (pts[:, 0] > HOLE[0]) & (pts[:, 0] < HOLE[1])
    assert above_floor[over].max() > C_MAX                   # the real ground's band is left
    raw, _ = corridor_margin(plan.path, terrain, C_MIN, C_MAX)
    assert raw < 0.0                                         # ... so the old corridor refused it
