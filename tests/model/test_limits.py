"""The limits of a step (docs/math.md section 6): the formulas on both backends, the contact force
by hand, the candidate limits at their edges, the order a step model lists them in, and the
codes of a user's limits."""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pytest

from planner.model.dynamics import G
from planner.model.limits import (Candidates, CandidateLimit, Friction, LegLength, Limit, NoStep,
                                  Stance, StanceLimit, StepWindow, Unilateral,
                                  contact_force_components, friction_excess, leg_length_excess,
                                  limit_codes, numbered, step_window_excess, unilateral_excess)
from planner.model.reasons import FIRST_USER_CODE, Reason, ReasonInfo
from planner.step.model import StepModel

RNG = np.random.default_rng(7)
N = 12


def samples():
    """N random stance nodes: CoM 0.5-1.2 m above the foot, so z - p_z never vanishes."""
    px = RNG.uniform(-1.0, 1.0, N)
    pz = RNG.uniform(-0.2, 0.2, N)
    return {"x": px + RNG.uniform(-0.5, 0.5, N), "z": pz + RNG.uniform(0.5, 1.2, N),
            "px": px, "pz": pz, "w": RNG.uniform(0.1, 4.0, N), "zdd": RNG.uniform(-5.0, 5.0, N),
            "slope": RNG.uniform(-0.6, 0.6, N)}


def on_casadi(formula, names, values, n_out):
    """``formula`` called on scalar SX symbols, as a casadi.Function, evaluated at every sample
    of ``values`` (name -> (N,) array): (n_out, N) numbers."""
    syms = [ca.SX.sym(n) for n in names]
    out = formula(*syms)
    out = out if isinstance(out, tuple) else (out,)
    assert len(out) == n_out and all(isinstance(o, ca.SX) for o in out)
    f = ca.Function("f", syms, list(out))
    rows = [[float(v) for v in f.call([values[n][i] for n in names])] for i in range(N)]
    return np.array(rows).T


def on_numpy(formula, names, values):
    out = formula(*(values[n] for n in names))
    return np.array(out if isinstance(out, tuple) else (out,), float)


# -- every formula: numpy and CasADi give the same numbers ---------------------------------------
FORMULAS = {
    "step_window": (lambda bx, fx: step_window_excess(bx, fx, 0.15, 0.4), ("px", "x"), 2),
    "leg_length": (lambda x, z, px, pz, ll: leg_length_excess(x, z, px, pz, ll),
                   ("x", "z", "px", "pz", "w"), 1),
    "contact_force": (contact_force_components, ("x", "z", "px", "pz", "zdd", "slope"), 2),
    "unilateral": (unilateral_excess, ("zdd",), 1),
    "friction": (lambda fn, ft, mu: friction_excess(fn, ft, mu), ("zdd", "x", "w"), 1),
}


@pytest.mark.parametrize("name", list(FORMULAS))
def test_formula_is_the_same_on_numpy_and_casadi(name):
    formula, names, n_out = FORMULAS[name]
    values = samples()
    num = on_numpy(formula, names, values)
    sym = on_casadi(formula, names, values, n_out)
    assert num.shape == (n_out, N)
    np.testing.assert_allclose(sym, num, rtol=1e-14, atol=1e-14)


STANCE_LIMITS = [LegLength(1.05), Unilateral(), Friction(0.6)]


@pytest.mark.parametrize("limit", STANCE_LIMITS, ids=lambda lim: type(lim).__name__)
def test_stance_limit_is_the_same_on_numpy_and_casadi(limit):
    """The class's excess on a numeric Stance and on a symbolic one (values as NLP symbols)."""
    fields = ("x", "z", "px", "pz", "w", "zdd", "slope")
    values = samples()
    num = np.asarray(limit.stance_excess(Stance(*(values[f] for f in fields)), limit.values()),
                     float)
    syms = [ca.SX.sym(f) for f in fields]
    par = [ca.SX.sym(f"v{k}") for k in range(len(limit.values()))]
    f = ca.Function("f", syms + par, [limit.stance_excess(Stance(*syms), par)])
    sym = np.array([float(f(*(values[n][i] for n in fields), *limit.values())) for i in range(N)])
    assert num.shape == (N,)
    np.testing.assert_allclose(sym, num, rtol=1e-14, atol=1e-14)


# -- the contact force, by hand ----------------------------------------------------------------
def rotated(fx, fz, slope):
    """(normal, tangential) of the force (fx, fz) on terrain inclined by atan(slope)."""
    th = math.atan(slope)
    return -fx * math.sin(th) + fz * math.cos(th), fx * math.cos(th) + fz * math.sin(th)


def test_contact_force_along_the_leg_on_a_slope():
    x, z, px, pz, zdd, slope = 0.35, 1.02, 0.05, 0.12, 0.7, 0.25
    # eq. (5): xdd = (x - px)(zdd + G)/(z - pz); the force is (xdd, zdd + G), along the leg
    fz = zdd + G
    fx = (x - px) * fz / (z - pz)
    normal, tangential = contact_force_components(x, z, px, pz, zdd, slope)
    n_ref, t_ref = rotated(fx, fz, slope)
    assert normal == pytest.approx(n_ref, rel=1e-14)
    assert tangential == pytest.approx(t_ref, rel=1e-14)
    assert math.hypot(normal, tangential) == pytest.approx(math.hypot(fx, fz), rel=1e-14)
    assert unilateral_excess(normal) == -normal
    assert friction_excess(normal, tangential, 0.5) == pytest.approx(t_ref**2 - 0.25 * n_ref**2,
                                                                     rel=1e-13)


def test_contact_force_at_known_angles():
    h = 0.9
    # flat ground, leg at 45 degrees, no vertical acceleration: f_n = f_t = G
    n, t = contact_force_components(0.8, 0.8, 0.0, 0.0, 0.0, 0.0)
    assert n == pytest.approx(G, rel=1e-15) and t == pytest.approx(G, rel=1e-15)
    # a 30 degree slope, the leg along the terrain normal: no tangential force, |F| normal
    th = math.radians(30)
    n, t = contact_force_components(-h * math.sin(th), h * math.cos(th), 0.0, 0.0, 1.5,
                                    math.tan(th))
    assert t == pytest.approx(0.0, abs=1e-14)
    assert n == pytest.approx((1.5 + G) / math.cos(th), rel=1e-14)
    # the same slope, the leg vertical: F = (0, zdd + G) splits by cos / sin of the slope
    n, t = contact_force_components(0.0, h, 0.0, 0.0, -2.0, math.tan(th))
    assert n == pytest.approx((G - 2.0) * math.cos(th), rel=1e-14)
    assert t == pytest.approx((G - 2.0) * math.sin(th), rel=1e-14)
    # the leg along the terrain: no normal force (the unilateral limit is just active)
    n, t = contact_force_components(h * math.cos(th), h * math.sin(th), 0.0, 0.0, 0.0,
                                    math.tan(th))
    assert n == pytest.approx(0.0, abs=1e-14) and t > 0


def test_friction_cone_decides_by_the_leg_angle():
    """|f_t|/f_n on flat ground is |x - p_x|/(z - p_z): inside the cone iff below mu."""
    for dx, mu, inside in ((0.3, 0.5, True), (0.6, 0.5, False), (0.45, 0.5, True)):
        n, t = contact_force_components(dx, 0.9, 0.0, 0.0, 0.3, 0.0)
        assert (friction_excess(n, t, mu) <= 0) == inside, (dx, mu)


# -- candidate limits -----------------------------------------------------------------------------
def test_step_window_edges_and_slack():
    back = np.array([0.0, 0.0])
    xs = np.array([0.1, 0.1 - 5e-13, 0.1 - 2e-12, 0.4, 0.4 + 5e-13, 0.4 + 2e-12, 0.25, -0.1,
                   0.0])
    feet = np.column_stack([xs, np.zeros_like(xs)])
    ok = StepWindow(0.1, 0.4).candidate_ok(Candidates(back, feet))
    assert ok.dtype == bool
    assert ok.tolist() == [True, True, False, True, True, False, True, False, False]
    # the window is relative to the back foot
    shifted = StepWindow(0.1, 0.4).candidate_ok(Candidates(np.array([1.0, 0.3]), feet + [1.0, 0]))
    assert shifted.tolist() == ok.tolist()


def test_no_step_uses_the_allowed_mask():
    back, feet = np.zeros(2), np.array([[0.2, 0.0], [0.3, 0.0], [0.4, 0.0]])
    assert NoStep().candidate_ok(Candidates(back, feet)).tolist() == [True, True, True]
    mask = np.array([True, False, True])
    assert NoStep().candidate_ok(Candidates(back, feet, mask)).tolist() == [True, False, True]


# -- the step model's limits -------------------------------------------------------------------
@dataclass(frozen=True)
class ForceCap(StanceLimit):
    """A user's stance limit: vertical force below ``cap`` [m/s^2]."""

    cap: float = 30.0
    message = "vertical force above the cap"
    hint = "raise the cap"

    def values(self):
        return (self.cap,)

    def stance_excess(self, stance, values):
        return stance.zdd + G - values[0]


@dataclass(frozen=True)
class EvenX(CandidateLimit):
    """A user's candidate limit, without its own message."""

    def candidate_ok(self, candidates):
        return np.ones(len(candidates.feet), bool)


def kinds(limits) -> list[str]:
    return [type(lim).__name__ for lim in limits]


def test_step_model_lists_its_limits_in_order():
    assert kinds(StepModel().limits) == ["StepWindow", "NoStep", "Unilateral"]
    assert StepModel().limits[0] == StepWindow(0.0, np.inf)
    assert kinds(StepModel(unilateral=False).limits) == ["StepWindow", "NoStep"]
    model = StepModel(step_length=(0.1, 0.5), leg_length=1.2, friction=0.7,
                      extra_limits=(ForceCap(), EvenX()))
    assert kinds(model.limits) == ["StepWindow", "NoStep", "LegLength", "Unilateral", "Friction",
                                   "ForceCap", "EvenX"]
    assert model.limits[0] == StepWindow(0.1, 0.5)
    assert model.limits[2] == LegLength(1.2) and model.limits[4] == Friction(0.7)
    assert kinds(model.stance_limits) == ["LegLength", "Unilateral", "Friction", "ForceCap"]
    assert kinds(StepModel(friction=0.5, unilateral=False).stance_limits) == ["Friction"]


def test_user_limits_are_numbered_from_100_in_order():
    limits = [StepWindow(0.1, 0.4), ForceCap(), NoStep(), LegLength(1.0), EvenX(), Friction(0.5)]
    assert FIRST_USER_CODE == 100
    assert numbered(limits) == [20, 100, 24, 21, 101, 23]
    codes = limit_codes(limits)
    assert list(codes) == [20, 100, 24, 21, 101, 23]
    assert codes[100] == ReasonInfo(100, "vertical force above the cap", "raise the cap")
    assert codes[101] == ReasonInfo(101, Limit.message, Limit.hint)
    assert codes[21] == ReasonInfo(21, Reason.LEG_LENGTH.message, Reason.LEG_LENGTH.hint)
    model = StepModel(leg_length=1.0, extra_limits=(EvenX(), ForceCap()))
    got = model.reason_codes()
    assert got[100].message == Limit.message and got[101].message == "vertical force above the cap"


def test_a_limit_without_its_formula_cannot_be_made():
    class NoExcess(StanceLimit):
        message = "never decided"

    class NoDecision(CandidateLimit):
        pass

    with pytest.raises(TypeError):
        NoExcess()
    with pytest.raises(TypeError):
        NoDecision()


def test_a_limit_that_is_neither_kind_is_refused_up_front():
    from planner.model.limits import Limit
    from planner.step.model import StepModel

    class Bare(Limit):
        pass

    with pytest.raises(TypeError, match="StanceLimit, planner.CandidateLimit or planner.StepLimit"):
        StepModel(extra_limits=(Bare(),))
