"""The OGH step of :mod:`planner.geometry.ogh` as the paper states it, a convex QP (cvxpy):
an independent check of the closed form :func:`~planner.geometry.ogh.ogh_scales`. A module of
its own, so that the curves load without cvxpy.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from ..caching import per_thread_cache

__all__ = ["ogh_scales_qp"]


@per_thread_cache(maxsize=1)
def _ogh_qp():
    """The parametrised OGH QP, built once per thread (a cvxpy problem holds solver state):
    ``(problem, a, basis, target)``."""

    a = cp.Variable(2, nonneg=True)
    basis = cp.Parameter((2, 2))
    target = cp.Parameter(2)
    return cp.Problem(cp.Minimize(cp.sum_squares(basis @ a - target))), a, basis, target


def ogh_scales_qp(p0, p1, v0, v1) -> tuple[float, float]:
    """The OGH step as a convex QP (cvxpy): ``min |a0 V0 + a1 V1 - 2 (p1 - p0)|^2, a >= 0``.

    Parameters
    ----------
    p0, p1
        End points [m].
    v0, v1
        End tangent directions (normalised here).

    Returns
    -------
    tuple[float, float]
        ``(a0, a1)`` [m]; equal to :func:`~planner.geometry.ogh.ogh_scales` wherever the single OGH is valid.
    """
    d = np.asarray(p1, dtype=float) - np.asarray(p0, dtype=float)
    scale = float(np.linalg.norm(d))
    if scale == 0.0:
        raise ValueError("p0 and p1 coincide: the chord has zero length")
    problem, a, basis, target = _ogh_qp()
    tangents = [np.asarray(v, dtype=float) for v in (v0, v1)]
    basis.value = np.column_stack([v / np.linalg.norm(v) for v in tangents])
    target.value = 2 * d / scale          # in units of the chord length, for conditioning
    problem.solve(solver="CLARABEL", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    if a.value is None:
        raise RuntimeError(f"the OGH QP did not solve (status {problem.status})")
    a0, a1 = np.maximum(a.value, 0.0) * scale
    return float(a0), float(a1)
