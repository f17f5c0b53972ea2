"""The certificate's checks of the contact schedule and the swing foot (docs/math.md section 8).

``contacts`` and ``duration`` in plan.json (docs/formats.md) are read field by
field and held to the steps (the footholds, and the times summed from the steps' ``t_back`` and
``t_front``: check ``contacts``) and to the certificate's own integration in time (check
``contact_times``: the integrated apex and transition times, each within ``TIME_TOL`` per
half-stance summed up to it: the error divided by that count is held to ``TIME_TOL``). A plan.json without ``schema_version`` predates the schedule: its
missing ``contacts`` is reported, not failed.

The swing foot (:mod:`planner.model.swing`) is re-measured on its own curve: at 401 samples of
each swing and at the instants it passes over every terrain vertex between its footholds (both
ends of a bracket on its x closed to a few ulps of time, the bracket found among those samples),
its height above the terrain must be at least ``robot.swing_clearance``
where it is at least ``SWING_RELIEF`` (5 mm) from both footholds, and at least 0 closer to them
(check ``swing_clearance``), and its lift above the chord between its footholds must stay below
the CoM's height above that chord (check ``swing_height``, reason
:attr:`~planner.model.reasons.Reason.SWING_CLEARANCE`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from ..model.reasons import Reason
from ..model.swing import SWING_RELIEF, plan_swings
from .brackets import illinois
from .checks import Worst, check, rounding


class _Stance(NamedTuple):
    """A foothold's stance as the swings need it: touch-down and lift-off [s]."""

    touchdown: float
    liftoff: float


#: Mismatch allowed between a contact's time and the steps' times summed [s], relative to the
#: plan's duration (the serializer writes the same sums), or its x, z and the foothold's [m]
#: (plus a few round-offs of the largest coordinate or time).
SCHEDULE_RTOL = 1e-12
#: Integrated vs planned time of one half-stance [s] (the certificate's ``TIME_TOL``), for
#: half-stances of up to 1 s; relative to the longest half-stance beyond (:func:`time_tolerance`).
TIME_TOL = 1e-6


def time_tolerance(steps) -> float:
    """The time checks' tolerance [s]: :data:`TIME_TOL` times the longest planned half-stance
    (``t_back`` or ``t_front``) in seconds, at least 1 s. The integration's time error grows
    with the time integrated (slow apexes give long stances), so a fixed number of seconds would
    fail a slow plan's own timing."""
    longest = 1.0
    for s in steps:
        for t in (s.t_back, s.t_front):
            if math.isfinite(t):
                longest = max(longest, abs(t))
    return TIME_TOL * longest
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


def _touchdown(doc, k: int, planned: float) -> float:
    """Foothold ``k``'s planned touchdown [s]: its step's ``double_support.t_td`` (the front
    foot lands before the back one lifts), else the transition ``planned``."""
    ds = doc.steps[k - 1].double_support if 1 <= k <= len(doc.steps) else None
    v = None if ds is None else ds.get("t_td")
    if ds is None:
        return planned
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def schedule_checks(doc, transitions, apexes, scale: float,
                    ds_events=None) -> dict[str, dict]:
    """Checks ``contacts`` (against the steps) and ``contact_times`` (against the integration);
    ``ds_events`` maps a step's position to its integrated double support's (t_td, t_lo)."""
    ds_events = ds_events or {}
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
                    "touchdown": 0.0 if k == 0 else _touchdown(doc, k, touch[k - 1]),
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
                if k - 1 in ds_events:
                    t_tr = ds_events[k - 1][0]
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
            "contact_times": timing.entry(time_tolerance(doc.steps),
                                          note="|planned - integrated| [s] per half-stance "
                                               "summed up to it")}


def _stack(swings, owner: np.ndarray):
    """One :class:`~planner.model.swing.Swing` whose times, footholds and lift are arrays,
    entry ``i`` those of ``swings[owner[i]]``: its ``position`` evaluates each entry on its own
    swing's curve, by the same arithmetic, all in one call."""
    def field(get):
        return np.array([get(sw) for sw in swings], float)[owner]

    return replace(swings[0], t0=field(lambda sw: sw.t0), t1=field(lambda sw: sw.t1),
                   start=(field(lambda sw: sw.start[0]), field(lambda sw: sw.start[1])),
                   end=(field(lambda sw: sw.end[0]), field(lambda sw: sw.end[1])),
                   lift=field(lambda sw: sw.lift), rise=field(lambda sw: sw.rise))


def _crossing_times(stack, xs: np.ndarray, lo: np.ndarray, hi: np.ndarray, flo: np.ndarray,
                    fhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The instants [s] just before and just after each entry of ``stack`` (:func:`_stack`)
    passes over ``xs``: the ends of its bracket ``x(lo) < xs <= x(hi)`` on the foot's x
    (nondecreasing in time; ``flo``, ``fhi`` = x - xs there), closed to a few ulps of time
    (:func:`planner.certify.brackets.illinois`, all of them at once; on the vertex exactly,
    both are that instant)."""
    return illinois(lambda t: stack.position(t)[0] - xs, lo, hi, flo, fhi)


def _swing_samples(swings, vx: np.ndarray):
    """(owner, x, z) [-, m, m] of every swing's samples: :data:`SWING_SAMPLES` in time over the
    whole swing, and the instants just before and after it passes over each terrain vertex
    strictly between its footholds (the bracket found among those samples, else the carry)."""
    n = len(swings)
    t0 = np.array([sw.t0 for sw in swings], float)
    t1 = np.array([sw.t1 for sw in swings], float)
    times = np.linspace(t0, t1, SWING_SAMPLES, axis=1)            # (n, samples)
    owner = np.repeat(np.arange(n), SWING_SAMPLES)
    x, z = _stack(swings, owner).position(times.reshape(-1))
    xs_rows = x.reshape(n, SWING_SAMPLES)
    inner, who, lo, hi, flo, fhi = [], [], [], [], [], []
    for k, sw in enumerate(swings):
        xa, xb = sw.start[0], sw.end[0]
        v = vx[(vx > xa) & (vx < xb)]
        if not v.size:
            continue
        row = xs_rows[k]
        i = np.clip(np.searchsorted(row, v, side="left"), 1, SWING_SAMPLES - 1)
        a, b, fa, fb = times[k, i - 1], times[k, i], row[i - 1] - v, row[i] - v
        bad = ~((fa < 0.0) & (fb >= 0.0))
        if bad.any():             # not bracketed by the samples: the whole swing (x increases)
            c0, c1 = sw.t0, sw.t1
            a, b = np.where(bad, c0, a), np.where(bad, c1, b)
            fa = np.where(bad, sw.position(a)[0] - v, fa)
            fb = np.where(bad, sw.position(b)[0] - v, fb)
        inner.append(v)
        who.append(np.full(v.size, k))
        lo.append(a)
        hi.append(b)
        flo.append(fa)
        fhi.append(fb)
    if inner:
        who_v = np.concatenate(who)
        stack = _stack(swings, who_v)
        before, after = _crossing_times(stack, np.concatenate(inner), np.concatenate(lo),
                                        np.concatenate(hi), np.concatenate(flo),
                                        np.concatenate(fhi))
        xc, zc = _stack(swings, np.concatenate([who_v, who_v])).position(
            np.concatenate([before, after]))
        owner = np.concatenate([owner, who_v, who_v])
        x, z = np.concatenate([x, xc]), np.concatenate([z, zc])
    return owner, x, z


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
    contacts = [_Stance(0.0 if k == 0 else touch[k - 1],
                        touch[k] if k < len(touch) else apex[-1]) for k in range(len(feet))]
    terrain, need = problem.terrain, float(problem.robot.swing_clearance)
    swings = plan_swings(feet, contacts, [s.x for s in steps], terrain, path, need)
    clear, height = Worst(), Worst()
    if swings:
        owner, x, z = _swing_samples(swings, np.asarray(terrain.vertices_x, float))
        xa = np.array([sw.start[0] for sw in swings], float)[owner]
        xb = np.array([sw.end[0] for sw in swings], float)[owner]
        between = (x > xa) & (x < xb)
        margin = np.full(x.shape, np.inf)
        # swing_clearance SWING_RELIEF or further from both footholds, above the terrain closer
        far = np.minimum(x[between] - xa[between], xb[between] - x[between]) >= SWING_RELIEF
        margin[between] = (z[between] - np.asarray(terrain.height(x[between]), float).reshape(-1)
                           - np.where(far, need, 0.0))
        lowest = np.full(len(swings), np.inf)
        np.minimum.at(lowest, owner, margin)
        seen = np.zeros(len(swings), bool)
        seen[owner[between]] = True
    for k, sw in enumerate(swings):
        where = f"steps[{sw.foothold - 1}].to"
        if seen[k]:
            clear.see(-float(lowest[k]), where, "spec.robot.swing_clearance")
        height.see(sw.lift - sw.headroom, where, "the CoM's height above the chord meanwhile")
    failing = [s for s in swings if not s.ok]
    note = {}
    if failing:
        r = Reason.SWING_CLEARANCE
        note = {"note": f"steps[{failing[0].foothold - 1}]: {r.message} (reason {int(r)}); "
                        f"{r.hint}"}
    return {"swing_clearance": clear.entry(SWING_TOL),
            "swing_height": height.entry(0.0, "<", **note)}
