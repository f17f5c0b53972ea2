"""Plans on the rough terrain: the shipped rough problem (foothold NLP, greedy plans and their
shares), the 6 m rough terrain of the whole-sequence targets (:data:`SEQUENCE_SPEC`: greedy, dp,
nlp, dp over a velocity range, dp against candidates in reach), ``import planner`` and
``planner solve`` as subprocesses, and the plan time against steps."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from typing import Callable

import numpy as np
import yaml

from ..compath.planning import plan_com_path
from ..planners import solve
from ..planners.common import build_foothold_nlp, step_model
from ..spec.loader import load_problem
from ..problems import PROBLEMS_DIR
from ..step.foot_nlp import FootholdNLP
from ..step.grid import grid_search
from ..step.refine import nlp_search
from .timing import ROOT, Row, _row, measure

def rough_problem(goal_x: float | None = None, max_steps: int | None = None):
    """The shipped rough-terrain problem, its goal moved so that the plan takes ~20 steps."""
    raw = yaml.safe_load((PROBLEMS_DIR / "rough.yaml").read_text())
    raw["gait"]["goal_x"] = 1.45 if goal_x is None else goal_x
    if max_steps is not None:
        raw["gait"]["max_steps"] = max_steps
    return load_problem(raw)


def nlp_rows(plan, problem, repeats: int) -> tuple[list[Row], dict]:
    path, terrain, model = plan.path, problem.terrain, step_model(problem)
    builds = measure(lambda: build_foothold_nlp(problem, path), max(1, repeats // 2), warmup=0)
    nlp: FootholdNLP = build_foothold_nlp(problem, path)
    grids = [(s, grid_search(path, terrain, s.back, s.v_back, s.v_front, model,
                             problem.solver.grid_step, problem.gait.progress_weight,
                             problem.solver.tie_break)) for s in plan.steps]
    per_step, per_solve, solves, solves_all = [], [], 0, 0
    for prune in (True, False):
        for _ in range(repeats):
            for s, grid in grids:
                started = time.perf_counter()
                res = nlp_search(nlp, path, terrain, s.back, s.v_back, s.v_front, model, grid,
                                 problem.gait.progress_weight, prune=prune)
                took = time.perf_counter() - started
                if prune:
                    per_step.append(took)
                    solves += res.solves
                    if res.solves:
                        per_solve.append(took / res.solves)
                else:
                    solves_all += res.solves
    n = len(plan.steps) * repeats
    info = {"pieces": nlp.P, "node_constraints": nlp.n_node_g,
            "solves_per_step": solves / n, "solves_per_step_without_pruning": solves_all / n}
    rows = [_row("NLP build (CasADi + Ipopt)", builds, target=1.0),
            _row("NLP re-solve per step", per_step, target=0.030,
                 note=f"{solves / n:.1f} solves/step ({solves_all / n:.1f} unpruned)"),
            _row("NLP per-piece solve (incl. check)", per_solve)]
    return rows, info


def _goal_after(plan, steps: int) -> float:
    return float(plan.steps[steps - 1].front[0]) - 1e-9


def plan_rows(repeats: int, quick: bool) -> tuple[list[Row], dict, object, object, list]:
    problem = rough_problem()
    problem = replace(problem, solver=replace(problem.solver, planner="greedy"))
    started = time.perf_counter()
    plan = solve(problem)                        # the first plan: the NLP is built in it
    cold = time.perf_counter() - started
    times, shares = [], {"path": [], "build": [], "grid": [], "nlp": [], "other": []}
    for _ in range(repeats):
        started = time.perf_counter()
        p = solve(problem)
        times.append(time.perf_counter() - started)
        grid = sum(s.grid.seconds for s in p.steps)
        nlp = sum(s.nlp.seconds for s in p.steps if s.nlp)
        for key, val in (("path", p.timings.get("path", np.nan)),
                         ("build", p.timings.get("nlp_build", np.nan)), ("grid", grid),
                         ("nlp", nlp), ("other", p.timings.get("steps", np.nan) - grid - nlp)):
            shares[key].append(val)
    rows = [_row(f"plan {len(plan.steps)} steps, rough (grid + NLP)", times, target=1.0,
                 note=f"first plan in this process {cold:.3f} s")]
    for key, name, note in (("path", "CoM path planning", "planner.compath (not tuned here)"),
                            ("build", "NLP build", ""), ("grid", "grid searches", ""),
                            ("nlp", "NLP searches", ""),
                            ("other", "step records, re-evaluation", "planner.planners.common")):
        if np.isfinite(shares[key]).all():     # a share the plan's timings do not report: none
            rows.append(_row(f"  of which {name}", shares[key], note=note))
    scaling = []
    for n in ((5, 20) if quick else (5, 10, 15, 20)):
        prob_n = rough_problem(goal_x=_goal_after(plan, min(n, len(plan.steps))))
        prob_n = replace(prob_n, solver=replace(prob_n.solver, planner="greedy"))
        t = measure(lambda: solve(prob_n), max(1, repeats // 2), warmup=0)
        scaling.append({"steps": n, "median_s": float(np.median(t)), "min_s": float(t.min())})
    return rows, {"steps": len(plan.steps), "first_plan_s": cold}, plan, problem, scaling


#: The 6 m rough terrain of the whole-sequence targets: 0.15-0.35 m steps, 5 mm grid, the CoM
#: path through fixed waypoint heights (a level path would make S zero everywhere).
SEQUENCE_SPEC = {
    "name": "rough_6m",
    "terrain": {"generator": "rough", "x_range": [-1.0, 6.0], "spacing": 0.1,
                "amplitude": 0.03, "seed": 7},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.97, "heading": 0},
                 "waypoints": [{"x": 0.6, "z": 1.02, "heading": 0},
                               {"x": 2.1, "z": 0.93, "heading": 0},
                               {"x": 3.6, "z": 1.03, "heading": 0},
                               {"x": 5.7, "z": 0.95, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 5.3},
}


def sequence_rows(repeats: int, quick: bool) -> tuple[list[Row], list[dict]]:
    """greedy, dp and nlp on the 6 m rough terrain (one CoM path), and dp over a velocity range;
    the totals of each, and dp's time against the candidates in reach."""
    problem = load_problem(SEQUENCE_SPEC)
    path = plan_com_path(problem.terrain, problem.robot, problem.com_path, gait=problem.gait)
    rows, totals = [], {}
    for name, target in (("greedy", None), ("dp", 1.0), ("nlp", 2.0)):
        solve(problem, path_plan=path, planner=name)          # builds what it caches
        times = measure(lambda: solve(problem, path_plan=path, planner=name), repeats, warmup=0)
        plan = solve(problem, path_plan=path, planner=name)
        totals[name] = (len(plan.steps), plan.total_cost)
        rows.append(_row(f"{name}, 6 m rough ({len(plan.steps)} steps)", times, target=target,
                         note=f"total S {plan.total_cost:.4g}"))
    ranged = replace(problem, gait=replace(problem.gait, apex_velocity=(0.7, 1.3)))
    levels = 3 if quick else 9
    ranged = replace(ranged, solver=replace(ranged.solver, velocity_levels=levels))
    times = measure(lambda: solve(ranged, path_plan=path, planner="dp"), 1, warmup=0)
    plan = solve(ranged, path_plan=path, planner="dp") if quick else None
    rows.append(_row(f"dp, 6 m rough, apex velocity [0.7, 1.3] at {levels} levels", times,
                     target=5.0 if levels == 9 else None,
                     note="" if plan is None else f"total S {plan.total_cost:.4g}"))
    scaling = []
    for grid in ((0.02, 0.01) if quick else (0.02, 0.01, 0.005, 0.0025)):
        fine = replace(problem, solver=replace(problem.solver, grid_step=grid))
        t = measure(lambda: solve(fine, path_plan=path, planner="dp"), 1, warmup=0)
        reach = (problem.robot.step_length[1] - problem.robot.step_length[0]) / grid
        scaling.append({"grid_step_m": grid, "candidates_in_reach": round(reach),
                        "median_s": float(np.median(t))})
    return rows, scaling


def subprocess_rows(repeats: int, quick: bool) -> list[Row]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [env.get("PYTHONPATH")] if p])
    run = lambda args: subprocess.run([sys.executable, *args], env=env, capture_output=True,
                                      check=False)
    imports = measure(lambda: run(["-c", "import planner"]), repeats, warmup=1)
    bare = measure(lambda: run(["-c", "pass"]), repeats, warmup=0)
    rows = [_row("import planner (subprocess)", imports, target=1.5,
                 note=f"bare interpreter {np.median(bare):.3f} s")]
    spec = PROBLEMS_DIR / ("flat.yaml" if quick else "rough.yaml")
    with tempfile.TemporaryDirectory() as out:
        args = ["-m", "planner", "solve", str(spec), "--quiet", "--out", out]
        if quick:
            args.append("--no-figures")
        solves = measure(lambda: run(args), max(1, repeats // 2), warmup=0)
    label = "planner solve " + spec.name + (" --no-figures" if quick else " (with figures)")
    rows.append(_row(label, solves, target=3.0))
    return rows



def greedy_spec() -> dict:
    """:data:`SEQUENCE_SPEC` planned greedily: the 36-step plan of the Performance II targets."""
    spec = json.loads(json.dumps(SEQUENCE_SPEC))
    spec["solver"] = {"planner": "greedy"}
    return spec


def family_spec(z_samples: int = 41) -> dict:
    """:data:`SEQUENCE_SPEC` with its 4 waypoint heights free, ``z_samples`` heights each."""
    spec = json.loads(json.dumps(SEQUENCE_SPEC))
    for waypoint in spec["com_path"]["waypoints"]:
        waypoint.pop("z")
    spec["com_path"]["z_samples"] = z_samples
    return spec



def plan_steps_table(say: Callable[[str], None] = lambda msg: None,
                     counts=(6, 12, 18, 24, 30, 36), repeats: int = 3) -> list[dict]:
    """Greedy plan time against steps on the 36-step problem (goal moved after each count of
    steps), in this process after one warm-up plan; per step should stay flat (linear time)."""
    say("  plan time against steps (36-step problem) ...")
    spec = greedy_spec()
    full = solve(load_problem(spec))
    out = []
    for n in counts:
        n = min(n, len(full.steps))
        spec["gait"]["goal_x"] = _goal_after(full, n)
        prob_n = load_problem(spec)
        times = measure(lambda: solve(prob_n), repeats, warmup=0)
        out.append({"steps": n, "median_s": float(np.median(times)), "min_s": float(times.min()),
                    "per_step_ms": 1e3 * float(np.median(times)) / n})
    return out

