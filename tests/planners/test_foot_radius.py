"""robot.foot_radius keeps footholds that far from terrain vertices where the direction turns
by more than 10 degrees: the bands against a hand-computed terrain, every planned foothold out
of them, no band (the same plan) without a radius, and the certificate's own check."""

from __future__ import annotations

import copy
import dataclasses as dc
import json
import math

import numpy as np
import pytest

import planner
from planner.certify.certificate import verify_document
from planner.certify.foot_radius import foot_radius_check, turning_vertices
from planner.geometry.terrain import Terrain, foothold_terrain, keep_out_intervals, vertex_bands
from planner.problems import resolve_spec

RADIUS = 0.025


def _terrain() -> Terrain:
    # turns: at x=1 by atan(1) = 45 deg, at x=1.1 by 45 deg back, at x=2 by atan(0.1) = 5.7 deg
    # (no band), at x=3 by 5.7 deg the other way (no band)
    return Terrain(np.array([[0.0, 0.0], [1.0, 0.0], [1.1, 0.1], [2.0, 0.1], [3.0, 0.2],
                             [4.0, 0.2]]))


def test_bands_are_the_vertices_that_turn_more_than_ten_degrees():
    bands = vertex_bands(_terrain(), RADIUS)
    np.testing.assert_allclose(bands, [(1.0 - RADIUS, 1.0 + RADIUS), (1.1 - RADIUS, 1.1 + RADIUS)])
    # the certificate's copy finds the same vertices from atan2 of the points
    assert turning_vertices(_terrain().points) == pytest.approx([1.0, 1.1])
    # a turn just above and just below 10 degrees
    for deg, expect in ((10.5, 1), (9.5, 0)):
        s = math.tan(math.radians(deg))
        t = Terrain(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, s]]))
        assert len(vertex_bands(t, RADIUS)) == expect
        assert len(turning_vertices(t.points)) == expect


def test_no_radius_no_band_and_the_search_terrain_is_unchanged():
    t = _terrain()
    assert vertex_bands(t, 0.0) == ()
    assert foothold_terrain(t, 0.0, None, None, 0.0) is t
    np.testing.assert_allclose(keep_out_intervals(t, 0.0, None, None, RADIUS),
                               vertex_bands(t, RADIUS))
    # bands of vertices nearer than two radii merge
    np.testing.assert_allclose(keep_out_intervals(t, 0.0, None, None, 0.06), [(0.94, 1.16)])


@pytest.fixture(scope="module", params=[0.0, 0.1])
def stairs(request):
    """stairs planned with and without a foot radius, double support ``param`` [s]."""
    problem = planner.load_problem(resolve_spec("stairs"))
    problem = dc.replace(problem, gait=dc.replace(problem.gait, double_support=request.param))
    with_r = dc.replace(problem, robot=dc.replace(problem.robot, foot_radius=RADIUS))
    return problem, planner.solve(problem), planner.solve(with_r)


def test_every_planned_foothold_keeps_the_radius_from_turning_vertices(stairs):
    problem, bare, banded = stairs
    assert bare.ok and banded.ok
    vertices = turning_vertices(problem.terrain.points)
    assert vertices
    gaps = [min(abs(x - v) for v in vertices) for x in np.asarray(banded.footholds)[1:, 0]]
    assert min(gaps) >= RADIUS - 1e-9
    # without the radius the plan stands nearer than that to a stair's corner
    gaps0 = [min(abs(x - v) for v in vertices) for x in np.asarray(bare.footholds)[1:, 0]]
    assert min(gaps0) < RADIUS
    assert banded.verify().verification["checks"]["foot_radius"]["ok"]


def test_the_certificate_fails_a_foothold_inside_a_band(stairs):
    problem, _bare, banded = stairs
    doc = json.loads(json.dumps(banded.to_dict()))
    report = verify_document(copy.deepcopy(doc))
    assert report["ok"] and report["checks"]["foot_radius"]["enforced"]
    # a larger radius in the spec puts a band over the plan's footholds: only it fails
    doc["spec"]["robot"]["foot_radius"] = 0.06
    bad = {k: c for k, c in verify_document(copy.deepcopy(doc))["checks"].items()
           if c["enforced"] and not c["ok"]}
    assert set(bad) == {"foot_radius"}
    assert bad["foot_radius"]["against"] == "spec.robot.foot_radius"
    assert bad["foot_radius"]["field"].startswith("steps[")
    # a foothold moved into a band: named by its field, intrusion the band's depth
    fh = np.asarray(banded.footholds, float).copy()
    v = turning_vertices(problem.terrain.points)[2]
    fh[3, 0] = v - 0.01
    robot = dc.replace(problem.robot, foot_radius=RADIUS)
    entry = foot_radius_check(fh, problem.terrain, robot, banded.steps, 1.0,
                              lambda i, steps: f"steps[{i - 1}].to")
    assert not entry["ok"] and entry["field"] == "steps[2].to"
    assert entry["value"] == pytest.approx(RADIUS - 0.01)
