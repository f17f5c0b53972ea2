"""The certificate's checks of a plan.json document against itself and against the spec it
carries (docs/math.md section 8), on the document as :mod:`planner.certify.document` read it.

The checks need no re-planning: they compare the plan's arrays with each other (footholds with
the steps, ``total_cost`` with the steps' costs, the top-level apex velocity with the steps',
``com_path.length`` with the pieces, the grid and NLP records with the landscapes) and with the
spec (start and waypoints, F0, apex velocities, step count).
"""

from __future__ import annotations

import math

import numpy as np

from ..geometry.path import ComPath
from ..model.dynamics import d2z_bound
from .checks import Worst, check, rounding, shape_floor
from .document import Document, Step, planned_path
from .double_support import planned_touchdown

#: Relative mismatch allowed between a number and its copy elsewhere in plan.json (the planner
#: writes the same float twice: only rounding of a sum may differ) [-].
COPY_RTOL = 1e-12
#: Mismatch allowed between the path's direction and a waypoint's heading [rad].
HEADING_TOL = 1e-6
#: Relative mismatch allowed between ``com_path.length`` and the certificate's own arc length [-].
LENGTH_RTOL = 1e-9
#: Relative mismatch allowed between the reported ``max_abs_d2z`` / ``max_curvature`` and the
#: certificate's own dense samples (both are sampled maxima, on different grids) [-].
SHAPE_RTOL = 1e-2
#: Ties of the selection score (the planner's rule: 1e-12 plus 1e-9 of the largest |score| in the
#: landscape), and slack on it.
TIE_ATOL, TIE_RTOL = 1e-12, 1e-9



def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(1.0, abs(a), abs(b))


# -- the plan against itself ---------------------------------------------------------------------
def copy_checks(doc: Document, length_scale: float) -> dict[str, dict]:
    """Footholds vs the steps' from/to, step indices, total_cost vs the sum, com_path.length."""
    out = {}
    steps = doc.steps
    w = Worst()
    expected = ([steps[0].back] if steps else []) + [s.front for s in steps]
    if not steps and doc.footholds:
        expected = [doc.footholds[0]]
    for k, foot in enumerate(doc.footholds):
        if k >= len(expected):
            w.see(math.inf, f"footholds[{k}]", "no step ends there")
            break
        src = "steps[0].from" if k == 0 and steps else f"steps[{k - 1}].to"
        w.see(float(np.max(np.abs(foot - expected[k]))), f"footholds[{k}]", src)
    if len(doc.footholds) < len(expected):
        w.see(math.inf, f"footholds[{len(doc.footholds)}]", f"{len(expected)} footholds expected")
    out["footholds"] = w.entry(rounding(1e-12, length_scale, 4.0))
    bad = [s.where for k, s in enumerate(steps) if s.index != k + 1]
    out["step_index"] = check(float(len(bad)), 0.0, field=f"{bad[0]}.index" if bad else None)
    total = math.fsum(s.cost for s in steps)
    scale = max(1.0, math.fsum(abs(s.cost) for s in steps if math.isfinite(s.cost)))
    out["total_cost"] = check(abs(doc.total_cost - total) / scale, COPY_RTOL, field="total_cost",
                              against="the sum of steps[*].cost")
    if planned_path(doc.com_path):
        out["path_method_length"] = method_length_check(doc)
    if doc.path is not None:
        own = arc_length(doc.path)
        out["path_length"] = check(abs(doc.path_length - own) / max(own, 1e-300), LENGTH_RTOL,
                                   field="com_path.length", against="the pieces' arc length")
    return out


def method_length_check(doc: Document) -> dict:
    """A planned path's ``com_path.length`` is the length of the method it used
    (``method_used``: ``nlp_length`` or ``family_length``), relative, and the NLP's path was
    kept only when not longer than the family's (``family_length >= nlp_length - 1e-12``)."""
    com = doc.com_path
    method = com.get("method_used")
    w = Worst()
    if method not in ("nlp", "family"):
        doc.missing.append("com_path.method_used")
        w.see(math.nan, "com_path.method_used", "nlp or family")
        return w.entry(LENGTH_RTOL)
    used = doc.number(com, f"{method}_length", "com_path")
    w.see(_rel(doc.path_length, used), "com_path.length", f"com_path.{method}_length")
    if method == "nlp":
        family = doc.number(com, "family_length", "com_path")
        w.see(0.0 if family >= used - 1e-12 else math.inf, "com_path.family_length",
              "com_path.nlp_length - 1e-12 (the NLP's path is kept only when not longer)")
    return w.entry(LENGTH_RTOL)


def arc_length(path: ComPath, panels: int = 8, nodes: int = 16) -> float:
    """Arc length [m] of every piece by composite Gauss-Legendre on |X'(s)| (its own quadrature)."""
    xg, wg = np.polynomial.legendre.leggauss(nodes)
    edges = np.linspace(0.0, 1.0, panels + 1)
    s = (0.5 * (edges[:-1, None] + edges[1:, None]) + 0.5 * np.diff(edges)[:, None] * xg).ravel()
    w = (0.5 * np.diff(edges)[:, None] * wg).ravel()
    total = 0.0
    for c in path.coeffs:
        dx = c[1][None, :] + s[:, None] * (2.0 * c[2][None, :] + 3.0 * s[:, None] * c[3][None, :])
        total += float(np.hypot(dx[:, 0], dx[:, 1]) @ w)
    return total


def shape_checks(doc: Document, problem) -> dict[str, dict]:
    """The reported path shape (max |g''|, max curvature) and the spec's bound on |g''|."""
    out = {}
    path, com = doc.path, doc.com_path
    if path is None or com.get("planned") is False:
        return out
    s = np.linspace(0.0, 1.0, 801)
    d2z, curv = [], []
    for seg, c in zip(path.segments, path.coeffs):
        d1 = c[1][None, :] + s[:, None] * (2.0 * c[2][None, :] + 3.0 * s[:, None] * c[3][None, :])
        d2 = 2.0 * c[2][None, :] + 6.0 * s[:, None] * c[3][None, :]
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        d2z.append(np.abs(cross / d1[:, 0] ** 3))
        curv.append(np.abs(cross) / np.hypot(d1[:, 0], d1[:, 1]) ** 3)
        del seg
    own = {"max_abs_d2z": float(np.max(np.concatenate(d2z))),
           "max_curvature": float(np.max(np.concatenate(curv)))}
    w, floor = Worst(), shape_floor(path)
    for key, mine in own.items():
        w.see(abs(doc.number(com, key, "com_path") - mine) / max(mine, floor), f"com_path.{key}",
              "the certificate's samples")
    out["path_shape"] = w.entry(SHAPE_RTOL)
    spec_bound = None if problem is None else problem.com_path.max_d2z
    if spec_bound is not None and not isinstance(spec_bound, bool):
        # "auto" follows from the gait (the planner's own resolution: G / v_max^2 times a factor)
        bound = d2z_bound(spec_bound, problem.gait)
        out["path_d2z_bound"] = check(own["max_abs_d2z"], float(bound) * (1.0 + 1e-3),
                                      field="com_path.max_abs_d2z",
                                      against="spec.com_path.max_d2z", bound=float(bound))
    return out


# -- the plan against its spec -------------------------------------------------------------------
def spec_checks(doc: Document, problem, length_scale: float) -> dict[str, dict]:
    """Re-plan-free checks of the plan against the spec it carries."""
    out: dict[str, dict] = {}
    path, steps, gait = doc.path, doc.steps, problem.gait
    tol = rounding(1e-9, length_scale)
    # F0 at gait.first_foot, on the terrain
    f0 = doc.footholds[0] if doc.footholds else np.full(2, math.nan)
    ff = float(gait.first_foot)
    out["first_foot"] = check(max(abs(f0[0] - ff), abs(f0[1] - float(problem.terrain.height(ff)))),
                              tol, field="footholds[0]", against="spec.gait.first_foot")
    if gait.velocity_range is not None:
        out.update(velocity_range_checks(doc, gait))
    else:
        out.update(given_velocity_checks(doc, gait))
    out.update(transition_window_checks(doc, gait, tol))
    out["max_steps"] = check(float(len(steps)), float(gait.max_steps), field="steps",
                             against="spec.gait.max_steps")
    # the planner that made the plan is the spec's (it decides which records are checked)
    same = doc.planner is not None and doc.planner == problem.solver.planner
    out["planner"] = check(0.0 if same else 1.0, 0.0, field="planner",
                           against="spec.solver.planner",
                           note=None if same else f"{doc.planner!r} vs "
                                                  f"{problem.solver.planner!r}")
    if path is None:
        return out
    return out | path_spec_checks(doc, problem, tol)


def given_velocity_checks(doc: Document, gait) -> dict[str, dict]:
    """Apex velocities given by the gait: equal to them over every foothold."""
    steps = doc.steps
    w = Worst()
    key = "apex_velocities" if gait.apex_velocities is not None else "apex_velocity"

    def spec_field(i: int) -> str:
        if gait.apex_velocities is None:
            return "spec.gait.apex_velocity"
        return f"spec.gait.apex_velocities[{min(i, len(gait.apex_velocities) - 1)}]"

    w.see(_rel(doc.apex_velocity, gait.apex_velocity_at(0)), "apex_velocity", spec_field(0))
    for k, s in enumerate(steps):
        w.see(_rel(s.v_back, gait.apex_velocity_at(k)), f"{s.where}.apex_velocity[0]", spec_field(k))
        w.see(_rel(s.v_front, gait.apex_velocity_at(k + 1)), f"{s.where}.apex_velocity[1]",
              spec_field(k + 1))
    return {"gait_apex_velocity": w.entry(COPY_RTOL, note=f"spec.gait.{key}")}


def _velocities(doc: Document) -> list[tuple[float, str]]:
    """(apex velocity, field) over F0 and every foothold, as the document gives them."""
    steps = doc.steps
    if not steps:
        return [(doc.apex_velocity, "apex_velocity")]
    return [(steps[0].v_back, f"{steps[0].where}.apex_velocity[0]")] + [
        (s.v_front, f"{s.where}.apex_velocity[1]") for s in steps]


def velocity_range_checks(doc: Document, gait) -> dict[str, dict]:
    """A velocity range: every apex velocity inside it, consecutive ones within
    ``max_velocity_change``, F0's and the last pinned where the gait says, the top-level one
    F0's."""
    out: dict[str, dict] = {}
    v_min, v_max = gait.velocity_range
    vs = _velocities(doc)
    outside = Worst()
    for v, where in vs:
        outside.see(max(v_min - v, v - v_max), where, "spec.gait.apex_velocity")
    out["gait_apex_velocity"] = outside.entry(COPY_RTOL * v_max, note="inside the range")
    change = Worst()
    for (a, _), (b, where) in zip(vs[:-1], vs[1:]):
        change.see(abs(b - a), where, "spec.gait.max_velocity_change")
    dv = gait.max_velocity_change
    out["velocity_change"] = change.entry(None if dv is None else dv * (1 + COPY_RTOL) + 1e-12,
                                          enforced=dv is not None)
    pins = Worst()
    pins.see(_rel(doc.apex_velocity, vs[0][0]), "apex_velocity", vs[0][1])
    if gait.start_velocity is not None:
        pins.see(_rel(vs[0][0], gait.start_velocity), vs[0][1], "spec.gait.start_velocity")
    if gait.end_velocity is not None and doc.status == "ok":
        pins.see(_rel(vs[-1][0], gait.end_velocity), vs[-1][1], "spec.gait.end_velocity")
    out["velocity_pins"] = pins.entry(COPY_RTOL)
    return out


def transition_window_checks(doc: Document, gait, tol: float) -> dict[str, dict]:
    """Every transition between ``a`` and ``b`` of the way from its back foot to its front
    foot (``gait.transition_window`` in force; reported, not enforced, when there is none);
    with a double support its middle, where each leg carries half the load."""
    bounds = gait.transition_bounds
    a, b = (0.0, 1.0) if bounds is None else bounds
    w = Worst()
    for s in doc.steps:
        length = s.front[0] - s.back[0]
        x, where = s.x, f"{s.where}.transition.x"
        x_td = planned_touchdown(s)
        if x_td is not None:
            x, where = 0.5 * (x_td + s.x), f"{s.where}.double_support (x_td + x_lo) / 2"
        w.see(max(s.back[0] + a * length - x, x - (s.back[0] + b * length)),
              where, "spec.gait.transition_window")
    return {"transition_window": w.entry(tol, enforced=bounds is not None)}


def path_spec_checks(doc: Document, problem, tol: float) -> dict[str, dict]:
    """The path: from the start waypoint with its heading, through every waypoint."""
    out: dict[str, dict] = {}
    path = doc.path
    # the path: from the start waypoint, through every waypoint
    source = "none" if doc.com_path.get("planned") is False else \
        "planned" if planned_path(doc.com_path) else "given"
    cp = problem.com_path
    x0, x1 = path.x_range
    pos, head = Worst(), Worst()
    pos.see(abs(x0 - cp.start.x), "com_path.segments[0].p0", "spec.com_path.start.x")
    points = [("spec.com_path.start", cp.start)] + [
        (f"spec.com_path.waypoints[{i}]", wp) for i, wp in enumerate(cp.waypoints)]
    # com_path.waypoint_z: the chosen height of every waypoint, in the spec's order
    chosen = doc.com_path.get("waypoint_z")
    chosen = chosen if isinstance(chosen, list) else None
    for k, (name, wp) in enumerate(points):
        if wp.x > x1 + tol or wp.x < x0 - tol:
            pos.see(math.inf, "com_path.segments", f"{name}.x outside the path")
            continue
        g, dg, _ = (float(v) for v in path.derivatives(wp.x))
        if wp.z is not None:
            pos.see(abs(g - wp.z), "com_path", f"{name}.z")
        elif chosen is not None and k > 0:
            i = k - 1                                   # waypoint i (the start is point 0)
            if i < len(chosen) and isinstance(chosen[i], (int, float)) \
                    and not isinstance(chosen[i], bool):
                pos.see(abs(g - float(chosen[i])), f"com_path.waypoint_z[{i}]", f"{name}.x")
            else:
                pos.see(math.nan, f"com_path.waypoint_z[{i}]", name)
        head.see(abs(math.atan(dg) - wp.heading), "com_path", f"{name}.heading")
    enforce = source == "planned"
    note = {"note": "the caller gave the path: reported only"} if source == "given" else {}
    out["path_waypoints"] = pos.entry(tol, enforced=source != "given", **note)
    out["path_headings"] = head.entry(HEADING_TOL, enforced=enforce, **note)
    return out


# -- the per-step search records -----------------------------------------------------------------
def record_checks(doc: Document, problem, length_scale: float, exact_costs: dict[int, float],
                  cost_tol: float | None) -> dict[str, dict]:
    """The grid, NLP and landscape records of every step, against each other, the step and the
    terrain: every chosen foot and cost they claim.

    ``exact_costs`` maps a step's position to the certificate's own S (the records' costs are
    compared with it when the spec's methods are the exact ones and ``cost_tol`` is given).
    """
    tol = rounding(1e-9, length_scale)
    bad: list[str] = []
    greedy = doc.planner == "greedy"
    search = None if problem is None else problem.solver.foot_search
    weight = 0.0 if problem is None else float(problem.gait.progress_weight)
    exact = problem is not None and (problem.solver.phase, problem.solver.transition) == \
        ("exact", "root")
    for k, s in enumerate(doc.steps):
        w = s.where
        if greedy and problem is not None:
            for name in ("grid", "landscape") + (("nlp",) if search == "nlp" else ()):
                if getattr(s, name) is None:
                    bad.append(f"{w}.{name}: missing")
        land = _landscape(doc, s, problem, tol, bad)
        grid = s.grid
        if grid is not None:
            g_to = doc.point(grid.get("to"), f"{w}.grid.to")
            g_cost = doc.number(grid, "cost", f"{w}.grid")
            if land is not None:
                lx, lz, lc, _ = land
                hit = np.flatnonzero((np.abs(lx - g_to[0]) <= tol) & (np.abs(lz - g_to[1]) <= tol))
                if grid.get("evaluated") != len(lx):
                    bad.append(f"{w}.grid.evaluated: {grid.get('evaluated')} vs {len(lx)} candidates")
                if hit.size == 0:
                    bad.append(f"{w}.grid.to: not a landscape candidate")
                elif not _same(lc[hit[0]], g_cost):
                    bad.append(f"{w}.grid.cost: {g_cost} vs landscape {lc[hit[0]]}")
                elif greedy:
                    score = lc - weight * (lx - s.back[0])
                    best = np.nanmin(score) if np.isfinite(score).any() else math.nan
                    mine = score[hit[0]]
                    finite = np.abs(score[np.isfinite(score)])
                    scale = float(finite.max()) if finite.size else 0.0
                    if not mine <= best + TIE_ATOL + 2 * TIE_RTOL * scale:
                        bad.append(f"{w}.grid.to: score {mine} above the landscape's best {best}")
            nlp = s.nlp
            chosen_cost, chosen_to, chosen_name = g_cost, g_to, "grid"
            if nlp is not None:
                n_to = doc.point(nlp.get("to"), f"{w}.nlp.to")
                n_cost = doc.number(nlp, "cost", f"{w}.nlp")
                used = nlp.get("used")
                if not isinstance(used, bool):
                    bad.append(f"{w}.nlp.used: missing")
                elif not used and not (np.allclose(n_to, g_to, 0, tol) and _same(n_cost, g_cost)):
                    bad.append(f"{w}.nlp: unused but not the grid's foot and cost")
                elif used:
                    # the planner's rule: used only when it beats the grid's score by more than
                    # the step's tie tolerance (of the landscape's largest |score|)
                    gs = g_cost - weight * (g_to[0] - s.back[0])
                    ns = n_cost - weight * (n_to[0] - s.back[0])
                    scores = [gs] if land is None else land[2] - weight * (land[0] - s.back[0])
                    gain = TIE_ATOL + TIE_RTOL * _score_scale(scores)
                    if not ns < gs - gain * (1.0 - 1e-6):
                        bad.append(f"{w}.nlp.cost: used, but its score {ns} does not beat the "
                                   f"grid's {gs} by the tie tolerance {gain:.3g}")
                chosen_to, chosen_cost, chosen_name = n_to, n_cost, "nlp"
            if greedy:
                if np.allclose(s.front, chosen_to, 0, tol):
                    pass
                elif nlp is not None and np.allclose(s.front, g_to, 0, tol) and \
                        any("kept the grid foothold" in m for m in s.warnings):
                    chosen_cost, chosen_name = g_cost, "grid"
                else:
                    bad.append(f"{w}.to: not the foot its records chose")
                    continue
                mine = exact_costs.get(k)
                if exact and cost_tol is not None and mine is not None and \
                        not abs(chosen_cost - mine) <= cost_tol:
                    bad.append(f"{w}.{chosen_name}.cost: {chosen_cost} vs the certificate's S {mine}")
    return {"records": check(float(len(bad)), 0.0, field=bad[0].split(":")[0] if bad else None,
                             note="; ".join(bad[:3]) + (f"; {len(bad) - 3} more" if len(bad) > 3
                                                        else "") if bad else None)}


def _score_scale(scores) -> float:
    """The largest finite |score| (0 when none is finite): the planner's tie scale."""
    sc = np.abs(np.asarray(scores, float))
    sc = sc[np.isfinite(sc)]
    return float(sc.max()) if sc.size else 0.0


def _same(a: float, b: float) -> bool:
    return bool(abs(a - b) <= COPY_RTOL * max(1.0, abs(a), abs(b)))


def _landscape(doc: Document, s: Step, problem, tol: float, bad: list[str]):
    """The landscape arrays (x, z, cost, reason), checked: equal lengths, on the terrain, in the
    step window, a cost exactly where the reason is 0. None when absent or unreadable."""
    land = s.landscape
    if land is None:
        return None
    w = f"{s.where}.landscape"
    arrays = {}
    for name, kind, null in (("x", float, False), ("z", float, False), ("cost", float, True),
                             ("reason", int, False)):
        values = doc.typed(land, name, w, list)
        if values is None:
            bad.append(f"{w}.{name}: unreadable")
            return None
        before = len(doc.missing)
        doc.items(values, f"{w}.{name}", kind, null=null)
        if len(doc.missing) > before:
            bad.append(f"{w}.{name}: unreadable")
            return None
        arrays[name] = values
    lx, lz = (np.array(arrays[n], float).reshape(-1) for n in ("x", "z"))
    lc = np.array([math.nan if c is None else c for c in arrays["cost"]], float).reshape(-1)
    lr = np.array([int(r) for r in arrays["reason"]], np.int64).reshape(-1)
    if not len(lx) == len(lz) == len(lc) == len(lr):
        bad.append(f"{w}: arrays of lengths {len(lx)}, {len(lz)}, {len(lc)}, {len(lr)}")
        return None
    if np.any(np.isfinite(lc) != (lr == 0)):
        bad.append(f"{w}.cost: a cost where the reason is not 0, or none where it is")
    if problem is not None and len(lx):
        off = np.abs(np.asarray(problem.terrain.height(lx), float).reshape(-1) - lz)
        if float(off.max()) > tol:
            bad.append(f"{w}.z: off the terrain by {float(off.max()):.3g} m")
        lo, hi = problem.robot.step_length
        step = lx - s.back[0]
        feasible = lr == 0
        if np.any(feasible & ((step < lo - tol) | (step > hi + tol))):
            bad.append(f"{w}.reason: a feasible candidate outside the step window")
    return lx, lz, lc, lr
