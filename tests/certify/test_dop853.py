"""planner.certify.dop853: scipy's DOP853 loaded without scipy.integrate, its solve_ivp loop
with terminal events and the transcription of scipy's brentq, each against scipy's own."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp as scipy_solve_ivp
from scipy.optimize import brentq as scipy_brentq

from planner.certify import dop853

ROOT = Path(__file__).resolve().parents[2]


def pendulum(_t, y):
    return [y[1], -9.81 * math.sin(y[0]) - 0.1 * y[1]]


def _event(fun, direction):
    def event(t, y):
        return fun(t, y)
    event.terminal, event.direction = True, direction
    return event


@pytest.mark.parametrize("events", [
    [],
    [_event(lambda t, y: y[0], -1.0)],                              # first downward zero
    [_event(lambda t, y: y[1] - 1.0, 1.0), _event(lambda t, y: y[0] + 0.5, 0.0)],
    [_event(lambda t, y: t - 20.0, 0.0)],                           # never: the end
], ids=["none", "one", "two", "never"])
def test_the_same_steps_events_and_dense_output_as_solve_ivp(events):
    y0 = np.array([2.5, 0.0])
    mine = dop853.solve_ivp(pendulum, 0.0, 8.0, y0, rtol=1e-10, atol=1e-12, events=events)
    ref = scipy_solve_ivp(pendulum, (0.0, 8.0), y0, method="DOP853", rtol=1e-10, atol=1e-12,
                          dense_output=True, events=events or None)
    assert mine.status == ref.status and mine.message == ref.message
    assert mine.nfev == ref.nfev
    np.testing.assert_allclose(mine.t, ref.t, rtol=1e-15, atol=0)
    np.testing.assert_allclose(mine.y, ref.y, rtol=1e-14, atol=1e-15)
    assert len(mine.interpolants) == len(ref.sol.interpolants)
    for a, b in zip(mine.interpolants, ref.sol.interpolants):
        np.testing.assert_allclose(a.F, b.F, rtol=1e-14, atol=1e-15)
    for k in range(len(events)):
        np.testing.assert_allclose(mine.t_events[k], ref.t_events[k], rtol=1e-15, atol=0)
        np.testing.assert_allclose(mine.y_events[k].reshape(-1),
                                   np.asarray(ref.y_events[k]).reshape(-1), rtol=1e-14,
                                   atol=1e-15)
    if events and ref.status == 1:
        assert mine.t[-1] < 8.0 and any(len(te) for te in mine.t_events)


@pytest.mark.parametrize("f,a,b", [
    (lambda x: x * x - 2.0, 0.0, 2.0),
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: x ** 3 - 0.2 * x - 0.1, -1.0, 2.0),
    (lambda x: math.exp(x) - 1e3, 0.0, 10.0),
    (lambda x: math.atan(50 * (x - 0.123)), -3.0, 1.0),
], ids=["sqrt2", "cos", "cubic", "exp", "atan"])
def test_brentq_is_scipys(f, a, b):
    eps = 4 * dop853.EPS
    assert dop853.brentq(f, a, b, eps, eps) == pytest.approx(
        scipy_brentq(f, a, b, xtol=eps, rtol=eps), rel=4 * eps, abs=0)


def test_brentq_refuses_a_bracket_without_a_sign_change_and_nan():
    with pytest.raises(ValueError, match="different signs"):
        dop853.brentq(lambda x: x * x + 1.0, -1.0, 1.0, 1e-12, 1e-12)
    with pytest.raises(ValueError, match="NaN"):
        dop853.brentq(lambda x: math.nan if x > 0.2 else x - 0.5, 0.0, 1.0, 1e-12, 1e-12)


def test_the_certificate_loads_no_other_part_of_scipy_integrate():
    """Integrating loads DOP853's four files of scipy's integrate/_ivp and nothing of
    scipy.integrate, scipy.optimize, scipy.special or scipy.sparse (nor numpy.testing)."""
    probe = textwrap.dedent("""
        import json, sys
        from planner.certify.ode import integrate
        sol = integrate(lambda t, y: [y[1], -y[0]], 0.0, [1.0, 0.0], 3.0, 1e-9, 1e-12)
        print(json.dumps({"end": float(sol.y[-1, 0]), "modules": sorted(sys.modules)}))
    """)
    done = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True,
                          text=True, timeout=120,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout.splitlines()[-1])
    assert out["end"] == pytest.approx(math.cos(3.0), abs=1e-7)
    loaded = set(out["modules"])
    assert not {"scipy.integrate", "scipy.optimize", "scipy.special", "scipy.sparse",
                "numpy.testing"} & loaded
    assert f"{dop853.PRIVATE}.rk" in loaded


def test_scipy_integrates_class_is_used_once_scipy_integrate_is_loaded():
    import scipy.integrate
    assert dop853.dop853_class() is scipy.integrate.DOP853


def test_the_deferred_sparse_functions_are_scipys():
    """scipy's _ivp/common.py as loaded here: its scipy.sparse functions, imported on first
    call, give scipy's results (num_jac's sparse Jacobian, which only implicit methods use)."""
    cls = dop853._load_private()           # (the private copy, even with scipy.integrate loaded)
    assert cls.__module__ == f"{dop853.PRIVATE}.rk"
    common = sys.modules[f"{dop853.PRIVATE}.common"]
    import scipy.sparse
    structure = np.array([[1.0, 0.0, 2.0], [0.0, 0.0, 3.0]])
    for got, ref in zip(common.find(structure), scipy.sparse.find(structure)):
        np.testing.assert_array_equal(got, ref)
    m = common.coo_matrix(([1.0, 2.0], ([0, 1], [1, 0])), shape=(2, 2)).toarray()
    np.testing.assert_array_equal(m, [[0.0, 1.0], [2.0, 0.0]])
