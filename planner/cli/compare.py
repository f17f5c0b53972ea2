"""``planner compare SPEC [--out DIR] [--no-spacing] [--quiet]``: the grid search against the NLP
optimum step by step; writes compare.json and compare.png, prints the table."""

from __future__ import annotations

import json
from dataclasses import replace

from ..planners.compare import compare_plan
from ..results.io import write_atomic
from ..results.report import comparison_table, cost_symbol
from ..results.serialize import compare_rows_to_list
from .common import (EXIT_OK, add_out_argument, add_quiet_argument, add_spec_argument, load_spec,
                     out_dir, report_infeasible, report_written, say, solve_or_partial, writable)


def register(sub) -> None:
    p = sub.add_parser("compare", help="grid search vs NLP optimum, step by step")
    add_spec_argument(p)
    add_out_argument(p)
    p.add_argument("--no-spacing", action="store_true",
                   help="skip measuring the grid spacing needed to match the NLP")
    add_quiet_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    problem, _ = load_spec(args.spec)
    problem = replace(problem, solver=replace(problem.solver, foot_search="nlp"))
    out = writable(out_dir(args, problem))
    plan, failure = solve_or_partial(problem, args.quiet)
    if not plan.steps:
        return report_infeasible(failure)
    say("measuring the grid spacing that matches the NLP at each step ...", args.quiet)
    rows = compare_plan(plan, measure_spacing=not args.no_spacing)
    print(comparison_table(rows, cost_symbol(plan)))
    from ..viz.plots import plot_comparison, save_figure   # matplotlib: loaded only to draw
    written = [write_atomic(out / "compare.json",
                            json.dumps(compare_rows_to_list(rows), indent=2) + "\n"),
               save_figure(plot_comparison(plan, rows), out / "compare.png")]
    report_written(written)
    if failure is not None:
        return report_infeasible(failure)
    return EXIT_OK
