"""The certificate's own numerics, piece by piece: the graph of a path piece (inside and continued
past its ends), the dense outputs evaluated together, the swing foot's vertex crossings, the
stance samples on a path joint, and the vectorised contact measure against a plain loop."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from planner.geometry.hermite import HermiteSegment
from planner.geometry.path import ComPath
from planner.geometry.terrain import Terrain
from planner.certify import certificate, contact as certificate_contact, schedule as certificate_schedule
from planner.certify.integration import _BEYOND, PieceGraph
from planner.certify.ode import evaluate_many, integrate
from planner.results.swing import Swing


def _path() -> ComPath:
    """Two G1 cubic pieces, slope 0 -> 0.2 -> 0, joined at x = 1 (g'' jumps there)."""
    seg = HermiteSegment.make
    return ComPath((seg((0.0, 1.0), (1.0, 1.1), (1.0, 0.0), (1.0, 0.2)),
                    seg((1.0, 1.1), (2.0, 1.2), (1.0, 0.2), (1.0, 0.0))))


# -- the graph of one piece --------------------------------------------------------------------
def test_the_piece_graph_agrees_with_the_path_inside_the_piece():
    path = _path()
    graph = PieceGraph(path.coeffs[0])
    xs = np.linspace(0.0, 1.0 - 1e-9, 41)       # (the path reads x = 1 on the next piece)
    mine = np.array([graph(float(x)) for x in xs]).T
    ref = np.array([np.asarray(v, float) for v in path.derivatives(xs)])
    np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-12)


def test_the_piece_graph_continues_its_cubic_past_the_ends():
    """Past x = 1 the first piece's cubic goes on: smooth through the end (no jump of g, g',
    g''), its own polynomial (X(s) = x with s > 1), and the end's values beyond its reach."""
    path = _path()
    c = path.coeffs[0]
    graph = PieceGraph(c)
    inside, past = np.array(graph(1.0 - 1e-7)), np.array(graph(1.0 + 1e-7))
    np.testing.assert_allclose(inside, past, rtol=0, atol=1e-6)
    s = 1.1
    x = float(np.polyval(c[::-1, 0], s))
    z = float(np.polyval(c[::-1, 1], s))
    assert graph(x)[0] == pytest.approx(z, abs=1e-13)
    assert graph(float(np.polyval(c[::-1, 0], -0.2)))[0] == pytest.approx(
        float(np.polyval(c[::-1, 1], -0.2)), abs=1e-13)
    far = float(np.polyval(c[::-1, 0], 1.0 + 2 * _BEYOND))
    np.testing.assert_array_equal(graph(far), PieceGraph(c)(float(c[:, 0].sum())))


# -- the dense outputs together ----------------------------------------------------------------
def test_dense_outputs_evaluated_together_equal_each_alone():
    runs = [integrate(lambda _t, y, w=w: [y[1], -w * w * y[0]], 0.0, [1.0, 0.0], 3.0, 1e-10,
                      1e-12) for w in (1.0, 2.0, 3.5)]
    times = [np.linspace(-0.1, 3.1, 57), np.array([0.0, 1.5, 3.0]), np.array([])]
    together = evaluate_many([r.sol for r in runs], times)
    for run, t, y in zip(runs, times, together):
        np.testing.assert_array_equal(y, run.sol(t))


# -- the swing foot's vertex crossings --------------------------------------------------------
#: Machine epsilon of a float [-].
EPS = float(np.finfo(float).eps)


def _swing(x0: float, x1: float, t0: float) -> Swing:
    return Swing(foothold=2, start=(x0, 0.0), end=(x1, 0.05), t0=t0, t1=t0 + 0.4, lift=0.08,
                 clearance=0.05, top=0.13, headroom=0.9)


def test_every_vertex_crossing_is_bracketed_to_a_few_ulps():
    swings = (_swing(0.0, 0.3, 0.0), _swing(0.15, 0.45, 0.3), _swing(0.3, 0.6, 0.6))
    vx = np.array([-0.1, 1e-7, 0.1, 0.2, 0.2999999, 0.37, 0.5, 0.7])
    owner, x, _z = certificate_schedule._swing_samples(swings, vx)
    extra = slice(len(swings) * certificate_schedule.SWING_SAMPLES, None)
    for k, sw in enumerate(swings):
        inner = vx[(vx > sw.start[0]) & (vx < sw.end[0])]
        got = x[extra][owner[extra] == k]
        before, after = got[:inner.size], got[inner.size:]
        assert np.all((before < inner) | (before == after)) and np.all(after >= inner)
        # x's change over a few ulps of time: within the rounding of the ramp's polynomial
        # (coefficients summing to 209, and numpy's power, whose last bits differ by CPU)
        assert np.all(after - before <= 16 * 209 * EPS * (sw.end[0] - sw.start[0]))


def test_a_stack_of_swings_is_each_swing_on_its_own_curve():
    swings = (_swing(0.0, 0.3, 0.0), _swing(0.15, 0.45, 0.3))
    owner = np.array([0, 1, 1, 0])
    t = np.array([0.1, 0.45, 0.6, 0.3])
    x, z = certificate_schedule._stack(swings, owner).position(t)
    for i in range(t.size):
        xi, zi = swings[owner[i]].position(t[i:i + 1])
        assert (x[i], z[i]) == (xi[0], zi[0])


# -- the stance samples on a joint -------------------------------------------------------------
def test_a_sample_on_a_joint_is_read_on_both_sides_of_it():
    path = _path()
    x = np.array([0.5, 1.0 - 1e-13, 1.5])
    index, at = certificate._path_points(path, x)
    assert list(index) == [0, 1, 2, 1]
    assert at[1] > 1.0 > at[3] and at[0] == 0.5 and at[2] == 1.5
    _, _, d2g = path.derivatives(at)
    assert abs(d2g[1] - d2g[3]) > 0.1                 # the jump of g'' is seen


def test_the_stance_force_takes_the_worse_side_of_a_joint():
    """A stance whose last sample lies on the joint a rounding before it (read there on the
    first piece, g'' = +0.2): its smallest vertical force is the second piece's one-sided limit
    (g'' = -0.2), lower than at any sample read on its own side."""
    path = _path()
    foot = np.array([0.8, 0.0])
    x = np.array([0.8, 0.9, 1.0 - 1e-13])
    samples = {0: (np.array([0.0, 0.1, 0.2]), np.stack([x, np.ones(3)]))}
    state = certificate._stance_states(path, [foot], samples)[0]
    report = certificate._stance_report(foot, samples[0][0], state, 0.0, None)

    def vertical(at, xs):
        g, dg, d2g = (np.asarray(v, float) for v in path.derivatives(at))
        lever = g - foot[1] - (xs - foot[0]) * dg
        return d2g + dg * (xs - foot[0]) * (d2g + 9.81) / lever + 9.81

    own = vertical(x, x)
    after = vertical(np.array([np.nextafter(1.0, 2.0)]), x[2:])[0]
    assert after < own.min()
    assert report["min_vertical_force"] == pytest.approx(after, rel=1e-12)


# -- the contact measure -----------------------------------------------------------------------
def _measure_by_loop(foot, halves, terrain):
    """The contact measure written out sample by sample, vertex by vertex."""
    ratio, normal_min, clearance = 0.0, np.inf, np.inf
    for (px, pz), (x, z, zdd) in zip(foot, halves):
        m = float(terrain.slope(px))
        norm = np.hypot(1.0, m)
        for xi, zi, ai in zip(x, z, zdd):
            push = (ai + 9.81) / (zi - pz)
            fx, fz = push * (xi - px), push * (zi - pz)
            normal, tangential = (fz - m * fx) / norm, (fx + m * fz) / norm
            normal_min = min(normal_min, normal / 9.81)
            ratio = max(ratio, abs(tangential) / normal if normal > 0 else np.inf)
            clearance = min(clearance, zi - float(terrain.height(xi)))
            for v in terrain.vertices_x:
                if (v - px) * (xi - v) > 0 and abs(v - px) > 1e-9 and abs(xi - v) > 1e-9:
                    leg = zi - (xi - v) * (zi - pz) / (xi - px)
                    clearance = min(clearance, leg - float(terrain.height(v)))
    return ratio, normal_min, clearance


def test_the_vectorised_contact_measure_equals_the_loop():
    terrain = Terrain(points=[(-1.0, 0.0), (0.12, 0.0), (0.18, 0.06), (0.3, 0.06), (0.42, 0.0),
                              (2.0, 0.0)])
    rng = np.random.default_rng(3)
    foot = ((0.0, 0.0), (0.5, 0.0))
    halves = []
    for px in (0.0, 0.5):
        x = np.sort(px + rng.uniform(-0.25, 0.25, 40))
        halves.append((x, 0.95 + 0.01 * rng.standard_normal(40), rng.uniform(-3.0, 3.0, 40)))
    mine = certificate_contact.measure(None, foot, halves, terrain)
    ref = _measure_by_loop(foot, halves, terrain)
    assert mine[0] == pytest.approx(ref[0], rel=1e-14)
    assert mine[1] == pytest.approx(ref[1], rel=1e-14)
    assert mine[2] == ref[2]


# -- the document's type checks ------------------------------------------------------------------
def test_the_quick_type_check_of_a_list_only_passes_plain_numbers():
    from planner.certify.document import _plainly_of_kind
    assert _plainly_of_kind([0.5, 1.0, -2.0], float, False)
    assert _plainly_of_kind([1, 2, 3], int, False)
    assert _plainly_of_kind([0.5, None], float, True)
    for values in ([0.5, float("nan")], [0.5, True], [0.5, None], [0.5, "1"], [2**60]):
        assert not _plainly_of_kind(values, (float,) if values != [2**60] else int, False)


# -- independent of the planners ---------------------------------------------------------------
def test_the_certificate_does_not_import_the_planners_or_their_phase_code():
    """The judge depends on the plan's document and the model: loading it pulls in none of the
    code that produced the plan (phase curves, steps, planners, the plan class)."""
    code = ("import sys, planner.certify.certificate; "
            "bad = [m for m in sys.modules if m.split('.')[:2] in (['planner', 'phase'], "
            "['planner', 'step'], ['planner', 'planners'], ['planner', 'results'], ['planner', 'compath'])]; "
            "print(bad); sys.exit(bool(bad))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
