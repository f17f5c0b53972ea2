"""The simulation's reference carries the plan's swing profile (planner/sim/reference.py, the
swing part): its accelerations are the swing's own (the servo's feed-forward), consistent with
its velocities; the first swing is up at the start, the last goes straight up; and the point
robot walks flat ground on it with and without double support."""

from __future__ import annotations

import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import yaml

import planner
from planner.sim.reference import Reference, reference_swings
from planner.sim.run import simulate

ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=None)
def flat(duration: float):
    spec = yaml.safe_load((ROOT / "problems" / "flat.yaml").read_text())
    spec["gait"]["double_support"] = duration
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return planner.solve(planner.load_problem(spec))


@pytest.mark.parametrize("duration", [0.0, 0.1])
def test_reference_swing_accelerations_are_the_swings_own(duration):
    plan = flat(duration)
    ref = Reference.from_plan(plan, 0.001)
    cols = {name: ref.table[:, i] for i, name in enumerate(
        ("t", "x", "z", "xd", "zd", "xdd", "zdd", "fx1", "fz1", "fx2", "fz2", "foot_x",
         "foot_z", "foot2_x", "foot2_z", "swing_x", "swing_z", "swing_xd", "swing_zd",
         "swing_xdd", "swing_zdd"))}
    to = ref.discrete[:, 2]
    swings = {sw.foothold: sw for sw in reference_swings(plan)}
    checked = 0
    for k, sw in swings.items():
        rows = np.flatnonzero(to == k)
        if len(rows) < 5:
            continue
        t = cols["t"][rows]
        ax, az = sw.acceleration(t)
        np.testing.assert_allclose(cols["swing_xdd"][rows], ax, rtol=0, atol=1e-9)
        np.testing.assert_allclose(cols["swing_zdd"][rows], az, rtol=0, atol=1e-9)
        # and they are the rates of the velocities: central differences inside agree within
        # one sample's change of the acceleration (the jerk jumps where the lift levels off)
        inner = slice(1, -1)
        for v, a in (("swing_xd", "swing_xdd"), ("swing_zd", "swing_zdd")):
            diff = np.gradient(cols[v][rows], t)[inner]
            step = np.max(np.abs(np.diff(cols[a][rows]))) + 1e-9
            assert np.max(np.abs(diff - cols[a][rows][inner])) <= step
        checked += 1
    assert checked >= 3
    first, last = swings[1], swings[max(swings)]
    x0, z0 = first.position(0.0)
    assert float(z0) == pytest.approx(first.start[1] + first.lift, abs=1e-12)   # risen at t = 0
    assert last.start == last.end                                               # straight up
    xs, _zs = last.position(np.linspace(last.t0, last.t1, 50))
    np.testing.assert_allclose(xs, last.start[0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("duration", [0.0, 0.1])
def test_point_robot_walks_flat_on_the_swing_profile(duration):
    result = simulate(flat(duration), "point")
    assert result.completed and not result.fell, result.reason
    assert result.com_error["max"] <= 5e-3 and result.foothold_error["max"] <= 10e-3
