"""The family over sampled heights: its dynamic programme is exact, its failures are named."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle

import numpy as np
import pytest

from planner.bench import SEQUENCE_SPEC
from planner.compath.chain import build_chain, curves_at, straight_heights
from planner.compath.corridor import (CORRIDOR_TOL, SegmentCheck, batch_margin, end_d2z)
from planner.compath.family import family_optimum
from planner.compath.length import batch_length
from planner.compath.planning import d2z_bound, plan_com_path
from planner.errors import InfeasibleError
from planner.geometry import cubic
from planner.geometry.ogh import hermite_curve
from planner.geometry.terrain import Terrain
from planner.spec.loader import ComPathSpec, Waypoint, load_problem

from .conftest import FIG5A, make_robot, make_step_spec


def test_plan_is_no_longer_than_any_accepted_family_combination(step_terrain, robot, step_spec):
    plan = plan_com_path(step_terrain, robot(0.88, 1.05), step_spec(11))
    by_segment: dict = {}
    for m in plan.family:
        if m.accepted:
            by_segment.setdefault(m.segment, {})[(m.z0, m.z1)] = m.length
    assert set(by_segment) == {0, 1, 2}
    totals = []
    for (a, b), la in by_segment[0].items():
        for (b2, c), lb in by_segment[1].items():
            if b2 == b and (c, 1.10) in by_segment[2]:
                totals.append(la + lb + by_segment[2][c, 1.10])
    assert totals
    assert plan.family_length == pytest.approx(min(totals), abs=1e-10)
    assert plan.family_length <= min(totals) + 1e-10
    assert plan.length <= plan.family_length + 1e-9
    rejected = [m for m in plan.family if not m.accepted]
    assert rejected and all("corridor" in m.reason or "folds" in m.reason for m in rejected)


# -- infeasibility -------------------------------------------------------------------------------
def test_too_narrow_corridor_names_the_waypoint(step_terrain, robot, step_spec):
    with pytest.raises(InfeasibleError) as info:
        plan_com_path(step_terrain, robot(0.9, 1.0), step_spec())
    message = str(info.value)
    assert "com_path.waypoints[1]" in message and "x=0.6" in message
    assert "leaves the corridor by" in message
    assert info.value.reasons["miss"] > 0


def test_backward_headings_fold_back(step_terrain, robot):
    spec = ComPathSpec(Waypoint(-0.8, 0.0, 0.95), (Waypoint(0.0, 2.5, 0.95),), z_samples=5,
                       max_d2z=None)
    with pytest.raises(InfeasibleError, match="folds back"):
        plan_com_path(step_terrain, robot(0.85, 1.10), spec)


def test_impossible_max_d2z_names_the_field(step_terrain, robot, step_spec):
    spec = dataclasses.replace(step_spec(), max_d2z=1e-4)
    with pytest.raises(InfeasibleError, match=r"com_path\.max_d2z") as info:
        plan_com_path(step_terrain, robot(0.88, 1.05), spec)
    assert "com_path.waypoints[" in str(info.value)
    assert info.value.reasons["max_d2z"] == 1e-4


# -- the batched family against the one-by-one construction --------------------------------------
def reference_family(chain, terrain, c_min, c_max, z_samples, max_d2z=None):
    """The family as it was built before it ran on arrays: every curve one by one
    (:func:`hermite_curve`), checked and measured per piece count, the DP over a cost matrix.
    Returns ``(z, members)`` with members ``(segment, z0, z1, curve, check, length)``, or
    ``(None, members)`` when a segment has no feasible candidate."""
    cands = [np.array([z]) if z is not None else np.union1d(np.linspace(lo, hi, z_samples), line)
             for z, lo, hi, line in zip(chain.z_fixed, chain.lo, chain.hi,
                                        straight_heights(chain))]
    members = []
    best, back = np.zeros(1), []
    for i in range(len(chain.x) - 1):
        pairs = [(a, b) for a in range(len(cands[i])) if math.isfinite(best[a])
                 for b in range(len(cands[i + 1]))]
        curves = [hermite_curve((chain.x[i], cands[i][a]), (chain.x[i + 1], cands[i + 1][b]),
                                chain.heading[i], chain.heading[i + 1]) for a, b in pairs]
        checks = _reference_checks(curves, terrain, c_min, c_max, max_d2z)
        cost = np.full((len(cands[i]), len(cands[i + 1])), math.inf)
        for (a, b), curve, (check, length) in zip(pairs, curves, checks):
            members.append((i, float(cands[i][a]), float(cands[i + 1][b]), curve, check, length))
            if check.ok:
                cost[a, b] = length
        total = best[:, None] + cost
        back.append(np.argmin(total, axis=0))
        best = total.min(axis=0)
        if not np.isfinite(best).any():
            return None, members
    idx = [int(np.argmin(best))]
    for arg in reversed(back):
        idx.append(int(arg[idx[-1]]))
    return [float(c[k]) for c, k in zip(cands, reversed(idx))], members


def _reference_checks(curves, terrain, c_min, c_max, max_d2z):
    out = [None] * len(curves)
    groups: dict = {}
    for k, curve in enumerate(curves):
        groups.setdefault(curve.n_pieces, []).append(k)
    for ks in groups.values():
        coeffs = np.stack([np.stack([seg.coefficients() for seg in curves[k].segments])
                           for k in ks])
        (dx0, _), (dx1, _) = cubic.end_derivatives(*np.moveaxis(coeffs[..., 0], -1, 0))
        dx = np.minimum(dx0, dx1).min(axis=1)
        margin, where = batch_margin(coeffs, terrain, c_min, c_max)
        lengths = batch_length(coeffs)
        bend = None if max_d2z is None else end_d2z(coeffs)
        for j, k in enumerate(ks):
            m = float(margin[j]) if dx[j] > 0 else -math.inf
            check = SegmentCheck(float(dx[j]), m, float(where[j]))
            if bend is not None:
                check = check._replace(d2z=float(bend[j]), max_d2z=float(max_d2z))
            out[k] = (check, float(lengths[j]))
    return out


def _rough_problem(z_samples: int):
    spec = copy.deepcopy(SEQUENCE_SPEC)
    for w in spec["com_path"]["waypoints"]:
        del w["z"]
    spec["com_path"]["z_samples"] = z_samples
    return load_problem(spec)


def _family_cases():
    """(name, terrain, robot, com_path spec, max_d2z): corridor rejections, folds, an active
    bend bound, many rules (C, S, wide-C, three) and a long rough chain of free heights."""
    step = Terrain([[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]])
    fig5a = load_problem(FIG5A)
    turning = ComPathSpec(Waypoint(-0.8, 0.0, 0.95),
                          (Waypoint(-0.2, 0.5), Waypoint(0.6, -0.9), Waypoint(1.0, 2.2),
                           Waypoint(1.8, -0.3, 1.10)), z_samples=9, max_d2z=None)
    rough = _rough_problem(9)
    return [
        ("step", step, make_robot(0.88, 1.05), make_step_spec(11), None),
        ("step_bent", step, make_robot(0.85, 1.10), make_step_spec(15), 2.0),
        ("fig5a_bound", fig5a.terrain, fig5a.robot, fig5a.com_path, 3.0),
        ("turning", step, make_robot(0.80, 1.20), turning, None),
        ("rough_6m", rough.terrain, rough.robot, rough.com_path,
         d2z_bound(rough.com_path.max_d2z, rough.gait)),
    ]


@pytest.mark.parametrize("case", _family_cases(), ids=lambda c: c[0])
def test_batched_family_equals_the_one_by_one_construction(case):
    name, terrain, robot, spec, max_d2z = case
    c_min, c_max = (float(v) for v in robot.com_offset)
    chain = build_chain(terrain, robot, spec)
    z_ref, ref = reference_family(chain, terrain, c_min, c_max, spec.z_samples, max_d2z)
    if z_ref is None:
        with pytest.raises(InfeasibleError):
            family_optimum(chain, terrain, c_min, c_max, spec.z_samples, max_d2z)
        return
    z, length, family = family_optimum(chain, terrain, c_min, c_max, spec.z_samples, max_d2z)
    assert z == z_ref
    assert length == sum(c.arc_length() for c in curves_at(chain, z_ref))
    assert len(family) == len(ref)
    members = list(family)
    reasons = set()
    for m, (seg, z0, z1, curve, check, ref_length) in zip(members, ref):
        where = f"{name}: segment {seg}, z0={z0}, z1={z1}"
        assert (m.segment, m.z0, m.z1) == (seg, z0, z1), where
        assert m.accepted == bool(check.ok) and m.reason == check.reason, where
        assert m.length == pytest.approx(ref_length, rel=1e-14, abs=0), where
        assert (m.curve.region, m.curve.kind, m.curve.variant) == (
            curve.region, curve.kind, curve.variant), where
        assert len(m.curve.segments) == len(curve.segments), where
        for a, b in zip(m.curve.segments, curve.segments):
            np.testing.assert_allclose(np.stack(a), np.stack(b), rtol=0, atol=1e-15, err_msg=where)
        np.testing.assert_allclose(m.curve.legs(), curve.legs(), rtol=1e-15, err_msg=where)
        reasons.add(m.reason.split(" (")[0].split(" by ")[0])
    expected = {"step": {"ok", "leaves the corridor"},
                "step_bent": {"ok", "leaves the corridor", "bends too sharply"},
                "fig5a_bound": {"ok", "bends too sharply"},
                "turning": {"ok", "folds back in x"},
                "rough_6m": {"ok", "leaves the corridor"}}[name]
    assert expected <= reasons, reasons
    if name == "turning":
        assert {m.curve.region for m in members} >= {"S", "three"}


def test_family_failure_matches_the_one_by_one_checks(step_terrain, robot, step_spec):
    """The infeasible segment's message is made from the batched checks as it was from the
    per-curve ones: the best miss and where it is, or the flattest bend."""
    for spec, rob in ((step_spec(), robot(0.9, 1.0)),
                      (dataclasses.replace(step_spec(), max_d2z=1e-4), robot(0.88, 1.05))):
        c_min, c_max = (float(v) for v in rob.com_offset)
        chain = build_chain(step_terrain, rob, spec)
        z_ref, ref = reference_family(chain, step_terrain, c_min, c_max, spec.z_samples,
                                      spec.max_d2z)
        assert z_ref is None
        failing = [check for seg, *_, check, _length in ref if seg == ref[-1][0]]
        with pytest.raises(InfeasibleError) as info:
            family_optimum(chain, step_terrain, c_min, c_max, spec.z_samples, spec.max_d2z)
        reasons = info.value.reasons
        assert reasons["candidates"] == len(failing)
        if spec.max_d2z is None:
            worst = max((c for c in failing if c.min_dx > 0), key=lambda c: c.margin)
            assert reasons["miss"] == -worst.margin
            assert f"x={worst.where:.4f} m" in str(info.value)
        else:
            assert reasons["d2z"] == min(c.d2z for c in failing
                                         if c.min_dx > 0 and c.margin >= -CORRIDOR_TOL)


def test_family_is_a_sequence_of_members(step_terrain, robot, step_spec):
    plan = plan_com_path(step_terrain, robot(0.88, 1.05), step_spec(7))
    family = plan.family

    def key(m):          # a Curve compares by identity: compare what it is made of
        return (m.segment, m.z0, m.z1, m.length, m.accepted, m.reason, m.curve.variant,
                tuple(np.stack(seg).tobytes() for seg in m.curve.segments))

    members = [key(m) for m in family]
    assert len(family) == len(members) == sum(len(s) for s in family.segments) > 0
    assert [key(family[k]) for k in range(len(family))] == members
    assert key(family[-1]) == members[-1]
    assert [key(m) for m in family[1:5]] == members[1:5]
    assert [m[0] for m in members] == sorted(m[0] for m in members)
    with pytest.raises(IndexError):
        family[len(family)]
    assert key(pickle.loads(pickle.dumps(family))[3]) == members[3]
