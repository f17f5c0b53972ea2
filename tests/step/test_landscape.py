"""Cost landscapes: reasons for every infeasible candidate, one constructed case per reason,
feasible costs equal to the strain energy, and the paper's apex-velocity claim measured."""

from __future__ import annotations

import numpy as np
import pytest

from planner.phase.energy import strain_energy
from planner.model.reasons import Reason
from planner.step.landscape import cost_landscape
from planner.step.model import StepModel
from planner.phase.curves import OK, SINGULAR, STOPS
from planner.phase.transition import NO_TRANSITION, ORDER, OUTSIDE_PATH

BACK = np.array([0.0, 0.0])


def test_infeasible_iff_reason(two_piece_path):
    """NaN cost <=> reason != OK, over a grid mixing every failure mode."""
    xs = np.linspace(-0.3, 1.8, 43)
    feet = np.stack([xs, 0.05 * np.sin(7 * xs)], axis=1)
    model = StepModel(step_length=(0.2, 1.0), leg_length=1.25, friction=0.6)
    land = cost_landscape(two_piece_path, BACK, feet, 1.0, 1.0, model)
    assert np.all(np.isnan(land.cost) == (land.reason != OK))
    assert land.feasible.any() and (~land.feasible).any()
    assert all(isinstance(k, str) for k in land.reason_counts())


def test_feasible_costs_equal_strain_energy(curved_paths):
    xs = np.linspace(0.3, 1.0, 8)
    feet = np.stack([xs, 0.02 * xs], axis=1)
    for path in curved_paths.values():
        land = cost_landscape(path, BACK, feet, 0.9, 1.1)
        ok = land.feasible
        assert ok.all()
        S = strain_energy(path, BACK, feet[ok], 0.9, 1.1, land.transitions.x[ok])
        np.testing.assert_allclose(land.cost[ok], S, rtol=1e-13)   # same definition, rounding


# -- one constructed case per reason -----------------------------------------------------------
def test_reason_no_transition(flat_path):
    # v1^2 > v2^2 + omega^2 L^2: the back curve stays above the front one.
    land = cost_landscape(flat_path, BACK, [[0.3, 0.0]], 3.0, 0.3)
    assert land.reason[0] == NO_TRANSITION


def test_reason_com_stops(ogh):
    # Strong concave curvature at high speed: exact dynamics only slow down (w stays > 0 while
    # D > 0), so the stop shows with the paper's Euler method at coarse steps.
    arc = ogh((-0.5, 1.0), (0.0, 2.0), (0.5, 1.0))
    model = StepModel(phase="perturbation", perturbation_steps=4)
    land = cost_landscape(arc, (-0.05, 1.45), [[0.45, 1.0]], 6.0, 6.0, model)
    assert land.reason[0] == STOPS


def test_reason_singular_contact(ogh):
    # Convex parabola z = 1 + 2 x^2; a foot far ahead under the steep part, at (1, 2): its
    # backward curve has D(x) = g - p_z - (x - p_x) g' = -2 x^2 + 4 x - 1, D(0) = -1 m.
    parabola = ogh((-0.5, 1.5), (0.5, -0.5), (1.5, 5.5))
    land = cost_landscape(parabola, (-0.3, 0.9), [[1.0, 2.0]], 1.0, 1.0)
    assert land.reason[0] == SINGULAR


def test_reason_outside_path_and_order(two_piece_path):
    land = cost_landscape(two_piece_path, BACK, [[1.8, 0.0], [-0.2, 0.0]], 1.0, 1.0)
    assert land.reason[0] == OUTSIDE_PATH
    assert land.reason[1] == ORDER


def test_reason_leg_length(bump_path):
    land = cost_landscape(bump_path, BACK, [[0.6, 0.0]], 1.0, 1.0, StepModel(leg_length=1.0))
    assert land.reason[0] == Reason.LEG_LENGTH
    ok = cost_landscape(bump_path, BACK, [[0.6, 0.0]], 1.0, 1.0, StepModel(leg_length=2.0))
    assert ok.reason[0] == OK


def test_reason_friction(flat_path):
    # On the flat the force is along the leg: |f_t/f_n| = |x - p_x|/h ~ 0.4 at mid-step.
    land = cost_landscape(flat_path, BACK, [[0.8, 0.0]], 1.0, 1.0, StepModel(friction=0.2))
    assert land.reason[0] == Reason.FRICTION
    ok = cost_landscape(flat_path, BACK, [[0.8, 0.0]], 1.0, 1.0, StepModel(friction=0.8))
    assert ok.reason[0] == OK


def test_reason_step_window(flat_path):
    land = cost_landscape(flat_path, BACK, [[0.1, 0.0], [1.2, 0.0]], 1.0, 1.0,
                          StepModel(step_length=(0.2, 1.0)))
    assert np.all(land.reason == Reason.STEP_WINDOW)


# -- 6. the paper's Figs. 7-8 claim, measured -------------------------------------------------
V_APEX = (0.6, 0.75, 1.0, 1.2, 1.5)


def _landscape_stats(path):
    xs = np.linspace(0.3, 1.0, 15)
    feet = np.stack([xs, 0.02 * xs], axis=1)
    stats = []
    for v in V_APEX:
        land = cost_landscape(path, BACK, feet, v, v)
        assert land.feasible.all()
        stats.append((np.mean(land.cost), np.min(land.cost)))
    return np.array(stats)


def test_apex_velocity_effect_measured(curved_paths):
    """Paper (Figs. 7-8): a higher apex velocity lowers the landscape. Measured with
    S = int q''^2 of h = zd: it holds on single quadratic OGH pieces (h = g' xd with g' linear;
    a faster CoM has a flatter xd) and fails on the two-piece cubic path, where S grows for
    v >= 1 m/s (h ~ v g'(x) D0/D at high speed, and g' is not linear there)."""
    table = {name: _landscape_stats(path) for name, path in curved_paths.items()}
    print("\nlandscape mean / min over feet x in [0.3, 1.0] m, v1 = v2 = v")
    for name, st in table.items():
        cells = "  ".join(f"v={v:4.2f}: {m:8.4f} / {n:7.4f}" for v, (m, n) in zip(V_APEX, st))
        print(f"  {name:10s} {cells}")
    for name in ("bump", "dip"):
        mean, low = table[name].T
        assert np.all(np.diff(mean) < 0) and np.all(np.diff(low) < 0), name   # claim holds
    mean, low = table["two_piece"].T
    assert mean[-1] > mean[2] > mean[1] and low[-1] > low[2]                 # claim fails


@pytest.mark.parametrize("phase", ["exact", "perturbation"])
def test_methods_agree_on_landscape(bump_path, phase):
    xs = np.linspace(0.3, 1.0, 6)
    feet = np.stack([xs, 0.02 * xs], axis=1)
    ref = cost_landscape(bump_path, BACK, feet, 1.0, 1.0)
    land = cost_landscape(bump_path, BACK, feet, 1.0, 1.0,
                          StepModel(phase=phase, perturbation_steps=4000))
    # Euler at 4000 steps: ~1e-4 relative in w; S follows to a few 1e-3 (trapezoid moments).
    np.testing.assert_allclose(land.cost, ref.cost, rtol=2e-2)
