"""The data the paper's figures share (:mod:`planner.viz.figures`): the shipped problems under
the paper's rules, their CoM paths and plans, each computed once. Planning only, no drawing.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..compath.planning import plan_com_path
from ..errors import InfeasibleError
from ..planners import solve
from ..spec.loader import load_problem
from ..problems import PROBLEMS_DIR

__all__ = ["PaperData", "paper_rules"]


def paper_rules(problem):
    """``problem`` under the paper's rules: no friction cone, no foot margin, an unbounded
    bend of the minimum-length CoM path, the greedy Algorithm 1, the instant switch at the
    transition (no double support; the figures are counterparts of the paper's)."""
    return replace(problem, robot=replace(problem.robot, friction=None, foot_margin=0.0),
                   com_path=replace(problem.com_path, max_d2z=None),
                   solver=replace(problem.solver, planner="greedy"),
                   gait=replace(problem.gait, double_support=0.0))


class PaperData:
    """Problems, CoM paths and plans of Figs. 2 and 5-8, each computed once on first use.

    Parameters
    ----------
    problems_dir
        Folder holding ``paper_fig5a.yaml`` and ``paper_fig5d.yaml`` (and ``step_up.yaml``,
        ``stairs.yaml`` for Fig. 2).
    path_plans
        Optional ready CoM path plans by problem name (anything with a ``.path`` ComPath), used
        instead of planning them.
    plans
        Optional ready plans by problem name, each of the problem as specified (its own apex
        velocity), used instead of planning them.
    """

    def __init__(self, problems_dir: str | Path = PROBLEMS_DIR, path_plans: dict | None = None,
                 plans: dict | None = None):
        self.problems_dir = Path(problems_dir)
        self._problems: dict[str, object] = {}
        self._path_plans: dict[str, object] = dict(path_plans or {})
        self._plans: dict[tuple[str, float], object] = {}
        self._ready: dict[str, object] = dict(plans or {})

    def problem(self, name: str):
        """The problem loaded from ``problems_dir/name.yaml``, under the paper's rules
        (:func:`paper_rules`)."""
        if name not in self._problems:
            self._problems[name] = paper_rules(load_problem(self.problems_dir / f"{name}.yaml"))
        return self._problems[name]

    def path_plan(self, name: str):
        """The planned CoM path of problem ``name`` (planned once)."""
        if name not in self._path_plans:
            p = self.problem(name)
            self._path_plans[name] = plan_com_path(p.terrain, p.robot, p.com_path,
                                                   method=p.solver.path_search, gait=p.gait)
        return self._path_plans[name]

    def problem_at(self, name: str, apex_velocity: float | None = None):
        """Problem ``name`` with a constant apex velocity [m/s] (its own when None)."""
        p = self.problem(name)
        if apex_velocity is None:
            return p
        return replace(p, gait=replace(p.gait, apex_velocity=float(apex_velocity),
                                       apex_velocities=None))

    def plan(self, name: str, apex_velocity: float | None = None):
        """The plan of problem ``name`` at ``apex_velocity`` [m/s]; a partial plan if a step
        is infeasible."""
        problem = self.problem_at(name, apex_velocity)
        key = (name, float(problem.gait.apex_velocity))
        if key not in self._plans and apex_velocity is None and name in self._ready:
            self._plans[key] = self._ready[name]
        if key not in self._plans:
            try:
                self._plans[key] = solve(problem, path_plan=self.path_plan(name))
            except InfeasibleError as exc:
                if exc.partial is None:
                    raise
                self._plans[key] = exc.partial
        return self._plans[key]
