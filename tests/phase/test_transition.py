"""Step transitions: straight-path closed form, the time law, root vs the paper's polyfit."""

from __future__ import annotations

import numpy as np
import pytest

from planner.model.dynamics import G
from planner.phase.curves import OK
from planner.phase.transition import step_transitions, unique_rows

BACK = np.array([0.0, 0.05])
FRONT = np.array([[0.6, 0.2], [0.4, 0.1], [0.9, 0.0]])   # unequal foot heights [m]


def closed_form(slope, offset, back, front, v1, v2):
    """Root in (p1, p2) of w1 = w2 for w_i = v_i^2 + omega_i^2 (x - p_i)^2 (docs/math.md section 4)."""
    o1 = G / (slope * back[0] + offset - back[1])
    x_tp, t1, t2 = [], [], []
    for p2x, p2z in front:
        o2 = G / (slope * p2x + offset - p2z)
        roots = np.roots([o1 - o2, -2 * (o1 * back[0] - o2 * p2x),
                          o1 * back[0] ** 2 - o2 * p2x**2 + v1**2 - v2**2])
        inside = roots[(abs(roots.imag) < 1e-12) & (roots.real > back[0]) & (roots.real < p2x)]
        assert len(inside) == 1
        x = float(inside[0].real)
        x_tp.append(x)
        t1.append(np.arcsinh(np.sqrt(o1) * (x - back[0]) / v1) / np.sqrt(o1))
        t2.append(np.arcsinh(np.sqrt(o2) * (p2x - x) / v2) / np.sqrt(o2))
    return np.array(x_tp), np.array(t1), np.array(t2), o1


@pytest.mark.parametrize("slope", [0.0, 0.1, -0.2])
@pytest.mark.parametrize("v1, v2", [(0.8, 0.8), (0.6, 1.0), (1.1, 0.7)])
def test_root_matches_closed_form(straight, slope, v1, v2):
    path = straight(-0.5, 2.0, slope, 1.0)
    tr = step_transitions(path, BACK, FRONT, v1, v2, nodes=20, subdivide=8)
    assert np.all(tr.reason == OK)
    x_tp, t1, t2, o1 = closed_form(slope, 1.0, BACK, FRONT, v1, v2)
    np.testing.assert_allclose(tr.x, x_tp, rtol=0, atol=1e-10)       # brief: 1e-10 m
    xd = np.sqrt(v1**2 + o1 * (x_tp - BACK[0]) ** 2)
    np.testing.assert_allclose(tr.xd, xd, rtol=1e-10)
    np.testing.assert_allclose(tr.zd, slope * xd, rtol=0, atol=1e-12)
    # Times from the sinh law; 8 sub-panels resolve 1/xd to ~1e-14 s, 1e-10 s asserted.
    np.testing.assert_allclose(tr.t_back, t1, rtol=0, atol=1e-10)
    np.testing.assert_allclose(tr.t_front, t2, rtol=0, atol=1e-10)


def test_equal_apex_velocities_weighted_mean(straight):
    """With v1 = v2: x_tp = (omega1 p1 + omega2 p2)/(omega1 + omega2) (docs/math.md section 4)."""
    path = straight(-0.5, 2.0, 0.15, 1.0)
    tr = step_transitions(path, BACK, FRONT, 0.9, 0.9)
    om1 = np.sqrt(G / float(path.height(BACK[0]) - BACK[1]))
    om2 = np.sqrt(G / (path.height(FRONT[:, 0]) - FRONT[:, 1]))
    expected = (om1 * BACK[0] + om2 * FRONT[:, 0]) / (om1 + om2)
    np.testing.assert_allclose(tr.x, expected, rtol=0, atol=1e-10)   # brief: 1e-10 m


def test_root_vs_polyfit_on_curved_paths(curved_paths):
    back = np.array([0.0, 0.0])
    xs = np.linspace(0.3, 1.0, 8)
    front = np.stack([xs, 0.02 * xs], axis=1)
    print("\nroot vs polyfit transition |dx| [m], v1 = v2 = 1 m/s")
    for name, path in curved_paths.items():
        root = step_transitions(path, back, front, 1.0, 1.0, method="root")
        poly = step_transitions(path, back, front, 1.0, 1.0, method="polyfit")
        assert np.all(root.feasible) and np.all(poly.feasible)
        for tr in (root, poly):
            assert np.all((tr.x > back[0]) & (tr.x < front[:, 0]))
        diff = np.abs(root.x - poly.x)
        print(f"  {name:10s} max {diff.max():.3e}  mean {diff.mean():.3e}")
        # Degree-6 fits of xd(x) over a whole step. On one smooth OGH piece they are close
        # (brief's bound 1e-3 m; measured < 1e-4 m). When the step spans a joint, g'' and so
        # xdd jump there, xd(x) has a kink the fit cannot follow: measured up to 3e-3 m,
        # bound 5e-3 m (the brief's 1e-3 m does not hold across joints).
        spans_joint = front[:, 0] > path.x_breaks[1] if path.n_segments > 1 else 0 * xs > 0
        assert diff[~spans_joint].max() < 1e-4
        if spans_joint.any():
            assert diff[spans_joint].max() < 5e-3


def test_perturbation_transition_converges_to_root(bump_path):
    back = np.array([0.0, 0.0])
    front = np.array([[0.5, 0.05], [0.7, 0.1], [0.9, 0.0]])
    root = step_transitions(bump_path, back, front, 1.0, 1.0)
    errs = []
    for steps in (250, 1000, 4000):
        tr = step_transitions(bump_path, back, front, 1.0, 1.0, phase="perturbation", steps=steps)
        errs.append(np.max(np.abs(tr.x - root.x)))
    errs = np.array(errs)
    # Euler is first order: each 4x in steps divides the error by ~4 (accept > 3).
    assert np.all(errs[:-1] / errs[1:] > 3.0)
    assert errs[-1] < 1e-5


def test_no_transition_when_back_curve_dominates(straight):
    """v1^2 > v2^2 + omega^2 L^2: the back curve lies above the front one on the whole step."""
    path = straight(-0.5, 2.0, 0.0, 1.0)
    tr = step_transitions(path, (0.0, 0.0), [[0.3, 0.0]], 3.0, 0.3)
    assert not tr.feasible[0] and np.isnan(tr.x[0])


def test_repeated_curves_of_a_batch_are_computed_once_with_the_same_bits(bump_path,
                                                                          monkeypatch):
    """A batch over velocity levels (each foot pair at every pair of levels) shares each
    distinct span (its geometry and integrals, each level by the closed form); the transitions, times and curves are those of the batch computed row by
    row, bit for bit."""
    import planner.phase.transition as transition

    back = np.array([[-0.3, 0.0], [0.0, 0.0]])
    front = np.array([[-0.05, 0.0], [0.1, 0.0], [0.25, 0.0]])
    levels = (0.6, 0.8, 1.0)
    rows = [(b, f, v1, v2) for b in back for f in front for v1 in levels for v2 in levels]
    b, f = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
    v1, v2 = np.array([r[2] for r in rows]), np.array([r[3] for r in rows])
    feet = np.concatenate([b, f])
    v = np.concatenate([v1, v2])
    first, inverse = transition.distinct_curves(feet, v, np.concatenate([f[:, 0], b[:, 0]]))
    assert len(first) == 2 * len(back) * len(front)      # each span once, at every level
    np.testing.assert_array_equal(feet[first][inverse], feet)
    shared = step_transitions(bump_path, b, f, v1, v2)
    monkeypatch.setattr(transition, "distinct_curves", lambda *args: None)
    each = step_transitions(bump_path, b, f, v1, v2)
    assert np.any(shared.feasible)
    for name in ("x", "z", "xd", "zd", "sigma", "t_back", "t_front", "reason"):
        np.testing.assert_array_equal(getattr(shared, name), getattr(each, name), err_msg=name)
    for name in ("w", "t", "x", "sigma", "valid"):
        np.testing.assert_array_equal(getattr(shared.back, name), getattr(each.back, name))
        np.testing.assert_array_equal(getattr(shared.front, name), getattr(each.front, name))


@pytest.mark.parametrize("rows", [1, 2, 7, 400])
def test_unique_rows_are_numpys(rows):
    """The distinct curves of a batch: numpy.unique's rows, first occurrences and inverse."""
    rng = np.random.default_rng(rows)
    key = rng.choice([0.0, 0.5, 1.25], size=(rows, 4))       # many repeats
    key[::3, 2] = rng.uniform(size=len(key[::3]))
    first, inverse = unique_rows(key)
    _, first_np, inverse_np = np.unique(key, axis=0, return_index=True, return_inverse=True)
    np.testing.assert_array_equal(first, first_np)
    np.testing.assert_array_equal(inverse, inverse_np.reshape(-1))
    np.testing.assert_array_equal(key[first][inverse], key)


def test_the_uniform_projection_is_numpys_least_squares_fit():
    """The rows taking values at uniform nodes of [-1, 1] to the degree-6 fit, against
    numpy.polynomial's least-squares fit of the same values."""
    from numpy.polynomial import polynomial as P

    from planner.phase.transition import uniform_projection
    t = np.linspace(-1.0, 1.0, 1001)
    rng = np.random.default_rng(4)
    for _ in range(5):
        y = np.cos(rng.uniform(0.5, 3.0) * t + rng.uniform(0, 3)) + 0.1 * rng.normal(size=t.size)
        got = uniform_projection(1001) @ y
        ref = P.polyfit(t, y, 6)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))


def _polyfit_reference(path, back, front, v1, v2, steps):
    """The paper's transition one pair at a time with numpy's fits: degree-6 least squares
    of each curve's xd(x) over its valid nodes, the real root of their difference inside
    (p1_x, p2_x) nearest the Euler curves' own crossing (the root method's)."""
    from numpy.polynomial import Polynomial

    from planner.phase.curves import phase_curve
    guess = step_transitions(path, back, front, v1, v2, method="root", phase="perturbation",
                             steps=steps)
    out = []
    for i, (f, g) in enumerate(zip(front, guess.x)):
        c1 = phase_curve(path, back[i], v1, f[0], method="perturbation", steps=steps)
        c2 = phase_curve(path, f, v2, back[i][0], method="perturbation", steps=steps)
        fits = [Polynomial.fit(c.x[0][c.valid[0]], np.sqrt(c.w[0][c.valid[0]]), 6).convert()
                for c in (c1, c2)]
        roots = (fits[0] - fits[1]).roots()
        real = roots[np.abs(roots.imag) < 1e-8].real
        real = real[(real > back[i][0]) & (real < f[0])]
        out.append(real[np.argmin(np.abs(real - g))] if real.size else np.nan)
    return np.array(out)


@pytest.mark.parametrize("name", ["bump", "dip", "two_piece"])
def test_the_paper_transition_on_euler_curves_is_numpys_fits(curved_paths, name):
    """polyfit on perturbation curves (every row's nodes valid: one projection of the curves'
    difference) against numpy's fits of each pair: the same transition to 1e-9 m."""
    path = curved_paths[name]
    rng = np.random.default_rng(6)
    bx = rng.uniform(0.0, 0.6, 12)
    back = np.column_stack([bx, 0.02 * bx])
    fx = bx + rng.uniform(0.2, 0.4, 12)
    front = np.column_stack([fx, -0.01 + 0.03 * fx])
    tr = step_transitions(path, back, front, 1.0, 1.0, method="polyfit", phase="perturbation",
                          steps=400)
    assert np.all(tr.feasible)
    np.testing.assert_allclose(tr.x, _polyfit_reference(path, back, front, 1.0, 1.0, 400),
                               rtol=0, atol=1e-9)
