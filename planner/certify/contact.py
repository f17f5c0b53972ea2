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
from .checks import Worst, check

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


class _Half:
    """The samples of one foot's stance before (``front``) or after the apex over it, and the
    points where the path is read for them.

    d2z/dx2 jumps at a path joint, so the side matters there: the half-stance before the apex
    lies left of the foot, the one after it right of the foot (samples that round past the foot
    by an ulp are taken at the foot), and a sample on a joint (up to :data:`JOINT_TOL`: an
    integration leg ends there, at an event) is taken on the piece towards a joint side (-inf:
    the one before, +inf: the one after). A foot on a joint, placed there up to rounding, leaves
    either side possible for the planner's nodes: the check accepts the measure of either."""

    def __init__(self, path, foot, t_y, front: bool) -> None:
        _t, y = t_y
        x, xd = np.asarray(y[0], float), np.asarray(y[1], float)
        keep = x <= foot[0] + 1e-12 if front else x >= foot[0] - 1e-12
        self.foot = foot
        self.x, self.xd = x[keep], xd[keep]
        self.at = np.minimum(self.x, foot[0]) if front else np.maximum(self.x, foot[0])
        self.joint = np.zeros(self.at.shape, bool)
        self.near = self.at
        # a sample on a joint up to rounding (an integration leg ends there, at an event) is on it
        joints = np.asarray(path.x_breaks, float)[1:-1]
        if joints.size and self.at.size:
            self.near = joints[np.argmin(np.abs(self.at[:, None] - joints[None, :]), axis=1)]
            self.joint = (np.abs(self.at - self.near)
                          <= JOINT_TOL * np.maximum(1.0, np.abs(self.near)))
        self.sided = bool(self.joint.any())      # whether the joint side changes anything

    def points(self, joint_side: float) -> np.ndarray:
        """Where the path is read: on a joint, a rounding towards ``joint_side``."""
        if not self.sided:
            return self.at
        return np.where(self.joint, np.nextafter(self.near, joint_side), self.at)

    def state(self, g, dg, d2g):
        """x, z, zdd [m, m, m/s^2] from the path's g, g', g'' at :meth:`points`."""
        px, pz = float(self.foot[0]), float(self.foot[1])
        x, xd = self.x, self.xd
        xdd = (x - px) * (d2g * xd**2 + G) / (g - pz - (x - px) * dg)
        return x, g, d2g * xd**2 + dg * xdd


def _half_stances(path, halves: list[_Half]) -> list[tuple]:
    """x, z, zdd [m, m, m/s^2] of every half on both joint sides (``(at -inf, at +inf)``, the
    same twice for a half without a sample on a joint), the path read once for all of them."""
    sides = (-np.inf, np.inf)
    pieces = [[h.points(side) for side in (sides if h.sided else sides[:1])] for h in halves]
    flat = [p for ps in pieces for p in ps]
    if not flat:
        return []
    g, dg, d2g = (np.asarray(v, float) for v in path.derivatives(np.concatenate(flat)))
    out, start = [], 0
    for h, ps in zip(halves, pieces):
        states = []
        for p in ps:
            cut = slice(start, start + p.size)
            states.append(h.state(g[cut], dg[cut], d2g[cut]))
            start += p.size
        out.append((states[0], states[-1]))
    return out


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
        vx = np.asarray(terrain.vertices_x, float)
        # the vertices strictly between foot and CoM at some sample (a vertex within 1e-9 m of
        # either is not under it), each against every sample (samples x vertices)
        lo, hi = min(px, float(x.min())), max(px, float(x.max()))
        v = vx[(vx > lo) & (vx < hi) & (np.abs(vx - px) > 1e-9)]
        if v.size:
            xs, zs, vv = x[:, None], z[:, None], v[None, :]
            under = ((vv - px) * (xs - vv) > 0) & (np.abs(xs - vv) > 1e-9)
            with np.errstate(invalid="ignore", divide="ignore"):
                leg = zs - (xs - vv) * (zs - pz) / (xs - px)
            hit = np.any(under, axis=0)
            if hit.any():
                lowest = np.min(np.where(under, leg, np.inf), axis=0)[hit]
                heights = lowest - np.asarray(terrain.height(v[hit]), float).reshape(-1)
                heights = heights[~np.isnan(heights)]
                if heights.size:
                    clearance = min(clearance, float(np.min(heights)))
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
    measured = [k for k, rec in enumerate(records)
                if rec is not None and k in samples and k + 1 in samples]
    halves = [h for k in measured for h in (_Half(path, feet[k], samples[k], False),
                                             _Half(path, feet[k + 1], samples[k + 1], True))]
    states = _half_stances(path, halves)
    per_step = {k: (states[2 * i], states[2 * i + 1], halves[2 * i].sided or
                    halves[2 * i + 1].sided) for i, k in enumerate(measured)}
    for k, (s, rec) in enumerate(zip(steps, records)):
        where = f"{s.where}.contact"
        if k not in per_step:
            ratio_err.see(None, where if rec is None else f"{s.where}: no integrated stance")
            continue
        back, front, sided = per_step[k]
        sides = [measure(path, (feet[k], feet[k + 1]), (back[i], front[i]), terrain)
                 for i in ((0, 1) if sided else (0,))]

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
