"""The step cost interface (docs/math.md sections 5-6): the strain energy against an independent
quadrature, its symbolic form in the foothold NLP, and what a user's cost must provide."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import legendre as L

from planner.errors import PlannerError
from planner.phase.curves import phase_curve
from planner.phase.energy import strain_energy_from_curves
from planner.phase.transition import step_transitions
from planner.step.costs import NoSymbolicForm, StepCost, StrainEnergy
from planner.step.foot_nlp import FootholdNLP
from planner.step.landscape import cost_landscape
from planner.step.model import StepModel

BACK = np.array([0.0, 0.0])
LINE = (0.02, 0.0)                  # terrain z = 0.02 x [m]
XS = np.array([0.35, 0.6, 0.95])
V1, V2 = 0.9, 1.1


def feet_on_line(xs):
    xs = np.atleast_1d(np.asarray(xs, float))
    return np.stack([xs, LINE[0] * xs + LINE[1]], axis=1)


def stance_curves(path, feet):
    """The two stance phases of each step, split at its transition (exact method)."""
    tr = step_transitions(path, BACK, feet, V1, V2)
    assert tr.feasible.all()
    backs = np.broadcast_to(BACK, feet.shape)
    return (phase_curve(path, backs, V1, tr.x), phase_curve(path, feet, V2, tr.x), tr.x)


def reference_strain_energy(path, ivp_w, back, foot, x_tp, nodes=40):
    """S of eq. (10) without the package's quadrature: zd = g' sqrt(w) from scipy's DOP853,
    Gauss-Legendre on each smooth span (split at x_tp and at the path's joints), the L2
    projection onto degree 5 and the integral of q''^2 by numpy's polynomial algebra."""
    x1, x2 = float(back[0]), float(foot[0])
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    t, wts = L.leggauss(nodes)
    moments = np.zeros(6)
    joints = [float(b) for b in path.x_breaks[1:-1]]
    spans = []
    for a, b, f, v in ((x1, x_tp, back, V1), (x_tp, x2, foot, V2)):
        cuts = [a] + [j for j in joints if a < j < b] + [b]
        spans += [(c, d, f, v) for c, d in zip(cuts[:-1], cuts[1:])]
    for a, b, f, v in spans:
        x = 0.5 * (a + b) + 0.5 * (b - a) * t
        w = ivp_w(path, f, v, x)
        _, dz, _ = path.derivatives(x)
        h = np.asarray(dz, float) * np.sqrt(w)
        for k in range(6):
            moments[k] += 0.5 * (b - a) * np.sum(wts * h * L.legval((x - mid) / half,
                                                                    np.eye(6)[k]))
    coef = moments * (2 * np.arange(6) + 1) / (2 * half)
    q2 = L.Legendre(coef, domain=[x1, x2]).deriv(2)
    return float((q2 * q2).integ(lbnd=x1)(x2))


# -- the numeric form -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bump", "dip", "two_piece"])
def test_strain_energy_evaluates_the_energy_of_its_curves(curved_paths, ivp_w, name):
    path = curved_paths[name]
    feet = feet_on_line(XS)
    c1, c2, x_tp = stance_curves(path, feet)
    x1 = np.full(len(feet), BACK[0])
    S = StrainEnergy().evaluate(c1, c2, x1, feet[:, 0])
    assert S.shape == (len(feet),)
    np.testing.assert_array_equal(S, strain_energy_from_curves(c1, c2, x1, feet[:, 0]))
    ref = [reference_strain_energy(path, ivp_w, BACK, f, x) for f, x in zip(feet, x_tp)]
    np.testing.assert_allclose(S, ref, rtol=1e-9)          # measured: about 1e-11
    assert np.all(S > 0)


def test_strain_energy_identity():
    assert StrainEnergy() == StrainEnergy() and hash(StrainEnergy()) == hash(StrainEnergy())
    assert StrainEnergy.name == "strain_energy" and StrainEnergy.unit == "1/(m s^2)"
    assert StepModel().cost == StrainEnergy()


# -- the symbolic form -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def strain_nlp():
    return FootholdNLP(2, nodes=20, cost=StrainEnergy())


@pytest.mark.parametrize("name", ["bump", "two_piece"])
def test_symbolic_strain_energy_matches_the_landscape(strain_nlp, curved_paths, name):
    path = curved_paths[name]
    feet = feet_on_line(XS)
    land = cost_landscape(path, BACK, feet, V1, V2)
    assert land.feasible.all()
    p, k0 = strain_nlp.parameters(path, BACK, V1, V2, LINE)
    for i, x in enumerate(XS):
        u2 = float(np.sum(path.locate(x))) - k0
        cost, _, x2 = strain_nlp.evaluate([u2, float(land.transitions.sigma[i]) - k0], p)
        assert float(x2) == pytest.approx(x, abs=1e-12)
        assert float(cost) == pytest.approx(land.cost[i], rel=1e-8)


class StepLengthSquared(StepCost):
    """A user's cost with a symbolic form: the squared step length [m^2]."""

    name = "step_length_squared"
    unit = "m^2"

    def evaluate(self, back, front, x1, x2):
        return (np.asarray(x2) - np.asarray(x1)) ** 2

    def symbolic(self, back, front, x1, x2, nodes):
        return (x2 - x1) ** 2


def test_a_user_symbolic_cost_is_what_the_nlp_evaluates(bump_path):
    nlp = FootholdNLP(2, nodes=12, cost=StepLengthSquared())
    back = np.array([0.1, 0.002])
    p, k0 = nlp.parameters(bump_path, back, V1, V2, LINE)
    tr = step_transitions(bump_path, back, feet_on_line(XS), V1, V2, nodes=12)
    for i, x in enumerate(XS):
        u2 = float(np.sum(bump_path.locate(x))) - k0
        cost, _, _ = nlp.evaluate([u2, float(tr.sigma[i]) - k0], p)
        assert float(cost) == pytest.approx((x - 0.1) ** 2, rel=1e-12)
    land = cost_landscape(bump_path, back, feet_on_line(XS), V1, V2,
                          StepModel(cost=StepLengthSquared()))
    np.testing.assert_allclose(land.cost, (XS - 0.1) ** 2, rtol=1e-14)


# -- what a cost must provide ----------------------------------------------------------------
class GridOnly(StepCost):
    """A cost without a symbolic form."""

    def evaluate(self, back, front, x1, x2):
        return np.zeros(len(np.atleast_1d(x2)))


def test_a_cost_without_evaluate_cannot_be_made():
    class NoEvaluate(StepCost):
        def symbolic(self, back, front, x1, x2, nodes):
            return x2 - x1

    with pytest.raises(TypeError):
        NoEvaluate()
    assert GridOnly().symbolic(None, None, 0.0, 1.0, 20) is None


def test_the_nlp_refuses_a_cost_without_a_symbolic_form():
    with pytest.raises(NoSymbolicForm, match="GridOnly") as info:
        FootholdNLP(1, nodes=8, cost=GridOnly())
    assert isinstance(info.value, PlannerError) and isinstance(info.value, ValueError)
