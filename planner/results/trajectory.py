"""Controller-ready output: the plan's contact schedule and its CoM, force and swing-foot
trajectories sampled in time (:meth:`planner.Plan.trajectory`), and their export files.

Time starts at 0 at the apex over F0. Step ``k`` (1-based) stands on its back foot ``F[k-1]``
from the apex over it to its transition (``t_back`` seconds) and on its front foot ``F[k]`` from
the transition to the apex over it (``t_front``), so, with ``A_0 = 0``,

    ``T_k = A_{k-1} + t_back_k``  (the transition: ``F[k]`` touches down, ``F[k-1]`` lifts off)
    ``A_k = T_k + t_front_k``     (the apex over ``F[k]``)

and the plan lasts ``duration = A_n``. The single-contact model has one foot down at a time:
foothold ``k`` is in stance from ``T_k`` to ``T_{k+1}`` (:class:`Contact`); F0 from 0 (its apex:
the plan starts there) and the last foothold to ``duration`` (its apex: the plan ends there).

Inside each half-stance the time law is the phase curve's (docs/math.md section 3,
``t(x) = integral dx / xd``): the stance curve is propagated again with the exact method
(:func:`planner.phase.curves.propagate_exact`, panels refined until its end time and end state
agree to :data:`CURVE_TOL` between resolutions), and each sample time is mapped to the path
parameter by solving ``t(sigma) = tau`` on the Chebyshev panel holding it (Newton on the
panel's interpolant of ``t``, bracketed: converged to rounding). ``w = xd^2`` is interpolated
on the same panel, the path gives ``x, z, g', g''`` at that parameter, and eq. (6) the
accelerations. The half-stance's curve time is scaled to the plan's recorded ``t_back`` /
``t_front`` (they agree to about 1e-9 s), so that every apex and transition time is exactly
a sample with exactly the recorded state.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path

import numpy as np

from ..geometry.path import graph_derivatives
from ..model.dynamics import G
from ..phase.curves import PhaseCurves, propagate_exact
from ..phase.spectral import interpolate, panel, root
from .ds_samples import double_support_curve, leg_forces
from .io import atomic_target, write_atomic
from .swing import Swing, plan_swings

#: Default sampling step of :meth:`planner.Plan.trajectory` [s].
DEFAULT_DT = 0.005
#: Largest number of samples of one trajectory [-] (a smaller ``dt`` is refused): 1,000,000
#: samples are about 130 MB of arrays and 250 MB of CSV (a 1 kHz controller's 17 minutes).
MAX_SAMPLES = 1_000_000
#: Bytes of memory per sample: every array of a Trajectory, 16 of 8 bytes [B].
SAMPLE_BYTES = 8 * 16
#: The stance curves are refined (4 times the panels per path piece) until their end time [s]
#: and end velocity [m/s] agree to this between two resolutions (at most :data:`MAX_SUBDIVIDE`).
CURVE_TOL = 1e-12
MAX_SUBDIVIDE = 256
#: The export formats of :func:`write_trajectory`.
FORMATS = ("csv", "npz", "json")
#: The CSV columns, in order (SI units: s, m, m/s, m/s^2; ``stance`` an index).
COLUMNS = ("t", "x", "z", "xd", "zd", "xdd", "zdd", "stance", "foot_x", "foot_z", "fx", "fz",
           "swing_x", "swing_z", "stance2", "foot2_x", "foot2_z", "fx1", "fz1", "fx2", "fz2")
#: Every array of a :class:`Trajectory`, with its unit.
UNITS = {"t": "s", "x": "m", "z": "m", "xd": "m/s", "zd": "m/s", "xdd": "m/s^2",
         "zdd": "m/s^2", "stance": "index into footholds", "foot_x": "m", "foot_z": "m",
         "fx": "m/s^2 (force per unit mass)", "fz": "m/s^2 (force per unit mass)",
         "swing_x": "m", "swing_z": "m",
         "stance2": "index into footholds of the second foot down (-1: single support)",
         "foot2_x": "m", "foot2_z": "m",
         "fx1": "m/s^2 (the stance leg's force per unit mass)", "fz1": "m/s^2",
         "fx2": "m/s^2 (the second leg's force per unit mass; 0 in single support)",
         "fz2": "m/s^2",
         "step": "1-based step", "phase": "0 past apex, 1 to apex, 2 double support"}
_INTEGER = ("stance", "stance2", "step", "phase")
#: Version of the export files' layout (npz ``format_version``, JSON ``format_version``).
EXPORT_VERSION = "1"


class Phase(IntEnum):
    """Where a sample lies within its step (``Trajectory.phase``)."""

    PAST_APEX = 0   # from the apex over the back foot to the transition (stance on the back foot)
    TO_APEX = 1     # from the transition to the apex over the front foot (stance on the front)
    DOUBLE = 2      # both feet down: from the front foot's touchdown to the back one's lift-off


@dataclass(frozen=True)
class Contact:
    """One foothold's stance in the single-contact schedule [m, s from the apex over F0]."""

    foothold: int       # index in plan.footholds
    x: float
    z: float
    touchdown: float    # F0: 0, the plan's start (its apex)
    liftoff: float      # the last foothold: the plan's end (its apex)
    apex_time: float    # the CoM passes over it


def contact_schedule(first_foot, steps) -> tuple[Contact, ...]:
    """The contact schedule of F0 and the steps' front feet (module docstring), from the steps'
    ``t_back`` and ``t_front``."""
    apex, touch, lift, feet = [0.0], [0.0], [], [np.asarray(first_foot, float)]
    for s in steps:
        t_tr = apex[-1] + float(s.transition.t_back)
        ds = getattr(s, "double_support", None)
        # with a double support the front foot lands at t_td, before the back one lifts
        touch.append(t_tr if ds is None else apex[-1] + float(ds.t_td))
        lift.append(t_tr)
        apex.append(t_tr + float(s.transition.t_front))
        feet.append(np.asarray(s.front, float))
    lift.append(apex[-1])
    return tuple(Contact(k, float(f[0]), float(f[1]), touch[k], lift[k], apex[k])
                 for k, f in enumerate(feet))


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A plan sampled in time (:func:`plan_trajectory`); every array has one entry per sample.

    ``t`` [s] from the apex over F0, increasing, holding every apex and transition time;
    ``x, z, xd, zd, xdd, zdd`` the CoM [m, m/s, m/s^2]; ``stance`` the index (in
    ``plan.footholds``) of the stance foot, at ``foot_x, foot_z`` [m]; ``fx, fz`` the ground
    reaction force per unit mass [m/s^2], ``(xdd, zdd + G)``; ``swing_x, swing_z`` [m] the
    swing foot (:mod:`planner.results.swing`), NaN where no foot swings (during F0's stance,
    before the first transition, and after the last transition) or without a problem (no
    terrain); ``step`` the 1-based step and ``phase`` the :class:`Phase` of each sample.
    In a double support ``stance`` is the back foot and ``stance2`` (-1 in single support) the
    front one, at ``foot2_x, foot2_z`` (NaN in single support); ``fx1, fz1`` and ``fx2, fz2``
    are each leg's force (along its leg, pushing), summing to ``fx, fz``; the second leg's is
    0 in single support.

    At a transition time the sample belongs to the stance that begins there (the front foot's:
    the accelerations and force jump there, the state does not), and so does the swing foot
    (the one lifting off, except at the last transition, where the last swing lands); the last
    sample, at ``duration``, belongs to the last step.
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    xd: np.ndarray
    zd: np.ndarray
    xdd: np.ndarray
    zdd: np.ndarray
    stance: np.ndarray
    foot_x: np.ndarray
    foot_z: np.ndarray
    fx: np.ndarray
    fz: np.ndarray
    swing_x: np.ndarray
    swing_z: np.ndarray
    stance2: np.ndarray
    foot2_x: np.ndarray
    foot2_z: np.ndarray
    fx1: np.ndarray
    fz1: np.ndarray
    fx2: np.ndarray
    fz2: np.ndarray
    step: np.ndarray
    phase: np.ndarray
    contacts: tuple[Contact, ...] = ()
    swings: tuple[Swing, ...] = field(default=(), repr=False)

    def __post_init__(self) -> None:
        for name in UNITS:
            arr = np.array(getattr(self, name), dtype=int if name in _INTEGER else float)
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """[s] from the apex over F0 to the apex over the last foothold."""
        return float(self.contacts[-1].apex_time) if self.contacts else float(self.t[-1])

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array by name (:data:`UNITS`: the CSV columns, then ``step`` and ``phase``)."""
        return {name: getattr(self, name) for name in UNITS}


# -- the time law ---------------------------------------------------------------------------------

def _stance_curve(path, foot, v: float, x_to: float) -> PhaseCurves:
    """The exact phase curve from ``foot`` to ``x_to``, refined until converged."""
    def end_state(c: PhaseCurves) -> np.ndarray:
        return np.array([c.t[0, -1], c.w[0, -1]], float)

    sub = 1
    curve = propagate_exact(path, foot[None], v, x_to, subdivide=sub)
    while sub < MAX_SUBDIVIDE:
        sub *= 4
        finer = propagate_exact(path, foot[None], v, x_to, subdivide=sub)
        diff = np.abs(end_state(finer) - end_state(curve))
        curve = finer
        if bool(np.all(diff <= CURVE_TOL * np.maximum(1.0, np.abs(end_state(finer))))):
            break
    if not bool(curve.valid.all()):
        raise ValueError(f"the stance curve on the foot ({foot[0]:.6g}, {foot[1]:.6g}) m is not "
                         "valid up to its transition: the plan's record does not hold")
    return curve


def _on_curve(path, curve: PhaseCurves, elapsed: np.ndarray) -> dict[str, np.ndarray]:
    """The state at times ``elapsed`` [s] from the apex (>= 0, outward along ``curve``)."""
    P, n = curve.panel_shape
    pan = panel(n)
    t_abs = np.abs(curve.t[0]).reshape(P, n)
    sig = curve.sigma[0].reshape(P, n)
    w_nodes = curve.w[0].reshape(P, n)
    widths = curve.widths[0]
    used = np.flatnonzero(widths != 0)
    ends = t_abs[used, -1]
    j = used[np.clip(np.searchsorted(ends, elapsed, side="left"), 0, len(used) - 1)]
    target = np.clip(elapsed, t_abs[j, 0], t_abs[j, -1])
    lo, hi = -np.ones(len(j)), np.ones(len(j))
    local = np.clip(root(t_abs[j] - target[:, None], lo, hi, pan), -1.0, 1.0)
    sigma = sig[j, 0] + 0.5 * (local + 1.0) * widths[j]
    piece = np.clip(np.floor(0.5 * (sig[j, 0] + sig[j, -1])), 0, path.n_segments - 1).astype(int)
    s = np.clip(sigma - piece, 0.0, 1.0)
    x = path.point(piece, s)[..., 0]
    z, dz, d2z = graph_derivatives(path.coeffs[piece], s)
    w = interpolate(w_nodes[j], local, pan)
    return {"x": x, "z": z, "dz": dz, "d2z": d2z, "w": w}


def _accelerations(state, foot) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """xd, zd, xdd, zdd from x, z, g', g'', w under ``foot`` (eq. 6)."""
    px, pz = float(foot[0]), float(foot[1])
    x, z, dz, d2z, w = (state[k] for k in ("x", "z", "dz", "d2z", "w"))
    xd = np.sqrt(w) if "xd" not in state else state["xd"]
    zd = dz * xd if "zd" not in state else state["zd"]
    xdd = (x - px) * (d2z * w + G) / (z - pz - (x - px) * dz)
    return xd, zd, xdd, d2z * w + dz * xdd


def sample_times(contacts, dt: float) -> np.ndarray:
    """A uniform grid of step ``dt`` [s] from 0 merged with every apex and transition time
    (uniform samples closer than 1e-9 dt to one of those are dropped)."""
    duration = float(contacts[-1].apex_time)
    events = np.unique(np.array([0.0, duration] + [c.apex_time for c in contacts] +
                                [c.touchdown for c in contacts[1:]] +
                                [c.liftoff for c in contacts[:-1]], float))
    grid = dt * np.arange(int(math.floor(duration / dt)) + 1)
    grid = grid[grid < duration]
    near = np.abs(grid[:, None] - events[None, :]).min(axis=1) <= 1e-9 * dt if grid.size else \
        np.zeros(0, bool)
    return np.union1d(grid[~near], events)


def plan_trajectory(plan, dt: float = DEFAULT_DT) -> Trajectory:
    """The plan sampled every ``dt`` seconds, and at every apex and transition time
    (:class:`Trajectory`, module docstring).

    Raises ``ValueError`` when ``dt`` is not a positive number of seconds or would give more
    than :data:`MAX_SAMPLES` samples.
    """
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) \
            or not dt > 0:
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    contacts = contact_schedule(plan.first_foot, plan.steps)
    duration = float(contacts[-1].apex_time)
    if duration / dt > MAX_SAMPLES:
        raise ValueError(f"dt {dt:g} s gives {duration / dt:.3g} samples over {duration:.4g} s "
                         f"(about {duration / dt * SAMPLE_BYTES / 1e9:.2g} GB of arrays), more "
                         f"than the {MAX_SAMPLES} a trajectory may hold; use a dt of at least "
                         f"{duration / MAX_SAMPLES:.2g} s")
    path, steps = plan.path, plan.steps
    t = sample_times(contacts, float(dt))
    m = len(t)
    out = {k: np.full(m, np.nan) for k in ("x", "z", "xd", "zd", "xdd", "zdd", "foot_x",
                                            "foot_z", "foot2_x", "foot2_z", "fx2", "fz2")}
    stance, stance2 = np.zeros(m, int), np.full(m, -1)
    profile = "smoothstep" if plan.problem is None else plan.problem.gait.double_support_profile
    step = np.zeros(m, int)
    phase = np.zeros(m, int)
    feet = plan.footholds

    def put(mask, state, foot, k_stance, k_step, ph):
        xd, zd, xdd, zdd = _accelerations(state, foot)
        for name, v in (("x", state["x"]), ("z", state["z"]), ("xd", xd), ("zd", zd),
                        ("xdd", xdd), ("zdd", zdd)):
            out[name][mask] = v
        out["foot_x"][mask], out["foot_z"][mask] = foot[0], foot[1]
        stance[mask], step[mask], phase[mask] = k_stance, k_step, ph

    def exact(x, xd, foot, left: bool = False):
        """The state at a recorded (x, xd) under ``foot`` (``left``: the piece before a joint)."""
        at = np.nextafter(x, -np.inf) if left and np.any(np.isin(x, path.x_breaks)) else x
        g, dz, d2z = (np.atleast_1d(np.asarray(v, float)) for v in path.derivatives(at))
        return {"x": np.atleast_1d(float(x)), "z": g, "dz": dz, "d2z": d2z,
                "w": np.atleast_1d(float(xd)) ** 2, "xd": np.atleast_1d(float(xd))}

    for k, s in enumerate(steps):
        back, front = feet[k], feet[k + 1]
        tr, ds = s.transition, s.double_support
        a0, t_tr, a1 = contacts[k].apex_time, contacts[k].liftoff, contacts[k + 1].apex_time
        t_td = contacts[k + 1].touchdown          # t_tr without a double support
        last = k == len(steps) - 1
        first_half = (t >= a0) & (t < t_td)
        second_half = (t >= t_tr) & ((t <= a1) if last else (t < a1))
        x_td = float(tr.x) if ds is None else float(ds.x_td)
        w_td = None
        for mask, foot, v, k_stance, ph, sign, x_to in (
                (first_half, back, s.v_back, k, Phase.PAST_APEX, 1.0, x_td),
                (second_half, front, s.v_front, k + 1, Phase.TO_APEX, -1.0, float(tr.x))):
            if not mask.any() and not (sign > 0 and ds is not None):
                continue
            curve = _stance_curve(path, np.asarray(foot, float), float(v), x_to)
            if sign > 0:
                w_td = float(curve.w[0, -1])
            if not mask.any():
                continue
            # the touchdown's time from the contact schedule, as plan.json holds it (the
            # step's own t_td read back from the plan's start differs from it by a rounding)
            recorded = float((tr.t_back if ds is None else t_td - a0) if sign > 0
                             else tr.t_front)
            scale = abs(float(curve.t[0, -1])) / recorded
            elapsed = (t[mask] - a0) if sign > 0 else (a1 - t[mask])
            put(mask, _on_curve(path, curve, elapsed * scale), foot, k_stance, k + 1, int(ph))
        both = (t >= t_td) & (t < t_tr)
        if ds is not None and both.any():
            dcurve = double_support_curve(path, back, front, w_td, ds, profile)
            scale = float(dcurve.duration[0]) / (t_tr - t_td)
            state = _on_curve(path, dcurve.curve, (t[both] - t_td) * scale)
            xd, zd, xdd, zdd, legs = leg_forces(state, back, front, ds.x_td, ds.x_lo, profile)
            for name, v in (("x", state["x"]), ("z", state["z"]), ("xd", xd), ("zd", zd),
                            ("xdd", xdd), ("zdd", zdd), ("fx2", legs[2]), ("fz2", legs[3])):
                out[name][both] = v
            out["foot_x"][both], out["foot_z"][both] = back[0], back[1]
            out["foot2_x"][both], out["foot2_z"][both] = front[0], front[1]
            stance[both], stance2[both], step[both] = k, k + 1, k + 1
            phase[both] = int(Phase.DOUBLE)
        # the recorded states, exactly, at the apex over the back foot and at the transition
        i0 = np.flatnonzero(t == a0)
        put(i0, exact(float(back[0]), float(s.v_back), back), back, k, k + 1, int(Phase.PAST_APEX))
        i_tr = np.flatnonzero(t == t_tr)
        state = exact(float(tr.x), float(tr.xdot), front)
        state["z"], state["zd"] = np.atleast_1d(float(tr.z)), np.atleast_1d(float(tr.zdot))
        put(i_tr, state, front, k + 1, k + 1, int(Phase.TO_APEX))
        if last:
            i1 = np.flatnonzero(t == a1)
            put(i1, exact(float(front[0]), float(s.v_front), front, left=True), front, k + 1,
                k + 1, int(Phase.TO_APEX))
    if not steps:       # F0 alone: its apex
        put(np.array([0]), exact(float(feet[0][0]), float(plan.apex_velocity), feet[0]),
            feet[0], 0, 0, int(Phase.PAST_APEX))
    swings = trajectory_swings(plan)
    sx, sz = np.full(m, np.nan), np.full(m, np.nan)
    for sw in swings:                 # later swings overwrite at a shared instant: right-continuous
        inside = (t >= sw.t0) & (t <= sw.t1)
        sx[inside], sz[inside] = sw.position(t[inside])
    fx, fz = out["xdd"], out["zdd"] + G
    single = stance2 < 0
    fx2, fz2 = np.where(single, 0.0, out["fx2"]), np.where(single, 0.0, out["fz2"])
    return Trajectory(t, out["x"], out["z"], out["xd"], out["zd"], out["xdd"], out["zdd"],
                      stance, out["foot_x"], out["foot_z"], fx, fz, sx, sz, stance2,
                      out["foot2_x"], out["foot2_z"], fx - fx2, fz - fz2, fx2, fz2,
                      step, phase, tuple(contacts), swings)


def trajectory_swings(plan) -> tuple[Swing, ...]:
    """The plan's swings (:func:`planner.results.swing.plan_swings`), or none without a problem
    (no terrain to clear)."""
    if plan.problem is None or len(plan.steps) < 2:
        return ()
    ds = [s.double_support for s in plan.steps]
    x_lo = [s.transition.x for s in plan.steps]
    x_td = [s.transition.x if d is None else d.x_td for s, d in zip(plan.steps, ds)]
    return plan_swings(plan.footholds, contact_schedule(plan.first_foot, plan.steps),
                       x_lo, plan.problem.terrain, plan.path,
                       plan.problem.robot.swing_clearance, touchdowns_x=x_td)


# -- export files -----------------------------------------------------------------------------------

def contacts_to_list(contacts) -> list[dict]:
    """The plan.json ``contacts`` mappings."""
    return [{"foothold": int(c.foothold), "x": float(c.x), "z": float(c.z),
             "touchdown": float(c.touchdown), "liftoff": float(c.liftoff),
             "apex_time": float(c.apex_time)} for c in contacts]


def contacts_from_list(items) -> tuple[Contact, ...]:
    return tuple(Contact(int(c["foothold"]), float(c["x"]), float(c["z"]), float(c["touchdown"]),
                         float(c["liftoff"]), float(c["apex_time"])) for c in items)


def _csv_text(traj: Trajectory) -> str:
    cols = [getattr(traj, name) for name in COLUMNS]
    lines = [",".join(COLUMNS)]
    for i in range(len(traj)):
        lines.append(",".join(str(int(c[i])) if name in _INTEGER else repr(float(c[i]))
                              for name, c in zip(COLUMNS, cols)))
    return "\n".join(lines) + "\n"


def _json_text(traj: Trajectory, meta: dict) -> str:
    def column(name):
        arr = getattr(traj, name)
        if name in _INTEGER:
            return [int(v) for v in arr]
        return [float(v) if math.isfinite(v) else None for v in arr]
    doc = {**meta, "format_version": EXPORT_VERSION, "units": UNITS,
           "duration": traj.duration, "contacts": contacts_to_list(traj.contacts),
           "columns": {name: column(name) for name in UNITS}}
    return json.dumps(doc, allow_nan=False) + "\n"


def write_trajectory(traj: Trajectory, path: str | os.PathLike, fmt: str,
                     meta: dict | None = None) -> Path:
    """Write ``traj`` as ``fmt`` (csv, npz or json) to ``path``, whole or not at all.

    CSV: the :data:`COLUMNS` with a header line, one row per sample, NaN as ``nan``, floats
    with 17 significant digits (they read back exactly). NPZ: every array of
    :data:`UNITS`, the contacts as ``contact_<field>`` arrays, ``duration`` and
    ``format_version``. JSON: ``columns`` (NaN as null), ``units``, ``contacts``,
    ``duration`` and ``format_version``; ``meta`` (e.g. the plan's problem and version) is
    added to the JSON and NPZ files.
    """
    meta = dict(meta or {})
    path = Path(path)
    if fmt == "csv":
        return write_atomic(path, _csv_text(traj))
    if fmt == "json":
        return write_atomic(path, _json_text(traj, meta))
    if fmt == "npz":
        arrays = dict(traj.arrays())
        for key in ("foothold", "x", "z", "touchdown", "liftoff", "apex_time"):
            kind = int if key == "foothold" else float
            arrays[f"contact_{key}"] = np.array([getattr(c, key) for c in traj.contacts], kind)
        arrays["duration"] = np.array(traj.duration)
        arrays["format_version"] = np.array(EXPORT_VERSION)
        for k, v in meta.items():
            arrays[f"meta_{k}"] = np.array(str(v))
        with atomic_target(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **arrays)
                fh.flush()
                os.fsync(fh.fileno())
        return path
    raise ValueError(f"unknown export format {fmt!r}; use one of {', '.join(FORMATS)}")


def read_trajectory(path: str | os.PathLike, fmt: str | None = None) -> dict:
    """Read an export file back: ``{name: array}`` for every array it holds, plus
    ``contacts`` (a tuple of :class:`Contact`, npz and json) and ``duration`` (npz, json).
    ``fmt`` defaults to the file's suffix."""
    path = Path(path)
    fmt = fmt or path.suffix.lstrip(".").lower()
    if fmt == "csv":
        data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
        data = np.atleast_1d(data)
        return {name: (data[name].astype(int) if name in _INTEGER else np.asarray(data[name]))
                for name in data.dtype.names}
    if fmt == "json":
        doc = json.loads(path.read_text(encoding="utf-8"))
        out = {name: np.array([np.nan if v is None else v for v in values],
                              int if name in _INTEGER else float)
               for name, values in doc["columns"].items()}
        out["contacts"] = contacts_from_list(doc["contacts"])
        out["duration"] = float(doc["duration"])
        return out
    if fmt == "npz":
        with np.load(path, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files if k in UNITS}
            cols = {k[len("contact_"):]: data[k] for k in data.files if k.startswith("contact_")}
            out["contacts"] = tuple(
                Contact(int(f), float(x), float(z), float(a), float(b), float(c))
                for f, x, z, a, b, c in zip(cols["foothold"], cols["x"], cols["z"],
                                            cols["touchdown"], cols["liftoff"],
                                            cols["apex_time"]))
            out["duration"] = float(data["duration"])
        return out
    raise ValueError(f"unknown export format {fmt!r}; use one of {', '.join(FORMATS)}")
