"""``planner compare SPEC [--set KEY=VALUE ...] [--out DIR] [--steps] [--no-spacing] [--quiet]
[--format png|pdf|svg]``:
the planners side by side on one CoM path (greedy with the grid search, greedy with the
Newton refinement, greedy with Ipopt's, dp, nlp: those registered); writes compare.json and compare.png, prints the
table. ``--steps`` adds the paper's question, the grid search against the NLP optimum step by
step (of the greedy-nlp plan): its table, compare.json ``steps`` and compare_steps.png.

Exit status: 0 when every planner that ran planned the problem; 3 when one was infeasible, 2
when one refused the spec, 1 when one failed with an internal error (its row says which; the
traceback with ``--debug``), the files written in each case; 3 with nothing written when no CoM
path fits.
"""

from __future__ import annotations

import json
import sys
import traceback

from ..planners.compare import VARIANTS, compare_plan, compare_planners
from ..results.io import write_atomic
from ..results.report import comparison_table, cost_unit, planner_table
from ..results.serialize import compare_rows_to_list, planner_row_to_dict
from ..yaml_io import printable
from .common import (EXIT_INFEASIBLE, EXIT_INTERNAL, EXIT_OK, EXIT_SPEC, load_spec, out_dir,
                     progress_printer, report_written, say, writable)

#: The cost the comparison plans with (planner.solve's default).
SYMBOL = "S"


def _progress(quiet: bool):
    def show(row):
        if row.ok:
            say(f"  {row.label}: {row.steps} steps, total {SYMBOL} {row.total_cost:.6g}, "
                f"{row.seconds:.2f} s" + (f" (note: {row.message})" if row.message else ""),
                quiet)
        elif row.status == "skipped":
            say(f"  {row.label}: skipped, {row.message}", quiet)
        else:
            say(f"  {row.label}: {row.status} after {row.steps} steps ({row.seconds:.2f} s)",
                quiet)
    return show


def run(args) -> int:
    problem, source = load_spec(args.spec, args.overrides)
    out = writable(out_dir(args, problem))
    say(f"comparing planners on {problem.name} ({source})"
        + "".join(f" --set {item}" for item in args.overrides), args.quiet)
    # Raises InfeasibleError (exit 3, nothing written) when no CoM path fits.
    result = compare_planners(problem, VARIANTS, progress=_progress(args.quiet),
                              step_progress=progress_printer(True), keep_errors=True)
    rows = result.rows
    document = {"problem": problem.name, "cost_function": "strain_energy",
                "cost_unit": cost_unit(SYMBOL),
                "com_path": {"length": float(result.path.length),
                             "seconds": float(result.path_seconds)},
                "best": None if result.best is None else result.best.label,
                "rows": [planner_row_to_dict(r) for r in rows],
                "spec": problem.to_dict()}
    step_rows, steps_plan = None, result.plans.get("greedy-nlp")
    if args.steps:
        step_rows = []
        if steps_plan is not None and steps_plan.steps:
            if not args.no_spacing:
                say("measuring the grid spacing that matches the NLP at each step ...",
                    args.quiet)
            step_rows = compare_plan(steps_plan, measure_spacing=not args.no_spacing)
        document["steps"] = compare_rows_to_list(step_rows)
    print(printable(f"problem {problem.name}: CoM path {result.path.length:.4f} m, planned "
                    f"once ({result.path_seconds:.2f} s) and shared by every planner"))
    print(planner_table(rows, SYMBOL))
    if step_rows is not None:
        print()
        print("grid search vs NLP optimum, step by step (greedy-nlp):")
        print(comparison_table(step_rows, SYMBOL) if step_rows else "  no steps to compare")
    from ..viz.background import command_line_style   # the drawing settings: only to draw
    fmt = args.figure_format
    written = [write_atomic(out / "compare.json", json.dumps(document, indent=2,
                                                             allow_nan=False) + "\n")]
    with command_line_style():              # files only (Agg, chosen before pyplot): no window
        from ..viz.compare import plot_planner_comparison    # matplotlib: loaded only to draw
        from ..viz.plots import plot_comparison, save_figure   # matplotlib too
        written.append(save_figure(plot_planner_comparison(problem, rows, result.path, SYMBOL),
                                   out / f"compare.{fmt}", fmt=fmt))
        if step_rows:
            written.append(save_figure(plot_comparison(steps_plan, step_rows),
                                       out / f"compare_steps.{fmt}", fmt=fmt))
    report_written(written)
    return _status(rows, result.errors if args.debug else {})


#: Which failure decides the exit status when several planners fail: the most serious.
_SEVERITY = {EXIT_OK: 0, EXIT_INFEASIBLE: 1, EXIT_SPEC: 2, EXIT_INTERNAL: 3}


def _status(rows, tracebacks) -> int:
    """1 when a planner failed with an internal error, 2 when one refused the spec, 3 when one
    was infeasible, else 0; one line each on stderr (and the tracebacks of ``tracebacks``)."""
    status = EXIT_OK
    for row in rows:
        if row.status == "error":
            if row.label in tracebacks:
                traceback.print_exception(tracebacks[row.label])
            line, code = f"planner: {row.label}: {row.message} (rerun with --debug for the " \
                         "traceback)", EXIT_INTERNAL
        elif row.status == "refused":
            line, code = f"{row.label}: {row.message}", EXIT_SPEC
        elif row.status == "infeasible":
            line, code = f"infeasible: {row.label}: {row.message}", EXIT_INFEASIBLE
        else:
            continue
        print(printable(line), file=sys.stderr)
        status = max(status, code, key=_SEVERITY.get)
    return status
