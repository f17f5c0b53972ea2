"""The double support of a plan's step sampled in time (docs/double_support.md): the CoM on
the sliding-pivot curve from the front foot's touchdown to the back foot's lift-off, the total
force and each leg's share (docs/math.md section 8).

The curve is propagated again from the back stance's end state (``w`` at ``x_td``) with
:func:`planner.phase.double_support.propagate_double`, its time scaled to the recorded
duration (they agree to about 1e-9 s), and each sample time mapped to the path parameter as
the stance samples are (:func:`planner.results.trajectory._on_curve`'s method).
"""

from __future__ import annotations

import numpy as np

from ..model.dynamics import G
from ..phase.double_support import load_share, propagate_double


def sigma_of_x(path, x: float) -> float:
    """The path parameter (piece + s) at ``x`` [m]."""
    piece, s = path.locate(np.array([float(x)]))
    return float(piece[0] + s[0])


def double_support_curve(path, back, front, w_td: float, ds, profile: str):
    """The double-support curve of one step (:class:`~planner.phase.double_support.
    DoubleSupportCurves`, one row) from ``x_td`` (where ``w = w_td``) to ``x_lo``."""
    sig_td, sig_lo = sigma_of_x(path, ds.x_td), sigma_of_x(path, ds.x_lo)
    return propagate_double(path, np.asarray(back, float)[None], np.asarray(front, float)[None],
                            np.array([w_td]), np.array([sig_td]), np.array([sig_lo]), profile)


def leg_forces(state, back, front, x_td: float, x_lo: float, profile: str):
    """xd, zd, xdd, zdd and each leg's force per unit mass ``(fx_b, fz_b, fx_f, fz_f)`` at
    states ``x, z, dz, d2z, w`` of a double support: the front leg's share ``s(u)``, the pivot
    ``p = (1 - s) p_b + s p_f``, ``Λ = (g'' w + G)/D`` and ``F_i = λ_i (c - p_i)``."""
    x, z, dz, d2z, w = (np.asarray(state[k], float) for k in ("x", "z", "dz", "d2z", "w"))
    u = np.clip((x - x_td) / (x_lo - x_td), 0.0, 1.0)
    s = load_share(u, profile)
    bx, bz, fx, fz = float(back[0]), float(back[1]), float(front[0]), float(front[1])
    px, pz = (1 - s) * bx + s * fx, (1 - s) * bz + s * fz
    lam = (d2z * w + G) / (z - pz - (x - px) * dz)
    xd = np.sqrt(w)
    xdd = (x - px) * lam
    zdd = d2z * w + dz * xdd
    lb, lf = (1 - s) * lam, s * lam
    return xd, dz * xd, xdd, zdd, (lb * (x - bx), lb * (z - bz), lf * (x - fx), lf * (z - fz))
