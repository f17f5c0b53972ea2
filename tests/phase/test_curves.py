"""Phase curves: analytic straight-path baseline, an independent integrator, the Euler order."""

from __future__ import annotations

import numpy as np
import pytest

from planner.model.dynamics import G, vertical_acceleration
from planner.geometry.hermite import HermiteSegment
from planner.geometry.path import ComPath
import planner.phase.curves as curves
import planner.phase.panels as panels
from planner.phase.curves import (OK, STOPS, phase_curve, propagate_sigma, propagate_together,
                                   sigma_of_x)


# -- 1. the straight-path analytic case (docs/math.md section 3) ----------------------------------
@pytest.mark.parametrize("slope", [0.0, 0.25, -0.35])
@pytest.mark.parametrize("foot_z", [0.0, 0.2])
@pytest.mark.parametrize("v_apex", [0.4, 1.3])
@pytest.mark.parametrize("x_to", [1.4, -0.7], ids=["forward", "backward"])
def test_exact_matches_straight_path_closed_form(straight, slope, foot_z, v_apex, x_to):
    path = straight(-1.0, 2.0, slope, 1.0)
    px = 0.3
    curves = phase_curve(path, (px, foot_z), v_apex, x_to, nodes=20, subdivide=8)
    assert curves.reason[0] == OK and curves.valid.all()
    h = float(path.height(px)) - foot_z
    omega = np.sqrt(G / h)
    w = v_apex**2 + omega**2 * (curves.x - px) ** 2
    # Tolerance 1e-9 relative from the brief; the spectral scheme reaches ~1e-15 here.
    np.testing.assert_allclose(curves.w, w, rtol=1e-9, atol=0)
    np.testing.assert_allclose(curves.zd, slope * np.sqrt(w), rtol=1e-9, atol=1e-14)
    # Time law x(t) - p = (v/omega) sinh(omega t), t < 0 behind the foot; 8 sub-panels per
    # piece resolve 1/xd (poles at x - p = +-i v/omega) to ~1e-14 s, 1e-10 s asserted.
    t = np.arcsinh(omega * (curves.x - px) / v_apex) / omega
    np.testing.assert_allclose(curves.t, t, rtol=0, atol=1e-10)


def test_exact_is_batched_like_single():
    """A curve must not depend on which other curves share its batch: panels of pieces it does
    not reach have zero width and must not mark it invalid. Here the second piece rises
    steeply at its end, so extrapolating its cubic backwards dives below the foot (D < 0)."""
    path = ComPath((HermiteSegment.make((-0.5, 1.0), (0.5, 1.0), (1.0, 0.0), (1.0, 0.0)),
                    HermiteSegment.make((0.5, 1.0), (1.5, 1.0), (1.0, 0.0), (1.0, 3.0))))
    feet = np.zeros((2, 2))
    x_to = np.array([0.1, 1.2])
    batch = phase_curve(path, feet, 1.0, x_to)
    for i in range(len(feet)):
        one = phase_curve(path, feet[i:i + 1], 1.0, x_to[i:i + 1])
        assert batch.reason[i] == one.reason[0] == OK
        assert batch.valid[i].all()
        np.testing.assert_allclose(batch.w[i, -1], one.w[0, -1], rtol=1e-13)


# -- 2. exact vs an independent integrator, across a joint ------------------------------------
@pytest.mark.parametrize("foot, x_to", [((-0.1, 0.0), 1.4), ((1.2, 0.05), -0.4)],
                         ids=["forward", "backward"])
def test_exact_matches_dop853_across_joint(two_piece_path, ivp_w, foot, x_to):
    assert min(foot[0], x_to) < two_piece_path.x_breaks[1] < max(foot[0], x_to)
    curves = phase_curve(two_piece_path, foot, 0.8, x_to, nodes=20, subdivide=2)
    assert curves.valid.all()
    # Compare at the curve's own nodes (no interpolation error).
    ref = ivp_w(two_piece_path, foot, 0.8, curves.x[0, 1:])
    # 1e-9 relative from the brief (DOP853 at rtol = atol = 1e-12 is good to ~1e-11 here).
    np.testing.assert_allclose(curves.w[0, 1:], ref, rtol=1e-9)


def test_exact_never_stops_with_positive_lever(bump_path):
    """With D > 0 the closed form w = e^A (v^2 + C), C >= 0, stays positive: the exact method
    cannot report STOPS on a concave path even at high speed (it decelerates towards G/|g''|)."""
    feet = np.array([[0.7, 0.2], [0.7, 0.2]])
    curves = phase_curve(bump_path, feet, 4.0, np.array([1.6, -0.2]))
    assert np.all(curves.reason == OK)
    assert np.all(curves.w > 0)


# -- 3. the perturbation method is first order (docs/math.md section 3) ---------------------------
def test_perturbation_first_order_on_lipm(straight):
    path = straight(-1.0, 1.0, 0.0, 1.0)            # h = 1 m over a foot at (0, 0)
    exact = np.sqrt(1.0 + G * 0.4**2)                # v = 1 m/s, 0.4 m ahead
    steps = np.array([50, 100, 200, 400, 800, 1600, 3200])
    errors = np.array([abs(phase_curve(path, (0.0, 0.0), 1.0, 0.4, method="perturbation",
                                       steps=int(n)).xd[0, -1] - exact) for n in steps])
    order = -np.polyfit(np.log(steps), np.log(errors), 1)[0]
    print("\nperturbation xd error at x = 0.4 m (LIPM, h = 1 m, v = 1 m/s)")
    for n, e in zip(steps, errors):
        print(f"  steps {n:5d}   |xd error| {e:.4e} m/s")
    print(f"  observed order {order:.4f}")
    assert abs(order - 1.0) <= 0.15                  # first order, brief's band 1 +- 0.15
    e1000 = abs(phase_curve(path, (0.0, 0.0), 1.0, 0.4, method="perturbation",
                            steps=1000).xd[0, -1] - exact)
    assert 2e-4 <= e1000 <= 1e-3                     # docs/math.md: "about 5e-4 m/s" at 1000 steps


def test_perturbation_overshoot_reports_stop(ogh):
    """Euler can overshoot w through zero where the exact method cannot (high speed on a tight
    concave arc with coarse steps): the node and all beyond are invalid, reason STOPS."""
    arc = ogh((-0.5, 1.0), (0.0, 2.0), (0.5, 1.0))     # g'' = -4 1/m, apex 1.5 m
    foot = (0.0, 1.45)                                  # D = 0.05 m at the apex
    curves = phase_curve(arc, foot, 6.0, 0.45, method="perturbation", steps=4)
    assert curves.reason[0] == STOPS
    first_bad = int(np.argmax(~curves.valid[0]))
    assert first_bad > 0 and not curves.valid[0, first_bad:].any()
    exact = phase_curve(arc, foot, 6.0, 0.45)
    assert exact.reason[0] == OK and np.all(exact.w > 0)


# -- 4. the vertical acceleration on the path ---------------------------------------------------
def test_zdd_is_the_path_form_of_the_vertical_acceleration(bump_path, straight):
    curves = phase_curve(bump_path, (0.7, 0.2), 1.0, 1.5)
    assert curves.valid.all()
    np.testing.assert_array_equal(
        curves.zdd, vertical_acceleration(curves.w, curves.xdd, curves.dz, curves.d2z))
    np.testing.assert_array_equal(curves.zdd, curves.d2z * curves.w + curves.dz * curves.xdd)
    line = phase_curve(straight(-1.0, 2.0, 0.25, 1.0), (0.3, 0.0), 0.8, 1.4)
    np.testing.assert_allclose(line.zdd, 0.25 * line.xdd, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("backs,v,calls", [
    ([-0.2, -0.1], [1.0, 0.8], 1),    # one piece: propagated together
    ([-0.2], [0.05], 1),              # one row, graded (so several panel rows): together
    ([-0.45, 0.5], [1.0, 0.9], 1),    # both parts meet both pieces: together
    ([0.25, 0.3], [1.0, 0.9], 2),     # the back stances end before the joint: apart
])
def test_propagated_together_equals_each_part_alone(two_piece_path, monkeypatch, backs, v,
                                                    calls):
    """Stance batches (back feet to their transitions, front feet back to them) propagated
    together give each part its own numbers, bit for bit, joined or not."""
    path = two_piece_path
    batches = []
    inner = curves._propagate_sigma
    monkeypatch.setattr(curves, "_propagate_sigma",
                        lambda *args: batches.append(len(args[1])) or inner(*args))
    xb = np.asarray(backs, float)
    back = np.column_stack([xb, np.zeros_like(xb)])
    front = np.column_stack([xb + 0.3, np.full_like(xb, 0.05)])
    sig_b, sig_f = sigma_of_x(path, back[:, 0]), sigma_of_x(path, front[:, 0])
    sig_tp = 0.5 * (sig_b + sig_f)
    parts = [(back, v, sig_b, sig_tp), (front, v, sig_f, sig_tp)]
    joined = propagate_together(path, parts)
    assert len(batches) == calls
    for together, part in zip(joined, parts):
        alone = propagate_sigma(path, *part)
        for name in ("sigma", "x", "z", "dz", "d2z", "w", "t", "valid", "reason", "widths"):
            np.testing.assert_array_equal(getattr(together, name), getattr(alone, name),
                                          err_msg=name)


def test_path_geometry_matches_the_horner_forms_and_ignores_its_batch(two_piece_path,
                                                                        monkeypatch):
    """The phase curves' path geometry (one product of a piece's derivative rows with the
    powers of s) agrees with the Horner forms to rounding, and a node's numbers are the same
    bits alone, in a batch on one piece and in a batch over both pieces (evaluated over all its
    nodes, or piece by piece)."""
    from planner.geometry import cubic
    path = two_piece_path
    rng = np.random.default_rng(3)
    s = rng.uniform(size=(5, 2, 7))
    piece = rng.integers(0, path.n_segments, size=(5, 2))          # one piece per panel
    (x, z), (xs, zs), (xss, zss) = panels.piece_geometry(path, piece, s)
    for got, coord, form in [(x, 0, cubic.value), (xs, 0, cubic.first), (xss, 0, cubic.second),
                             (z, 1, cubic.value), (zs, 1, cubic.first), (zss, 1, cubic.second)]:
        c = path.planes[coord][:, np.repeat(piece, 7, axis=-1).reshape(s.shape)]
        ref = form(*c, s)
        np.testing.assert_allclose(got, ref, rtol=0, atol=4e-16 * np.abs(c).sum(axis=0).max())
    stacked = panels.piece_geometry(path, piece, s)
    monkeypatch.setattr(panels, "STACKED_PIECES", 0)       # each piece over its own nodes
    for a, b in zip(sum(stacked, ()), sum(panels.piece_geometry(path, piece, s), ())):
        np.testing.assert_array_equal(a, b)
    for b, p in [(0, 0), (3, 1)]:
        k = int(piece[b, p])
        alone = panels.piece_geometry(path, k, s[b, p, :1])          # a single node
        on_one = panels.piece_geometry(path, k, s[b, p])             # its panel, one piece
        for mixed, single, panel in zip(sum(panels.piece_geometry(path, piece, s), ()),
                                        sum(alone, ()), sum(on_one, ())):
            assert mixed[b, p, 0] == single[0] == panel[0]
            np.testing.assert_array_equal(mixed[b, p], panel)
