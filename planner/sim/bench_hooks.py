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
