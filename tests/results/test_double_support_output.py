"""A plan with double support as written and exported (docs/double_support.md): plan.json's
per-step double support and contact schedule, the export's per-leg forces."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

import planner
from planner.results.trajectory import Phase

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "planner" / "plan.schema.json").read_text())
T = 0.1


@lru_cache(maxsize=None)
def step_up(duration: float):
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    spec["gait"]["double_support"] = duration
    spec["solver"] = {"planner": "greedy", "foot_search": "grid"}
    return planner.solve(planner.load_problem(spec))


def test_plan_json_holds_each_double_support_and_the_contacts_follow_it(tmp_path):
    plan = step_up(T)
    doc = plan.to_dict()
    jsonschema.validate(doc, SCHEMA)
    contacts = doc["contacts"]
    for k, step in enumerate(doc["steps"]):
        ds = step["double_support"]
        assert step["from"][0] <= ds["x_td"] < ds["x_lo"] <= step["to"][0]
        assert ds["t_lo"] - ds["t_td"] == pytest.approx(T, abs=1e-9)
        # the front foot lands at t_td, the back one lifts at t_lo: both down in between
        assert contacts[k + 1]["touchdown"] == ds["t_td"]
        assert contacts[k]["liftoff"] == ds["t_lo"]
        assert contacts[k]["apex_time"] < ds["t_td"] < ds["t_lo"] < contacts[k + 1]["apex_time"]
    # read back: the same double supports (times from each step's apex inside the record)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    again = planner.Plan.load(path)
    for a, b in zip(again.steps, plan.steps):
        assert a.double_support.x_td == b.double_support.x_td
        assert a.double_support.t_td == pytest.approx(b.double_support.t_td, abs=1e-12)
    assert again.to_dict()["steps"][0]["double_support"] == doc["steps"][0]["double_support"]


def test_export_splits_the_force_between_the_legs():
    traj = step_up(T).trajectory(dt=0.005)
    both = traj.stance2 >= 0
    assert both.any() and np.all(traj.phase[both] == int(Phase.DOUBLE))
    assert np.all(traj.stance2[~both] == -1)
    assert np.all(traj.fx2[~both] == 0) and np.all(traj.fz2[~both] == 0)
    np.testing.assert_allclose(traj.fx1 + traj.fx2, traj.fx, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.fz1 + traj.fz2, traj.fz, rtol=0, atol=1e-12)
    # each leg's force lies along its leg (foot -> CoM) and pushes
    for fx, fz, px, pz, m in ((traj.fx1, traj.fz1, traj.foot_x, traj.foot_z, slice(None)),
                              (traj.fx2, traj.fz2, traj.foot2_x, traj.foot2_z, both)):
        lx, lz = (traj.x - px)[m], (traj.z - pz)[m]
        np.testing.assert_allclose(fx[m] * lz - fz[m] * lx, 0.0, atol=1e-9)
        assert np.all(fx[m] * lx + fz[m] * lz >= -1e-12)
    assert np.all(traj.stance2[both] == traj.stance[both] + 1)


def test_total_force_is_continuous_where_the_switch_jumps():
    """The largest change of the total force between two 5 ms samples is at most a quarter of
    the instant switch's where that jumps by more than 1 m/s^2."""
    def jumps(traj):
        return np.hypot(np.diff(traj.fx), np.diff(traj.fz))
    switch = jumps(step_up(0.0).trajectory(dt=0.005))
    smooth = jumps(step_up(T).trajectory(dt=0.005))
    assert switch.max() > 1.0
    assert smooth.max() <= 0.25 * switch.max()


@pytest.mark.parametrize("duration", [0.0, T])
def test_swings_a_leg_can_follow(duration):
    """Each swing, from a lift-off to the next touchdown: horizontal peak speed and acceleration
    within 1.25x and 1.5x the minimum-jerk profile's (1.875 D/T, 5.77 D/T^2), measured by
    differencing sampled positions; at rest at both ends; plan.json reports the peaks."""
    plan = step_up(duration)
    swings = plan.swings()
    reported = plan.to_dict()["swings"]
    assert swings and len(reported) == len(swings)
    contacts = plan.contacts
    for sw, rep in zip(swings, reported):
        k = sw.foothold
        assert sw.t0 == contacts[k - 2].liftoff and sw.t1 == contacts[k].touchdown
        d, span = sw.end[0] - sw.start[0], sw.t1 - sw.t0
        t = np.linspace(sw.t0, sw.t1, 20001)
        x, z = sw.position(t)
        xd, zd = np.gradient(x, t), np.gradient(z, t)
        xdd, zdd = np.gradient(xd, t), np.gradient(zd, t)
        assert np.max(np.abs(xd)) <= 1.25 * 1.875 * d / span
        assert np.max(np.abs(xdd)) <= 1.5 * (10 / np.sqrt(3)) * d / span**2
        assert rep["peak_speed"] == pytest.approx(np.max(np.abs(xd)), rel=1e-4)
        assert rep["peak_acceleration"] == pytest.approx(np.max(np.abs(xdd)), rel=1e-3)
        assert rep["min_jerk_speed"] == pytest.approx(1.875 * d / span, rel=1e-12)
        assert rep["peak_vertical_acceleration"] == pytest.approx(np.max(np.abs(zdd[2:-2])),
                                                                  rel=1e-2)
        v0, v1 = sw.velocity(np.array([sw.t0, sw.t1]))
        np.testing.assert_allclose(np.concatenate([v0, v1]), 0.0, atol=1e-12)
