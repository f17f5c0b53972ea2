r"""The minimum-length CoM path through the waypoints, inside the corridor (docs/math.md section 2).

The path runs from ``start`` through every waypoint; the segment between consecutive points is
the OGH/COH curve :func:`~planner.geometry.ogh.hermite_curve` with the points' headings, so the
path is G1 at the waypoints. Free waypoint heights are chosen inside the CoM corridor

.. math:: \mathrm{terrain}(x) + c_{min} \le z \le \mathrm{terrain}(x) + c_{max}

to minimise the total arc length, in two ways:

``family`` (the paper's, :mod:`planner.compath.family`)
    every free height sampled at ``z_samples`` values across its corridor interval, the
    shortest feasible combination found exactly by dynamic programming.
``nlp`` (:mod:`planner.compath.nlp`)
    one Ipopt problem over the continuous free heights, warm-started from the family optimum;
    its result is re-checked exactly and kept only if it is feasible and not longer.

Feasibility is exact rather than sampled (:mod:`planner.compath.corridor`); the points and
their corridor intervals are :mod:`planner.compath.chain`'s. Heights and lengths are in metres,
angles in radians.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ..geometry.ogh import Curve
from ..geometry.path import ComPath
# the bound of com_path.max_d2z is the model's; kept importable from here as well
from ..model.dynamics import AUTO_D2Z_FRACTION, d2z_bound  # noqa: F401
from ..geometry.bridge import corridor_ground
from .chain import build_chain, curves_at
from .corridor import CORRIDOR_TOL, corridor_margin, min_dx_ds
from .family import Family, family_optimum


@dataclass(frozen=True, eq=False)
class PathPlan:
    """The planned CoM path and how it was found.

    Attributes
    ----------
    path
        The chosen path (all pieces in order).
    curves
        The OGH/COH curve of each segment.
    waypoint_z
        Chosen height of every waypoint [m], in the order of ``com_path.waypoints`` (the start's
        height is given).
    family_length
        Total length of the family optimum [m].
    family_z
        The family optimum's waypoint heights [m].
    nlp_length
        Total length of the NLP solution [m] (after its exact re-check), None if not run.
    method_used
        ``"family"`` or ``"nlp"``: whose path is returned.
    nlp_status
        Ipopt's return status, ``"Not_Run"``, or why the NLP result was not kept.
    seconds
        Wall time [s]: ``total``, ``family`` and ``nlp``.
    family
        Every sampled segment candidate (accepted or not, with the reason), for plotting: a
        sequence of :class:`~planner.compath.family.FamilyMember`, kept as arrays and made
        when read.
    corridor
        ``(c_min, c_max)`` [m] the path was planned in.
    nlp_info
        Ipopt solves, iterations and build/solve seconds, when the NLP ran.
    """

    path: ComPath
    curves: tuple[Curve, ...]
    waypoint_z: tuple[float, ...]
    family_length: float
    family_z: tuple[float, ...]
    nlp_length: float | None
    method_used: str
    nlp_status: str
    seconds: dict = field(default_factory=dict)
    family: Family = field(default_factory=Family)
    corridor: tuple[float, float] = (0.0, 0.0)
    nlp_info: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Length of the returned path [m]."""
        return self.path.length

    def verify(self, terrain) -> dict:
        """Exact certificate: smallest corridor margin [m] and smallest ``X'(s)``."""
        margin, where = corridor_margin(self.path, corridor_ground(terrain), *self.corridor)
        dx = min_dx_ds(self.path)
        return {"ok": bool(margin >= -CORRIDOR_TOL and dx > 0), "corridor_margin": margin,
                "corridor_margin_x": where, "min_dx_ds": dx}


def plan_com_path(terrain, robot, com_path_spec, method: str = "nlp", samples_per_piece: int = 16,
                  z_samples: int | None = None, max_iter: int = 200, *,
                  gait=None) -> PathPlan:
    """Plan the minimum-length CoM path through the waypoints inside the corridor.

    Parameters
    ----------
    terrain
        A :class:`~planner.geometry.terrain.TerrainModel` (its ``height``, ``height_casadi``,
        ``vertices_x``, ``x_range`` and ``pieces_in``).
    robot
        Provides ``com_offset = (c_min, c_max)`` [m].
    com_path_spec
        ``start`` (with z), ``waypoints`` (z fixed or None), ``z_samples`` and ``max_d2z``
        [1/m]: the largest ``|d2z/dx2|`` allowed (None: no bound; ``"auto"``: from ``gait``,
        see :func:`d2z_bound`).
    method
        ``"family"`` (sampled heights only) or ``"nlp"`` (family, then Ipopt).
    samples_per_piece
        Corridor samples per curve piece in the NLP [-] (terrain vertices are constrained
        exactly on top of these).
    z_samples
        Heights sampled per free waypoint; default ``com_path_spec.z_samples``.
    max_iter
        Ipopt iteration limit [-].
    gait
        The problem's gait (its largest apex velocity), needed when ``max_d2z`` is ``"auto"``.

    Returns
    -------
    PathPlan

    Raises
    ------
    InfeasibleError
        No sampled combination fits; the message names the waypoint (index and x) and by how
        much the best candidate misses the corridor, or, when candidates fit the corridor but
        bend more than ``max_d2z``, says to raise ``com_path.max_d2z``.
    """
    if method not in ("family", "nlp"):
        raise ValueError(f"method must be 'family' or 'nlp', got {method!r}")
    t0 = time.perf_counter()
    c_min, c_max = (float(v) for v in robot.com_offset)
    terrain = corridor_ground(terrain)   # over a hole: the rims' line (geometry.bridge)
    chain = build_chain(terrain, robot, com_path_spec)
    n_z = int(z_samples if z_samples is not None else com_path_spec.z_samples)
    max_d2z = d2z_bound(com_path_spec.max_d2z, gait)
    z_fam, len_fam, members = family_optimum(chain, terrain, c_min, c_max, n_z, max_d2z)
    t1 = time.perf_counter()
    z, method_used, status, len_nlp, nlp_info = z_fam, "family", "Not_Run", None, {}
    level = len_fam <= (chain.x[-1] - chain.x[0]) * (1.0 + 1e-12)
    if method == "nlp" and chain.free and level:
        status = "Not_Run: the family optimum is level and straight, the shortest possible path"
    elif method == "nlp" and chain.free:
        from .nlp import solve_path_nlp     # CasADi: loaded with the path NLP
        out = solve_path_nlp(chain, terrain, c_min, c_max, z_fam, samples_per_piece, max_iter,
                             max_d2z=max_d2z)
        z_nlp, status, len_nlp = out.z, out.status, out.length
        nlp_info = {"solves": out.solves, "iterations": out.iterations,
                    "build_seconds": out.build_seconds, "solve_seconds": out.solve_seconds}
        if z_nlp is not None and len_nlp <= len_fam + 1e-12:
            z, method_used = z_nlp, "nlp"
        elif z_nlp is not None:
            status = f"{status}; longer than the family optimum, not kept"
    elif method == "nlp":
        status = "Not_Run: no free waypoint height"
    t2 = time.perf_counter()
    curves = tuple(curves_at(chain, z))
    path = ComPath(tuple(seg for c in curves for seg in c.segments))
    return PathPlan(path, curves, tuple(z[1:]), len_fam, tuple(z_fam[1:]), len_nlp, method_used,
                    status, {"total": t2 - t0, "family": t1 - t0, "nlp": t2 - t1},
                    members, (c_min, c_max), nlp_info)
