"""Performance III: the rows of that issue's table, each in seconds and in T1, measured in one
run, plus the simulation's real-time factor and the replanning time.

T1 is the unit of the issue: one naive evaluation of a candidate's strain energy (scipy
``solve_ivp`` on both phase curves, ``brentq`` for the transition, the energy's quadrature:
:func:`planner.bench.cases.ivp_candidate`), measured at the start of the same run. The whole
process rows run ``python -m planner`` in child processes (:func:`process_times`); the in-process
rows plan in this one. A ratio compares two rows of this run.

:func:`performance_iii` is a benchmark family (``planner.bench.FAMILIES``); with ``--quick``
only the cheap rows run and the others say so. :func:`markdown` is the table of
docs/performance.md (``planner bench --only performance_iii --markdown docs/performance.md``).
"""

from __future__ import annotations

import compileall
import copy
import gc
import importlib.util
import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from ..planners import solve
from ..planners.replan_bench import replan_times
from ..problems import PROBLEMS_DIR
from ..spec.loader import load_problem
from ..viz.background import command_line_style
from .baseline import process_times
from .cases import _feet, ivp_candidate, straight_case
from .plans import SEQUENCE_SPEC, greedy_spec
from .timing import ROOT, measure

__all__ = ["performance_iii", "t1_seconds", "PAPER_METHODS_SPEC", "markdown"]

#: The paper's methods on a random 4-step spec (rough ground, seed 11): the issue's last row.
#: ``phase: perturbation`` knows the instant switch only: the spec says double_support 0 (the
#: default may be longer).
PAPER_METHODS_SPEC = {
    "name": "paper_methods_4",
    "terrain": {"generator": "rough", "x_range": [-1.0, 1.5], "amplitude": 0.03,
                "spacing": 0.1, "seed": 11},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.97, "heading": 0},
                 "waypoints": [{"x": 0.4, "z": 1.0, "heading": 0},
                               {"x": 1.4, "z": 0.96, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.5, "double_support": 0.0},
    "solver": {"phase": "perturbation", "transition": "polyfit"},
}

SKIPPED = "not run with --quick"


def t1_seconds(repeats: int = 5) -> float:
    """[s] T1: the median of ``repeats`` naive evaluations of one candidate."""
    path, foot = straight_case(), _feet(3)[1]
    return float(np.median(measure(lambda: ivp_candidate(path, foot), repeats)))


def _with(spec: dict, **solver) -> dict:
    out = copy.deepcopy(spec)
    out.setdefault("solver", {}).update(solver)
    return out


def _row(name, times, t1, target_t1=None, note="", unit="T1", value=None, target=None):
    """A family row: ``times`` [s] (None: not measured, ``note`` says why)."""
    if times is None or len(times) == 0:
        return {"name": name, "median": None, "unit": unit, "value": None,
                "target_value": target_t1 if target is None else target, "verdict": "",
                "note": note or SKIPPED}
    t = np.asarray(times, float)
    med = float(np.median(t))
    value = med / t1 if value is None else value
    goal = target_t1 if target is None else target
    verdict = "" if goal is None else ("pass" if value <= goal else "miss")
    return {"name": name, "median": med, "minimum": float(t.min()), "repeats": int(t.size),
            "unit": unit, "value": value, "target_value": goal, "verdict": verdict,
            "note": note}


def _ratio_row(name, num, den, target, note="", at_least=False):
    """The ratio of two medians of this run (``num / den``)."""
    if num is None or den is None or not len(num) or not len(den):
        return {"name": name, "median": None, "unit": "x", "value": None, "target_value": target,
                "verdict": "", "note": note or SKIPPED}
    ratio = float(np.median(num) / np.median(den))
    ok = ratio >= target if at_least else ratio <= target
    return {"name": name, "median": float(np.median(num)), "unit": "x", "value": ratio,
            "target_value": target, "verdict": "pass" if ok else "miss", "note": note}


def _plan_in_process(spec: dict, repeats: int):
    problem = load_problem(spec)
    plans = []
    times = measure(lambda: plans.append(solve(problem)), repeats, warmup=1)
    return times, plans[-1]


def _evaluations(plan_json: dict) -> int:
    """Candidate evaluations of a plan: each step's grid candidates and refinement iterations."""
    total = 0
    for step in plan_json.get("steps", []):
        total += int((step.get("grid") or {}).get("evaluated", 0) or 0)
        nlp = step.get("nlp") or {}
        total += int(nlp.get("iterations", 0) or 0) if isinstance(nlp, dict) else 0
    return total


def _process(args, repeats):
    """Wall seconds of ``python ARGS`` (None if it failed) and a note: why it failed, or its
    median CPU seconds (all its processes: on a loaded machine the wall time is longer)."""
    got = process_times({"now": ROOT}, args, repeats)["now"]
    if "unavailable" in got:
        return None, got["unavailable"]
    return got["times"], f"CPU {np.median(got['cpu']):.2f} s"


def byte_compile(root: Path = ROOT) -> bool:
    """Compile the package's modules under ``root`` to bytecode, as an installed package has
    them, so that the whole-process rows measure a start and not the compiling of every module
    (a checkout run with PYTHONDONTWRITEBYTECODE never writes its ``__pycache__``); False if
    some module could not be compiled or written."""
    return bool(compileall.compile_dir(str(Path(root) / "planner"), quiet=1))


def _figure_rows(plan, t1: float, out: Path) -> list[dict]:
    """Each plan figure drawn and written in this process (the command line's style), with the
    garbage collector as in the drawing processes (:mod:`planner.viz.processes`): off while a
    figure is drawn, run once it is written (not timed)."""
    from ..viz import plots     # matplotlib: loaded only for the figure rows (noqa: PLC0415)
    rows = []
    with command_line_style():
        for job in plots.plan_figure_jobs(plan, out, "png"):
            def draw(job=job):
                plots.render_figure(job.draw(plan), out / f"bench_{job.path.name}", "png")
            draw()                                  # (untimed: fonts and caches warm)
            times = []
            enabled = gc.isenabled()
            try:
                for _ in range(3):
                    gc.collect()
                    gc.disable()
                    times += list(measure(draw, 1, warmup=0))
                    gc.enable()
            finally:
                if enabled:
                    gc.enable()
                else:
                    gc.disable()
            rows.append(_row(f"figure {job.path.name}, drawn and written", times, t1,
                             note="in process, Agg canvas, collector off as when drawn"))
    return rows


def _simulation_row(quick: bool) -> dict:
    if importlib.util.find_spec("mujoco") is None:
        return _row("simulation real-time factor (point robot, flat)", None, 1.0,
                    note="MuJoCo not installed", unit="s/s")
    from ..sim.bench_hooks import simulate_point_rtf    # MuJoCo (noqa: PLC0415)
    rtf = [simulate_point_rtf("flat") for _ in range(1 if quick else 3)]
    return {"name": "simulation real-time factor (point robot, flat)",
            "median": None, "unit": "s/s", "value": float(np.median(rtf)), "target_value": 1.0,
            "verdict": "pass" if float(np.median(rtf)) <= 1.0 else "miss",
            "note": "wall seconds per simulated second, planning not timed"}


#: The problem and the double supports of the replan rows (docs/replanning.md).
REPLAN_PROBLEM, REPLAN_DOUBLE_SUPPORTS = "rough", (0.0, 0.1)


def _replan_rows(t1: float) -> list[dict]:
    """The warm replan's median (:func:`planner.planners.replan_bench.replan_times`) on the
    shipped rough problem, at each double support, against 0.1 T1."""
    problem = load_problem(PROBLEMS_DIR / f"{REPLAN_PROBLEM}.yaml")
    rows = []
    for duration in REPLAN_DOUBLE_SUPPORTS:
        spec = replace(problem, gait=replace(problem.gait, double_support=duration))
        times = replan_times(spec)
        rows.append(_row(f"replan time, warm ({REPLAN_PROBLEM}, double support {duration:g} s)",
                         times["seconds"], t1, 0.1,
                         note=f"{times['states']} states, planner.planners.replan_bench"))
    return rows


def performance_iii(quick: bool, say: Callable[[str], None] = lambda msg: None) -> dict:
    """The family's section: ``{"title", "rows", "t1"}``."""
    say("  T1: naive scipy evaluations of one candidate ...")
    t1_runs = [t1_seconds(3 if quick else 7)]
    t1 = t1_runs[0]
    reps = 1 if quick else 3
    rows = [{"name": "T1: one naive evaluation (solve_ivp + brentq + quadrature)",
             "median": t1, "unit": "s", "value": t1, "target_value": None, "verdict": "",
             "note": "the unit of the rows below"}]
    compiled = byte_compile()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        specs = {}
        for name, spec in (("greedy", greedy_spec()), ("dp", _with(SEQUENCE_SPEC, planner="dp")),
                           ("nlp", _with(SEQUENCE_SPEC, planner="nlp")),
                           ("dp_range", _with(SEQUENCE_SPEC, planner="dp")),
                           ("paper", PAPER_METHODS_SPEC)):
            if name == "dp_range":
                spec["gait"]["apex_velocity"] = [0.7, 1.3]
            specs[name] = tmp / f"{name}.yaml"
            specs[name].write_text(yaml.safe_dump(spec, sort_keys=False))
        solve_of = lambda name, *extra: ["-m", "planner", "solve", str(specs[name]), "--out",
                                         str(tmp / name), "--quiet", *extra]

        # -- whole sequence: nlp against dp, dp in process, a velocity range ----------------
        if quick:
            rows += [_ratio_row("default planner (nlp) vs dp, whole process", None, None, 1.25),
                     _row("dp in process, 36-step rough case", None, t1, 3.0),
                     _ratio_row("velocity range [0.7, 1.3] dp vs constant-velocity dp", None,
                                None, 4.0)]
        else:
            say("  nlp against dp as whole processes ...")
            dp_p, why_dp = _process(solve_of("dp", "--no-figures"), reps)
            nlp_p, why_nlp = _process(solve_of("nlp", "--no-figures"), reps)
            cost = {}
            for name in ("dp", "nlp"):
                plan_file = tmp / name / "plan.json"
                if plan_file.exists():
                    cost[name] = json.loads(plan_file.read_text())["total_cost"]
            note = (f"total cost nlp {cost['nlp']:.6g} vs dp {cost['dp']:.6g}; {why_nlp} vs "
                    f"{why_dp}" if len(cost) == 2 else f"{why_nlp}; {why_dp}")
            rows.append(_ratio_row("default planner (nlp) vs dp, whole process", nlp_p, dp_p,
                                   1.25, note=note))
            say("  dp in process, one velocity and a range ...")
            dp_t, _ = _plan_in_process(yaml.safe_load(specs["dp"].read_text()), reps)
            rows.append(_row("dp in process, 36-step rough case", dp_t, t1, 3.0))
            rng_t, _ = _plan_in_process(yaml.safe_load(specs["dp_range"].read_text()), 1)
            rows.append(_ratio_row("velocity range [0.7, 1.3] dp vs constant-velocity dp",
                                   rng_t, dp_t, 4.0, note="the 36-step rough case, in process"))

        # -- the command line's start ---------------------------------------------------------
        say("  planner --help and planner simulate --help against the bare interpreter ...")
        bare, _ = _process(["-c", "pass"], 3 if quick else 7)
        for args, label in ((["-m", "planner", "--help"], "planner --help"),
                            (["-m", "planner", "simulate", "--help"], "planner simulate --help")):
            times, why = _process(args, 3 if quick else 7)
            above = None if not times else np.asarray(times) - float(np.median(bare))
            rows.append(_row(f"{label}, above bare python", above, t1, 1.5,
                             note=f"{why}; bare python {np.median(bare):.3f} s"
                             + ("" if compiled else "; bytecode not written: compiling counted")))

        # -- planner solve on the 36-step greedy case ----------------------------------------
        say("  planner solve on the 36-step greedy case, with and without figures ...")
        greedy_t, plan = _plan_in_process(yaml.safe_load(specs["greedy"].read_text()), reps)
        no_figs, why = _process(solve_of("greedy", "--no-figures"), reps)
        rows.append(_row("planner solve --no-figures, whole process, 36-step greedy", no_figs,
                         t1, 8.0, note=f"{why}; in process {np.median(greedy_t) / t1:.2f} T1 "
                         f"({np.median(greedy_t):.2f} s)"))
        if quick:
            rows += [_row("planner solve with figures, same case", None, t1, 15.0),
                     _ratio_row("whole process vs the naive reference (with figures)", None,
                                None, 150.0, at_least=True)]
        else:
            figs, why = _process(solve_of("greedy"), reps)
            rows.append(_row("planner solve with figures, same case", figs, t1, 15.0, note=why))
            plan_file = tmp / "greedy" / "plan.json"
            evals = _evaluations(json.loads(plan_file.read_text())) if plan_file.exists() else 0
            naive = None if not evals else [evals * t1]
            rows.append(_ratio_row("whole process vs the naive reference (with figures)", naive,
                                   figs, 150.0, at_least=True,
                                   note=f"{evals} evaluations x T1 against the whole process"))
            say("  each plan figure ...")
            rows += _figure_rows(plan, t1, tmp)

        # -- the paper's methods under the default planner -----------------------------------
        if quick:
            rows.append(_row("paper's methods under the default planner, 4-step spec", None,
                             t1, 30.0))
        else:
            say("  the paper's methods under the default planner and greedy ...")
            paper = yaml.safe_load(specs["paper"].read_text())
            nlp_t, _ = _plan_in_process(paper, 1)
            gr_t, _ = _plan_in_process(_with(paper, planner="greedy"), 1)
            rows.append(_row("paper's methods under the default planner, 4-step spec", nlp_t,
                             t1, 30.0, note=f"greedy on it {np.median(gr_t):.2f} s; "
                             "progress line while dp searches"))

    say("  simulation and replanning ...")
    rows.append(_simulation_row(quick))
    if importlib.util.find_spec("mujoco") is not None:
        from ..sim.bench_hooks import simulation_rows    # MuJoCo (noqa: PLC0415)
        rows.extend(simulation_rows(t1, quick))
    rows.extend(_replan_rows(t1))
    t1_runs.append(t1_seconds(3 if quick else 7))     # again at the end: the load may change
    rows[0]["note"] += (f"; {t1_runs[1]:.4f} s measured again at the end")
    return {"title": "Performance III: seconds and T1 (one naive evaluation, this run)",
            "rows": rows, "t1": t1, "t1_runs": t1_runs}


def _cell(value, unit) -> str:
    if value is None:
        return "-"
    return f"{value:.3g} {unit}".strip()


def markdown(section: dict, machine: dict | None = None) -> str:
    """The family's table in Markdown (docs/performance.md)."""
    lines = ["| what | seconds | value | target | result | note |", "|---|---|---|---|---|---|"]
    for r in section.get("rows", []):
        med = r.get("median")
        secs = "-" if med is None else f"{med:.3g} s"
        target = r.get("target_value")
        tgt = "-" if target is None else (("&ge; " if r.get("unit") == "x" and
                                           "naive reference" in r["name"] else "&le; ")
                                          + _cell(target, r.get("unit", "")))
        lines.append(f"| {r['name']} | {secs} | {_cell(r.get('value'), r.get('unit', ''))} | "
                     f"{tgt} | {r.get('verdict') or '-'} | {r.get('note', '')} |")
    if machine:
        lines += ["", f"Measured on {machine.get('platform', '?')}, {machine.get('cpu_count')} "
                      f"CPUs, Python {machine.get('python')}, numpy {machine.get('numpy')}."]
    return "\n".join(lines) + "\n"
