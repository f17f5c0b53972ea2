"""A plan's certificate: the point-mass dynamics re-integrated in time, every limit re-measured,
every number of plan.json read and compared (docs/math.md section 8).

The check is independent of the phase-space code that produced the plan. From the apex over F0
with the planned apex velocity, the state ``(x, xd)`` is integrated in time (scipy's
DOP853: :mod:`planner.certify.ode`, :mod:`planner.certify.integration`)
under each foot in turn, with the CoM on the path ``z = g(x)``:

.. math:: \\ddot x = \\frac{(x - p_x)(g''(x)\\,\\dot x^2 + G)}{g(x) - p_z - (x - p_x)\\,g'(x)}

switching support where the plan says (an event at each planned transition x), on through every
step to the apex over the last foothold. The integrated trajectory is then compared with the plan
(transition states, apex velocities, times) and with eq. (5) itself, the vertical acceleration
being differentiated numerically from ``z = g(x(t))``; the strain energy of every step is
recomputed from it (:mod:`planner.certify.energy`); the limits (corridor,
footholds, step window, contact force, leg length) are measured on dense samples. What is
checked is the plan's document, field by field (:mod:`planner.certify.document`):
the spec it carries is the problem being certified, and a missing field is a failure.

The result is a JSON-ready mapping ``{"ok": bool, "checks": {name: {...}}, ...}``; each check has
its ``value``, ``tolerance`` (the bound the value is held to), ``sense`` (``"<="``, ``">="``, ...),
``ok`` and ``enforced`` (whether it counts towards ``ok``; some are only reported, such as the
leg length when the spec sets none), and ``field``, the plan.json field of the worst value,
where there is one.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import SpecError
from ..geometry.bridge import corridor_ground
from ..geometry.terrain import Terrain
from ..model.dynamics import G
from ..model.limits import Candidates, Stance
from ..spec.loader import load_problem
from .checks import Worst, check, failure_lines, num, rounding, worst
from .foot_radius import foot_radius_check
from .contact import JOINT_TOL, contact_checks
from .consistency import copy_checks, record_checks, shape_checks, spec_checks
from .document import read_document
from .double_support import double_support_checks, planned_touchdown
from .ode import METHOD
from .energy import step_energies_rounding
from .integration import Trajectory
from .schedule import schedule_checks, swing_checks, time_tolerance

__all__ = ["corridor_margin", "failure_lines", "verify_document", "verify_plan"]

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
#: Integrated vs planned time from an apex to a transition, or from a transition to an apex [s],
#: for half-stances up to 1 s, relative to the longest beyond (:func:`.schedule.time_tolerance`).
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
#: The certificate's own S of a step vs the plan's ``cost`` (cost_function strain_energy):
#: ``|cost - S| <= ENERGY_RTOL * S_scale + ENERGY_ATOL``, S_scale the largest S of the plan's
#: steps [1/(m s^2)]. Both are converged to about 1e-9 relative; the margin covers the dense
#: output's interpolation error (rtol 1e-11 in the state, amplified by the fit's second derivative).
ENERGY_RTOL = 1e-6
ENERGY_ATOL = 1e-12
#: Round-offs of a coordinate the plan's positions (footholds, x_td, x_lo) and the integrated
#: trajectory carry [-]: the step_cost tolerance adds their effect on each step's S (bounded
#: by :func:`~planner.certify.energy.step_energies_rounding`; negligible near the origin).
ENERGY_ROUNDING_ULPS = 2.0
#: The cost a step's grid or NLP record claims for the chosen foot is of the spec's search
#: resolution, not refined as the step's ``cost`` is: held to this many times the S tolerance
#: (only when the spec's methods are exact and root; otherwise the methods differ by design).
RECORD_COST_FACTOR = 100.0

#: Fields the ``document`` check names (and ``failure_lines`` prints, one line each) [-].
DOCUMENT_FIELDS = 20

_check = check

# -- the checks -----------------------------------------------------------------------------
def _path_checks(path, problem, planned: bool = True) -> dict[str, dict]:
    """x-monotonicity, G1 joints and, with a problem, the corridor margin; of a path that was
    not planned (an infeasible plan's chords through the waypoints) reported only."""
    enforced = {} if planned else {"enforced": False, "note": "no CoM path was planned (the "
                                                                "waypoints' chords): reported only"}
    out = {"path_monotone": _check(path.min_dx_ds(400), 0.0, ">", **enforced)}
    turns = []
    for a, b in zip(path.segments[:-1], path.segments[1:]):
        u, v = np.asarray(a.m1, float), np.asarray(b.m0, float)
        turns.append(abs(math.atan2(u[0] * v[1] - u[1] * v[0], float(u @ v))))
    out["path_g1"] = _check(worst(turns), TANGENT_TOL, **enforced)
    if problem is not None:
        out["corridor"] = _check(corridor_margin(path, corridor_ground(problem.terrain),
                                                 *problem.robot.com_offset),
                                 -CORRIDOR_TOL, ">=", **enforced)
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


def keep_out_zones(terrain, margin: float, max_slope: float | None) -> list[tuple[float, float]]:
    """The open x-intervals [m] a foothold after F0 must keep out of: every no-step zone and,
    with ``max_slope``, every terrain piece steeper than it (``|slope| > max_slope``), each
    widened by ``margin`` on both sides. The certificate's own copy of the planner's keep-out
    rule (docs/math.md section 6), written out here on purpose."""
    zones = [(float(a) - margin, float(b) + margin) for a, b in terrain.no_step]
    if max_slope is not None:
        pts = np.asarray(terrain.points, float)
        for k in range(len(pts) - 1):
            (xa, za), (xb, zb) = pts[k], pts[k + 1]
            if xb > xa and abs((zb - za) / (xb - xa)) > max_slope:
                zones.append((float(xa) - margin, float(xb) + margin))
    return zones


def foot_margin_check(fh: np.ndarray, terrain, robot, x_range, steps, scale: float) -> dict:
    """``foot_margin``: the deepest intrusion [m] of a foothold after F0 into a keep-out zone
    (:func:`keep_out_zones` with ``robot.foot_margin`` and ``robot.friction``) or outside the
    CoM path's x-range; 0 when none intrudes. A terrain that is not a :class:`Terrain` keeps
    its own foothold rules (the planner applies no margin to it): reported only."""
    margin, mu = float(robot.foot_margin), robot.friction
    if not isinstance(terrain, Terrain):
        return _check(None, None, enforced=False, field="spec.robot.foot_margin",
                      note=f"terrain {type(terrain).__name__} keeps its own foothold rules")
    zones = keep_out_zones(terrain, margin, None if mu is None else float(mu))
    x0, x1 = (float(v) for v in x_range)
    w = Worst()
    for i in range(1, len(fh)):
        x = float(fh[i, 0])
        depth = max([min(x - a, b - x) for a, b in zones] + [x0 - x, x - x1])
        if depth > 0.0:
            w.see(depth, _foot_field(i, steps), "spec.robot.foot_margin")
    return w.entry(rounding(1e-12, scale), margin=margin,
                   max_slope=None if mu is None else float(mu))


def _path_points(path, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sample index, point) of every place the path is read for samples at ``x`` [m]: each
    sample once at its own x, and a sample on a path joint (up to
    :data:`~planner.certify.contact.JOINT_TOL`: an integration leg ends there, at an
    event) twice, a rounding after the joint and a rounding before it. g'' jumps there, and a
    stance that passes the joint meets both one-sided limits of the force."""
    index = np.arange(x.size)
    joints = np.asarray(path.x_breaks, float)[1:-1]
    if not (joints.size and x.size):
        return index, x
    near = joints[np.argmin(np.abs(x[:, None] - joints[None, :]), axis=1)]
    on = np.abs(x - near) <= JOINT_TOL * np.maximum(1.0, np.abs(near))
    if not on.any():
        return index, x
    at = np.where(on, np.nextafter(near, np.inf), x)
    return (np.concatenate([index, np.flatnonzero(on)]),
            np.concatenate([at, np.nextafter(near[on], -np.inf)]))


def _stance_states(path, feet, samples) -> dict[int, tuple]:
    """Per stance ``j`` of ``samples`` ({j: (t, (x, xd))}): (x, xd, g, lever, zdd) [m, m/s, m,
    m, m/s^2] at its samples, those on a path joint on both sides of it (:func:`_path_points`);
    the path read once for all stances."""
    points = {j: _path_points(path, np.asarray(y[0], float)) for j, (_t, y) in samples.items()}
    if not points:
        return {}
    g, dg, d2g = (np.asarray(v, float) for v in
                  path.derivatives(np.concatenate([at for _i, at in points.values()])))
    out, start = {}, 0
    for j, (index, at) in points.items():
        cut = slice(start, start + at.size)
        start += at.size
        y = samples[j][1]
        x, xd = np.asarray(y[0], float)[index], np.asarray(y[1], float)[index]
        px, pz = float(feet[j][0]), float(feet[j][1])
        lever = g[cut] - pz - (x - px) * dg[cut]
        xdd = (x - px) * (d2g[cut] * xd**2 + G) / lever
        out[j] = (x, xd, g[cut], lever, d2g[cut] * xd**2 + dg[cut] * xdd)
    return out


def _stance_report(foot, t, state, slope: float | None, mu: float | None) -> dict[str, float]:
    """Force, friction use, leg length, lever and forward speed over one stance's samples
    (``state``: :func:`_stance_states`)."""
    px, pz = float(foot[0]), float(foot[1])
    x, xd, g, lever, zdd = state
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


def _extra_limit_checks(limits, feet, states, terrain) -> dict[str, dict]:
    """Checks of the limits added to a problem's (``solve(..., limits=[...])``, a user's own or
    a built-in class given again) on the plan: the stance limits on the integrated samples of
    every stance (through their own formula, the one the planner used: the certificate has no
    independent copy of a user's limit), the candidate limits on every chosen foothold. Each is
    ``limit:<class name>``, numbered ``#2``, ``#3``, ... when a class is given more than once
    (``states``: :func:`_stance_states`)."""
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
            for j, (x, xd, g, _lever, zdd) in states.items():
                slope = 0.0 if terrain is None else float(terrain.slope(feet[j][0]))
                st = Stance(x, g, float(feet[j][0]), float(feet[j][1]), xd**2, zdd, slope)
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

    What is certified is the plan's document: the mapping it was loaded from
    (``plan.source``, for :meth:`planner.Plan.load` / ``from_dict``) or else ``plan.to_dict()``;
    both go through :func:`verify_document`, field by field.

    Parameters
    ----------
    plan
        A :class:`planner.Plan` (possibly partial, possibly reloaded from plan.json).
    problem
        The :class:`planner.Problem` whose terrain and robot limits are checked; defaults to
        ``plan.problem``. A document (a loaded plan) without a spec fails check ``spec``; an
        in-memory plan without a problem gets only the dynamics and the path's shape checked.
    limits
        Limits to check besides the problem's own (default ``plan.limits``, the limits added
        when it was planned): a user's, or built-in classes with other numbers.
    rtol, atol
        Tolerances of the DOP853 time integration [-], [m and m/s].

    Returns
    -------
    dict
        ``ok`` (every enforced check passed), ``checks`` (name -> ``{value, tolerance, sense,
        ok, enforced}``, plus ``field``, the plan.json field of the worst value, where there is
        one), and the measurements behind them: ``transitions`` (per step), ``apexes`` (per
        foothold), ``stances`` (per foot), ``energies`` (the certificate's own S per step),
        ``integrator`` and ``seconds``. Every number is a plain float (JSON-ready).
    """
    source = plan.source
    data = source if source is not None else plan.to_dict()
    return verify_document(data, plan.problem if problem is None else problem,
                           plan.limits if limits is None else limits, rtol, atol,
                           require_spec=source is not None)


def verify_document(data: dict, problem=None, limits=(), rtol: float = INTEGRATION_RTOL,
                    atol: float = INTEGRATION_ATOL, require_spec: bool = True) -> dict[str, Any]:
    """Certify a plan.json mapping (see :func:`verify_plan`).

    ``problem`` defaults to the document's ``spec``; without either, check ``spec`` fails
    (``require_spec``) or is only reported.
    """
    t_start = time.perf_counter()
    doc = read_document(data if isinstance(data, dict) else {})
    checks: dict[str, dict] = {}
    notes: list[str] = []
    if problem is None and isinstance(data, dict) and "spec" in data:
        try:
            problem = load_problem(data["spec"])   # verifying does not solve
            checks["spec"] = check(1.0, None, field="spec")
        except SpecError as exc:
            checks["spec"] = check(None, None, field="spec", note=f"not a valid problem: {exc}")
    elif problem is None:
        checks["spec"] = check(None, None, field="spec", enforced=require_spec,
                               note="missing: the problem the plan is certified against")
    else:
        checks["spec"] = check(1.0, None, field="spec")
    path = doc.path
    if path is None:
        checks["document"] = _document_check(doc)
        where, why, value, tol = doc.path_problem or ("com_path", "no readable CoM path",
                                                      None, None)
        checks["com_path"] = check(value, tol, field=where, note=why)
        return _report(checks, [], [], [], [], None, rtol, atol, t_start,
                       [f"{why}: nothing integrated"])
    pts = np.concatenate([np.asarray(seg.p0, float) for seg in path.segments] +
                         [np.asarray(path.segments[-1].p1, float)])
    scale = max(1.0, float(np.max(np.abs(pts))))       # [m] positions are held relative to it
    steps = doc.steps
    feet = ([steps[0].back] + [s.front for s in steps]) if steps else \
        [doc.footholds[0] if doc.footholds else np.full(2, math.nan)]
    checks["chain"] = _check(_chain_error(doc, scale), CHAIN_TOL)
    order = [min(s.x - s.back[0], s.front[0] - s.x) for s in steps]
    checks["transition_order"] = _check(min(order) if order else None, 0.0, ">",
                                        enforced=bool(order))

    # -- the time integration, stance by stance -----------------------------------------------
    traj = Trajectory(path, rtol, atol)
    linear = problem is not None and problem.gait.double_support_profile == "linear"
    ds_events: dict[int, tuple[float, float]] = {}
    transitions: list[dict] = []
    apexes: list[dict] = []
    step_legs: dict[int, list] = {}
    x_lo, x_hi = path.x_range
    t_apex = 0.0
    completed = 0
    edge = 1e-12 * scale
    if steps and x_lo - edge <= feet[0][0] <= x_hi + edge and math.isfinite(steps[0].v_back):
        traj.y = np.array([float(feet[0][0]), float(steps[0].v_back)])
        apexes.append({"foot": [float(v) for v in feet[0]], "xd": float(steps[0].v_back),
                       "planned": float(steps[0].v_back), "error": 0.0, "t": 0.0})
        for j, step in enumerate(steps):
            if not (feet[j][0] < step.x < feet[j + 1][0]) or not (x_lo <= step.x <= x_hi) \
                    or not feet[j + 1][0] <= x_hi + edge or not math.isfinite(step.v_front):
                traj.failure = (f"{step.where}: transition or foothold out of order, missing or "
                                "off the path")
                break
            first = len(traj.legs)
            x_td = planned_touchdown(step)
            if x_td is not None and not feet[j][0] <= x_td < step.x:
                traj.failure = f"{step.where}.double_support.x_td: outside [back foot, x_lo)"
                break
            if not traj.run_to(j, feet[j], float(step.x if x_td is None else x_td)):
                break
            if x_td is not None:
                t_td = traj.t
                if not traj.run_double(j, feet[j], feet[j + 1], x_td, float(step.x), linear):
                    break
                ds_events[j] = (t_td, traj.t)
            x_sw, xd_sw = float(traj.y[0]), float(traj.y[1])
            g, dg, _ = (float(v) for v in path.derivatives(x_sw))
            t_sw = traj.t
            if not traj.run_to(j + 1, feet[j + 1], float(feet[j + 1][0])):
                transitions.append(_transition_entry(step, x_sw, g, xd_sw, dg, t_sw - t_apex, None))
                break
            step_legs[j] = traj.legs[first:]
            transitions.append(_transition_entry(step, x_sw, g, xd_sw, dg, t_sw - t_apex,
                                                 traj.t - t_sw))
            t_apex = traj.t
            xd_apex = float(traj.y[1])
            apexes.append({"foot": [float(v) for v in feet[j + 1]], "xd": xd_apex,
                           "planned": float(step.v_front), "error": abs(xd_apex - step.v_front),
                           "t": t_apex})
            completed += 1
    elif steps:
        traj.failure = "the first foothold lies outside the CoM path, or its apex velocity is missing"

    n = len(steps)
    checks["integration"] = _check(float(completed), float(n), ">=",
                                   field=steps[completed].where if completed < n else None,
                                   note=traj.failure or None)
    checks["dynamics_residual"] = _check(traj.residual, DYNAMICS_RESIDUAL_TOL + traj.roundoff,
                                         roundoff=traj.roundoff)
    checks["transition_position"] = _check(
        worst([t["position_error"] for t in transitions]), rounding(POSITION_TOL, scale))
    checks["transition_velocity"] = _check(
        worst([max(t["xdot_error"], t["zdot_error"]) for t in transitions]), VELOCITY_TOL)
    checks["apex_velocity"] = _check(worst([a["error"] for a in apexes]), VELOCITY_TOL)
    checks["transition_time"] = _check(
        worst([max(t["t_back_error"], math.inf if t["t_front_error"] is None else t["t_front_error"])
               for t in transitions]), time_tolerance(steps))

    # -- the strain energy of every step, the certificate's own ---------------------------------
    energies, slack = step_energies_rounding(
        path, [(step_legs.get(j), float(feet[j][0]), float(feet[j + 1][0])) for j in range(n)],
        ENERGY_ROUNDING_ULPS * np.finfo(float).eps * scale)
    s_scale = worst([abs(e) for e in energies if e is not None])
    # the positions' rounding far from the origin, through a short step's ill-conditioned S
    s_rounding = max([b for b in slack if b is not None], default=0.0)
    cost_tol = ENERGY_RTOL * s_scale + ENERGY_ATOL + s_rounding
    strain = doc.cost_function in (None, "strain_energy")
    w = Worst()
    for j, (step, e) in enumerate(zip(steps, energies)):
        w.see(None if e is None else abs(step.cost - e), f"{step.where}.cost", "the certificate's S")
    note = {} if strain else {"note": f"cost_function {doc.cost_function}: not re-derived"}
    checks["step_cost"] = w.entry(cost_tol, enforced=strain, s_scale=s_scale,
                                  s_rounding=s_rounding, **note)

    # -- per-stance limits ---------------------------------------------------------------------
    robot = None if problem is None else problem.robot
    terrain = None if problem is None else problem.terrain
    mu = None if robot is None else robot.friction
    stances, samples = [], {}
    for j in sorted({s[0] for s in traj.samples}):
        t = np.concatenate([s[1] for s in traj.samples if s[0] == j])
        y = np.concatenate([s[2] for s in traj.samples if s[0] == j], axis=1)
        samples[j] = (t, y)
    states = _stance_states(path, feet, samples)
    for j, (t, _y) in samples.items():
        slope = None if terrain is None else float(terrain.slope(feet[j][0]))
        stances.append(_stance_report(feet[j], t, states[j], slope, mu))
    if stances:
        checks["forward_velocity"] = _check(min(s["min_xd"] for s in stances), 0.0, ">")
        checks["contact_lever"] = _check(min(s["min_lever"] for s in stances), 0.0, ">")
    if robot is not None and stances:
        # A point foot can only push, whatever the friction: always enforced.
        checks["normal_force"] = _check(min(s["min_normal_force"] for s in stances), -FORCE_TOL,
                                        ">=", enforced=True)
        if mu is not None:
            uses = [s.get("max_friction_use") for s in stances]
            checks["friction_use"] = _check(None if None in uses else max(uses),
                                            1.0 + FRICTION_TOL)
        leg = robot.leg_length
        checks["leg_length"] = _check(max(s["max_leg_length"] for s in stances),
                                      None if leg is None else leg + LEG_TOL,
                                      enforced=leg is not None)
    checks.update(contact_checks(doc, path, feet, samples, terrain))
    checks.update(schedule_checks(doc, transitions, apexes, scale, ds_events))
    checks.update(double_support_checks(doc, problem, ds_events, traj, feet, scale))
    checks.update(swing_checks(doc, problem, path))

    # -- geometry: path, footholds, step window, goal ----------------------------------------
    # (only an infeasible plan without a step may carry the waypoints' chords for a path)
    placeholder = doc.com_path.get("planned") is False and doc.status != "ok" and not steps
    checks.update(_path_checks(path, problem, not placeholder))
    fh = np.array(feet, float)
    if problem is not None and np.all(np.isfinite(fh)):
        tol = rounding(GEOMETRY_TOL, scale)
        on = np.asarray(terrain.contains_point(fh, tol=tol), bool).reshape(-1)
        off = np.abs(np.asarray(terrain.height(fh[:, 0]), float).reshape(-1) - fh[:, 1])
        x_min, x_max = terrain.x_range
        off = np.maximum(off, np.maximum(x_min - fh[:, 0], fh[:, 0] - x_max))
        checks["footholds_on_terrain"] = _check(float(off.max()), tol,
                                                field=_foot_field(int(np.argmax(off)), steps))
        checks["footholds_on_terrain"]["ok"] &= bool(on.all())
        allowed = np.asarray(terrain.allowed(fh[:, 0]), bool).reshape(-1)
        checks["footholds_allowed"] = _check(float(np.sum(~allowed)), 0.0, field=(
            _foot_field(int(np.argmin(allowed)), steps) if not allowed.all() else None))
        checks["foot_margin"] = foot_margin_check(fh, terrain, robot, path.x_range, steps, scale)
        checks["foot_radius"] = foot_radius_check(fh, terrain, robot, steps, scale, _foot_field)
        lo, hi = robot.step_length
        lengths = np.diff(fh[:, 0])
        excess = np.maximum(lo - lengths, lengths - hi)
        checks["step_length"] = _check(float(excess.max()) if lengths.size else None, tol,
                                       enforced=lengths.size > 0,
                                       field=f"steps[{int(np.argmax(excess))}].to"
                                       if lengths.size else None)
    elif problem is not None:
        checks["footholds_on_terrain"] = _check(None, GEOMETRY_TOL, field="footholds")
    if problem is not None:
        goal = float(problem.gait.goal_x)
        checks["goal"] = _check(float(fh[-1, 0]), goal - rounding(1e-12, scale, 4.0), ">=",
                                enforced=doc.status == "ok",
                                field=_foot_field(len(fh) - 1, steps) if steps else "steps",
                                against="spec.gait.goal_x")
        checks.update(spec_checks(doc, problem, scale))
    checks.update(copy_checks(doc, scale))
    checks.update(shape_checks(doc, problem))
    exact_costs = {j: e for j, e in enumerate(energies) if e is not None}
    checks.update(record_checks(doc, problem, scale, exact_costs,
                                RECORD_COST_FACTOR * cost_tol if strain else None))
    checks.update(_extra_limit_checks(limits or (), feet, states, terrain))
    checks["document"] = _document_check(doc)
    if traj.failure:
        notes.append(traj.failure)
    if problem is None:
        notes.append("no problem given: terrain, corridor and robot limits not checked")
    return _report(checks, transitions, apexes, stances, energies, traj, rtol, atol, t_start,
                   notes)


def _document_check(doc) -> dict:
    """Every field the certificate reads was there and a number (``fields``: the first 20)."""
    missing = list(dict.fromkeys(doc.missing))
    return _check(float(len(missing)), 0.0, field=missing[0] if missing else None,
                  fields=missing[:DOCUMENT_FIELDS],
                  note="missing or not of its type" if missing else None)


def _foot_field(i: int, steps) -> str:
    """plan.json's field of foothold ``i`` (F0 is 0)."""
    return "footholds[0]" if i == 0 or not steps else f"steps[{i - 1}].to"


def _chain_error(doc, scale: float) -> float:
    """Largest mismatch between consecutive steps' shared foothold (relative to ``scale``) and
    apex velocity."""
    errs = []
    for a, b in zip(doc.steps[:-1], doc.steps[1:]):
        errs.append(float(np.max(np.abs(a.front - b.back))) / max(1.0, scale))
        errs.append(abs(a.v_front - b.v_back))
    return worst(errs)


def _report(checks, transitions, apexes, stances, energies, traj, rtol, atol, t_start,
            notes) -> dict[str, Any]:
    ok = all(c["ok"] for c in checks.values() if c["enforced"])
    report: dict[str, Any] = {
        "ok": bool(ok),
        "checks": checks,
        "transitions": transitions,
        "apexes": apexes,
        "stances": stances,
        "energies": energies,
        "integrator": {"method": METHOD, "rtol": float(rtol), "atol": float(atol),
                       "evaluations": 0 if traj is None else traj.evaluations,
                       "max_leg_evaluations": 0 if traj is None else traj.max_leg_evaluations,
                       "residual_samples": 0 if traj is None else traj.residual_samples},
        "seconds": time.perf_counter() - t_start,
    }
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
        return num(obj)
    return obj


def _transition_entry(step, x: float, z: float, xd: float, dz: float, t_back: float,
                      t_front: float | None) -> dict[str, Any]:
    """Integrated vs planned state and times at one step's transition."""
    errors = {
        "position_error": worst([abs(x - step.x), abs(z - step.z)]),
        "xdot_error": abs(xd - step.xdot),
        "zdot_error": abs(dz * xd - step.zdot),
        "t_back_error": abs(t_back - step.t_back),
        "t_front_error": None if t_front is None else abs(t_front - step.t_front),
    }
    # a missing planned number (NaN) must fail its check, not vanish from the maximum
    errors = {k: (math.inf if v is not None and math.isnan(v) else v) for k, v in errors.items()}
    return {"step": step.where, "x": x, "z": z, "xdot": xd, "zdot": dz * xd,
            "t_back": t_back, "t_front": t_front, **errors}
