"""Plug in your own step cost and your own limit: the research extension points.

    python examples/custom_cost.py

A cost is a :class:`planner.StepCost`: ``evaluate`` scores a batch of candidate steps from
their two stance phase curves (numpy), and an optional ``symbolic`` form (CasADi) lets the
foothold NLP refine it. A limit is a :class:`planner.StanceLimit` (a quantity bounded at every
node of both stances) or a :class:`planner.CandidateLimit` (a rule on the foothold). Both plug
into ``planner.solve(problem, cost=..., limits=[...])``, which keeps the grid search, the NLP,
the exact re-evaluation of each chosen step, the ``Plan``, its certificate and the plots.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

import planner
from planner.model.reasons import FIRST_USER_CODE
from planner.problems import shipped_problem


# -- 1. A cost with both forms: the integral of zd^2 over the step [m^3/s^2] ----------------------
def _trapezoid(f, x):
    """Trapezoid rule along the last axis (numpy rows, or a CasADi column)."""
    return 0.5 * ((x[1:] - x[:-1]) * (f[1:] + f[:-1]))


class VerticalSpeedCost(planner.StepCost):
    """How much the CoM moves vertically during a step: the integral of zd^2 dx [m^3/s^2]."""

    name = "vertical_speed"
    unit = "m^3/s^2"

    def evaluate(self, back, front, x1, x2):
        total = np.zeros(len(x1))
        for curves in (back, front):                    # nodes ordered outward from each foot
            f = np.nan_to_num(curves.zd**2)
            total += np.abs(np.sum(_trapezoid(f.T, curves.x.T), axis=0))
        return total

    def symbolic(self, back, front, x1, x2, nodes):
        total = 0
        for curve in (back, front):                     # per panel: (n, 1) node expressions
            part = 0
            for x, dz, w in zip(curve.x, curve.dz, curve.w):
                part += ca.sum1(_trapezoid(dz**2 * w, x))
            total += ca.fabs(part)
        return total


# -- 2. A cost without a symbolic form: the peak |zdd| [m/s^2] (grid search only) ----------------
class PeakVerticalAcceleration(planner.StepCost):
    """max |zdd| over both stances of each candidate step [m/s^2]."""

    name = "peak_vertical_acceleration"
    unit = "m/s^2"

    def evaluate(self, back, front, x1, x2):
        peaks = [np.max(np.where(c.valid, np.abs(c.zdd), -np.inf), axis=1) for c in (back, front)]
        return np.maximum(*peaks)


# -- 3. A limit: cap the normal contact force (per unit mass) [m/s^2] ----------------------------
@dataclass(frozen=True)
class NormalForceCap(planner.StanceLimit):
    """The normal contact force per unit mass stays below ``f_max`` [m/s^2] (an actuator cap)."""

    f_max: float
    message = "normal force above the cap"
    hint = "raise the force cap, lower the apex velocity or flatten the CoM path"

    def values(self):
        return (self.f_max,)

    def stance_excess(self, stance, values):
        (f_max,) = values
        return stance.force[0] - f_max                  # numpy arrays or CasADi expressions


def main(name: str = "paper_fig5d") -> dict[str, planner.Plan]:
    # -- 4. One problem, one CoM path, several costs and limits ----------------------------------
    problem = planner.load_problem(shipped_problem(name))
    path_plan = planner.plan_com_path(problem.terrain, problem.robot, problem.com_path,
                                      gait=problem.gait)
    grid_only = replace(problem, solver=replace(problem.solver, foot_search="grid"))
    plans = {
        "strain energy S": planner.solve(problem, path_plan=path_plan),
        "vertical speed": planner.solve(problem, path_plan=path_plan, cost=VerticalSpeedCost()),
        "peak |zdd| (grid)": planner.solve(grid_only, path_plan=path_plan,
                                           cost=PeakVerticalAcceleration()),
        "S, normal force <= 1.014 G": planner.solve(problem, path_plan=path_plan,
                                                    limits=[NormalForceCap(1.014 * planner.G)]),
    }
    # -- 5. Each plan certifies itself (a user's limit included); report what the cap rejected --
    for label, plan in plans.items():
        checked = plan.verify()
        capped = sum(int(np.sum(s.landscape.reason >= FIRST_USER_CODE))
                     for s in plan.steps)
        print(f"{label:>27}: {len(plan.steps):2d} steps, total {plan.total_cost:.4g}, "
              f"certificate {'ok' if checked.verification['ok'] else 'FAILED'}, "
              f"{capped} candidates rejected by a user limit")
    return plans


if __name__ == "__main__":
    main()
