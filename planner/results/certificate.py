"""A plan's certificate: the point-mass dynamics re-integrated in time, and every limit re-measured.

The check is independent of the phase-space code that produced the plan. From the apex over F0
with the planned apex velocity, the state ``(x, xd)`` is integrated in time (scipy's DOP853) under
each foot in turn, with the CoM on the path ``z = g(x)``:

.. math:: \\ddot x = \\frac{(x - p_x)(g''(x)\\,\\dot x^2 + G)}{g(x) - p_z - (x - p_x)\\,g'(x)}

switching support where the plan says (an event at each planned transition x), on through every
step to the apex over the last foothold. The integrated trajectory is then compared with the plan
(transition states, apex velocities, times) and with eq. (5) itself, the vertical acceleration
being differentiated numerically from ``z = g(x(t))``; the limits (corridor, footholds, step
window, contact force, leg length) are measured on dense samples.

The result is a JSON-ready mapping ``{"ok": bool, "checks": {name: {...}}, ...}``; each check has
its ``value``, ``tolerance`` (the bound the value is held to), ``sense`` (``"<="``, ``">="``, ...),
``ok`` and ``enforced`` (whether it counts towards ``ok``; some are only reported, such as the
leg length when the spec sets none).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ..model.dynamics import G
from ..model.limits import Candidates, Stance

#: Relative tolerance of the time integration [-]; DOP853 is accurate to about this.
INTEGRATION_RTOL = 1e-11
#: Absolute tolerance of the time integration [m, m/s].
INTEGRATION_ATOL = 1e-12
#: Largest |xdd - (x - p_x)(zdd + G)/(z - p_z)| [m/s^2] on the integrated trajectory: 1e-5 of G.
DYNAMICS_RESIDUAL_TOL = 1e-5 * G
#: Integrated CoM at a switch vs the planned transition point (x, z) [m].
POSITION_TOL = 1e-8
#: Integrated vs planned velocity [m/s]: transition (xdot, zdot) and the apex over each foothold.
VELOCITY_TOL = 1e-6
#: Integrated vs planned time from an apex to a transition, or from a transition to an apex [s].
TIME_TOL = 1e-6
#: How far the path may dip outside the CoM corridor [m] (rounding only).
CORRIDOR_TOL = 1e-9
#: How far a foothold may lie off the terrain, or outside the step window [m] (rounding only).
GEOMETRY_TOL = 1e-9
#: Mismatch allowed between consecutive steps' shared foothold and apex velocity [m, m/s].
CHAIN_TOL = 1e-12
#: Largest turn of the tangent direction at a path joint [rad] (the path must be G1).
TANGENT_TOL = 1e-6
#: Slack on the contact limits measured between the planner's nodes: normal force [m/s^2],
#: friction use [-] and leg length [m]. The planner enforces them at discrete nodes only.
FORCE_TOL = 1e-6
FRICTION_TOL = 1e-6
LEG_TOL = 1e-6

_FD_STEP = 1e-3           # [s] largest step of the 5-point second differences
_FD_MIN_INTERVAL = 1e-3   # [s] integrator steps shorter than this are not differenced
_FD_MIN_LEG = 2e-4        # [s] shorter legs (a sliver before a path joint) are not differenced
_FD_FRACTIONS = (0.25, 0.5, 0.75)  # where, inside each integrator step, residuals are taken


# -- the path as a graph z = g(x), one piece at a time ---------------------------------------
class _PieceGraph:
    """g, g', g'' of one Hermite piece at scalar x, by a safeguarded Newton solve of X(s) = x."""

    def __init__(self, coeffs: np.ndarray) -> None:
        (self.x0, self.x1, self.x2, self.x3), (self.z0, self.z1, self.z2, self.z3) = (
            [float(v) for v in coeffs[:, 0]], [float(v) for v in coeffs[:, 1]])
        self.s = 0.5

    def __call__(self, x: float) -> tuple[float, float, float]:
        a0, a1, a2, a3 = self.x0 - x, self.x1, self.x2, self.x3
        lo, hi, s = 0.0, 1.0, self.s
        for _ in range(100):
            f = a0 + s * (a1 + s * (a2 + s * a3))
            if f < 0.0:
                lo = s
            else:
                hi = s
            df = a1 + s * (2.0 * a2 + 3.0 * s * a3)
            s_new = s - f / df if df > 0.0 else 0.5 * (lo + hi)
            if not lo <= s_new <= hi:
                s_new = 0.5 * (lo + hi)
            if abs(s_new - s) <= 1e-15:
                s = s_new
                break
            s = s_new
        self.s = s
        xs = a1 + s * (2.0 * a2 + 3.0 * s * a3)
        xss = 2.0 * a2 + 6.0 * s * a3
        z = self.z0 + s * (self.z1 + s * (self.z2 + s * self.z3))
        zs = self.z1 + s * (2.0 * self.z2 + 3.0 * s * self.z3)
        zss = 2.0 * self.z2 + 6.0 * s * self.z3
        return z, zs / xs, (zss * xs - zs * xss) / xs**3


def _second_difference(f: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Fourth-order 5-point second derivative; ``f`` has shape (m, 5) at t + (-2..2) h."""
    return (-f[:, 0] + 16 * f[:, 1] - 30 * f[:, 2] + 16 * f[:, 3] - f[:, 4]) / (12 * h**2)


# -- integration ---------------------------------------------------------------------------
class _Trajectory:
    """The time integration through every stance, with the state recorded at each stop."""

    def __init__(self, path, rtol: float, atol: float) -> None:
        self.path, self.rtol, self.atol = path, rtol, atol
        self.breaks = np.asarray(path.x_breaks, float)
        self.t, self.y = 0.0, None
        self.evaluations = 0
        self.residual = 0.0
        self.residual_samples = 0
        self.failure = ""
        self.samples: list[tuple[int, np.ndarray, np.ndarray]] = []   # (stance, t, y)

    def _piece(self, xa: float, xb: float) -> int:
        k = int(np.searchsorted(self.breaks, 0.5 * (xa + xb), side="right") - 1)
        return min(max(k, 0), self.path.n_segments - 1)

    def run_to(self, stance: int, foot: np.ndarray, x_stop: float) -> bool:
        """Integrate under ``foot`` until x reaches ``x_stop``, restarting at every path joint."""
        px, pz = float(foot[0]), float(foot[1])
        x_now = float(self.y[0])
        stops = [float(b) for b in self.breaks[1:-1] if x_now < b < x_stop] + [x_stop]
        for xb in stops:
            if xb - float(self.y[0]) <= 1e-15:
                continue
            if not self._leg(stance, px, pz, xb):
                return False
        return True

    def _leg(self, stance: int, px: float, pz: float, xb: float) -> bool:
        xa, xda = float(self.y[0]), float(self.y[1])
        graph = _PieceGraph(self.path.coeffs[self._piece(xa, xb)])

        def rhs(_t, y):
            x, xd = y
            g, dg, d2g = graph(x)
            return [xd, (x - px) * (d2g * xd * xd + G) / (g - pz - (x - px) * dg)]

        def reach(_t, y):
            return y[0] - xb

        def stall(_t, y):
            return y[1]

        reach.terminal, reach.direction = True, 1.0
        stall.terminal, stall.direction = True, -1.0
        span = 100.0 * (1.0 + (xb - xa) / max(xda, 1e-3))   # [s] generous: an event ends it
        sol = solve_ivp(rhs, (self.t, self.t + span), [xa, xda], method="DOP853", rtol=self.rtol,
                        atol=self.atol, events=(reach, stall), dense_output=True)
        self.evaluations += int(sol.nfev)
        if sol.status != 1 or len(sol.t_events[0]) == 0:
            why = ("the CoM stopped (xd = 0)" if len(sol.t_events[1]) else
                   f"not reached in {span:.3g} s" if sol.status == 0 else sol.message)
            self.failure = (f"stance {stance} on foot ({px:.4f}, {pz:.4f}) m did not reach "
                            f"x={xb:.6f} m: {why}")
            return False
        t_end = float(sol.t_events[0][0])
        self._measure(stance, sol, px, pz)
        self.t, self.y = t_end, np.array(sol.y_events[0][0], float)
        return True

    def _measure(self, stance: int, sol, px: float, pz: float) -> None:
        """Residual of eq. (5) by numerical differentiation of the dense output; keep samples."""
        ts = np.asarray(sol.t, float)
        a, b = ts[:-1], ts[1:]
        width = b - a
        keep = width >= _FD_MIN_INTERVAL
        if not np.any(keep):    # a short leg: difference it as one interval, if not too short
            a, width = ts[:1], ts[-1:] - ts[:1]
            keep = width >= _FD_MIN_LEG
        a, width = a[keep], width[keep]
        self.residual_samples += int(a.size * len(_FD_FRACTIONS))
        frac = np.asarray(_FD_FRACTIONS)
        centres = (a[:, None] + frac[None, :] * width[:, None]).ravel()
        if centres.size:
            h = np.repeat(np.minimum(_FD_STEP, width / 10.0), len(frac))
            stencil = centres[:, None] + h[:, None] * np.arange(-2, 3)[None, :]
            x = sol.sol(stencil.ravel())[0].reshape(stencil.shape)
            z = np.asarray(self.path.height(x.ravel())).reshape(x.shape)
            xdd = _second_difference(x, h)
            zdd = _second_difference(z, h)
            res = np.abs(xdd - (x[:, 2] - px) * (zdd + G) / (z[:, 2] - pz))
            self.residual = max(self.residual, float(res.max()))
        t_all = np.concatenate([ts, centres])
        self.samples.append((stance, t_all, sol.sol(t_all)))


# -- the checks -----------------------------------------------------------------------------
_SENSES = {"<=": lambda v, t: v <= t, "<": lambda v, t: v < t,
           ">=": lambda v, t: v >= t, ">": lambda v, t: v > t}


def _check(value, tolerance, sense: str = "<=", enforced: bool = True) -> dict[str, Any]:
    """One entry of ``checks``: ``ok`` iff ``value`` is on the right side of ``tolerance``."""
    if value is None or tolerance is None:
        ok = value is not None or not enforced
    else:
        ok = bool(_SENSES[sense](float(value), float(tolerance)))
    return {"value": _num(value), "tolerance": _num(tolerance), "sense": sense,
            "ok": bool(ok), "enforced": bool(enforced)}


def _num(v):
    """A JSON-safe float (None for missing or non-finite values)."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _max(values, default=0.0):
    values = [v for v in values if v is not None]
    return max(values) if values else default


def _stance_feet(plan) -> list[np.ndarray]:
    """F0 (the first step's back foot) then each step's front foot."""
    if not plan.steps:
        return [np.asarray(plan.first_foot, float)]
    return [np.asarray(plan.steps[0].back, float)] + [np.asarray(s.front, float) for s in plan.steps]


def _chain_error(plan) -> float:
    """Largest mismatch between consecutive steps' shared foothold / apex velocity."""
    errs = []
    if plan.steps:
        errs.append(float(np.max(np.abs(np.asarray(plan.steps[0].back) - plan.first_foot))))
    for a, b in zip(plan.steps[:-1], plan.steps[1:]):
        errs.append(float(np.max(np.abs(np.asarray(a.front) - np.asarray(b.back)))))
        errs.append(abs(a.v_front - b.v_back))
    return _max(errs)


def _path_checks(path, problem) -> dict[str, dict]:
    """x-monotonicity, G1 joints and, with a problem, the corridor margin."""
    out = {"path_monotone": _check(path.min_dx_ds(400), 0.0, ">")}
    turns = []
    for a, b in zip(path.segments[:-1], path.segments[1:]):
        u, v = np.asarray(a.m1, float), np.asarray(b.m0, float)
        turns.append(abs(math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))))
    out["path_g1"] = _check(_max(turns), TANGENT_TOL)
    if problem is not None:
        out["corridor"] = _check(corridor_margin(path, problem.terrain, *problem.robot.com_offset),
                                 -CORRIDOR_TOL, ">=")
    return out


def corridor_margin(path, terrain, c_min: float, c_max: float, per_segment: int = 400) -> float:
    """Smallest min(z - terrain - c_min, terrain + c_max - z) [m] over the path.

    Taken at ``per_segment`` samples per piece and at every terrain vertex under the path: a
    check by sampling, deliberately independent of the planner's exact test
    (:func:`planner.compath.corridor.corridor_margin`), which the certificate is there to confirm.
    """
    pts = path.sample(per_segment)
    x0, x1 = path.x_range
    vx = np.asarray(terrain.vertices_x, float)
    vx = vx[(vx >= x0) & (vx <= x1)]
    if vx.size:
        pts = np.concatenate([pts, np.column_stack([vx, path.height(vx)])])
    ter = np.asarray(terrain.height(pts[:, 0]), float)
    margin = np.minimum(pts[:, 1] - ter - c_min, ter + c_max - pts[:, 1])
    return float(margin.min())


def _stance_state(path, foot, y):
    """CoM height, lever, xd and zdd [m, m, m/s, m/s^2] at one stance's integrated samples."""
    px, pz = float(foot[0]), float(foot[1])
    x, xd = y[0], y[1]
    g, dg, d2g = (np.asarray(v, float) for v in path.derivatives(x))
    lever = g - pz - (x - px) * dg
    xdd = (x - px) * (d2g * xd**2 + G) / lever
    zdd = d2g * xd**2 + dg * xdd
    return g, lever, xd, zdd


def _stance_report(path, foot, t, y, slope: float | None, mu: float | None) -> dict[str, float]:
    """Force, friction use, leg length, lever and forward speed over one stance's samples."""
    px, pz = float(foot[0]), float(foot[1])
    x = y[0]
    g, lever, xd, zdd = _stance_state(path, foot, y)
    scale = (zdd + G) / (g - pz)
    fx, fz = scale * (x - px), scale * (g - pz)
    out = {"foot": [px, pz], "t": [float(t.min()), float(t.max())],
           "min_xd": float(xd.min()), "min_lever": float(lever.min()),
           "min_vertical_force": float((zdd + G).min()),
           "max_leg_length": float(np.hypot(x - px, g - pz).max())}
    if slope is not None:
        norm = math.hypot(1.0, slope)
        normal = (fz - slope * fx) / norm
        tangential = (fx + slope * fz) / norm
        out["min_normal_force"] = float(normal.min())
        ratio = np.abs(tangential) / np.where(normal > 0, normal, np.nan)
        out["max_friction_ratio"] = (float(np.nanmax(ratio)) if np.all(normal > 0) else None)
        if mu is not None and out["max_friction_ratio"] is not None:
            out["max_friction_use"] = out["max_friction_ratio"] / mu
    return out


def _extra_limit_checks(limits, path, feet, samples, terrain) -> dict[str, dict]:
    """Checks of the limits added to a problem's (``solve(..., limits=[...])``, a user's own or
    a built-in class given again) on the plan: the stance limits on the integrated samples of
    every stance (through their own formula, the one the planner used: the certificate has no
    independent copy of a user's limit), the candidate limits on every chosen foothold. Each is
    ``limit:<class name>``, numbered ``#2``, ``#3``, ... when a class is given more than once."""
    checks = {}
    fh = np.array(feet, float)
    for lim in limits:
        name = base = f"limit:{type(lim).__name__}"
        count = 1
        while name in checks:
            count += 1
            name = f"{base}#{count}"
        if lim.stance:
            worst = -math.inf
            for j, (_t, y) in samples.items():
                g, _lever, xd, zdd = _stance_state(path, feet[j], y)
                slope = 0.0 if terrain is None else float(terrain.slope(feet[j][0]))
                st = Stance(y[0], g, float(feet[j][0]), float(feet[j][1]), xd**2, zdd, slope)
                worst = max(worst, float(np.max(lim.stance_excess(st, lim.values()))))
            checks[name] = _check(None if worst == -math.inf else worst, lim.tolerance)
        else:
            rejected = 0
            for k in range(len(fh) - 1):
                allowed = None if terrain is None else np.atleast_1d(terrain.allowed(fh[k + 1, 0]))
                rejected += int(not lim.candidate_ok(Candidates(fh[k], fh[k + 1:k + 2], allowed))[0])
            checks[name] = _check(float(rejected), 0.0)
    return checks


def verify_plan(plan, problem=None, rtol: float = INTEGRATION_RTOL,
                atol: float = INTEGRATION_ATOL, limits=None) -> dict[str, Any]:
    """Certify ``plan`` by integrating its dynamics in time and re-measuring its limits.

    Parameters
    ----------
    plan
        A :class:`planner.Plan` (possibly partial, possibly reloaded from plan.json).
    problem
        The :class:`planner.Problem` whose terrain and robot limits are checked; defaults to
        ``plan.problem``. Without one only the dynamics and the path's shape are checked.
    limits
        Limits to check besides the problem's own (default ``plan.limits``, the limits added
        when it was planned): a user's, or built-in classes with other numbers.
    rtol, atol
        Tolerances of the DOP853 time integration [-], [m and m/s].

    Returns
    -------
    dict
        ``ok`` (every enforced check passed), ``checks`` (name -> ``{value, tolerance, sense,
        ok, enforced}``), and the measurements behind them: ``transitions`` (per step),
        ``apexes`` (per foothold), ``stances`` (per foot), ``integrator`` and ``seconds``.
        Every number is a plain float (JSON-ready).
    """
    t_start = time.perf_counter()
    problem = plan.problem if problem is None else problem
    path = plan.path
    feet = _stance_feet(plan)
    steps = plan.steps
    checks: dict[str, dict] = {}
    checks["chain"] = _check(_chain_error(plan), CHAIN_TOL)
    order = [min(s.transition.x - s.back[0], s.front[0] - s.transition.x) for s in steps]
    checks["transition_order"] = _check(min(order) if order else None, 0.0, ">",
                                        enforced=bool(order))

    # -- the time integration, stance by stance -----------------------------------------------
    traj = _Trajectory(path, rtol, atol)
    transitions: list[dict] = []
    apexes: list[dict] = []
    x_lo, x_hi = path.x_range
    t_apex = 0.0
    completed = 0
    if x_lo - 1e-12 <= feet[0][0] <= x_hi + 1e-12 and steps:
        traj.y = np.array([float(feet[0][0]), float(steps[0].v_back)])
        apexes.append({"foot": [float(v) for v in feet[0]], "xd": float(steps[0].v_back),
                       "planned": float(steps[0].v_back), "error": 0.0, "t": 0.0})
        for j, step in enumerate(steps):
            tr = step.transition
            if not (feet[j][0] < tr.x < feet[j + 1][0]) or not (x_lo <= tr.x <= x_hi) \
                    or feet[j + 1][0] > x_hi:
                traj.failure = f"step {step.index}: transition or foothold out of order or off the path"
                break
            if not traj.run_to(j, feet[j], float(tr.x)):
                break
            x_sw, xd_sw = float(traj.y[0]), float(traj.y[1])
            g, dg, _ = (float(v) for v in path.derivatives(x_sw))
            t_sw = traj.t
            if not traj.run_to(j + 1, feet[j + 1], float(feet[j + 1][0])):
                transitions.append(_transition_entry(step, x_sw, g, xd_sw, dg, t_sw - t_apex, None))
                break
            transitions.append(_transition_entry(step, x_sw, g, xd_sw, dg, t_sw - t_apex,
                                                 traj.t - t_sw))
            t_apex = traj.t
            xd_apex = float(traj.y[1])
            apexes.append({"foot": [float(v) for v in feet[j + 1]], "xd": xd_apex,
                           "planned": float(step.v_front), "error": abs(xd_apex - step.v_front),
                           "t": t_apex})
            completed += 1
    elif steps:
        traj.failure = "the first foothold lies outside the CoM path"

    n = len(steps)
    checks["integration"] = _check(float(completed), float(n), ">=")
    checks["dynamics_residual"] = _check(traj.residual, DYNAMICS_RESIDUAL_TOL)
    checks["transition_position"] = _check(
        _max([t["position_error"] for t in transitions]), POSITION_TOL)
    checks["transition_velocity"] = _check(
        _max([max(t["xdot_error"], t["zdot_error"]) for t in transitions]), VELOCITY_TOL)
    checks["apex_velocity"] = _check(_max([a["error"] for a in apexes]), VELOCITY_TOL)
    checks["transition_time"] = _check(
        _max([max(t["t_back_error"], math.inf if t["t_front_error"] is None else t["t_front_error"])
              for t in transitions]), TIME_TOL)

    # -- per-stance limits ---------------------------------------------------------------------
    robot = None if problem is None else problem.robot
    terrain = None if problem is None else problem.terrain
    mu = None if robot is None else robot.friction
    stances, samples = [], {}
    for j in sorted({s[0] for s in traj.samples}):
        t = np.concatenate([s[1] for s in traj.samples if s[0] == j])
        y = np.concatenate([s[2] for s in traj.samples if s[0] == j], axis=1)
        samples[j] = (t, y)
        slope = None if terrain is None else float(terrain.slope(feet[j][0]))
        stances.append(_stance_report(path, feet[j], t, y, slope, mu))
    if stances:
        checks["forward_velocity"] = _check(min(s["min_xd"] for s in stances), 0.0, ">")
        checks["contact_lever"] = _check(min(s["min_lever"] for s in stances), 0.0, ">")
    if robot is not None and stances:
        friction_set = mu is not None
        # A point foot can only push, whatever the friction: always enforced.
        checks["normal_force"] = _check(min(s["min_normal_force"] for s in stances), -FORCE_TOL,
                                        ">=", enforced=True)
        if friction_set:
            uses = [s.get("max_friction_use") for s in stances]
            checks["friction_use"] = _check(None if None in uses else max(uses),
                                            1.0 + FRICTION_TOL)
        leg = robot.leg_length
        checks["leg_length"] = _check(max(s["max_leg_length"] for s in stances),
                                      None if leg is None else leg + LEG_TOL,
                                      enforced=leg is not None)

    # -- geometry: path, footholds, step window, goal ----------------------------------------
    checks.update(_path_checks(path, problem))
    if problem is not None:
        fh = np.array(feet, float)
        on = np.asarray(terrain.contains_point(fh, tol=GEOMETRY_TOL), bool).reshape(-1)
        off = np.abs(np.asarray(terrain.height(fh[:, 0]), float).reshape(-1) - fh[:, 1])
        x_min, x_max = terrain.x_range
        off = np.maximum(off, np.maximum(x_min - fh[:, 0], fh[:, 0] - x_max))
        checks["footholds_on_terrain"] = _check(float(off.max()), GEOMETRY_TOL)
        checks["footholds_on_terrain"]["ok"] &= bool(on.all())
        allowed = np.asarray(terrain.allowed(fh[:, 0]), bool).reshape(-1)
        checks["footholds_allowed"] = _check(float(np.sum(~allowed)), 0.0)
        lo, hi = robot.step_length
        lengths = np.diff(fh[:, 0])
        excess = float(np.max(np.maximum(lo - lengths, lengths - hi))) if lengths.size else None
        checks["step_length"] = _check(excess, GEOMETRY_TOL, enforced=lengths.size > 0)
        checks["goal"] = _check(float(fh[-1, 0]), float(problem.gait.goal_x) - 1e-12, ">=",
                                enforced=plan.status == "ok")

    checks.update(_extra_limit_checks(plan.limits if limits is None else limits, path, feet,
                                      samples, terrain))

    ok = all(c["ok"] for c in checks.values() if c["enforced"])
    report: dict[str, Any] = {
        "ok": bool(ok),
        "checks": checks,
        "transitions": transitions,
        "apexes": apexes,
        "stances": stances,
        "integrator": {"method": "DOP853", "rtol": float(rtol), "atol": float(atol),
                       "evaluations": traj.evaluations,
                       "residual_samples": traj.residual_samples},
        "seconds": time.perf_counter() - t_start,
    }
    notes = [traj.failure] if traj.failure else []
    if problem is None:
        notes.append("no problem given: terrain, corridor and robot limits not checked")
    if notes:
        report["message"] = "; ".join(notes)
    return _jsonable(report)


def _jsonable(obj):
    """Plain Python containers and floats; non-finite numbers become None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _num(obj)
    return obj


def _transition_entry(step, x: float, z: float, xd: float, dz: float, t_back: float,
                      t_front: float | None) -> dict[str, Any]:
    """Integrated vs planned state and times at one step's transition."""
    tr = step.transition
    return {
        "step": int(step.index), "x": x, "z": z, "xdot": xd, "zdot": dz * xd,
        "position_error": max(abs(x - tr.x), abs(z - tr.z)),
        "xdot_error": abs(xd - tr.xdot),
        "zdot_error": abs(dz * xd - tr.zdot),
        "t_back": t_back, "t_front": t_front,
        "t_back_error": abs(t_back - tr.t_back),
        "t_front_error": None if t_front is None else abs(t_front - tr.t_front),
    }
