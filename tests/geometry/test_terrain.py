"""Terrain model and generators: heights, slopes, the CasADi twin, candidates, determinism."""

import casadi as ca
import numpy as np
import pytest

from planner.geometry import generators as gen
from planner.geometry.terrain import MAX_TERRAIN_POINTS, Terrain, TerrainModel, window_candidates

# A terrain with a rise, a plateau, a fall and a gap on the plateau.
PTS = [[-1.0, 0.0], [0.0, 0.0], [0.5, 0.25], [1.2, 0.25], [1.6, 0.05], [2.0, 0.05]]
GAP = (0.7, 0.9)


@pytest.fixture
def terrain() -> Terrain:
    return Terrain(np.array(PTS), no_step=(GAP,))


# -- construction ---------------------------------------------------------------------------

@pytest.mark.parametrize("points", [
    [[0.0, 0.0]],                           # one point
    [[0.0, 0.0], [0.0, 1.0]],               # repeated x
    [[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]],   # decreasing x
    [[0.0, 0.0], [1.0, np.nan]],            # not finite
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],     # wrong shape
])
def test_invalid_points_rejected(points):
    with pytest.raises(ValueError):
        Terrain(np.array(points))


def test_invalid_no_step_rejected():
    with pytest.raises(ValueError):
        Terrain(np.array(PTS), no_step=((1.0, 0.5),))


def test_arrays_read_only_and_copied(terrain):
    src = np.array(PTS)
    t = Terrain(src)
    src[0, 1] = 9.0
    assert t.points[0, 1] == 0.0
    with pytest.raises(ValueError):
        t.points[0, 1] = 1.0
    with pytest.raises(ValueError):
        terrain.slopes[0] = 1.0


def test_equality_and_hash():
    a = Terrain(np.array(PTS), no_step=(GAP,))
    b = Terrain([tuple(p) for p in PTS], no_step=[list(GAP)])
    assert a == b and hash(a) == hash(b)
    assert a != Terrain(np.array(PTS))
    assert len({a, b}) == 1


# -- heights and slopes ---------------------------------------------------------------------

def test_heights_at_vertices_and_between(terrain):
    xs = np.array(PTS)[:, 0]
    np.testing.assert_allclose(terrain.height(xs), np.array(PTS)[:, 1], atol=1e-15)
    np.testing.assert_allclose(terrain.height([0.25, 0.85, 1.4]), [0.125, 0.25, 0.15])
    assert isinstance(terrain.height(0.25), float)
    assert terrain.x_range == (-1.0, 2.0)
    np.testing.assert_array_equal(terrain.vertices_x, xs)


def test_height_extrapolates_end_pieces(terrain):
    np.testing.assert_allclose(terrain.height([-2.0, 3.0]), [0.0, 0.05])
    ramp = Terrain(np.array([[0.0, 0.0], [1.0, 0.5]]))
    np.testing.assert_allclose(ramp.height([-1.0, 2.0]), [-0.5, 1.0])


def test_slopes_right_piece_at_vertex_left_at_end(terrain):
    s = [0.0, 0.5, 0.0, -0.5, 0.0]
    np.testing.assert_allclose(terrain.slope([-1.0, 0.0, 0.5, 1.2, 1.6]), s)
    assert terrain.slope(2.0) == 0.0          # last vertex: left piece
    np.testing.assert_allclose(terrain.slope([0.25, 1.4]), [0.5, -0.5])
    np.testing.assert_array_equal(terrain.piece_index([-5.0, 0.0, 0.1, 2.0, 9.0]),
                                  [0, 1, 1, 4, 4])


def test_casadi_height_matches_numpy(terrain):
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [terrain.height_casadi(x), terrain.slope_casadi(x)])
    xs = np.random.default_rng(0).uniform(-1.5, 2.5, 200)
    z, s = (np.array(v).ravel() for v in f.map(200)(xs))
    np.testing.assert_allclose(z, terrain.height(xs), atol=1e-12)
    np.testing.assert_allclose(s, terrain.slope(xs), atol=1e-12)
    xv = np.array(PTS)[:, 0]
    sv = np.array(f.map(len(xv))(xv)[1]).ravel()
    np.testing.assert_allclose(sv, terrain.slope(xv), atol=1e-12)


def test_casadi_height_mx(terrain):
    x = ca.MX.sym("x")
    f = ca.Function("f", [x], [terrain.height_casadi(x)])
    assert float(f(0.85)) == pytest.approx(0.25)


def test_contains_point(terrain):
    assert terrain.contains_point((0.25, 0.125))
    assert not terrain.contains_point((0.25, 0.2))
    assert not terrain.contains_point((3.0, terrain.height(3.0)))   # beyond the range
    np.testing.assert_array_equal(terrain.contains_point([[0.0, 0.0], [0.0, 1e-6]]),
                                  [True, False])


# -- footholds ------------------------------------------------------------------------------

def test_candidates_vertices_spacing_and_no_step(terrain):
    c = terrain.candidates(0.07, -1.0, 2.0)
    assert np.all(np.diff(c) > 1e-12)
    for v in np.array(PTS)[:, 0]:
        assert np.any(c == v), v
    assert np.any(c == GAP[0]) and np.any(c == GAP[1])
    assert not np.any((c > GAP[0]) & (c < GAP[1]))
    # Away from the vertices the grid is uniform at the spacing, anchored at x_min.
    grid = -1.0 + 0.07 * np.arange(43)
    assert np.all(np.min(np.abs(c[:, None] - grid[None, :]), axis=0)[
        np.asarray(terrain.allowed(grid))] < 1e-9)
    assert np.max(np.diff(c)) <= 0.2 + 1e-12   # only the gap is wider than the spacing


def test_candidates_window_clipped(terrain):
    c = terrain.candidates(0.1, 0.3, 5.0)
    assert c[0] == 0.3 and c[-1] == 2.0
    assert np.any(c == 0.5)
    assert terrain.candidates(0.1, 3.0, 4.0).size == 0
    with pytest.raises(ValueError):
        terrain.candidates(0.0, 0.0, 1.0)


def _windows_one_by_one(terrain, spacing, lo, hi):
    parts = [terrain.candidates(spacing, a, b) for a, b in zip(lo, hi)]
    return np.concatenate(parts), np.cumsum([0] + [len(p) for p in parts])


@pytest.mark.parametrize("seed", range(6))
def test_candidates_many_equals_one_window_at_a_time(seed):
    """Bit for bit, on terrains with vertices off the grid and within rounding of it, no-step
    edges, windows past the range or empty."""
    rng = np.random.default_rng(seed)
    spacing = [0.005, 0.02, 0.07][seed % 3]
    xs = np.sort(np.concatenate([rng.uniform(-1.0, 3.0, 25),
                                 -0.6 + spacing * rng.integers(0, 400, 10),
                                 -0.6 + 0.15 + spacing * rng.integers(0, 300, 5) + 1e-13]))
    xs = np.unique(xs)
    pts = np.column_stack([xs, rng.normal(0.0, 0.05, len(xs))])
    gaps = ((0.3, 0.45), (1.2 + 1e-13, 1.5)) if seed % 2 else ()
    terrain = Terrain(pts, no_step=gaps)
    backs = np.concatenate([rng.uniform(xs[0] - 0.5, xs[-1] + 0.2, 40),
                            -0.6 + spacing * np.arange(40), xs[:10], [xs[-1], xs[0] - 2.0]])
    lo, hi = backs + 0.15, backs + 0.35
    got, starts = terrain.candidates_many(spacing, lo, hi)
    want, want_starts = _windows_one_by_one(terrain, spacing, lo, hi)
    np.testing.assert_array_equal(starts, want_starts)
    assert got.tobytes() == want.tobytes()
    got, starts = window_candidates(terrain, spacing, lo, hi)
    assert got.tobytes() == want.tobytes()
    np.testing.assert_array_equal(starts, want_starts)


def test_window_candidates_asks_a_terrain_model_window_by_window(terrain):
    class Odd(Terrain):
        def candidates(self, spacing, x_min, x_max):
            return super().candidates(spacing, x_min, x_max)[::2]

    odd = Odd(np.array(PTS), no_step=(GAP,))
    lo = np.array([-1.0, 0.0, 0.6, 5.0])
    got, starts = window_candidates(odd, 0.05, lo, lo + 0.3)
    want, want_starts = _windows_one_by_one(odd, 0.05, lo, lo + 0.3)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(starts, want_starts)
    assert terrain.candidates_many(0.05, [], [])[0].size == 0
    with pytest.raises(ValueError):
        terrain.candidates_many(0.0, [0.0], [1.0])


def test_allowed(terrain):
    np.testing.assert_array_equal(
        terrain.allowed([-1.5, -1.0, GAP[0], 0.8, GAP[1], 2.0, 2.1]),
        [False, True, True, False, True, True, False])


def test_one_foothold_gets_the_arrays_slope_and_verdict():
    """A single float x (the refinement's and the records' case) takes a scalar path: the same
    slope and verdict as the array path, at vertices, no-step edges, outside the range and
    for NaN."""
    rng = np.random.default_rng(3)
    pts = np.column_stack([np.cumsum(rng.uniform(0.05, 0.3, 12)), rng.normal(0, 0.05, 12)])
    t = Terrain(pts, ((float(pts[3, 0]), float(pts[3, 0]) + 0.02), (1.0, 1.3)))
    xs = np.concatenate([pts[:, 0], [1.0, 1.3, 1.15, np.nan, -5.0, 50.0],
                         rng.uniform(pts[0, 0] - 0.2, pts[-1, 0] + 0.2, 300)])
    xs = np.concatenate([xs, np.nextafter(pts[:, 0], np.inf), np.nextafter(pts[:, 0], -np.inf)])
    slopes, allowed = t.slope(xs), t.allowed(xs)
    for x, s, a in zip(xs.tolist(), slopes.tolist(), allowed.tolist()):
        assert t.slope(x) == s and type(t.slope(x)) is float
        assert t.allowed(x) is a
    assert t.slope(np.float64(xs[5])) == slopes[5]


def test_pieces_in_are_the_pieces_overlapping_the_window():
    """The pieces found by bisection are those with xs[k] < hi and xs[k + 1] > lo, over random
    windows, vertices and edges included."""
    rng = np.random.default_rng(8)
    xs = np.cumsum(rng.uniform(0.05, 0.3, 40))
    terrain = Terrain(np.column_stack([xs, rng.uniform(-0.1, 0.1, 40)]))
    ends = np.concatenate([rng.uniform(xs[0] - 0.5, xs[-1] + 0.5, 300), xs])
    for _ in range(400):
        lo, hi = np.sort(rng.choice(ends, 2))
        got = [(a, b) for a, b, _, _ in terrain.pieces_in(lo, hi)]
        lo_c, hi_c = max(lo, xs[0]), min(hi, xs[-1])
        if lo_c > hi_c:
            assert got == []
            continue
        if lo_c == hi_c:
            assert len(got) == 1 and got[0] == (lo_c, lo_c)
            continue
        want = [(max(lo_c, xs[k]), min(hi_c, xs[k + 1])) for k in range(len(xs) - 1)
                if xs[k] < hi_c and xs[k + 1] > lo_c]
        assert got == want


def test_pieces_in(terrain):
    pieces = terrain.pieces_in(0.25, 1.4)
    assert [p[:2] for p in pieces] == [(0.25, 0.5), (0.5, 1.2), (1.2, 1.4)]
    for xa, xb, s, b in pieces:
        xm = 0.5 * (xa + xb)
        assert s * xm + b == pytest.approx(terrain.height(xm))
        assert s == pytest.approx(terrain.slope(xm))
    cut = terrain.pieces_in(0.25, 1.4, exclude_no_step=True)
    assert [p[:2] for p in cut] == [(0.25, 0.5), (0.5, GAP[0]), (GAP[1], 1.2), (1.2, 1.4)]
    assert terrain.pieces_in(0.3, 0.3) == [(0.3, 0.3, 0.5, 0.0)]
    assert terrain.pieces_in(5.0, 6.0) == []


# -- generators -----------------------------------------------------------------------------

X = (-1.0, 2.5)


def test_flat_and_step():
    assert gen.flat(X, 0.2).height(1.0) == pytest.approx(0.2)
    up = gen.step(X, 0.3, 0.15, riser_width=0.1)
    np.testing.assert_allclose(up.height([0.0, 0.35, 1.0]), [0.0, 0.075, 0.15])
    down = gen.step(X, 0.3, -0.15)
    assert down.height(0.3 + gen.VERTICAL_RISER) == pytest.approx(-0.15)


def test_block_stairs_gap_slope():
    b = gen.block(X, 0.4, 0.6, 0.2, riser_width=0.1)
    np.testing.assert_allclose(b.height([0.0, 0.7, 1.5]), [0.0, 0.2, 0.0])
    s = gen.stairs(X, 0.2, 0.1, 0.3, 3, 0.05)
    np.testing.assert_allclose(s.height([0.0, 0.4, 0.7, 2.0]), [0.0, 0.1, 0.2, 0.3])
    g = gen.gap(X, 0.3, 0.2)
    assert g.no_step == ((0.3, 0.5),) and not g.allowed(0.4) and g.allowed(0.5)
    sl = gen.slope(X, 0.0, 1.0, 10.0)
    assert sl.height(2.0) == pytest.approx(np.tan(np.radians(10.0)))


@pytest.mark.parametrize("call", [
    lambda: gen.flat((1.0, 0.0)),
    lambda: gen.step(X, 2.5, 0.1),
    lambda: gen.block(X, 0.0, 0.1, 0.1, riser_width=0.1),
    lambda: gen.stairs(X, 0.0, 0.1, 0.3, 0),
    lambda: gen.gap(X, 0.0, -0.1),
    lambda: gen.slope(X, 1.0, 0.0, 10.0),
    lambda: gen.rough(X, 0.0, 0.1, 1),
])
def test_generator_bad_parameters(call):
    with pytest.raises(ValueError):
        call()


def test_generators_make_at_most_the_limit_of_vertices():
    """Exactly at the limit a terrain is made; one vertex more is refused before it is made."""
    limit = MAX_TERRAIN_POINTS
    assert len(gen.rough((0.0, limit - 1.0), 1.0, 0.01, 0).vertices_x) == limit
    assert len(gen.stairs((0.0, 6e4), 1.0, 1e-4, 1.0, limit // 2 - 1).vertices_x) == limit
    with pytest.raises(ValueError, match=f"makes {limit + 1} vertices"):
        gen.rough((0.0, float(limit)), 1.0, 0.01, 0)
    with pytest.raises(ValueError, match=f"makes {limit + 2} vertices"):
        gen.stairs((0.0, 6e4), 1.0, 1e-4, 1.0, limit // 2)


@pytest.mark.parametrize("call, name", [
    (lambda: gen.rough(X, 1e-9, 0.1, 1), "spacing"),
    (lambda: gen.stairs(X, 0.0, 0.1, 1e-9, 10**9), "count"),
    (lambda: gen.gap(X, 0.3, 0.2, depth=-1.0), "depth"),
    (lambda: gen.step(X, 0.5, 0.1, riser_width=-0.1), "riser_width"),
])
def test_generator_errors_start_with_the_parameter(call, name):
    """The spec names the field by the message's first word; a terrain of more vertices than
    the limit is refused before its arrays are made."""
    with pytest.raises(ValueError) as info:
        call()
    assert str(info.value).split(" ", 1)[0] == name, info.value


def test_rough_deterministic():
    a = gen.rough(X, 0.1, 0.05, seed=3)
    b = gen.rough(X, 0.1, 0.05, seed=3)
    c = gen.rough(X, 0.1, 0.05, seed=4)
    assert a == b
    assert a != c
    assert a.x_range == X
    assert np.all(np.abs(a.points[:, 1]) <= 0.05)
    np.testing.assert_allclose(np.diff(a.points[:, 0])[:-1], 0.1)


def test_registry_complete():
    assert set(gen.GENERATORS) == {"flat", "step", "block", "stairs", "gap", "slope", "rough",
                                   "random_stairs"}


# -- the windowed CasADi height and the protocol ---------------------------------------------

@pytest.mark.parametrize("window", [(-0.5, 0.3), (0.1, 1.5), (0.5, 1.2), (1.3, 1.9)])
def test_casadi_height_on_a_window_matches_numpy_there(terrain, window):
    lo, hi = window
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [terrain.height_casadi(x, lo, hi)])
    xs = np.linspace(lo, hi, 101)
    np.testing.assert_allclose(np.array(f.map(xs.size)(xs)).ravel(), terrain.height(xs),
                               atol=1e-15)
    # only the kinks inside the window (every interior vertex of PTS is one)
    inside = [k for k in range(1, len(PTS) - 1) if lo < PTS[k][0] < hi]
    assert str(terrain.height_casadi(x, lo, hi)).count("fmax") == len(inside)
    assert str(terrain.height_casadi(x)).count("fmax") == len(PTS) - 2


def test_terrain_is_a_terrain_model(terrain):
    assert isinstance(terrain, TerrainModel)
    assert isinstance(gen.flat((0.0, 1.0)), TerrainModel)


def test_pieces_in_are_numpys_lines_of_the_pieces_in_the_window():
    rng = np.random.default_rng(4)
    pts = np.column_stack([np.cumsum(rng.uniform(0.05, 0.4, 12)), rng.uniform(-0.2, 0.3, 12)])
    terrain = Terrain(pts, no_step=((float(pts[4, 0]) + 0.01, float(pts[5, 0]) - 0.01),))
    xs, zs = terrain.points[:, 0], terrain.points[:, 1]
    for _ in range(50):
        lo, hi = np.sort(rng.uniform(xs[0] - 0.1, xs[-1] + 0.1, 2))
        for piece in terrain.pieces_in(lo, hi):
            a, b, slope, intercept = piece
            assert all(type(v) is float for v in piece)
            k = int(np.searchsorted(xs, a, side="right")) - 1 if a < xs[-1] else len(xs) - 2
            assert slope == terrain.slopes[k] and intercept == zs[k] - slope * xs[k]
            assert max(lo, xs[0]) <= a <= b <= min(hi, xs[-1])
