"""Performance benchmarks with their baselines: ``planner bench [--quick] [--json FILE]``.

Every figure is the median (and minimum) of repeated wall-clock runs on this machine; a ratio
compares with a baseline measured in the same run. Nothing here is asserted: the numbers are
reported, with the accuracy each method reached on the analytic reference.

Sections
--------
1. Cost landscape of many candidate footholds (exact phase) on the straight-path case of
   docs/math.md sections 3-4, where the transition and the energy are known in closed form.
2. Baselines for the same landscape: scipy ``solve_ivp`` + ``brentq`` candidate by candidate,
   and the paper's perturbation method at the Euler step count that reaches 1e-6 m.
3. The foothold NLP: build, and the re-solves of a 20-step plan on the rough terrain.
4. The 20-step plan (grid + NLP), ``import planner`` and ``planner solve`` as subprocesses.
5. Scaling tables: landscape time against candidates and nodes, plan time against steps.
6. Performance II (:func:`performance_ii`): the issue's targets, one row each (median, target,
   pass/miss), each measured alike for this tree and for the baseline release
   :data:`BASELINE_COMMIT` in child processes of the same run (PYTHONPATH at either), the two
   taking turns (five rounds of the in-process rows, every whole-process repeat), with the
   ratio baseline / now. The baseline is checked out by ``git worktree add`` into a temporary
   folder (removed afterwards) when the package runs from a git checkout, or given as a
   checkout (``--baseline PATH``); a row it cannot measure (an API it lacks) says why. Rows:
   ``import planner`` and ``python -m planner solve SPEC --no-figures --out TMP`` (and with
   figures) as whole processes, on :data:`SEQUENCE_SPEC` planned greedily (36 footholds)
   written to a temporary YAML, with their CPU seconds (a loaded machine stretches the wall
   clock, not those); that greedy plan in process; the foothold refinement per step
   (``StepRecord.nlp.seconds``); the CoM family with its 4 waypoint heights free at 41
   samples; dp and nlp on the same problem and CoM path. Then three scaling tables: plan time
   against steps (the same problem), landscape time against candidates, dp time against
   candidates in reach. ``--quick`` measures the imports, the greedy plan and ``planner solve
   --no-figures`` only, once each; the other rows say "not run with --quick".
7. Sweeps (:func:`sweep_section`, not with ``--quick``): the same sweep (the suite's rough
   ground, greedy) on an embedded Dask cluster of 1 and of 2 worker processes: plans per
   second, parallel efficiency from 1 to 2 workers (target >= 80 %) and the scheduling overhead
   per run against the median run (target <= 5 %), :mod:`planner.sweep.scaling`.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Callable

try:
    import resource  # CPU time of the child processes (POSIX)
except ImportError:
    resource = None

import casadi
import numpy as np
import scipy
import yaml
from numpy.polynomial import legendre as L
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .bench_ds import double_support_cost, force_jumps, format_double_support
from .compath.planning import plan_com_path
from .geometry.hermite import HermiteSegment
from .geometry.path import ComPath
from .model.dynamics import G, dw_dx
from .phase.energy import FIT_DEGREE, legendre_weighted_sums, strain_energy_from_moments
from .phase.transition import step_transitions
from .planners import solve
from .planners.common import build_foothold_nlp, step_model
from .results.io import write_atomic
from .spec.loader import load_problem
from .spec.shipped import PROBLEMS_DIR
from .step.foot_nlp import FootholdNLP
from .step.grid import grid_search
from .step.landscape import cost_landscape
from .step.model import StepModel
from .step.refine import nlp_search
from .sweep.scaling import measure_scaling

# -- the analytic reference case -----------------------------------------------------------------
SLOPE, OFFSET = 0.1, 1.0            # path z = SLOPE x + OFFSET [m] on [-0.5, 2.0] m
BACK = np.array([0.0, 0.02])        # back foot [m]
V_BACK, V_FRONT = 0.9, 1.0          # apex velocities [m/s]
TRANSITION_TARGET = 1e-6            # [m] transition accuracy the timed landscapes must reach
BENCH_NODES = 12                    # Chebyshev nodes per panel for the 1e-6 m landscape
ROUGH_STEPS = 20
ROOT = Path(__file__).resolve().parents[1]   # the folder holding the package


def _feet(count: int) -> np.ndarray:
    xs = np.linspace(0.15, 0.9, count)
    return np.stack([xs, 0.05 * np.sin(9.0 * xs)], axis=1)


def straight_case():
    """The straight path z = SLOPE x + OFFSET: w_i = v_i^2 + omega_i^2 (x - p_i)^2 (docs/math.md section 3)."""
    p0, p1 = np.array([-0.5, SLOPE * -0.5 + OFFSET]), np.array([2.0, SLOPE * 2.0 + OFFSET])
    return ComPath((HermiteSegment.make(p0, p1, p1 - p0, p1 - p0),))


def bump_case():
    """A single concave OGH (the tests' ``bump_path``): a curved case without closed form."""
    p0, control, p1 = np.array([-0.5, 1.0]), np.array([0.7, 1.25]), np.array([1.9, 0.95])
    return ComPath((HermiteSegment.make(p0, p1, 2 * (control - p0), 2 * (p1 - control)),))


def analytic_transition(feet: np.ndarray) -> np.ndarray:
    """Root in (p1, p2) of w1 = w2 for the straight case (docs/math.md section 4), cancellation-free."""
    o1 = G / (SLOPE * BACK[0] + OFFSET - BACK[1])
    o2 = G / (SLOPE * feet[:, 0] + OFFSET - feet[:, 1])
    a = o1 - o2
    b = -2.0 * (o1 * BACK[0] - o2 * feet[:, 0])
    c = o1 * BACK[0] ** 2 - o2 * feet[:, 0] ** 2 + V_BACK**2 - V_FRONT**2
    q = -0.5 * (b + np.sign(b) * np.sqrt(b * b - 4.0 * a * c))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.stack([q / a, c / q], axis=1)
    inside = (roots > BACK[0]) & (roots < feet[:, :1])
    return np.where(inside[:, 0], roots[:, 0], roots[:, 1])


def analytic_energy(feet: np.ndarray, x_tp: np.ndarray, points: int = 200) -> np.ndarray:
    """S of the straight case from the closed-form h = slope * xd, Gauss-Legendre on each side."""
    t, wts = L.leggauss(points)
    x1, x2 = BACK[0], feet[:, 0]
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments = 0.0
    for (a, b), (px, pz), v in (((x1, x_tp), (BACK[0], BACK[1]), V_BACK),
                                ((x_tp, x2), (feet[:, 0], feet[:, 1]), V_FRONT)):
        a, b = np.broadcast_to(a, x2.shape), np.broadcast_to(b, x2.shape)
        x = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * t
        px, pz = np.broadcast_to(px, x2.shape)[:, None], np.broadcast_to(pz, x2.shape)[:, None]
        omega2 = G / (SLOPE * px + OFFSET - pz)
        h = SLOPE * np.sqrt(v**2 + omega2 * (x - px) ** 2)
        quad = 0.5 * (b - a)[:, None] * wts * h
        moments = moments + legendre_weighted_sums((x - mid[:, None]) / half[:, None], quad)
    return strain_energy_from_moments(moments, half)


# -- timing --------------------------------------------------------------------------------------
@dataclass
class Row:
    """One benchmark line: seconds are medians / minima over ``repeats`` runs."""

    name: str
    median: float
    minimum: float
    repeats: int
    target: float | None = None      # [s]
    baseline: str | None = None
    ratio: float | None = None       # baseline median / this median (> 1: faster)
    note: str = ""

    @property
    def verdict(self) -> str:
        if self.target is None:
            return ""
        return "pass" if self.median <= self.target else "miss"


def measure(fn: Callable[[], object], repeats: int, warmup: int = 1) -> np.ndarray:
    """Wall-clock seconds of ``repeats`` calls after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        started = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - started
    return out


def _row(name, times, **kw) -> Row:
    times = np.asarray(times, float)
    return Row(name, float(np.median(times)), float(times.min()), len(times), **kw)


# -- 1. the landscape and its accuracy -----------------------------------------------------------
def landscape_accuracy(nodes: int, count: int = 200) -> dict:
    """Transition error [m] vs the closed form, and energy errors (relative) of the landscape."""
    feet = _feet(count)
    land = cost_landscape(straight_case(), BACK, feet, V_BACK, V_FRONT, StepModel(nodes=nodes))
    x_ref = analytic_transition(feet)
    S_ref = analytic_energy(feet, x_ref)
    bump = bump_case()
    curved = cost_landscape(bump, BACK, feet, V_BACK, V_FRONT, StepModel(nodes=nodes))
    fine = cost_landscape(bump, BACK, feet, V_BACK, V_FRONT, StepModel(nodes=40, subdivide=4))
    return {"nodes": nodes,
            "transition_error_m": float(np.nanmax(np.abs(land.transitions.x - x_ref))),
            "energy_rel_error": float(np.nanmax(np.abs(land.cost / S_ref - 1.0))),
            "curved_transition_error_m": float(np.nanmax(np.abs(curved.transitions.x
                                                                 - fine.transitions.x))),
            "curved_energy_rel_error": float(np.nanmax(np.abs(curved.cost / fine.cost - 1.0)))}


def time_landscape(count: int, nodes: int, repeats: int) -> np.ndarray:
    path, feet, model = straight_case(), _feet(count), StepModel(nodes=nodes)
    return measure(lambda: cost_landscape(path, BACK, feet, V_BACK, V_FRONT, model), repeats)


# -- 2. baselines --------------------------------------------------------------------------------
def ivp_candidate(path, foot, rtol: float = 1e-10) -> tuple[float, float]:
    """Transition x and S for one front foot: solve_ivp on dw/dx, brentq, the same energy."""
    def curve(px, pz, v, x_end):
        def rhs(x, w):
            g, dg, d2g = (float(val) for val in path.derivatives(x))
            return [dw_dx(x, w[0], g, dg, d2g, px, pz)]
        return solve_ivp(rhs, (px, x_end), [v**2], method="DOP853", rtol=rtol,
                         atol=rtol * 1e-2, dense_output=True).sol

    x1, x2 = float(BACK[0]), float(foot[0])
    w1 = curve(x1, float(BACK[1]), V_BACK, x2)
    w2 = curve(x2, float(foot[1]), V_FRONT, x1)
    x_tp = brentq(lambda x: w1(x)[0] - w2(x)[0], x1, x2, xtol=1e-14, rtol=1e-15)
    t, wts = L.leggauss(32)
    mid, half = 0.5 * (x1 + x2), 0.5 * (x2 - x1)
    moments = np.zeros(FIT_DEGREE + 1)
    for a, b, w in ((x1, x_tp, w1), (x_tp, x2, w2)):
        x = 0.5 * (a + b) + 0.5 * (b - a) * t
        h = path.derivatives(x)[1] * np.sqrt(w(x)[0])
        moments += legendre_weighted_sums((x - mid) / half, 0.5 * (b - a) * wts * h)
    return x_tp, float(strain_energy_from_moments(moments, half))


def ivp_landscape(feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    path = straight_case()
    out = np.array([ivp_candidate(path, f) for f in feet])
    return out[:, 0], out[:, 1]


def perturbation_steps_for(target: float, count: int, start: int = 1000,
                           most: int = 2**22) -> tuple[int, float]:
    """Euler steps per curve reaching ``target`` [m] transition error on the straight case, by
    doubling; returns (steps, error)."""
    feet = _feet(count)
    x_ref = analytic_transition(feet)
    steps = start
    while True:
        tr = step_transitions(straight_case(), BACK, feet, V_BACK, V_FRONT, phase="perturbation",
                              steps=steps)
        err = float(np.nanmax(np.abs(tr.x - x_ref)))
        if err <= target or steps >= most:
            return steps, err
        steps *= 2


# -- 3.-4. NLP and plans on the rough terrain ----------------------------------------------------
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


# -- Performance II: targets against the baseline release ----------------------------------------
#: The release the Performance II targets are measured against (the commit the issue starts from).
BASELINE_COMMIT = "0bea83a"

#: The measurements made in a child process, so that the working tree and the baseline are timed
#: by the same code: ``python -c PROBE '[{"kind": ..., "spec": ..., "repeats": ...}, ...]'``
#: imports ``planner`` from PYTHONPATH and prints one line ``PROBE {json}``: per kind the seconds
#: of each run, or ``unavailable`` with why (an API that package lacks), never a traceback. Only
#: the baseline's public API is used.
PROBE = r"""
import json, sys, time

def timed(fn, repeats):
    seconds = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        seconds.append(time.perf_counter() - started)
    return seconds

def measure(kind, spec, repeats):
    from planner import load_problem, plan_com_path, solve
    problem, out = load_problem(spec), {}
    if kind == "greedy":
        started = time.perf_counter()
        solve(problem)                          # the first plan builds what it caches
        out["first"] = time.perf_counter() - started
        plans = []
        out["times"] = timed(lambda: plans.append(solve(problem)), repeats)
        out["steps"] = len(plans[-1].steps)
        out["refine"] = [s.nlp.seconds for p in plans for s in p.steps if s.nlp is not None]
    elif kind == "family":
        run = lambda: plan_com_path(problem.terrain, problem.robot, problem.com_path,
                                    method="family", gait=problem.gait)
        run()
        out["times"] = timed(run, repeats)
    else:                                       # a whole-sequence planner on one CoM path
        path = plan_com_path(problem.terrain, problem.robot, problem.com_path, gait=problem.gait)
        out["steps"] = len(solve(problem, path_plan=path, planner=kind).steps)
        out["times"] = timed(lambda: solve(problem, path_plan=path, planner=kind), repeats)
    return out

report = {}
try:
    import planner
    report["package"] = planner.__file__
except Exception as exc:  # noqa: BLE001
    report["unavailable"] = f"import planner: {type(exc).__name__}: {exc}"
for run in json.loads(sys.argv[1]) if "package" in report else []:
    try:
        report[run["kind"]] = measure(run["kind"], run["spec"], run["repeats"])
    except Exception as exc:  # noqa: BLE001 - what the package cannot do is reported
        report[run["kind"]] = {"unavailable": f"{type(exc).__name__}: {exc}"}
print("PROBE " + json.dumps(report))
"""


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


def package_env(root: str | os.PathLike) -> dict:
    """The environment of a child process that imports ``planner`` from ``root``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root)] + [p for p in [env.get("PYTHONPATH")] if p])
    env.setdefault("MPLBACKEND", "Agg")
    return env


def probe(root: str | os.PathLike, runs: list[dict]) -> dict:
    """Run :data:`PROBE` on ``runs`` with ``planner`` from ``root``: kind -> its report
    (``{"unavailable": why}`` for a kind it could not measure), checked to come from ``root``."""
    with tempfile.TemporaryDirectory() as cwd:     # no package in the working folder shadows it
        done = subprocess.run([sys.executable, "-c", PROBE, json.dumps(runs)],
                              env=package_env(root), cwd=cwd, capture_output=True, text=True,
                              check=False)
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("PROBE ")]
    if lines:
        out = json.loads(lines[-1][len("PROBE "):])
        package = out.get("package")
        if package and not Path(package).resolve().is_relative_to(Path(root).resolve()):
            out = {"unavailable": f"planner was imported from {package}, not from {root}"}
    else:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        out = {"unavailable": f"the probe failed (exit {done.returncode}): {tail}"}
    why = {"unavailable": out["unavailable"]} if "unavailable" in out else None
    return {run["kind"]: why or out.get(run["kind"], {"unavailable": "not reported"})
            for run in runs}


def probe_in_turns(roots: dict, runs: list[dict], rounds: int) -> dict:
    """:func:`probe` of each root (name -> folder) in ``rounds`` rounds, the roots taking turns
    within each (a slow spell of the machine falls on both alike), each round with its share of
    every run's repeats: name -> kind -> the report, its lists (the timings) joined over the
    rounds, its other values the first round's."""
    share = [dict(run, repeats=max(1, math.ceil(run["repeats"] / rounds))) for run in runs]
    out: dict = {name: {} for name in roots}
    for _ in range(rounds):
        for name, root in roots.items():
            for kind, report in probe(root, share).items():
                have = out[name].setdefault(kind, report)
                if have is report or "unavailable" in have:
                    continue
                if "unavailable" in report:
                    out[name][kind] = report
                    continue
                for key, value in report.items():
                    if isinstance(value, list):
                        have[key] = have.get(key, []) + value
    return out


def _children_cpu() -> float:
    """CPU seconds (user + system) of the waited-for child processes so far; NaN without
    :mod:`resource` (not POSIX)."""
    if resource is None:
        return math.nan
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def process_times(roots: dict, args: list[str], repeats: int) -> dict:
    """Wall-clock seconds (``times``) and CPU seconds (``cpu``, all its processes) of
    ``python ARGS`` with ``planner`` from each of ``roots`` (name -> folder), the roots taking
    turns (a load on the machine falls on both alike); a failed run makes that root's entry
    ``{"unavailable": why}``."""
    out = {name: {"times": [], "cpu": []} for name in roots}
    with tempfile.TemporaryDirectory() as cwd:
        for _ in range(repeats):
            for name, root in roots.items():
                if "unavailable" in out[name]:
                    continue
                cpu, started = _children_cpu(), time.perf_counter()
                done = subprocess.run([sys.executable, *args], env=package_env(root), cwd=cwd,
                                      capture_output=True, text=True, check=False)
                took = time.perf_counter() - started
                if done.returncode != 0:
                    tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
                    out[name] = {"unavailable": f"exit {done.returncode}: {tail}"}
                else:
                    out[name]["times"].append(took)
                    out[name]["cpu"].append(_children_cpu() - cpu)
    return out


@contextmanager
def baseline_checkout(path: str | os.PathLike | None, commit: str = BASELINE_COMMIT):
    """The baseline's folder and what it is: ``path`` when given (a checkout holding
    ``planner/``), else ``commit`` checked out with ``git worktree add`` into a temporary folder
    (removed afterwards) when the package runs from a git checkout; ``(None, why not)`` else."""
    if path is not None:
        root = Path(path)
        if not (root / "planner" / "__init__.py").is_file():
            yield None, f"--baseline {root}: no planner/__init__.py in it"
        else:
            yield root, f"--baseline {root}"
        return
    git = lambda *a: subprocess.run(["git", "-C", str(ROOT), *a], capture_output=True,
                                    text=True, check=False)
    try:
        inside = git("rev-parse", "--is-inside-work-tree")
    except OSError as exc:
        yield None, f"git is not available ({exc}); give --baseline PATH"
        return
    if inside.returncode != 0 or inside.stdout.strip() != "true":
        yield None, "not run from a git checkout; give --baseline PATH"
        return
    with tempfile.TemporaryDirectory(prefix="planner-baseline-") as tmp:
        tree = Path(tmp) / "baseline"
        added = git("worktree", "add", "--detach", str(tree), commit)
        if added.returncode != 0:
            tail = (added.stderr.strip().splitlines() or ["failed"])[-1]
            yield None, f"git worktree add {commit} failed: {tail}"
            return
        try:
            yield tree, f"git worktree of {commit}"
        finally:
            git("worktree", "remove", "--force", str(tree))
            git("worktree", "prune")


def _stats(times) -> dict:
    t = np.asarray(times, float)
    return {"median": float(np.median(t)), "minimum": float(t.min()), "repeats": int(len(t))}


def target_row(name: str, target: float, now: dict, base: dict, note: str = "",
               key: str = "times") -> dict:
    """One Performance II row: this tree's median against ``target`` [s], the baseline's median
    and the ratio baseline / now (> 1: faster now); a side without ``key`` says why."""
    row = {"name": name, "target": target, "median": None, "minimum": None, "repeats": 0,
           "verdict": "", "baseline_median": None, "ratio": None, "note": note,
           "baseline_note": ""}
    if now.get(key):
        row.update(_stats(now[key]))
        row["verdict"] = "pass" if row["median"] <= target else "miss"
    else:
        row["note"] = now.get("unavailable", "not measured") + (f"; {note}" if note else "")
    if base.get(key):
        row["baseline_median"] = float(np.median(base[key]))
        if row["median"]:
            row["ratio"] = row["baseline_median"] / row["median"]
    else:
        row["baseline_note"] = base.get("unavailable", "not measured")
    cpu = [float(np.median(side["cpu"])) if side.get("cpu") and np.isfinite(side["cpu"]).all()
           else None for side in (now, base)]
    if cpu[0] is not None:      # a loaded machine stretches the wall clock, not the CPU time
        row["cpu_median"], row["baseline_cpu_median"] = cpu
        row["note"] = "; ".join(x for x in (row["note"], f"CPU {cpu[0]:.2f} s" + (
            "" if cpu[1] is None else f" (baseline {cpu[1]:.2f} s)")) if x)
    return row


def performance_ii(quick: bool, baseline: str | os.PathLike | None = None,
                   say: Callable[[str], None] = lambda msg: None) -> dict:
    """The targets of "Performance II" (rows of :func:`target_row`), this tree and the baseline
    release measured alike in child processes in this run, taking turns
    (:func:`probe_in_turns`, :func:`process_times`), and the plan-time-vs-steps table of the
    36-step problem (the other two scaling tables come with :func:`run`)."""
    reps = 1 if quick else 5
    greedy, family = greedy_spec(), family_spec()
    with baseline_checkout(baseline) as (base_root, base_what), \
            tempfile.TemporaryDirectory() as tmp:
        roots = {"now": ROOT} if base_root is None else {"now": ROOT, "base": base_root}
        say(f"Performance II: baseline {base_what} ...")
        runs = [{"kind": "greedy", "spec": greedy, "repeats": reps}]
        if not quick:
            runs += [{"kind": "family", "spec": family, "repeats": 7},
                     {"kind": "dp", "spec": SEQUENCE_SPEC, "repeats": reps},
                     {"kind": "nlp", "spec": SEQUENCE_SPEC, "repeats": reps}]
        rounds = 1 if quick else reps
        say(f"  greedy 36-step plan, CoM family, dp, nlp in child processes, {rounds} "
            f"round(s), {' and '.join(roots)} taking turns ...")
        res = probe_in_turns(roots, runs, rounds)
        say("  import planner, planner solve as whole processes ...")
        spec_file = Path(tmp) / "rough_6m.yaml"
        spec_file.write_text(yaml.safe_dump(greedy, sort_keys=False))
        solve_args = ["-m", "planner", "solve", str(spec_file), "--out", str(Path(tmp) / "out")]
        imports = process_times(roots, ["-c", "import planner"], 3 if quick else 9)
        bare = process_times({"now": ROOT}, ["-c", "pass"], 3)["now"]["times"]
        no_figs = process_times(roots, solve_args + ["--no-figures"], 1 if quick else 5)
        figs = None if quick else process_times(roots, solve_args, 3)
        steps_table = [] if quick else plan_steps_table(say)
    skipped, missing = ({"unavailable": "not run with --quick"},
                        {"unavailable": f"not measured: {base_what}"})
    now = lambda key: res["now"].get(key, skipped)
    base = lambda key: res["base"].get(key, skipped) if "base" in res else missing
    pick = lambda d, name: skipped if d is None else d.get(name, missing)
    now_g = now("greedy")
    rows = [target_row("import planner (whole process)", 0.25, imports["now"],
                       pick(imports, "base"), note=f"bare interpreter {np.median(bare):.3f} s"),
            target_row(f"greedy plan, {now_g.get('steps', '?')} steps, in process", 0.3, now_g,
                       base("greedy"), note=f"first plan in its process {now_g['first']:.2f} s"
                       if "first" in now_g else ""),
            target_row("planner solve --no-figures (whole process)", 1.0, no_figs["now"],
                       pick(no_figs, "base")),
            target_row("planner solve with figures (whole process)", 2.0, pick(figs, "now"),
                       pick(figs, "base")),
            target_row("foothold refinement per step", 0.001, now_g, base("greedy"),
                       key="refine", note="StepRecord.nlp.seconds of the greedy plans"),
            target_row("CoM family, 4 free waypoints x 41 heights", 0.050, now("family"),
                       base("family")),
            target_row("dp, same problem and CoM path", 0.5, now("dp"), base("dp")),
            target_row("nlp, same problem and CoM path", 1.0, now("nlp"), base("nlp"))]
    return {"baseline": {"commit": BASELINE_COMMIT, "source": base_what,
                         "measured": base_root is not None},
            "rows": rows, "plan_steps": steps_table}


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


# -- the whole run -------------------------------------------------------------------------------
def machine() -> dict:
    return {"platform": platform.platform(), "processor": platform.processor(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "casadi": casadi.__version__}


def run(quick: bool = False, progress: Callable[[str], None] | None = None,
        baseline: str | os.PathLike | None = None) -> dict:
    """All benchmarks; returns the JSON-ready report. ``baseline``: a checkout of the baseline
    release for Performance II (default: :data:`BASELINE_COMMIT` in a temporary git worktree)."""
    say = progress or (lambda msg: None)
    reps = 3 if quick else 15
    count = 200 if quick else 1000
    rows: list[Row] = []
    accuracy = {}

    say("landscape accuracy against the closed form ...")
    for n in (BENCH_NODES, 20):
        accuracy[f"exact_{n}_nodes"] = landscape_accuracy(n, count=200)
    say(f"landscape of {count} candidates ...")
    fast = time_landscape(count, BENCH_NODES, reps)
    default = time_landscape(count, 20, reps)

    say("baseline: solve_ivp + brentq, candidate by candidate ...")
    sub = 3 if quick else 40
    feet = _feet(count)[np.linspace(0, count - 1, sub).astype(int)]
    ivp_times = measure(lambda: ivp_landscape(feet), 1 if quick else 3, warmup=0) * (count / sub)
    x_ivp, S_ivp = ivp_landscape(feet)
    x_ref = analytic_transition(feet)
    accuracy["solve_ivp_rtol_1e-10"] = {
        "transition_error_m": float(np.max(np.abs(x_ivp - x_ref))),
        "energy_rel_error": float(np.max(np.abs(S_ivp / analytic_energy(feet, x_ref) - 1.0))),
        "candidates_measured": sub}
    ivp = _row(f"baseline solve_ivp+brentq x{count}", ivp_times,
               note=f"measured on {sub} candidates, scaled x{count / sub:.1f}")

    # Euler needs ~1e5 nodes per curve here: the candidates go in chunks that fit in memory
    # (each node holds ~15 doubles), and one chunk's time is scaled to the whole landscape.
    say("baseline: perturbation method, doubling the Euler steps to 1e-6 m ...")
    chunk = 4 if quick else 10
    steps, err = perturbation_steps_for(TRANSITION_TARGET, chunk,
                                        most=8000 if quick else 2**22)
    accuracy["perturbation"] = {"steps": steps, "transition_error_m": err,
                                "candidates_measured": chunk}
    model_p = StepModel(phase="perturbation", perturbation_steps=steps)
    pert_feet, path = _feet(chunk), straight_case()
    pert = measure(lambda: cost_landscape(path, BACK, pert_feet, V_BACK, V_FRONT, model_p),
                   1 if quick else 3, warmup=0) * (count / chunk)
    pert_row = _row(f"baseline perturbation ({steps} steps) x{count}", pert,
                    note=f"chunks of {chunk} candidates: one chunk x{count / chunk:.0f}"
                         + (", capped below 1e-6 m (--quick)" if err > TRANSITION_TARGET else ""))

    rows.append(_row(f"landscape x{count}, exact, {BENCH_NODES} nodes", fast, target=0.020,
                     baseline=ivp.name, ratio=ivp.median / float(np.median(fast)),
                     note=f"vs perturbation {pert_row.median / float(np.median(fast)):.0f}x"))
    rows.append(_row(f"landscape x{count}, exact, 20 nodes (default)", default, target=0.020,
                     baseline=ivp.name, ratio=ivp.median / float(np.median(default))))
    rows += [ivp, pert_row]

    say("plans on the rough terrain ...")
    plan_r, plan_info, plan, problem, plan_scaling = plan_rows(2 if quick else 7, quick)
    say("foothold NLP ...")
    nlp_r, nlp_info = nlp_rows(plan, problem, 1 if quick else 3)
    rows += nlp_r + plan_r
    say("whole-sequence planners on a 6 m rough terrain ...")
    seq_r, dp_scaling = sequence_rows(1 if quick else 3, quick)
    rows += seq_r
    say("import and planner solve in subprocesses ...")
    rows += subprocess_rows(2 if quick else 5, quick)

    say("scaling tables ...")
    cand_scaling = []
    for n in ((1, 10, 100, 1000) if quick else (1, 10, 30, 100, 300, 1000, 3000, 10000)):
        t = time_landscape(n, BENCH_NODES, reps if n <= 3000 else max(3, reps // 3))
        cand_scaling.append({"candidates": n, "median_s": float(np.median(t)),
                             "min_s": float(t.min()),
                             "per_candidate_us": 1e6 * float(np.median(t)) / n})
    node_scaling = []
    for n in ((8, 12, 20) if quick else (8, 10, 12, 16, 20, 24, 32, 40)):
        t = time_landscape(count, n, reps)
        acc = landscape_accuracy(n, count=200)
        node_scaling.append({"nodes": n, "median_s": float(np.median(t)), "min_s": float(t.min()),
                             **{k: v for k, v in acc.items() if k != "nodes"}})
    perf = performance_ii(quick, baseline, say)
    sweep = None if quick else sweep_section(say)
    say("double support: dp with and without, force jumps ...")
    ds = {"cost": double_support_cost(1 if quick else 3), "force": force_jumps()}
    return {"machine": machine(), "quick": quick, "candidates": count, "performance_ii": perf,
            "sweep": sweep, "double_support": ds,
            "bench_nodes": BENCH_NODES, "rows": [dict(asdict(r), verdict=r.verdict) for r in rows],
            "accuracy": accuracy, "plan": plan_info, "nlp": nlp_info,
            "scaling": {"landscape_candidates": cand_scaling, "landscape_nodes": node_scaling,
                        "plan_steps": plan_scaling, "dp_candidates": dp_scaling}}


# -- report --------------------------------------------------------------------------------------
def _ms(seconds: float | None) -> str:
    if seconds is None or not np.isfinite(seconds):
        return "-"
    return f"{seconds * 1e3:.1f} ms" if seconds < 10 else f"{seconds:.1f} s"


def format_report(report: dict) -> str:
    m = report["machine"]
    lines = [f"planner bench{' --quick' if report['quick'] else ''}: {m['platform']}, "
             f"{m['cpu_count']} cpus, python {m['python']}, numpy {m['numpy']}, "
             f"scipy {m['scipy']}, casadi {m['casadi']}", ""]
    head = (f"{'benchmark':44s} {'median':>10s} {'min':>10s} {'n':>3s} {'vs base':>8s} "
            f"{'target':>9s}  result")
    lines += [head, "-" * len(head)]
    for r in report["rows"]:
        ratio = f"{r['ratio']:.0f}x" if r["ratio"] else "-"
        lines.append(f"{r['name']:44s} {_ms(r['median']):>10s} {_ms(r['minimum']):>10s} "
                     f"{r['repeats']:3d} {ratio:>8s} {_ms(r['target']):>9s}  {r['verdict']:4s} "
                     f"{r['note']}")
    lines += ["", "accuracy (straight path vs closed form; curved = bump vs 40 nodes x 4 panels)"]
    for name, acc in report["accuracy"].items():
        parts = ", ".join(f"{k} {v:.2e}" if isinstance(v, float) else f"{k} {v}"
                          for k, v in acc.items())
        lines.append(f"  {name}: {parts}")
    sc = report["scaling"]
    lines += ["", f"landscape time vs candidates ({report['bench_nodes']} nodes; at 1 candidate, "
              "the fixed cost of an evaluation)"]
    lines += [f"  {r['candidates']:6d}  {_ms(r['median_s']):>10s}  "
              f"{r['per_candidate_us']:7.1f} us/candidate" for r in sc["landscape_candidates"]]
    lines += ["", f"landscape time vs nodes ({report['candidates']} candidates)",
              "  nodes    median   transition err  S rel err   curved tr err  curved S rel err"]
    lines += [f"  {r['nodes']:5d} {_ms(r['median_s']):>10s}   {r['transition_error_m']:.1e} m"
              f"      {r['energy_rel_error']:.1e}     {r['curved_transition_error_m']:.1e} m"
              f"      {r['curved_energy_rel_error']:.1e}" for r in sc["landscape_nodes"]]
    lines += ["", "plan time vs steps (rough terrain, grid + NLP, NLP built in every plan)"]
    lines += [f"  {r['steps']:4d}  {_ms(r['median_s']):>10s}" for r in sc["plan_steps"]]
    if sc.get("dp_candidates"):
        lines += ["", "dp time vs candidates in reach (6 m rough terrain, constant velocity)"]
        lines += [f"  grid {r['grid_step_m']:.4f} m  {r['candidates_in_reach']:5d} candidates  "
                  f"{_ms(r['median_s']):>10s}" for r in sc["dp_candidates"]]
    n = report["nlp"]
    lines += ["", f"NLP: {n['pieces']} pieces, {n['node_constraints']} node constraints, "
              f"{n['solves_per_step']:.2f} solves/step ({n['solves_per_step_without_pruning']:.2f} "
              f"without pruning)"]
    if report.get("performance_ii"):
        lines += ["", *format_performance_ii(report["performance_ii"], sc)]
    if report.get("sweep"):
        lines += ["", *format_sweep(report["sweep"])]
    if report.get("double_support"):
        lines += format_double_support(report["double_support"])
    return "\n".join(lines)


# -- sweeps: parallel efficiency and overhead ----------------------------------------------------
#: Targets of the sweep section: efficiency from 1 to 2 workers, overhead per run / median run.
SWEEP_EFFICIENCY, SWEEP_OVERHEAD = 0.80, 0.05


def sweep_section(say: Callable[[str], None] = lambda msg: None, seeds: int = 8) -> dict:
    """The same sweep on 1 and on 2 workers (:func:`planner.sweep.scaling.measure_scaling`)."""
    workers = (1, 2) if (os.cpu_count() or 1) >= 2 else (1,)
    rows = measure_scaling(seeds=seeds, workers=workers, progress=say)
    return {"rows": [dict(asdict(r), overhead_share=r.overhead_share) for r in rows],
            "efficiency_target": SWEEP_EFFICIENCY, "overhead_target": SWEEP_OVERHEAD}


def format_sweep(sweep: dict) -> list[str]:
    """The sweep section: plans per second per worker count, efficiency and overhead."""
    eff_t, over_t = sweep["efficiency_target"], sweep["overhead_target"]
    lines = [f"sweep on an embedded Dask cluster ({sweep['rows'][0]['runs']} greedy plans of the "
             "suite's rough ground per worker count)",
             "  workers  plans/s  efficiency  overhead/run  of median run  result"]
    for r in sweep["rows"]:
        ok = (r["efficiency"] >= eff_t or r["workers"] == 1) and r["overhead_share"] <= over_t
        lines.append(f"  {r['workers']:7d}  {r['rate']:7.2f}  {100 * r['efficiency']:9.0f}%  "
                     f"{1e3 * r['overhead_per_run']:9.1f} ms  {100 * r['overhead_share']:12.1f}%"
                     f"  {'pass' if ok else 'miss'} (targets: efficiency >= {100 * eff_t:.0f}%, "
                     f"overhead <= {100 * over_t:.0f}% of the median run "
                     f"{1e3 * r['median_run']:.0f} ms)")
    return lines


def format_performance_ii(perf: dict, scaling: dict) -> list[str]:
    """The Performance II section: one row per target, then the three scaling tables."""
    base = perf["baseline"]
    lines = [f"Performance II: medians of this run; baseline {base['commit']} "
             f"({base['source']}) measured in the same run, ratio = baseline / now"]
    head = (f"{'target':44s} {'median':>10s} {'min':>10s} {'n':>3s} {'target':>9s} result "
            f"{'baseline':>10s} {'ratio':>7s}")
    lines += [head, "-" * len(head)]
    for r in perf["rows"]:
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.2f}x"
        notes = "; ".join(x for x in (r["note"], r["baseline_note"] and
                                      f"baseline: {r['baseline_note']}") if x)
        lines.append(f"{r['name']:44s} {_ms(r['median']):>10s} {_ms(r['minimum']):>10s} "
                     f"{r['repeats']:3d} {_ms(r['target']):>9s} {r['verdict'] or '-':6s} "
                     f"{_ms(r['baseline_median']):>10s} {ratio:>7s}  {notes}")
    if perf.get("plan_steps"):
        lines += ["", "  plan time vs steps (36-step problem, greedy; linear: ms/step flat)"]
        lines += [f"  {r['steps']:4d} steps  {_ms(r['median_s']):>10s}  {r['per_step_ms']:7.1f} "
                  f"ms/step" for r in perf["plan_steps"]]
    lines += ["", "  landscape time vs candidates (12 nodes; at 1 candidate, the fixed cost of an "
              "evaluation: a refinement's floor)"]
    lines += [f"  {r['candidates']:6d} candidates  {_ms(r['median_s']):>10s}  "
              f"{r['per_candidate_us']:7.1f} us/candidate" for r in scaling["landscape_candidates"]]
    lines += ["", "  dp time vs candidates in reach (36-step problem's terrain, one velocity)"]
    lines += [f"  {r['candidates_in_reach']:6d} candidates  {_ms(r['median_s']):>10s}  "
              f"{1e3 * r['median_s'] / r['candidates_in_reach']:7.2f} ms/candidate"
              for r in scaling["dp_candidates"]]
    return lines


def write_report(report: dict, target: str | os.PathLike) -> Path:
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    return write_atomic(target, json.dumps(report, indent=2) + "\n")

