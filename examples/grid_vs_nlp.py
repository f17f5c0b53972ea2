"""The paper's grid search against the Ipopt NLP, step by step.

    python examples/grid_vs_nlp.py [SPEC.yaml]

Every step first evaluates the strain energy S on the terrain grid (the paper's search), then
Ipopt refines the foothold over the continuous terrain, warm-started from the grid's best
point; the NLP result is kept only when the numpy landscape confirms it is feasible and better.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import planner
from planner.planners.compare import compare_plan
from planner.results.report import comparison_table

SPEC = Path(__file__).resolve().parent.parent / "problems" / "paper_fig5a.yaml"


def main(spec: str | Path = SPEC) -> list[dict]:
    # -- 1. The problem, with both searches on -------------------------------------------
    problem = planner.load_problem(spec)
    problem = replace(problem, solver=replace(problem.solver, foot_search="nlp"))

    # -- 2. Solve: each step records the grid's and the NLP's choice ---------------------
    plan = planner.solve(problem)

    # -- 3. Compare per step (the grid-spacing measurement is skipped for speed) ---------
    rows = compare_plan(plan, measure_spacing=False)
    print(comparison_table(rows))

    # -- 4. Summary -------------------------------------------------------------------
    better = [r for r in rows if r.improvement > 1e-12]
    gain = sum(r.improvement for r in rows)
    grid_ms = 1e3 * sum(r.grid_seconds for r in rows)
    nlp_ms = 1e3 * sum(r.nlp_seconds for r in rows)
    print(f"{len(rows)} steps: the NLP lowered S at {len(better)} of them, by {gain:.3g} in "
          f"total; grid {grid_ms:.0f} ms, NLP {nlp_ms:.0f} ms")
    largest = max(rows, key=lambda r: abs(r.nlp_x - r.grid_x))
    print(f"largest foothold move: step {largest.step}, grid x={largest.grid_x:.4f} m -> "
          f"NLP x={largest.nlp_x:.4f} m")
    return rows


if __name__ == "__main__":
    main(*sys.argv[1:2])
