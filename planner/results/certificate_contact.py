"""The certificate's check of the plan's ``contact`` records against its own dense measurements.

Step ``k`` (1-based) stands on foothold ``k - 1`` from its apex to the transition and on
foothold ``k`` from the transition to its apex; the certificate's integrated samples of those
two half-stances give the step's largest friction ratio and smallest normal force (its own
formula of the contact force along the leg, written out here) and the leg's clearance: the
smallest height of the leg over the terrain vertices under it, and of the CoM over the ground
(the leg's height taken from the CoM end here, from the foot end in the planner).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.dynamics import G
from .certificate_checks import Worst, check

#: Relative mismatch allowed between a recorded friction ratio or normal force (the planner's,
#: at its nodes) and the certificate's (on the integrated samples, between the nodes too) [-].
#: With each half-stance measured on its own side of a path joint (a sample on a joint up to
#: rounding taken on it), the disagreement measured on the shipped plans (planners greedy, with
#: foot_search grid and nlp, dp and nlp) is at most 1e-5 (normal force) and 5e-15 (friction
#: ratio): a margin of 200 and more.
CONTACT_RTOL = 2e-3
#: Absolute slack on the same [-, G]: where a measure is near zero.
CONTACT_ATOL = 1e-6
#: Slack on the clearance [m]: the planner's nodes and the certificate's samples are different
#: instants of the stance (measured: at most 3e-15 m on the shipped plans).
CLEARANCE_TOL = 5e-4


#: A sample within this of a path joint [m, relative to max(1, |x|)] is on the joint: an
#: integration leg ends there at an event, up to rounding.
JOINT_TOL = 1e-12


def _half_stance(path, foot, t_y, front: bool, joint_side: float):
    """x, z, zdd [m, m, m/s^2] of the samples of one foot's stance before (``front``) or after
    the apex over it.

    d2z/dx2 jumps at a path joint, so the side matters there: the half-stance before the apex
    lies left of the foot, the one after it right of the foot (samples that round past the foot
    by an ulp are taken at the foot), and a sample on a joint (up to :data:`JOINT_TOL`: an
    integration leg ends there, at an event) is taken on the piece
    towards ``joint_side`` (-inf: the one before, +inf: the one after). A foot on a joint,
    placed there up to rounding, leaves either side possible for the planner's nodes: the
    check accepts the measure of either."""
    _t, y = t_y
    x, xd = np.asarray(y[0], float), np.asarray(y[1], float)
    keep = x <= foot[0] + 1e-12 if front else x >= foot[0] - 1e-12
    x, xd = x[keep], xd[keep]
    at = np.minimum(x, foot[0]) if front else np.maximum(x, foot[0])
    # a sample on a joint up to rounding (an integration leg ends there, at an event) is on it
    joints = np.asarray(path.x_breaks, float)[1:-1]
    if joints.size and at.size:
        near = joints[np.argmin(np.abs(at[:, None] - joints[None, :]), axis=1)]
        joint = np.abs(at - near) <= JOINT_TOL * np.maximum(1.0, np.abs(near))
        at = np.where(joint, np.nextafter(near, joint_side), at)
    g, dg, d2g = (np.asarray(v, float) for v in path.derivatives(at))
    px, pz = float(foot[0]), float(foot[1])
    xdd = (x - px) * (d2g * xd**2 + G) / (g - pz - (x - px) * dg)
    return x, g, d2g * xd**2 + dg * xdd


def measure(path, foot, halves, terrain) -> tuple[float, float, float]:
    """(largest friction ratio, smallest normal force [G], smallest leg clearance [m]) over the
    ``halves`` (x, z, zdd) of a step's stances on ``foot`` (one per half)."""
    ratio, normal_min, clearance = 0.0, math.inf, math.inf
    for (px, pz), (x, z, zdd) in zip(foot, halves):
        if not x.size:
            continue
        m = float(terrain.slope(px))
        push = (zdd + G) / (z - pz)                     # the force along the leg, per unit mass
        fx, fz = push * (x - px), push * (z - pz)
        normal = (fz - m * fx) / math.hypot(1.0, m)
        tangential = (fx + m * fz) / math.hypot(1.0, m)
        normal_min = min(normal_min, float(normal.min()) / G)
        ratio = max(ratio, float(np.max(np.where(normal > 0, np.abs(tangential)
                                                 / np.where(normal > 0, normal, 1.0), np.inf))))
        clearance = min(clearance, float(np.min(z - np.asarray(terrain.height(x), float))))
        for v in np.asarray(terrain.vertices_x, float):
            # strictly between foot and CoM (a vertex within 1e-9 m of either is not under it)
            under = ((v - px) * (x - v) > 0) & (abs(v - px) > 1e-9) & (np.abs(x - v) > 1e-9)
            if under.any():
                xu, zu = x[under], z[under]
                leg = zu - (xu - v) * (zu - pz) / (xu - px)
                clearance = min(clearance, float(np.min(leg)) - float(terrain.height(v)))
    return ratio, normal_min, clearance


def _value(v) -> float:
    """A contact number as written: a JSON number, or null (infinite); anything else, such as
    a number given as a string, is NaN."""
    if v is None:
        return math.inf
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return math.nan
    return float(v)


def read_measure(doc, rec: dict, key: str, where: str) -> float:
    """``rec[key]``, read strictly: null only for the friction ratio (an infinite ratio, a
    pulling foot); a missing or non-number value (a string, a bool, null elsewhere) is
    recorded as missing (check ``document``) and read as NaN."""
    v = _value(rec.get(key)) if key in rec else math.nan
    if math.isinf(v) and (rec.get(key) is not None or key == "max_friction_ratio"):
        return v
    if math.isnan(v) or math.isinf(v):
        doc.missing.append(f"{where}.{key}")
        return math.nan
    return v


def contact_checks(doc, path, feet, samples, terrain) -> dict[str, dict]:
    """``contact``: every step's recorded contact measures against the certificate's, and the
    plan's (the worst over its steps) against its steps'. Plans without the records (a user's
    planner may not measure them) are reported, not failed."""
    steps = doc.steps
    records = [s.contact for s in steps]
    if not steps or terrain is None or all(r is None for r in records):
        return {"contact": check(None, None, enforced=False,
                                 note="no contact records to compare")}
    ratio_err, normal_err, clearance_err = Worst(), Worst(), Worst()
    for k, (s, rec) in enumerate(zip(steps, records)):
        where = f"{s.where}.contact"
        if rec is None or (k not in samples or k + 1 not in samples):
            ratio_err.see(None, where if rec is None else f"{s.where}: no integrated stance")
            continue
        sides = [measure(path, (feet[k], feet[k + 1]),
                         (_half_stance(path, feet[k], samples[k], False, side),
                          _half_stance(path, feet[k + 1], samples[k + 1], True, side)), terrain)
                 for side in (-np.inf, np.inf)]

        def error(key: str, i: int, relative: bool) -> float:
            """The record's mismatch with the nearer of the two one-sided measures."""
            got = read_measure(doc, rec, key, where)
            if math.isnan(got):
                return math.nan
            errs = []
            for m in sides:
                want = m[i]
                if float(got) == want:
                    errs.append(0.0)
                    continue
                diff = abs(float(got) - want)
                errs.append(diff / (abs(want) + CONTACT_ATOL) if relative else diff)
            return min(errs)

        ratio_err.see(error("max_friction_ratio", 0, True), f"{where}.max_friction_ratio",
                      "the certificate's friction ratio")
        normal_err.see(error("min_normal_force", 1, True), f"{where}.min_normal_force",
                       "the certificate's normal force")
        clearance_err.see(error("min_leg_clearance", 2, False), f"{where}.min_leg_clearance",
                          "the certificate's leg clearance")
    top = doc.data.get("contact")
    overall = Worst()
    if isinstance(top, dict):
        measured = [r for r in records if r is not None]
        for key, pick in (("max_friction_ratio", max), ("min_normal_force", min),
                          ("min_leg_clearance", min)):
            values = [_value(r.get(key)) for r in measured]
            want = math.nan if any(math.isnan(v) for v in values) else pick(values)
            got = read_measure(doc, top, key, "contact")
            overall.see(0.0 if got == want else abs(got - want), f"contact.{key}",
                        f"the worst of steps[].contact.{key}")
    else:
        overall.see(None, "contact")
    return {"contact_friction_ratio": ratio_err.entry(CONTACT_RTOL),
            "contact_normal_force": normal_err.entry(CONTACT_RTOL),
            "contact_leg_clearance": clearance_err.entry(CLEARANCE_TOL),
            "contact": overall.entry(0.0)}
