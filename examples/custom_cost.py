"""Swap in your own step cost: the research extension point.

    python examples/custom_cost.py

``cost_landscape`` returns, for every candidate front foot, the transition and both stance
phase curves (``back_stance`` on [back foot, transition], ``front_stance`` on [transition,
front foot]) with their velocities and accelerations. Any cost computed from those can drive
the footstep choice: score the candidates, mark infeasible ones NaN, and let
``planner.step.select.select`` apply the same selection rule (progress weight, tie break) that the
built-in strain-energy search uses. Here the custom cost is the peak vertical CoM acceleration
|zdd| over the two stances, compared with the paper's strain energy S.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

import planner
from planner.step.landscape import Landscape
from planner.compath.planning import plan_com_path
from planner.planners.common import apex_velocity, step_model
from planner.step.grid import candidate_feet
from planner.step.select import select

SPEC = Path(__file__).resolve().parent.parent / "problems" / "paper_fig5d.yaml"


# -- 1. A custom cost: one number per candidate, NaN where infeasible --------------------------
def peak_vertical_acceleration(land: Landscape) -> np.ndarray:
    """max |zdd| [m/s^2] over both stances of each candidate step."""
    peaks = []
    for c in (land.back_stance, land.front_stance):
        zdd = np.where(c.valid, np.abs(c.zdd), -np.inf)
        peaks.append(np.max(zdd, axis=1))
    cost = np.maximum(*peaks)
    return np.where(land.feasible, cost, np.nan)


def strain_energy(land: Landscape) -> np.ndarray:
    """The built-in cost, for comparison: S as computed by the landscape."""
    return land.cost


# -- 2. The sequential loop (Algorithm 1) with a pluggable cost ---------------------------------
def plan_footholds(problem, path, cost: Callable[[Landscape], np.ndarray],
                   spacing: float = 0.005) -> list[np.ndarray]:
    """Footholds from F0 to the goal, each step choosing the candidate that ``cost`` ranks best."""
    terrain, gait, solver = problem.terrain, problem.gait, problem.solver
    model = step_model(problem)
    back = np.array([gait.first_foot, terrain.height(gait.first_foot)])
    feet = [back]
    for i in range(1, gait.max_steps + 1):
        cand, slopes = candidate_feet(terrain, back[0], model.step_length, spacing)
        land = planner.cost_landscape(path, back, cand, apex_velocity(gait, i - 1),
                                      apex_velocity(gait, i), model,
                                      back_slope=float(terrain.slope(back[0])),
                                      front_slopes=slopes)
        k = select(cost(land), cand[:, 0] - back[0], gait.progress_weight, solver.tie_break)
        if k is None:
            raise planner.InfeasibleError(f"step {i}: no feasible foothold from x={back[0]:.3f} m")
        back = cand[k]
        feet.append(back)
        if back[0] >= gait.goal_x:
            break
    return feet


def main() -> dict[str, list[np.ndarray]]:
    # -- 3. Problem and CoM path (planned once, shared by both costs) ------------------------
    problem = planner.load_problem(SPEC)
    problem = replace(problem, gait=replace(problem.gait, progress_weight=2.0))
    path_plan = plan_com_path(problem.terrain, problem.robot, problem.com_path)
    path = path_plan.path

    # -- 4. Plan with each cost and compare ------------------------------------------------
    results = {name: plan_footholds(problem, path, fn)
               for name, fn in (("strain energy S", strain_energy),
                                ("peak |zdd|", peak_vertical_acceleration))}
    for name, feet in results.items():
        xs = ", ".join(f"{f[0]:+.3f}" for f in feet)
        print(f"{name:>16}: {len(feet) - 1} steps, foothold x [m]: {xs}")

    # -- 5. The built-in planner gives the same footholds for the S cost ---------------------
    grid = replace(problem, solver=replace(problem.solver, foot_search="grid"))
    builtin = planner.solve(grid, path_plan=path_plan)
    same = np.allclose(builtin.footholds, np.array(results["strain energy S"]))
    print(f"built-in grid search agrees with the S loop above: {same}")
    return results


if __name__ == "__main__":
    main()
