"""plan.json: the one place where a plan becomes a JSON mapping and back (docs/spec.md).

Every typed result (:class:`~planner.results.plan.Plan`, the step records of
:mod:`planner.results.records`) is converted here and nowhere else.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import __version__
from ..geometry.hermite import HermiteSegment
from ..geometry.path import ComPath
from ..spec.loader import load_problem
from ..step.contact import ContactMeasures
from .records import (CompareRow, DoubleSupportState, GridSummary, LandscapeSummary,
                      NlpSummary, PathReport, PlannerRow, StepRecord, TransitionState)
from .trajectory import contacts_from_list, contacts_to_list

#: The layout of plan.json (plan.schema.json): "2" adds ``schema_version``,
#: ``planner_version``, ``contacts`` and ``duration``; a file without ``schema_version`` is "1".
SCHEMA_VERSION = "2"
#: The layouts this release reads ("1": a file without ``schema_version``).
READ_VERSIONS = ("1", SCHEMA_VERSION)


def unreadable_version(data: dict[str, Any]) -> str | None:
    """Why plan.json's ``schema_version`` is not one this release reads (a newer release's, or
    no version at all: "999", "abc", "", a number), or None when it reads it (absent: "1")."""
    if "schema_version" not in data:
        return None
    version = data["schema_version"]
    if isinstance(version, str) and version in READ_VERSIONS:
        return None
    newer = isinstance(version, str) and version.isdigit() and int(version) > int(SCHEMA_VERSION)
    return (f"schema_version {version!r} is {'newer than' if newer else 'not'} a layout this "
            f"release reads (it reads {' and '.join(READ_VERSIONS)}); "
            + ("write it with that planner release or this one's planner solve" if newer else
               "write it again with planner solve"))


def vector(v) -> list[float]:
    """A flat list of floats from any array-like."""
    return [float(a) for a in np.asarray(v, float).reshape(-1)]


# -- the CoM path --------------------------------------------------------------------------------

def path_to_dict(path: ComPath) -> dict[str, Any]:
    """``com_path``'s pieces: every Hermite segment (p0, p1, m0, m1) and the total length [m]."""
    return {"length": path.length,
            "segments": [{k: vector(v) for k, v in zip(("p0", "p1", "m0", "m1"), seg)}
                         for seg in path.segments]}


def path_from_dict(data: dict[str, Any]) -> ComPath:
    return ComPath(tuple(HermiteSegment.make(d["p0"], d["p1"], d["m0"], d["m1"])
                         for d in data["segments"]))


def path_report_to_dict(report: PathReport) -> dict[str, Any]:
    if not report.planned:
        return {"planned": False}
    out: dict[str, Any] = {"max_abs_d2z": report.max_abs_d2z,
                           "max_curvature": report.max_curvature}
    if report.source == "planned":
        out.update({"family_length": report.family_length, "nlp_length": report.nlp_length,
                    "method_used": report.method_used, "nlp_status": report.nlp_status,
                    "seconds": dict(report.seconds),
                    "waypoint_z": [float(z) for z in report.waypoint_z]})
    return out


def path_report_from_dict(data: dict[str, Any]) -> PathReport:
    if data.get("planned", True) is False:
        return PathReport("none")
    source = "planned" if "family_length" in data else "given"
    return PathReport(source, data.get("max_abs_d2z"), data.get("max_curvature"),
                      data.get("family_length"), data.get("nlp_length"),
                      data.get("method_used"), data.get("nlp_status"),
                      tuple(data.get("seconds", {}).items()),
                      tuple(data.get("waypoint_z", ())))


# -- step records --------------------------------------------------------------------------------

def transition_to_dict(tr: TransitionState) -> dict[str, float]:
    return {"x": float(tr.x), "z": float(tr.z), "xdot": float(tr.xdot), "zdot": float(tr.zdot),
            "t_back": float(tr.t_back), "t_front": float(tr.t_front)}


def grid_to_dict(g: GridSummary) -> dict[str, Any]:
    return {"to": vector(g.to), "cost": float(g.cost), "evaluated": int(g.evaluated),
            "seconds": float(g.seconds)}


def nlp_to_dict(n: NlpSummary) -> dict[str, Any]:
    return {"to": vector(n.to), "cost": float(n.cost), "status": n.status,
            "seconds": float(n.seconds), "solves": int(n.solves),
            "iterations": int(n.iterations), "used": bool(n.used), "statuses": list(n.statuses),
            "solver": n.solver}


def landscape_to_dict(land: LandscapeSummary) -> dict[str, list]:
    return {"x": vector(land.x), "z": vector(land.z),
            "cost": [None if not np.isfinite(c) else float(c) for c in land.cost],
            "reason": [int(r) for r in land.reason]}


def contact_to_dict(c: ContactMeasures) -> dict[str, float | None]:
    """``contact``: the margins to the contact limits (friction ratio [-], normal force [G],
    leg clearance [m]); an infinite friction ratio (a pulling foot) is written as null."""
    def num(v: float) -> float | None:
        return float(v) if np.isfinite(v) else None
    return {"max_friction_ratio": num(c.max_friction_ratio),
            "min_normal_force": num(c.min_normal_force),
            "min_leg_clearance": num(c.min_leg_clearance)}


def contact_from_dict(d: dict[str, Any] | None) -> ContactMeasures | None:
    if d is None:
        return None
    def num(v) -> float:
        return np.inf if v is None else float(v)
    return ContactMeasures(num(d["max_friction_ratio"]), num(d["min_normal_force"]),
                           num(d["min_leg_clearance"]))


def step_to_dict(step: StepRecord, start: float = 0.0) -> dict[str, Any]:
    """plan.json's mapping of a step whose back apex is at ``start`` [s] (its double support's
    times are from the plan's start)."""
    out: dict[str, Any] = {"index": step.index, "from": vector(step.back), "to": vector(step.front),
                           "cost": float(step.cost), "transition": transition_to_dict(step.transition),
                           "apex_velocity": [float(step.v_back), float(step.v_front)]}
    ds = step.double_support
    if ds is not None:
        out["double_support"] = {"x_td": float(ds.x_td), "x_lo": float(ds.x_lo),
                                 "t_td": float(start + ds.t_td), "t_lo": float(start + ds.t_lo)}
    if step.grid is not None:
        out["grid"] = grid_to_dict(step.grid)
    if step.nlp is not None:
        out["nlp"] = nlp_to_dict(step.nlp)
    if step.landscape is not None:
        out["landscape"] = landscape_to_dict(step.landscape)
    if step.warnings:
        out["warnings"] = list(step.warnings)
    if step.contact is not None:
        out["contact"] = contact_to_dict(step.contact)
    return out


def double_support_from_dict(d: dict[str, Any] | None, start: float
                             ) -> DoubleSupportState | None:
    """A step's ``double_support`` (times from the plan's start) as times from the step's back
    apex at ``start`` [s]; a missing number reads as NaN (the certificate names it)."""
    if d is None:
        return None
    num = lambda k: float(d.get(k, np.nan))
    return DoubleSupportState(num("x_td"), num("x_lo"), num("t_td") - start, num("t_lo") - start)


def step_from_dict(d: dict[str, Any], start: float = 0.0) -> StepRecord:
    v = d.get("apex_velocity", [np.nan, np.nan])
    tr = d["transition"]
    # a missing number reads as NaN: the certificate (which reads the document) names it
    transition = TransitionState(*(float(tr.get(k, np.nan))
                                   for k in ("x", "z", "xdot", "zdot", "t_back", "t_front")))
    grid = nlp = land = None
    if d.get("grid") is not None:
        g = d["grid"]
        grid = GridSummary(g["to"], float(g["cost"]), int(g["evaluated"]), float(g["seconds"]))
    if d.get("nlp") is not None:
        n = d["nlp"]
        nlp = NlpSummary(n["to"], float(n["cost"]), str(n["status"]), float(n["seconds"]),
                         int(n["solves"]), int(n["iterations"]), bool(n["used"]),
                         tuple(n.get("statuses", ())), str(n.get("solver", "ipopt")))
    if d.get("landscape") is not None:
        ls = d["landscape"]
        land = LandscapeSummary(ls["x"], ls["z"], [np.nan if c is None else c for c in ls["cost"]],
                                ls["reason"])
    return StepRecord(int(d.get("index", 0)), d["from"], d["to"], float(d.get("cost", np.nan)),
                      transition,
                      float(v[0]), float(v[1]), grid, nlp, land, tuple(d.get("warnings", ())),
                      contact_from_dict(d.get("contact")),
                      double_support_from_dict(d.get("double_support"), start))


def compare_rows_to_list(rows: list[CompareRow]) -> list[dict[str, Any]]:
    """compare.json: one mapping per :class:`~planner.results.records.CompareRow`."""
    return [{"step": r.step, "grid_x": r.grid_x, "grid_cost": r.grid_cost,
             "grid_seconds": r.grid_seconds, "nlp_x": r.nlp_x, "nlp_cost": r.nlp_cost,
             "nlp_seconds": r.nlp_seconds, "nlp_status": r.nlp_status,
             "improvement": r.improvement, "matching_spacing": r.matching_spacing,
             "matched": r.matched} for r in rows]


def _finite(v) -> float | None:
    return None if v is None or not np.isfinite(v) else float(v)


def planner_row_to_dict(r: PlannerRow) -> dict[str, Any]:
    """compare.json ``rows``: one mapping per :class:`~planner.results.records.PlannerRow`
    (a number that is not finite is null)."""
    return {"label": r.label, "planner": r.planner, "foot_search": r.foot_search,
            "status": r.status, "steps": int(r.steps), "total_cost": _finite(r.total_cost),
            "distance": _finite(r.distance), "duration": _finite(r.duration),
            "mean_speed": _finite(r.mean_speed), "seconds": float(r.seconds),
            "ratio_to_best": _finite(r.ratio), "certified": r.certified, "message": r.message,
            "footholds": [vector(f) for f in r.footholds],
            "step_costs": [_finite(c) for c in r.step_costs]}


def planner_row_from_dict(d: dict[str, Any]) -> PlannerRow:
    """The :class:`~planner.results.records.PlannerRow` of a compare.json row."""
    def num(key):
        return None if d.get(key) is None else float(d[key])
    return PlannerRow(d["label"], d["planner"], d["foot_search"],
                      d["status"], int(d.get("steps", 0)), num("total_cost"), num("distance"),
                      num("duration"), num("mean_speed"), float(d.get("seconds", 0.0)),
                      num("ratio_to_best"), d.get("certified"), d.get("message", ""),
                      tuple((float(x), float(z)) for x, z in d.get("footholds", ())),
                      tuple(np.nan if c is None else float(c) for c in d.get("step_costs", ())))


# -- the plan ------------------------------------------------------------------------------------

def plan_to_dict(plan, reproducible: bool = False) -> dict[str, Any]:
    """The plan.json mapping of ``plan`` (see :meth:`planner.results.plan.Plan.to_dict`)."""
    com = path_to_dict(plan.path)
    com.update(path_report_to_dict(plan.path_report))
    contacts = plan.contacts
    out: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "planner_version": __version__,
        "problem": plan.name,
        "status": plan.status,
        "apex_velocity": float(plan.apex_velocity),
        "com_path": com,
        "footholds": [vector(f) for f in plan.footholds],
        "steps": [step_to_dict(s, c.apex_time) for s, c in zip(plan.steps, contacts)],
        "total_cost": plan.total_cost,
        "duration": float(contacts[-1].apex_time),
        "contacts": contacts_to_list(contacts),
        "planner": plan.planner,
        "cost_function": plan.cost_name,
        "timings": {k: float(v) for k, v in plan.timings.items()},
    }
    swings = plan.swings()
    if swings:
        out["swings"] = [{"foothold": int(sw.foothold), "t0": float(sw.t0), "t1": float(sw.t1),
                          **{k: float(v) for k, v in sw.peaks().items()}} for sw in swings]
    if plan.status != "ok" or plan.message:
        out["message"] = plan.message
    if plan.verification is not None:
        out["verification"] = plan.verification
    if plan.warnings:
        out["warnings"] = list(plan.warnings)
    contact = plan.contact
    if contact is not None:
        out["contact"] = contact_to_dict(contact)
    if plan.problem is not None:
        out["spec"] = plan.problem.to_dict()
    if reproducible:
        del out["timings"]
        out = zero_timings(out)
    return out


def plan_fields_from_dict(data: dict[str, Any]) -> dict[str, Any]:
    """The constructor arguments of a :class:`~planner.results.plan.Plan` from plan.json."""
    # the plan is read back, not solved: its spec is not held to the solve budget
    problem = load_problem(data["spec"]) if "spec" in data else None
    steps, start = [], 0.0
    for d in data["steps"]:        # each step's back apex: the sum of the steps' times before it
        steps.append(step_from_dict(d, start))
        tr = steps[-1].transition      # summed as the contact schedule sums them
        start = (start + float(tr.t_back)) + float(tr.t_front)
    steps = tuple(steps)
    report = path_report_from_dict(data["com_path"])
    return dict(problem=problem, name=data["problem"], status=data["status"],
                path=path_from_dict(data["com_path"]), steps=steps,
                first_foot=np.array(data["footholds"][0], float),
                apex_velocity=float(data["apex_velocity"]), message=data.get("message", ""),
                path_report=report, timings=dict(data.get("timings", {})),
                verification=data.get("verification"), warnings=tuple(data.get("warnings", ())),
                planner=data.get("planner", "greedy"),
                cost_name=data.get("cost_function", "strain_energy"),
                recorded_contacts=_recorded_contacts(data))


def _recorded_contacts(data: dict[str, Any]):
    """plan.json's ``contacts``, or None when absent or unreadable (the certificate, which
    reads the document itself, names the field)."""
    try:
        return contacts_from_list(data["contacts"]) if "contacts" in data else None
    except (KeyError, TypeError, ValueError):
        return None


def _is_timing(key: str) -> bool:
    return key == "seconds" or key.endswith("_seconds")


def zero_timings(obj: Any, timing: bool = False) -> Any:
    """A copy of ``obj`` with every timing [s] (keys ``seconds``, ``*_seconds``) set to 0.0."""
    if isinstance(obj, dict):
        return {k: zero_timings(v, timing or _is_timing(str(k))) for k, v in obj.items()}
    if isinstance(obj, list):
        return [zero_timings(v, timing) for v in obj]
    if timing and isinstance(obj, (int, float)) and not isinstance(obj, bool):
        return 0.0
    return obj
