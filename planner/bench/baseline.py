"""The baseline release of the Performance II targets, measured in child processes of the same
run: the probe a child runs (:data:`PROBE`), the roots taking turns (:func:`probe_in_turns`,
:func:`process_times`), the baseline's checkout (:func:`baseline_checkout`) and one target's row
against it (:func:`target_row`)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

try:
    import resource  # CPU time of the child processes (POSIX)
except ImportError:
    resource = None

import numpy as np

from .timing import ROOT, _stats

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

