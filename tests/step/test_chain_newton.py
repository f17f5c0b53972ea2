"""The chain Newton solver (planner.step.chain_newton) on chains whose minimum scipy finds
independently: its working-set steps satisfy the KKT conditions, and the solve ends where
SLSQP does."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from planner.step.chain_newton import (
    Chain,
    Rows,
    derivatives,
    equality_step,
    filled,
    multipliers,
    positive_definite,
    qp_step,
    refine_chain,
    solve_tridiagonal,
)


def _dense(ab: np.ndarray) -> np.ndarray:
    return np.diag(ab[1]) + np.diag(ab[0, 1:], 1) + np.diag(ab[0, 1:], -1)


def _matrix(rows, n):
    A = np.zeros((len(rows), n))
    for i, (k, j, s, _) in enumerate(rows):
        A[i, k] = s
        if j >= 0:
            A[i, j] = -s
    return A


def _random_chain(rng, n):
    """A positive definite tridiagonal H (banded), a gradient and a chain of constraints."""
    diag = rng.uniform(2.0, 4.0, n)
    off = rng.uniform(-0.9, 0.9, n - 1)
    ab = np.zeros((2, n))
    ab[0, 1:], ab[1] = off, diag
    g = rng.normal(size=n)
    bounds = np.column_stack([np.arange(n) * 0.3 - 0.05, np.arange(n) * 0.3 + 0.05]) + 0.3
    return ab, g, Chain(0.0, bounds, (0.27, 0.33))


@pytest.mark.parametrize("seed", range(6))
def test_qp_step_meets_the_kkt_conditions_and_slsqp(seed):
    rng = np.random.default_rng(seed)
    n = 7
    ab, g, chain = _random_chain(rng, n)
    x = 0.3 * np.arange(1, n + 1)         # inside every bound and window
    rows = Rows(chain.rows())
    d, W = qp_step(ab, g, rows, x)
    H = _dense(ab)
    assert np.all(rows.excess(x + d) >= -1e-12)
    active = [rows.list[i] for i in W]
    A = _matrix(active, n)
    lam = multipliers(active, g + H @ d, n)
    assert np.allclose(A.T @ lam, g + H @ d, atol=1e-10)         # stationarity
    assert np.all(lam >= -1e-9)                                  # dual feasibility
    for r in active:                                             # the working set holds
        assert abs(rows.excess(x + d)[rows.list.index(r)]) <= 1e-12
    cons = {"type": "ineq", "fun": lambda y: rows.excess(x + y),
            "jac": lambda y: _matrix(rows.list, n)}
    ref = minimize(lambda y: g @ y + 0.5 * y @ H @ y, np.zeros(n), jac=lambda y: g + H @ y,
                   constraints=[cons], method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    assert ref.success
    assert np.allclose(d, ref.x, atol=1e-7)


def test_multipliers_equal_a_least_squares_solve():
    rng = np.random.default_rng(1)
    n = 6
    rows = [(1, 0, 1.0, 0.2), (2, 1, -1.0, -0.4), (2, -1, 1.0, 0.5), (4, -1, -1.0, -2.0),
            (5, 4, 1.0, 0.1)]
    A = _matrix(rows, n)
    lam = rng.normal(size=len(rows))
    r = A.T @ lam
    assert np.allclose(multipliers(rows, r, n), np.linalg.lstsq(A.T, r, rcond=None)[0])


def test_equality_step_keeps_its_rows_and_is_the_reduced_newton_step():
    rng = np.random.default_rng(2)
    n = 8
    ab, g, _ = _random_chain(rng, n)
    rows = [(1, 0, 1.0, 0.0), (2, 1, -1.0, 0.0), (5, -1, 1.0, 0.0), (6, 5, 1.0, 0.0)]
    d, lam = equality_step(ab, g, rows)
    A = _matrix(rows, n)
    H = _dense(ab)
    K = np.block([[H, A.T], [A, np.zeros((len(rows), len(rows)))]])
    ref = np.linalg.solve(K, np.concatenate([-g, np.zeros(len(rows))]))
    assert np.allclose(A @ d, 0, atol=1e-14)
    assert np.allclose(d, ref[:n], atol=1e-12)
    assert np.allclose(lam, -ref[n:], atol=1e-10)


def test_positive_definite_leaves_a_definite_matrix_and_fixes_an_indefinite_one():
    ab = filled(np.array([3.0, 2.0, np.nan, 4.0]), np.array([0.5, np.nan, 1.0]))
    assert ab[1, 2] == 4.0 and ab[0, 2] == 0.0                 # NaN filled
    assert np.array_equal(positive_definite(ab, 1e-8), ab)
    bad = filled(np.array([-1.0, 2.0, 3.0]), np.array([2.5, 0.1]))
    fixed = positive_definite(bad, 1e-8)
    assert np.all(np.linalg.eigvalsh(_dense(fixed)) > 0)
    assert np.array_equal(fixed[0], bad[0])                    # only the diagonal moves


def _chain_problem():
    """Steps of rest lengths L with a quartic stiffening: c_k = a_k (x_k - x_{k-1} - L_k)^2 +
    b (x_k - x_{k-1})^4 + e_k x_k^2 (a smooth, coupled, non-quadratic chain)."""
    rng = np.random.default_rng(5)
    n = 9
    L = rng.uniform(0.2, 0.34, n)
    a = rng.uniform(1.0, 3.0, n)
    e = rng.uniform(0.0, 0.2, n)

    def evaluate(ks, xb, xf):
        ks = np.asarray(ks)
        s = xf - xb
        return a[ks] * (s - L[ks]) ** 2 + 0.5 * s ** 4 + e[ks] * xf ** 2

    def total(x):
        xe = np.concatenate([[0.0], x])
        c = evaluate(np.arange(n), xe[:-1], xe[1:])
        return float(c.sum()), c

    bounds = np.column_stack([np.full(n, -10.0), np.full(n, 10.0)])
    bounds[3] = [0.8, 0.86]        # a short piece: its bound will be active
    return evaluate, total, Chain(0.0, bounds, (0.15, 0.3)), n


def test_refine_chain_ends_where_slsqp_does():
    evaluate, total, chain, n = _chain_problem()
    k = np.arange(n)
    x0 = np.where(k <= 3, 0.84 - 0.21 * (3 - k), 0.84 + 0.28 * (k - 3))
    rows = Rows(chain.rows())
    assert np.all(rows.excess(x0) >= 0)
    result = refine_chain(evaluate, chain, x0, total, gain_tol=1e-14)
    assert result.status == "Converged" and result.total < result.start_total
    cons = {"type": "ineq", "fun": rows.excess, "jac": lambda y: _matrix(rows.list, n)}
    ref = minimize(lambda y: total(y)[0], x0, constraints=[cons], method="SLSQP",
                   options={"ftol": 1e-15, "maxiter": 1000})
    assert ref.success
    assert result.total <= ref.fun + 1e-10
    assert np.allclose(result.x, ref.x, atol=1e-5)
    assert np.all(rows.excess(result.x) >= -1e-12)


def test_derivatives_match_the_closed_form():
    evaluate, total, chain, n = _chain_problem()
    x = np.cumsum(np.full(n, 0.25))
    _, c = total(x)
    g, diag, off = derivatives(evaluate, 0.0, x, c)
    rng = np.random.default_rng(5)     # the chain's own numbers, drawn again
    L, a, e = rng.uniform(0.2, 0.34, n), rng.uniform(1.0, 3.0, n), rng.uniform(0.0, 0.2, n)
    s = np.diff(np.concatenate([[0.0], x]))
    step1 = 2 * a * (s - L) + 2 * s ** 3       # d c_k / d s_k
    ref_g = step1 + 2 * e * x
    ref_g[:-1] -= step1[1:]
    assert np.allclose(g, ref_g, rtol=1e-7, atol=1e-9)
    step2 = 2 * a + 6 * s ** 2                 # d2 c_k / d s_k2
    ref_diag = step2 + 2 * e
    ref_diag[:-1] += step2[1:]
    assert np.allclose(diag, ref_diag, rtol=1e-4)
    assert np.allclose(off, -step2[1:], rtol=1e-4)


def test_an_infeasible_start_is_reported_and_kept():
    evaluate, total, chain, n = _chain_problem()
    x0 = np.cumsum(np.full(n, 0.28))

    def nan_total(x):
        return float("nan"), np.full(n, np.nan)

    result = refine_chain(evaluate, chain, x0, nan_total)
    assert result.status == "Start_Infeasible" and np.array_equal(result.x, x0)


@pytest.mark.parametrize("m", [1, 2, 3, 17, 40])
def test_the_tridiagonal_solve_agrees_with_scipys_banded_cholesky_and_a_dense_solve(m):
    from scipy.linalg import solveh_banded
    rng = np.random.default_rng(m)
    off = rng.normal(size=m - 1)
    diag = np.abs(np.concatenate([off, [0.0]])) + np.abs(np.concatenate([[0.0], off])) \
        + rng.uniform(1e-3, 2.0, m)          # diagonally dominant: positive definite
    ab = np.zeros((2, m))
    ab[0, 1:], ab[1] = off, diag
    rhs = rng.normal(size=m)
    dense = np.diag(diag) + np.diag(off, 1) + np.diag(off, -1)
    x = solve_tridiagonal(ab, rhs)
    scale = np.linalg.norm(rhs) / np.linalg.norm(dense, 2) * np.linalg.cond(dense)
    assert np.allclose(x, np.linalg.solve(dense, rhs), rtol=0, atol=1e-12 * scale)
    expected = rhs / diag if m == 1 else solveh_banded(ab, rhs)
    assert np.allclose(x, expected, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("nan_below", [None, 0.17])
def test_prefetching_leaves_the_solve_as_it_was_in_fewer_evaluations(nan_below):
    """The same solve with the steps asked ahead in batches (a cache between them): the same
    footholds and total, fewer calls of ``evaluate``; also where a full step meets steps made
    infeasible (NaN) below a length, so that trials are frozen and tried again."""
    evaluate, _, chain, n = _chain_problem()
    if nan_below is not None:
        smooth = evaluate

        def evaluate(ks, xb, xf):          # noqa: F811 (steps 4 and 6 shorter than a length)
            c = smooth(ks, xb, xf)
            return np.where(np.isin(ks, [4, 6]) & (xf - xb < nan_below), np.nan, c)

    k = np.arange(n)
    x0 = np.where(k <= 3, 0.84 - 0.21 * (3 - k), 0.84 + 0.26 * (k - 3))

    def solve(ahead: bool):
        calls, known = [0], {}

        def cached(ks, xb, xf):
            keys = list(zip(np.asarray(ks).tolist(), np.asarray(xb).tolist(),
                            np.asarray(xf).tolist()))
            new = list(dict.fromkeys(key for key in keys if key not in known))
            if new:
                calls[0] += 1
                nk, nb, nf = (np.array(col) for col in zip(*new))
                known.update(zip(new, evaluate(nk.astype(int), nb, nf).tolist()))
            return np.array([known[key] for key in keys], float)

        def total(x):
            c = cached(np.arange(n), np.concatenate([[0.0], x])[:-1], x)
            return float(c.sum()), c

        def prefetch(rows):
            cached(*(np.concatenate(col) for col in zip(*rows)))

        result = refine_chain(cached, chain, x0, total, gain_tol=1e-14,
                              prefetch=prefetch if ahead else None)
        return result, calls[0]

    (plain, n_plain), (ahead, n_ahead) = solve(False), solve(True)
    assert plain.status == ahead.status == "Converged"
    assert ahead.total == pytest.approx(plain.total, rel=1e-13, abs=1e-15)
    assert np.allclose(ahead.x, plain.x, rtol=0, atol=1e-12)
    assert ahead.iterations == plain.iterations
    assert n_ahead < n_plain
    if nan_below is not None:                  # trials were frozen and tried again
        assert any(plain.freezes) and ahead.freezes == plain.freezes
