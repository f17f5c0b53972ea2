"""The CasADi foothold NLP against the numpy landscape: cost, optimum, and gradient."""

from __future__ import annotations

import numpy as np
import pytest

from planner.step.foot_nlp import FootholdNLP
from planner.step.landscape import cost_landscape
from planner.phase.transition import step_transitions

BACK = np.array([0.0, 0.0])
LINE = (0.02, 0.0)                  # terrain z = 0.02 x [m]


def feet_on_line(xs):
    xs = np.atleast_1d(np.asarray(xs, float))
    return np.stack([xs, LINE[0] * xs + LINE[1]], axis=1)


@pytest.fixture(scope="module")
def nlp():
    return FootholdNLP(2, nodes=20)


def numpy_cost(path, x):
    return float(cost_landscape(path, BACK, feet_on_line(x), 1.0, 1.0).cost[0])


@pytest.mark.parametrize("name", ["bump", "two_piece"])
def test_evaluate_matches_numpy_landscape(nlp, curved_paths, name):
    path = curved_paths[name]
    xs = np.linspace(0.3, 1.1, 9)
    land = cost_landscape(path, BACK, feet_on_line(xs), 1.0, 1.0)
    tr = step_transitions(path, BACK, feet_on_line(xs), 1.0, 1.0)
    p, k0 = nlp.parameters(path, BACK, 1.0, 1.0, LINE)
    for i, x in enumerate(xs):
        u2 = float(np.sum(path.locate(x))) - k0
        cost, g, x2 = nlp.evaluate([u2, float(tr.sigma[i]) - k0], p)
        assert abs(float(x2) - x) < 1e-12
        assert abs(float(g[0])) < 1e-12                 # the transition residual w1 - w2
        # Same scheme in both (brief: 1e-9 relative; measured ~1e-12).
        np.testing.assert_allclose(float(cost), land.cost[i], rtol=1e-9)


@pytest.mark.parametrize("name", ["bump", "dip", "two_piece"])
def test_solution_not_worse_than_grid(nlp, curved_paths, name):
    path = curved_paths[name]
    xs = np.linspace(0.3, 1.1, 17)
    land = cost_landscape(path, BACK, feet_on_line(xs), 1.0, 1.0)
    best = int(np.nanargmin(land.cost))
    sol = nlp.solve(path, BACK, 1.0, 1.0, LINE, (0.3, 1.1), warm_x=xs[best],
                    warm_tp=float(land.transitions.x[best]))
    assert sol.success
    assert sol.cost <= land.cost[best] * (1 + 1e-9)
    # Its cost and transition are those of the numpy scheme at its foothold.
    check = cost_landscape(path, BACK, sol.foot[None], 1.0, 1.0)
    np.testing.assert_allclose(sol.cost, check.cost[0], rtol=1e-9)
    assert abs(sol.x_transition - check.transitions.x[0]) < 1e-9


@pytest.mark.parametrize("name, x", [("bump", 0.45), ("bump", 0.85), ("dip", 0.7),
                                     ("two_piece", 0.35), ("two_piece", 0.8)])
def test_cost_gradient_matches_finite_differences(nlp, curved_paths, name, x):
    path = curved_paths[name]
    S, dS = nlp.cost_gradient(path, BACK, 1.0, 1.0, LINE, x)
    np.testing.assert_allclose(S, numpy_cost(path, x), rtol=1e-9)
    h = 1e-5
    fd = (numpy_cost(path, x + h) - numpy_cost(path, x - h)) / (2 * h)
    # Central differences: O(h^2 S''') truncation + O(eps S / h) rounding, both << 1e-5
    # relative here (brief: h ~ 1e-5, relative 1e-5).
    np.testing.assert_allclose(dS, fd, rtol=1e-5, atol=1e-9 * abs(S))


def test_split_point_is_stationary(nlp, curved_paths):
    """dS/du_tp = 0 at a transition: moving the split changes the moments by (h1 - h2) at x_tp,
    and h = zd is continuous there (w1 = w2). So the implicit term of the gradient vanishes and
    the IFT correction only guards against an inexact root."""
    for path in curved_paths.values():
        for x in (0.45, 0.8):
            p, k0 = nlp.parameters(path, BACK, 1.0, 1.0, LINE)
            tr = step_transitions(path, BACK, feet_on_line(x), 1.0, 1.0)
            jac = np.array(nlp.gradient([float(np.sum(path.locate(x))) - k0,
                                         float(tr.sigma[0]) - k0], p))
            assert abs(jac[1, 1]) > 1e-3                     # transversal crossing
            assert abs(jac[0, 1]) < 1e-9 * abs(jac[0, 0])
