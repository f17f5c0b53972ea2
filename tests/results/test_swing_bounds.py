"""The swing profile on every shipped problem, with the instant switch and with 0.1 s of double
support: horizontal peaks within 1.25x / 1.5x of the minimum-jerk profile over the same
distance and time (measured by differencing sampled positions, not from the formula), at rest
at both ends, clear of the terrain sampled under the foot (docs/double_support.md, Swings)."""

from __future__ import annotations

import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import minimize_scalar

import planner
from planner.model.swing import (ACCELERATION_RATIO, SPEED_RATIO, SWING_RELIEF,
                                 minimum_snap, minimum_snap_rate, minimum_snap_rate2)

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ("flat", "gap", "rough", "slope", "stairs", "step_down", "step_up", "paper_fig5a",
            "paper_fig5d")
SAMPLES = 20001


@lru_cache(maxsize=None)
def solved(name: str, duration: float):
    spec = yaml.safe_load((ROOT / "planner" / "problems" / f"{name}.yaml").read_text())
    spec.setdefault("gait", {})["double_support"] = duration
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return planner.solve(planner.load_problem(spec))


def sampled(sw):
    t = np.linspace(sw.t0, sw.t1, SAMPLES)
    x, z = sw.position(t)
    xd, zd = np.gradient(x, t), np.gradient(z, t)
    return t, x, z, xd, zd, np.gradient(xd, t), np.gradient(zd, t)


@pytest.mark.parametrize("duration", [0.0, 0.1])
@pytest.mark.parametrize("name", PROBLEMS)
def test_swing_bounds_on_the_shipped_problems(name, duration, shipped_plan):
    shipped = planner.load_problem(ROOT / "planner" / "problems" / f"{name}.yaml")
    # the session's plan where the shipped spec already has this duration
    plan = (shipped_plan(name) if shipped.gait.double_support == duration
            else solved(name, duration))
    assert plan.problem.gait.double_support == duration
    swings = plan.swings()
    assert swings
    terrain, need = plan.problem.terrain, plan.problem.robot.swing_clearance
    for sw in swings:
        d, span = sw.end[0] - sw.start[0], sw.t1 - sw.t0
        assert d > 0 and span > 0
        t, x, z, xd, zd, xdd, zdd = sampled(sw)
        assert np.max(np.abs(xd)) <= 1.25 * 1.875 * d / span
        assert np.max(np.abs(xdd)) <= 1.5 * (10.0 / np.sqrt(3.0)) * d / span**2
        # at rest at both ends, on the footholds
        v = np.concatenate(sw.velocity(np.array([sw.t0, sw.t1])))
        a = np.concatenate(sw.acceleration(np.array([sw.t0, sw.t1])))
        np.testing.assert_allclose(v, 0.0, atol=1e-12)
        np.testing.assert_allclose(a, 0.0, atol=1e-9)
        assert (x[0], z[0]) == sw.start and (x[-1], z[-1]) == sw.end
        # clearance on the terrain sampled under the foot, relaxed within SWING_RELIEF of the
        # footholds (there only above the terrain)
        height = z - np.asarray(terrain.height(x), float).reshape(-1)
        far = (x >= sw.start[0] + SWING_RELIEF) & (x <= sw.end[0] - SWING_RELIEF)
        assert height[far].min() >= need - 1e-9
        assert height.min() >= -1e-9
        # and over every terrain vertex between the footholds
        vx = np.asarray(terrain.vertices_x, float)
        vx = vx[(vx >= sw.start[0] + SWING_RELIEF) & (vx <= sw.end[0] - SWING_RELIEF)]
        if vx.size:
            zv = np.interp(vx, x, z)
            assert np.min(zv - np.asarray(terrain.height(vx), float).reshape(-1)) >= need - 1e-6
    assert plan.verify().verification["checks"]["swing_clearance"]["ok"]


def test_ratio_constants_match_an_independent_maximisation():
    """The minimum-snap ramp's peak rates, found numerically (scipy), over the minimum-jerk
    ramp's closed forms (1.875, 10/sqrt 3)."""
    speed = -minimize_scalar(lambda u: -float(minimum_snap_rate(u)), bounds=(0, 1),
                             method="bounded", options={"xatol": 1e-12}).fun
    acc = -minimize_scalar(lambda u: -float(minimum_snap_rate2(u)), bounds=(0, 0.5),
                           method="bounded", options={"xatol": 1e-12}).fun
    assert speed / 1.875 == pytest.approx(SPEED_RATIO, rel=1e-9)
    assert acc / (10.0 / np.sqrt(3.0)) == pytest.approx(ACCELERATION_RATIO, rel=1e-9)
    assert SPEED_RATIO <= 1.25 and ACCELERATION_RATIO <= 1.5
    u = np.linspace(0.0, 1.0, 10001)
    assert minimum_snap(0.0) == 0.0 and minimum_snap(1.0) == 1.0
    assert np.all(np.diff(minimum_snap(u)) >= 0.0)
