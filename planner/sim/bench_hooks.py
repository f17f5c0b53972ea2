"""Speed of the simulation, for ``planner bench``: wall seconds per simulated second.

:func:`simulate_point_rtf` plans its problem first (not timed), then times one whole
:func:`planner.sim.run.simulate` call of the ``point`` robot: building the model, the
reference and the controller's gains, and every engine step with its control and
measurements. Below 1 the simulation runs faster than real time.
"""

from __future__ import annotations

import time

from ..planners import solve
from ..spec.loader import load_problem
from ..problems import resolve_spec
from .run import simulate


def _plan(problem):
    if hasattr(problem, "footholds") and hasattr(problem, "steps"):
        return problem                          # a Plan already
    if isinstance(problem, str):
        problem = load_problem(resolve_spec(problem))
    return solve(problem)


def simulate_point_rtf(problem, robot: str = "point", **options) -> float:
    """[s/s] wall seconds of one simulation per simulated second.

    Parameters
    ----------
    problem
        A :class:`planner.Problem`, a shipped problem's name or spec path, or a
        :class:`planner.Plan` (then nothing is planned).
    robot, options
        As for :func:`planner.sim.run.simulate`.
    """
    plan = _plan(problem)
    start = time.perf_counter()
    result = simulate(plan, robot, **options)
    wall = time.perf_counter() - start
    return wall / result.duration


#: The simulation's speed targets [T1 per simulated second] (the bench's rows).
TARGET_T1 = {"point": 3.0, "walker": 5.0}
#: The problems each robot's speed is measured on.
BENCH_PROBLEMS = ("flat", "rough")


def simulation_rows(t1: float, quick: bool = False) -> list[dict]:
    """``planner bench`` rows: wall seconds of one whole :func:`simulate` call per simulated
    second of each robot on flat and rough ground (the median of 1 or 3 runs), in T1 (``t1``
    [s], measured in the same process) against :data:`TARGET_T1`; the real-time factor
    (simulated per wall second) and the CPU seconds per simulated second in the note."""
    rows = []
    for robot, target in TARGET_T1.items():
        for name in BENCH_PROBLEMS:
            plan = _plan(name)
            walls, cpus = [], []
            for _ in range(1 if quick else 3):
                wall0, cpu0 = time.perf_counter(), time.process_time()
                result = simulate(plan, robot)
                walls.append((time.perf_counter() - wall0) / result.duration)
                cpus.append((time.process_time() - cpu0) / result.duration)
            wall = float(sorted(walls)[len(walls) // 2])
            cpu = float(sorted(cpus)[len(cpus) // 2])
            value = wall / t1
            rows.append({"name": f"simulation, {robot} robot, {name}: wall s per simulated s",
                         "median": wall, "minimum": min(walls), "repeats": len(walls),
                         "unit": "T1", "value": value, "target_value": target,
                         "verdict": "pass" if value <= target else "miss",
                         "note": f"real-time factor {1.0 / wall:.2f}; CPU {cpu:.3f} s/s "
                                 f"({cpu / t1:.1f} T1); planning not timed"})
    return rows
