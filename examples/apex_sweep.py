"""Sweep the apex velocity: how the strain-energy landscape and the plan change with speed.

    python examples/apex_sweep.py

The paper (Figs. 7, 8) reports that a faster apex velocity lowers the cost landscape and a
slower one raises it. The CoM path does not depend on the speed, so it is planned once and
reused for every velocity (``solve(..., path_plan=...)``).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

import planner
from planner.compath.planning import plan_com_path
from planner.planners.common import step_model

SPEC = Path(__file__).resolve().parent.parent / "problems" / "paper_fig5a.yaml"
VELOCITIES = (0.6, 0.75, 1.0, 1.25, 1.5)      # apex velocities [m/s]


def main(velocities=VELOCITIES) -> list[dict]:
    # -- 1. Problem and its CoM path (once) -----------------------------------------------
    problem = planner.load_problem(SPEC)
    problem = replace(problem, solver=replace(problem.solver, foot_search="grid"))
    path_plan = plan_com_path(problem.terrain, problem.robot, problem.com_path,
                              method=problem.solver.path_search, gait=problem.gait)
    path, terrain = path_plan.path, problem.terrain

    # -- 2. Candidate second feet over the whole terrain ahead of F0 ----------------------
    f0 = np.array([problem.gait.first_foot, terrain.height(problem.gait.first_foot)])
    xs = terrain.candidates(0.01, f0[0] + 0.05, path.x_range[1] - 0.05)
    feet = np.column_stack([xs, terrain.height(xs)])
    model = replace(step_model(problem), step_length=(0.0, np.inf))   # no step window here

    # -- 3. The landscape and the plan at each velocity -----------------------------------
    rows = []
    for v in velocities:
        land = planner.cost_landscape(path, f0, feet, v, v, model)
        ok = land.feasible
        sproblem = replace(problem, gait=replace(problem.gait, apex_velocity=v))
        try:
            plan = planner.solve(sproblem, path_plan=path_plan)
        except planner.InfeasibleError as exc:
            plan = exc.partial
        rows.append({"v": v, "feasible": ok, "cost": land.cost, "steps": len(plan.steps),
                     "status": plan.status, "total": plan.total_cost,
                     "first": plan.steps[0].front[0] if plan.steps else np.nan})

    # -- 4. Statistics over the candidates feasible at every velocity ---------------------
    common = np.logical_and.reduce([r["feasible"] for r in rows])
    print(f"{len(feet)} candidate feet, {common.sum()} feasible at every velocity")
    print(f"{'v [m/s]':>8} {'feasible':>8} {'min S':>9} {'median S':>9} {'mean S':>9} "
          f"{'steps':>5} {'total S':>9} {'F1 x [m]':>9}  status")
    for r in rows:
        c = r["cost"][common]
        r["mean"] = float(np.mean(c)) if c.size else np.nan
        print(f"{r['v']:8.2f} {int(r['feasible'].sum()):8d} {np.min(c):9.4g} "
              f"{np.median(c):9.4g} {r['mean']:9.4g} {r['steps']:5d} {r['total']:9.4g} "
              f"{r['first']:9.4f}  {r['status']}")
    means = [r["mean"] for r in rows]
    trend = "decreases" if np.all(np.diff(means) < 0) else "is not monotone"
    print(f"the mean S over the common candidates {trend} with the apex velocity")
    return rows


if __name__ == "__main__":
    main()
