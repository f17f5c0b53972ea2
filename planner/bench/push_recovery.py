"""``planner bench``'s push-recovery family (registered in :data:`planner.bench.FAMILIES`)
(docs/replanning.md): for the shipped problems, the largest push the point robot survives in
each direction, 50 ms after the apex over F1, and the speed error it leaves over the last
three apexes, with and without replanning (:func:`planner.sim.push_recovery.push_survival`,
a bisection between 0 and :data:`MOST` to :data:`TOL`: a few runs per row).
"""

from __future__ import annotations

import importlib.util
from typing import Callable

from ..planners import solve
from ..spec.loader import load_problem
from ..problems import PROBLEMS_DIR

#: The shipped problems of the family (every one with a plan); ``--quick``: the first two.
PROBLEMS = ("flat", "rough", "gap", "slope", "stairs", "step_down", "step_up", "paper_fig5a",
            "paper_fig5d")
#: Largest push tried [m/s] and the bisection's resolution [m/s].
MOST, TOL = 1.0, 0.2


def _cell(row: dict) -> str:
    err = row["speed_error"]
    return f"{row['dvx']:+.2f} m/s ({'-' if err is None else f'{err:.3f}'})"


def push_recovery_rows(quick: bool, say: Callable[[str], None]) -> dict:
    """One row per problem: the largest forward and backward push survived with replanning
    (value: the forward one) and without (note), each with the speed error it leaves."""
    title = "Push recovery (point robot)"
    if importlib.util.find_spec("mujoco") is None:
        return {"title": title, "rows": [{"name": "push recovery", "median": None,
                                          "verdict": "", "note": "MuJoCo not installed"}]}
    from ..sim.push_recovery import push_survival   # MuJoCo, loaded here only (noqa: PLC0415)
    rows = []
    for name in PROBLEMS[:2] if quick else PROBLEMS:
        say(f"  largest pushes survived on {name} ...")
        plan = solve(load_problem(PROBLEMS_DIR / f"{name}.yaml"))
        out = push_survival(plan.problem, plan=plan, most=MOST, tol=TOL)
        fwd, back = out["forward"], out["backward"]
        never_worse = all(abs(d["replan"]["dvx"]) >= abs(d["fixed"]["dvx"]) - TOL
                          for d in (fwd, back))
        rows.append({
            "name": f"{name}: largest push survived, replanned (fwd / back)", "median": None,
            "value": fwd["replan"]["dvx"], "unit": "m/s", "verdict":
                "pass" if never_worse else "miss",
            "note": f"replan {_cell(fwd['replan'])} / {_cell(back['replan'])}; fixed plan "
                    f"{_cell(fwd['fixed'])} / {_cell(back['fixed'])}; (speed error over the "
                    f"last 3 apexes); resolution {TOL} m/s, pushes up to {MOST} m/s"})
    return {"title": title, "rows": rows}
