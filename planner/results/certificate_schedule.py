"""The certificate's checks of the contact schedule and the swing foot (docs/math.md section 8).

``contacts`` and ``duration`` in plan.json (:mod:`planner.results.trajectory`) are read field by
field and held to the steps (the footholds, and the times summed from the steps' ``t_back`` and
``t_front``: check ``contacts``) and to the certificate's own integration in time (check
``contact_times``: the integrated apex and transition times, each within ``TIME_TOL`` per
half-stance summed up to it: the error divided by that count is held to ``TIME_TOL``). A plan.json without ``schema_version`` predates the schedule: its
missing ``contacts`` is reported, not failed.

The swing foot (:mod:`planner.results.swing`) is re-measured on its own curve: at 401 samples of
each carry and at the instant it passes over every terrain vertex between its footholds (found by
bisection on its x), its height above the terrain must be at least ``robot.swing_clearance``
(check ``swing_clearance``), and its lift above the chord between its footholds must stay below
the CoM's height above that chord (check ``swing_height``, reason
:attr:`~planner.model.reasons.Reason.SWING_CLEARANCE`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.reasons import Reason
from .certificate_checks import Worst, check, rounding
from .swing import plan_swings
from .trajectory import Contact

#: Mismatch allowed between a contact's time and the steps' times summed [s], relative to the
#: plan's duration (the serializer writes the same sums), or its x, z and the foothold's [m]
#: (plus a few round-offs of the largest coordinate or time).
SCHEDULE_RTOL = 1e-12
#: Integrated vs planned time of one half-stance [s] (the certificate's ``TIME_TOL``).
TIME_TOL = 1e-6
#: Slack on the swing foot's clearance [m] (its curve is evaluated in floating point).
SWING_TOL = 1e-9
#: Samples of each swing's carry [-].
SWING_SAMPLES = 401

_FIELDS = ("touchdown", "liftoff", "apex_time")


def _planned(doc):
    """(apex times, transition times) summed from the steps' records [s]."""
    apex, touch = [0.0], []
    for s in doc.steps:
        touch.append(apex[-1] + s.t_back)
        apex.append(touch[-1] + s.t_front)
    return apex, touch


def _read_contacts(doc) -> list[dict] | None:
    items = doc.data.get("contacts")
    if not isinstance(items, list):
        if items is not None or doc.data.get("schema_version") is not None:
            doc.missing.append("contacts")
        return None
    out = []
    for k, c in enumerate(items):
        where = f"contacts[{k}]"
        if not isinstance(c, dict):
            doc.missing.append(where)
            c = {}
        out.append({key: doc.number(c, key, where)
                    for key in ("foothold", "x", "z") + _FIELDS})
    return out


def schedule_checks(doc, transitions, apexes, scale: float) -> dict[str, dict]:
    """Checks ``contacts`` (against the steps) and ``contact_times`` (against the integration)."""
    old = doc.data.get("schema_version") is None and "contacts" not in doc.data
    if old:
        note = "plan.json without schema_version (1): no contact schedule"
        return {"contacts": check(None, None, enforced=False, note=note)}
    contacts = _read_contacts(doc)
    duration = doc.number(doc.data, "duration", "")
    apex, touch = _planned(doc)
    feet = ([doc.steps[0].back] if doc.steps else doc.footholds[:1]) + [s.front for s in doc.steps]
    span = max(1.0, abs(apex[-1]) if math.isfinite(apex[-1]) else 1.0)
    copy, timing = Worst(), Worst()
    copy.see(abs(duration - apex[-1]), "duration", "the steps' t_back + t_front summed")
    if contacts is None:
        copy.see(math.nan, "contacts")
    else:
        if len(contacts) != len(feet):
            copy.see(math.inf, "contacts", f"{len(feet)} footholds")
        for k, c in enumerate(contacts[:len(feet)]):
            where = f"contacts[{k}]"
            want = {"foothold": float(k), "x": float(feet[k][0]), "z": float(feet[k][1]),
                    "touchdown": 0.0 if k == 0 else touch[k - 1],
                    "liftoff": touch[k] if k < len(touch) else apex[-1],
                    "apex_time": apex[k]}
            for key, value in want.items():
                against = ("footholds" if key in ("x", "z") else
                           "its index" if key == "foothold" else "the steps' times summed")
                copy.see(abs(c[key] - value), f"{where}.{key}", against)
            # the certificate's own times: apex k after 2k half-stances, transition k after 2k-1
            integrated = {"apex_time": (apexes[k]["t"] if k < len(apexes) else None, 2 * k)}
            if k >= 1 and k - 1 < len(transitions) and k - 1 < len(apexes):
                t_tr = apexes[k - 1]["t"] + transitions[k - 1]["t_back"]
                integrated["touchdown"] = (t_tr, 2 * k - 1)
            if k + 1 <= len(transitions) and k < len(apexes):
                integrated["liftoff"] = (apexes[k]["t"] + transitions[k]["t_back"], 2 * k + 1)
            elif k == len(feet) - 1 and k < len(apexes):
                integrated["liftoff"] = (apexes[k]["t"], 2 * k)
            for key, (t_int, legs) in integrated.items():
                if t_int is None or legs == 0:
                    continue
                timing.see(abs(c[key] - t_int) / legs, f"{where}.{key}",
                           "the certificate's integrated time")
    return {"contacts": copy.entry(rounding(SCHEDULE_RTOL * span, max(scale, span), 4.0)),
            "contact_times": timing.entry(TIME_TOL, note="|planned - integrated| [s] per "
                                                         "half-stance summed up to it")}


def _crossing_times(swing, xs: np.ndarray) -> np.ndarray:
    """The instants [s] the swing foot passes over each ``xs`` (inside its span), by bisection
    on its x (increasing in time during the carry)."""
    lo, hi = (np.full(xs.shape, v) for v in swing.carry_times())
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        below = swing.position(mid)[0] < xs
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def swing_checks(doc, problem, path) -> dict[str, dict]:
    """``swing_clearance`` (the largest shortfall [m] of the swing foot's height above the
    terrain below ``robot.swing_clearance``, strictly between its footholds) and
    ``swing_height`` (the largest excess [m] of a swing's lift above the chord over the CoM's
    smallest height above that chord during it) of every swing (module docstring)."""
    steps = doc.steps
    if problem is None or len(steps) < 2:
        return {}
    feet = np.array([steps[0].back] + [s.front for s in steps], float)
    apex, touch = _planned(doc)
    values = np.array(touch + apex, float)
    if not (np.all(np.isfinite(feet)) and np.all(np.isfinite(values))):
        return {"swing_clearance": check(None, None, field="steps",
                                         note="footholds or times missing")}
    contacts = [Contact(k, *feet[k], 0.0 if k == 0 else touch[k - 1],
                        touch[k] if k < len(touch) else apex[-1], apex[k])
                for k in range(len(feet))]
    terrain, need = problem.terrain, float(problem.robot.swing_clearance)
    swings = plan_swings(feet, contacts, [s.x for s in steps], terrain, path, need)
    clear, height = Worst(), Worst()
    vx = np.asarray(terrain.vertices_x, float)
    for sw in swings:
        where = f"steps[{sw.foothold - 1}].to"
        (xa, _), (xb, _) = sw.start, sw.end
        inner = vx[(vx > xa) & (vx < xb)]
        times = np.concatenate([np.linspace(sw.t0, sw.t1, SWING_SAMPLES),
                                _crossing_times(sw, inner)])
        x, z = sw.position(times)
        between = (x > xa) & (x < xb)
        if between.any():
            margin = z[between] - np.asarray(terrain.height(x[between]), float) - need
            clear.see(-float(margin.min()), where, "spec.robot.swing_clearance")
        height.see(sw.lift - sw.headroom, where, "the CoM's height above the chord meanwhile")
    failing = [s for s in swings if not s.ok]
    note = {}
    if failing:
        r = Reason.SWING_CLEARANCE
        note = {"note": f"steps[{failing[0].foothold - 1}]: {r.message} (reason {int(r)}); "
                        f"{r.hint}"}
    return {"swing_clearance": clear.entry(SWING_TOL),
            "swing_height": height.entry(0.0, "<", **note)}
