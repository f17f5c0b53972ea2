"""``planner solve SPEC [--set KEY=VALUE ...] [--out DIR] [--no-figures] [--show] [--quiet]
[--reproducible] [--export FMT] [--format png|pdf|svg]``: plan a problem (with its spec overridden by ``--set``), write
plan.json (and the plan's figures, and with ``--export`` its trajectory), print the summary
table; ``--show`` opens the figures in windows where a display exists."""

from __future__ import annotations

from pathlib import Path

from ..results.uncertified import certified_or_infeasible
from ..viz.background import start as start_drawing
from .common import (EXIT_OK, load_spec, out_dir, progress_printer, report_infeasible,
                     report_written, say, solve_or_partial, writable)
from .export import check_format, export_plan


def write(plan, out: Path, figures: bool, reproducible: bool = False,
          fmt: str = "png", drawing=None) -> list[Path]:
    """plan.json, and unless ``figures`` is false plan.FMT, phase.FMT, landscapes.FMT (and
    landscapes_2.FMT, ... for many steps) and timeline.FMT: drawn by ``drawing`` (a
    :class:`planner.viz.background.Drawing` started before planning and told the plan), else
    here."""
    written = [plan.save(out / "plan.json", reproducible=reproducible)]
    if figures and drawing is not None:
        written += drawing.certified(plan)
    elif figures:
        from ..viz.background import save_plan_figures   # matplotlib: loaded only to draw
        written += save_plan_figures(plan, out, fmt=fmt)
    return written


def run(args) -> int:
    if args.export is not None:
        check_format(args.export, "--export")
    problem, source = load_spec(args.spec, args.overrides)
    out = writable(out_dir(args, problem))
    say(f"planning {problem.name} ({source})"
        + "".join(f" --set {item}" for item in args.overrides), args.quiet)
    fmt = getattr(args, "figure_format", "png")
    # the figures' process loads matplotlib while this one plans, and draws while it certifies
    drawing = None if args.no_figures else start_drawing(out, fmt)
    try:
        progress = progress_printer(args.quiet)
        plan, failure = solve_or_partial(problem, args.quiet, progress)
        if drawing is not None:
            drawing.planned(plan)
        progress.phase("certificate", "start")
        checked = certified_or_infeasible(plan)     # an ok plan failing its certificate: infeasible
        progress.phase("certificate", "end")
        if failure is None and checked.status != plan.status:
            failure = checked.message
        plan = checked
        if drawing is not None and args.export is not None and plan.steps:
            plan.trajectory()   # the export's, computed while the figures are drawn (kept)
        written = write(plan, out, not args.no_figures, args.reproducible, fmt, drawing)
    finally:
        if drawing is not None:
            drawing.close()
    if args.export is not None and plan.steps:
        written.append(export_plan(plan, out / f"trajectory.{args.export}", args.export))
    print(plan.summary())
    report_written(written)
    if getattr(args, "show", False):
        from ..viz.show import show_plan_figures     # matplotlib: loaded only to show
        say(show_plan_figures(plan), args.quiet)
    if failure is not None:
        return report_infeasible(failure)
    return EXIT_OK
