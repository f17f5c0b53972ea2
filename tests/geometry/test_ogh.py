"""OGH / COH curves: closed form vs QP, validity over the whole angle plane, CasADi form."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planner.geometry.ogh import (LEG_MARGIN, REGIONS, TURN_MARGIN, Curve, coh_region,
                                  hermite_curve, hermite_curves, is_single_ogh, ogh_curve,
                                  ogh_scales, wrap_angle)
from planner.geometry.ogh_qp import ogh_scales_qp
from planner.geometry.ogh_symbolic import hermite_curve_casadi, region_margins_casadi

DENSE_S = np.linspace(0.0, 1.0, 201)


def unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def angle_of(v) -> float:
    return math.atan2(v[1], v[0])


def close(actual, desired, *, atol: float = 0.0, rtol: float = 0.0, msg: str = "") -> None:
    """A lean ``assert_allclose`` for the dense-grid loops."""
    actual, desired = np.asarray(actual, float), np.asarray(desired, float)
    err = np.abs(actual - desired)
    assert np.all(err <= atol + rtol * np.abs(desired)), f"{msg}: {actual} != {desired}"


# -- closed form ---------------------------------------------------------------------------------
def test_straight_case_is_uniform_speed():
    assert ogh_scales(0.0, 0.0, 2.5) == (2.5, 2.5)
    curve = ogh_curve([0.0, 1.0], [2.0, 1.0], 0.0, 0.0)
    assert curve.kind == "line" and len(curve.segments) == 1
    speed = np.linalg.norm(curve.evaluate(DENSE_S, 1), axis=-1)
    np.testing.assert_allclose(speed, 2.0, rtol=0, atol=1e-12)
    assert curve.arc_length() == pytest.approx(2.0, abs=1e-12)


def test_paper_fig3_angles_give_one_ogh():
    # Paper Fig. 3: theta = 10 deg, phi = 340 deg = -20 deg is a C-shaped single OGH.
    theta, phi = math.radians(10), math.radians(340)
    assert is_single_ogh(theta, phi)
    assert coh_region(theta, phi) == "C"
    curve = ogh_curve([0.0, 0.0], [1.0, 0.0], theta, phi)
    assert curve.kind == "ogh" and len(curve.segments) == 1


@pytest.mark.parametrize("theta, phi, expected", [
    (0.3, -0.4, True), (0.3, 0.4, False), (2.0, -1.5, False), (0.0, 0.0, True),
    (0.0, -0.4, False), (math.pi, -0.1, False), (0.2, 6.0, True),  # 6 rad == -0.28 rad
])
def test_is_single_ogh(theta, phi, expected):
    assert is_single_ogh(theta, phi) is expected


def test_is_single_ogh_margin():
    assert is_single_ogh(0.05, -1.0)
    assert not is_single_ogh(0.05, -1.0, margin=0.1)
    assert not is_single_ogh(1.6, -1.5, margin=0.1)


def test_ogh_scales_accepts_casadi():
    t, f, length = ca.SX.sym("t"), ca.SX.sym("f"), ca.SX.sym("L")
    fun = ca.Function("scales", [t, f, length], list(ogh_scales(t, f, length)))
    a0, a1 = fun(0.4, -0.7, 1.3)
    np.testing.assert_allclose([float(a0), float(a1)], ogh_scales(0.4, -0.7, 1.3), rtol=1e-14)


def valid_grid():
    """(theta, phi) pairs strictly inside the single-OGH region, both signs of theta."""
    pairs = []
    for t in np.radians(np.arange(3.0, 177.0, 8.0)):
        for f in np.radians(np.arange(3.0, 177.0, 8.0)):
            if t + f < math.radians(177.0):
                pairs += [(t, -f), (-t, f)]
    return pairs


def test_closed_form_matches_qp_on_valid_grid():
    pairs = valid_grid()
    assert len(pairs) >= 200
    p0, p1 = np.array([0.2, -0.1]), np.array([1.4, 0.6])
    chord = angle_of(p1 - p0)
    length = float(np.linalg.norm(p1 - p0))
    for t, f in pairs:
        closed = np.array(ogh_scales(t, f, length))
        qp = np.array(ogh_scales_qp(p0, p1, unit(chord + t), unit(chord + f)))
        np.testing.assert_allclose(qp, closed, rtol=1e-6, atol=1e-9 * length,
                                   err_msg=f"theta={t}, phi={f}")


def test_qp_clips_outside_valid_region():
    # S-shaped data: the unconstrained optimum has a negative scale; the QP keeps a >= 0.
    a0, a1 = ogh_scales_qp([0, 0], [1, 0], unit(0.5), unit(0.4))
    assert a0 >= 0 and a1 >= 0


# -- validity of every construction -------------------------------------------------------------
def check_curve(curve: Curve, p0, p1, theta: float, phi: float) -> None:
    """Every geometric promise of ogh.py, for one curve."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    chord = angle_of(p1 - p0)
    segs = curve.segments
    tol = 1e-9 * max(1.0, length)
    where = f"theta={theta!r}, phi={phi!r}, region={curve.region}"
    assert curve.kind == {"line": "line", "C": "ogh", "S": "coh2", "wide-C": "coh2",
                          "three": "coh3"}[curve.region], where
    assert len(segs) == {"line": 1, "ogh": 1, "coh2": 2, "coh3": 3}[curve.kind], where
    # exact end points and end tangent directions
    close(segs[0].p0, p0, msg=where)
    close(segs[-1].p1, p1, msg=where)
    close(segs[0].m0 / np.linalg.norm(segs[0].m0), unit(chord + theta),
                               atol=1e-12, msg=where)
    close(segs[-1].m1 / np.linalg.norm(segs[-1].m1), unit(chord + phi),
                               atol=1e-12, msg=where)
    # G1 joints: shared point, same tangent direction
    for a, b in zip(segs, segs[1:]):
        close(a.p1, b.p0, atol=tol, msg=where)
        close(a.m1 / np.linalg.norm(a.m1), b.m0 / np.linalg.norm(b.m0),
                                   atol=1e-12, msg=where)
    # legs: two per piece, every one at least the stated margin
    legs = curve.legs()
    assert legs.shape == (2 * len(segs),), where
    assert legs.min() >= LEG_MARGIN * length * (1 - 1e-12), where
    for seg, (lam, mu) in zip(segs, legs.reshape(-1, 2)):
        close([np.linalg.norm(seg.m0), np.linalg.norm(seg.m1)],
                                   [2 * lam, 2 * mu], rtol=1e-12, msg=where)
        check_piece(seg, where)


def check_piece(seg, where: str) -> None:
    """One piece is a valid OGH on its own data: closed-form scales positive and equal to its
    tangent magnitudes, zero curvature variation, no cusp, no inflection, turn below pi."""
    chord_vec = seg.p1 - seg.p0
    length = float(np.linalg.norm(chord_vec))
    chord = angle_of(chord_vec)
    t = wrap_angle(angle_of(seg.m0) - chord)
    f = wrap_angle(angle_of(seg.m1) - chord)
    turn = wrap_angle(f - t)
    assert abs(turn) <= math.pi - TURN_MARGIN + 1e-12, where
    speed = np.linalg.norm(seg.evaluate(DENSE_S, 1), axis=-1)
    assert speed.min() > 1e-3 * length, where                     # no cusp
    assert seg.curvature_variation() <= 1e-20 * max(1.0, length) ** 2, where   # P''' = 0
    if abs(turn) < 1e-6:    # a straight piece: tangents along its chord
        assert abs(t) < 1e-6 and abs(f) < 1e-6, where
        return
    a0, a1 = ogh_scales(t, f, length)
    assert a0 > 0 and a1 > 0, where
    close([a0, a1], [np.linalg.norm(seg.m0), np.linalg.norm(seg.m1)],
                               rtol=1e-7, msg=where)
    kappa = seg.curvature(DENSE_S)
    assert np.all(np.sign(kappa) == np.sign(turn)), where        # no inflection


GRID = np.concatenate([np.linspace(-math.pi, math.pi, 72, endpoint=False) + math.pi / 72,
                       [math.pi, 0.0]])


@pytest.mark.slow
def test_whole_angle_plane_dense_grid():
    """72x72 grid (offset to avoid exact symmetry) plus theta or phi = 0 and = pi; nothing is
    skipped, the degenerate corner theta = phi = pi included."""
    p0, p1 = np.array([0.3, -0.2]), np.array([1.5, 0.4])
    chord = angle_of(p1 - p0)
    regions = set()
    for t in GRID:
        for f in GRID:
            curve = ogh_curve(p0, p1, t, f)
            check_curve(curve, p0, p1, wrap_angle(t), wrap_angle(f))
            regions.add(curve.region)
            # headings form builds the same curve
            same = hermite_curve(p0, p1, chord + t, chord + f)
            assert same.region == curve.region
            for a, b in zip(same.segments, curve.segments):
                close(np.stack(a), np.stack(b), atol=1e-9, msg=f"{t}, {f}")
    assert regions == {"line", "C", "S", "wide-C", "three"}


def test_segments_unpack_as_numpy_arrays():
    curve = ogh_curve([0, 0], [1, 0], 0.6, 0.5)
    for p0, p1, m0, m1 in curve.segments:
        for v in (p0, p1, m0, m1):
            assert isinstance(v, np.ndarray) and v.shape == (2,)


def test_curve_evaluate_covers_all_pieces():
    curve = ogh_curve([0, 0], [1, 0], 2.8, 2.9)
    assert curve.kind == "coh3"
    for i, seg in enumerate(curve.segments):
        np.testing.assert_allclose(curve.evaluate(i + 0.25), seg.evaluate(0.25), atol=1e-15)
    np.testing.assert_allclose(curve.evaluate(3.0), [1.0, 0.0], atol=1e-12)
    assert curve.arc_length() > 1.0


def test_three_piece_is_not_the_degenerate_min_length_polygon():
    """The three-piece rule keeps joints off the chord and legs at least L/10."""
    for t, f in [(math.pi, math.pi), (2.9, 2.9), (-2.5, -2.7), (0.001, -2.6), (3.0, -0.2)]:
        curve = ogh_curve([0, 0], [1, 0], t, f)
        assert curve.kind == "coh3", (t, f)
        assert curve.legs().min() >= 0.1
        for seg in curve.segments:
            turn = wrap_angle(angle_of(seg.m1) - angle_of(seg.m0))
            assert TURN_MARGIN <= abs(turn) <= math.pi - TURN_MARGIN


def test_to_path_of_monotone_curve():
    curve = hermite_curve([0.0, 0.9], [1.0, 1.0], 0.0, 0.0)
    path = curve.to_path()
    assert path.is_x_monotone()
    assert path.length == pytest.approx(curve.arc_length(), rel=1e-14)
    assert path.height(0.5) == pytest.approx(0.95, abs=1e-12)     # S rule is point-symmetric


angles = st.floats(-math.pi, math.pi, allow_nan=False)
coords = st.floats(-5.0, 5.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(coords, coords, coords, coords, angles, angles)
def test_random_curves_are_valid(x0, z0, x1, z1, theta, phi):
    p0, p1 = np.array([x0, z0]), np.array([x1, z1])
    # a chord of 1e-5 beside coordinates of 1 leaves the check's own tangent angles (from
    # differences of points) ill-conditioned beyond its tolerance: chords from 1e-4
    assume(np.linalg.norm(p1 - p0) > 1e-4)
    check_curve(ogh_curve(p0, p1, theta, phi), p0, p1, wrap_angle(theta), wrap_angle(phi))


def test_zero_chord_is_an_error():
    with pytest.raises(ValueError, match="zero length"):
        ogh_curve([1.0, 2.0], [1.0, 2.0], 0.1, 0.2)


# -- CasADi form ---------------------------------------------------------------------------------
@pytest.mark.parametrize("p1, h0, h1, region", [
    ((1.2, 0.9), 0.0, 0.0, "line"),
    ((1.2, 1.0), 0.3, -0.4, "C"),
    ((1.2, 1.05), 0.0, 0.0, "S"),
    ((1.2, 0.7), 0.4, 0.1, "S"),
    ((1.2, 0.9), 2.0, -1.6, "wide-C"),
    ((1.2, 1.0), 2.9, 2.8, "three"),
])
def test_casadi_form_matches_numeric(p1, h0, h1, region):
    p0 = np.array([0.1, 0.9])
    p1 = np.array(p1)
    curve = hermite_curve(p0, p1, h0, h1)
    assert curve.region == region
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 2)
    pieces, legs = hermite_curve_casadi(a, b, h0, h1, curve.kind, curve.variant)
    fun = ca.Function("f", [a, b], [ca.horzcat(*[ca.horzcat(*pc) for pc in pieces]),
                                    ca.vertcat(*legs)])
    mats, leg_values = (np.array(v) for v in fun(p0, p1))
    sym = [mats[:, 4 * i:4 * i + 4].T for i in range(len(pieces))]   # rows p0, p1, m0, m1
    if region == "line":   # symbolic straight segment = the line split at its midpoint
        seg = curve.segments[0]
        for k, piece in enumerate(sym):
            s0, s1 = 0.5 * k, 0.5 * (k + 1)
            np.testing.assert_allclose(piece[:2], seg.evaluate([s0, s1]), atol=1e-12)
            np.testing.assert_allclose(piece[2:], 0.5 * seg.evaluate([s0, s1], 1), atol=1e-12)
        assert leg_values.min() > 0
        return
    assert len(sym) == len(curve.segments)
    for piece, seg in zip(sym, curve.segments):
        np.testing.assert_allclose(piece, np.stack(seg), rtol=0, atol=1e-12)
    np.testing.assert_allclose(leg_values.ravel(), curve.legs(), rtol=0, atol=1e-12)


def test_casadi_coh3_needs_variant():
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 2)
    with pytest.raises(ValueError, match="coh3"):
        hermite_curve_casadi(a, b, 0.0, 0.0, "coh3")
    pieces, legs = hermite_curve_casadi(a, b, 0.0, 0.0, "coh2")   # default: the S rule
    assert len(pieces) == 2 and len(legs) == 4


def test_casadi_gradient_matches_finite_difference():
    """Derivative of the curve's mid-point height w.r.t. the end height (S rule)."""
    z = ca.SX.sym("z")
    pieces, _ = hermite_curve_casadi(ca.vertcat(0.0, 0.9), ca.vertcat(1.0, z), 0.0, 0.0, "coh2")
    mid = pieces[0][1][1]
    fun = ca.Function("g", [z], [mid, ca.jacobian(mid, z)])
    h = 1e-6
    fd = (float(fun(1.0 + h)[0]) - float(fun(1.0 - h)[0])) / (2 * h)
    assert float(fun(1.0)[1]) == pytest.approx(fd, rel=1e-7)


@pytest.mark.parametrize("p1, h0, h1", [((1.2, 1.0), 0.3, -0.4), ((1.2, 1.05), 0.0, 0.0),
                                        ((1.2, 0.9), 2.0, -1.6), ((1.2, 1.0), 2.9, 2.8)])
def test_region_margins_hold_at_the_numeric_curve(p1, h0, h1):
    """The NLP's region margins are >= 0 where the numeric rule is the one recorded, and one of
    them goes negative once the end height moves far enough for the rule to change."""
    p0 = np.array([0.1, 0.9])
    curve = hermite_curve(p0, p1, h0, h1)
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b", 2)
    fun = ca.Function("m", [a, b], [ca.vertcat(*region_margins_casadi(a, b, h0, h1,
                                                                       curve.variant))])
    assert np.all(np.array(fun(p0, p1)) >= 0)
    if curve.region not in ("C", "S"):      # exact region margins exist for C and S only
        return
    for dz in np.linspace(-0.6, 0.6, 61):
        q1 = np.array(p1) + [0.0, dz]
        same = hermite_curve(p0, q1, h0, h1).region == curve.region
        if np.all(np.array(fun(p0, q1)) > 1e-12):
            assert same, dz


# -- many curves at once -------------------------------------------------------------------------
@pytest.mark.parametrize("h0, h1", [(0.0, 0.0), (0.3, -0.4), (2.0, -1.6), (2.9, 2.8),
                                    (-3.1, 3.0), (math.pi, -math.pi), (4.0, -5.0)])
def test_batch_of_curves_equals_one_by_one(h0, h1):
    """hermite_curves builds, rule by rule on arrays, the curves hermite_curve builds one at a
    time: same rule, variant (turns of 2 pi included), pieces, legs and power coefficients."""
    rng = np.random.default_rng(3)
    p0 = rng.uniform(-1.0, 1.0, (400, 2))
    p1 = rng.uniform(-1.0, 1.0, (400, 2))
    p1[:5] = p0[:5] + [[1.0, 0.0], [1.0, 1e-14], [1.0, -0.5], [-1.0, 0.0], [0.0, 1.0]]
    batch = hermite_curves(p0, p1, h0, h1)
    assert len(batch) == 400
    regions = set()
    for k in range(len(batch)):
        one = hermite_curve(p0[k], p1[k], h0, h1)
        many = batch.curve(k)
        regions.add(one.region)
        assert (many.region, many.kind, many.variant) == (one.region, one.kind, one.variant)
        assert batch.n_pieces[k] == one.n_pieces == many.n_pieces
        np.testing.assert_allclose(many.legs(), one.legs(), rtol=1e-15, atol=0)
        for a, b in zip(many.segments, one.segments):
            np.testing.assert_allclose(np.stack(a), np.stack(b), rtol=0, atol=1e-15)
        np.testing.assert_allclose(batch.coefficients([k])[0],
                                   np.stack([s.coefficients() for s in one.segments]),
                                   rtol=0, atol=1e-15)
    assert len(regions) >= 2


def test_batch_covers_every_rule_and_refuses_mixed_piece_counts():
    p0 = np.zeros((5, 2))
    p1 = np.tile([[1.2, 0.0]], (5, 1))
    angles = [(0.0, 0.0), (0.3, -0.4), (0.4, 0.1), (2.0, -1.6), (2.9, 2.8)]   # one per rule
    curves = [hermite_curves(p0[:1], p1[:1], t, f) for t, f in angles]
    assert [REGIONS[int(c.region[0])] for c in curves] == list(REGIONS)
    assert [coh_region(t, f) for t, f in angles] == list(REGIONS)
    both = hermite_curves([[0.0, 0.0]], [[1.2, 0.0], [1.2, 0.5]], 0.0, 0.0)
    assert both.n_pieces.tolist() == [1, 2]
    with pytest.raises(ValueError, match="different numbers of pieces"):
        both.coefficients([0, 1])
    with pytest.raises(ValueError, match="zero length"):
        hermite_curves([[0.0, 0.0], [1.0, 2.0]], [[1.0, 0.0], [1.0, 2.0]], 0.0, 0.0)
