"""Tracking gains of a leg-force controller: a time-varying LQR along the reference.

Why not PD alone. A stance leg of the plan's model pushes only along itself: the CoM's
acceleration is ``p'' = s (p - f) + g`` with ``f`` the foot and ``s >= 0`` the leg's force per
unit mass and length (``s = |F| / (m |p - f|)``), one input for two coordinates. PD on the
CoM error projected on the leg corrects the error along the leg only; the error across it is
the inverted pendulum's, unstable with the rate ``sqrt(g / h)`` (about 3 1/s): it grows from
stance to stance. Changing ``s`` moves the CoM along the leg, and the leg turns during the
stance, so the error across it is reachable over time: the time-varying linearisation along
the reference is controllable though no single instant is.

The gains. With ``e = (p - p_ref, v - v_ref)`` the linearisation about the reference is

    e' = A e + B ds,   A = [[0, I], [s_ref I, 0]],   B = [[0], [p_ref - f]]

(one column of ``B`` per foot in contact: two in double support, then the system is fully
actuated). Discretised on the reference's samples (explicit Euler, ``dt`` of the samples), the
Riccati recursion runs backward from the plan's end with the costs ``Q = diag(QP, QP, QV, QV)``
and ``R = RS`` per input (:data:`QP`, :data:`QV`, :data:`RS`, all per second) and gives
``ds = -K e`` at every sample. The controller commands ``s = s_ref - K e`` (clipped at 0: a
leg cannot pull) on each stance leg.
"""

from __future__ import annotations

import bisect

import numpy as np

from .reference import COLUMNS

#: Weights of the tracking cost: position error [1/(m^2 s)], velocity error [1/(m^2/s^2 s)],
#: and each leg's input ds [s^3] (ds in 1/s^2).
QP, QV, RS = 1.0e6, 1.0e3, 1.0


def reference_stiffness(table, columns, discrete) -> np.ndarray:
    """(samples, 2) the planned ``s`` of the first and second stance leg at each sample
    [1/s^2]: the planned force per unit mass projected on the unit vector from the foot to the
    CoM, over that distance (0 where a leg has no load)."""
    col = {name: i for i, name in enumerate(columns)}
    x, z = table[:, col["x"]], table[:, col["z"]]
    out = np.zeros((len(table), 2))
    for j, (fx, fz, px, pz) in enumerate((("fx1", "fz1", "foot_x", "foot_z"),
                                          ("fx2", "fz2", "foot2_x", "foot2_z"))):
        rx, rz = x - table[:, col[px]], z - table[:, col[pz]]
        r2 = rx * rx + rz * rz
        with np.errstate(invalid="ignore", divide="ignore"):
            s = (table[:, col[fx]] * rx + table[:, col[fz]] * rz) / r2
        used = discrete[:, j] >= 0 if j else np.ones(len(table), bool)
        out[:, j] = np.where(used & np.isfinite(s), np.maximum(s, 0.0), 0.0)
    return out


class Gains:
    """The LQR gains along a :class:`~planner.sim.reference.Reference` (module docstring).

    ``at(t)`` gives ``(K, s_ref)``: ``K`` (2, 4) the gains of the first and second stance leg
    on ``(ex, ez, exd, ezd)`` and ``s_ref`` (2,) their planned ``s``, of the sample at or
    before ``t``.
    """

    def __init__(self, reference, qp: float = QP, qv: float = QV, rs: float = RS) -> None:
        table, disc = reference.table, reference.discrete
        col = {name: i for i, name in enumerate(COLUMNS)}
        self.times = table[:, 0].tolist()
        self.s_ref = reference_stiffness(table, COLUMNS, disc)
        n = len(table)
        x, z = table[:, col["x"]], table[:, col["z"]]
        feet = ((table[:, col["foot_x"]], table[:, col["foot_z"]]),
                (table[:, col["foot2_x"]], table[:, col["foot2_z"]]))
        dts = np.diff(table[:, 0]).tolist()
        q = np.diag([qp, qp, qv, qv])
        gains = np.zeros((n, 2, 4))
        p = q.copy()
        s_all = (self.s_ref[:, 0] + self.s_ref[:, 1]).tolist()
        lever = [(x - feet[j][0], z - feet[j][1]) for j in (0, 1)]
        double = (disc[:, 1] >= 0).tolist()
        a = np.eye(4)
        b1 = np.zeros(4)
        for k in range(n - 2, -1, -1):
            dt = dts[k] if dts[k] > 0 else 1e-9
            a[0, 2] = a[1, 3] = dt
            a[2, 0] = a[3, 1] = dt * s_all[k]
            pa = p @ a
            if not double[k]:      # one input: the scalar form of the recursion
                b1[2], b1[3] = dt * lever[0][0][k], dt * lever[0][1][k]
                pb = p @ b1
                gain = (pb @ a) / (rs * dt + b1 @ pb)
                gains[k, 0, :] = gain
                p = q * dt + a.T @ (pa - np.outer(pb, gain))
            else:
                b = np.zeros((4, 2))
                for j in (0, 1):
                    b[2, j], b[3, j] = dt * lever[j][0][k], dt * lever[j][1][k]
                pb = p @ b
                gain = np.linalg.solve(rs * dt * np.eye(2) + b.T @ pb, pb.T @ a)
                gains[k] = gain
                p = q * dt + a.T @ (pa - pb @ gain)
            p = 0.5 * (p + p.T)
        gains[n - 1] = gains[n - 2] if n > 1 else 0.0
        self.gains = gains

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        i = min(max(bisect.bisect_right(self.times, t) - 1, 0), len(self.times) - 1)
        return self.gains[i], self.s_ref[i]
