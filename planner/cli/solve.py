"""``planner solve SPEC [--set KEY=VALUE ...] [--out DIR] [--no-figures] [--show] [--quiet]
[--reproducible] [--export FMT] [--format png|pdf|svg]``: plan a problem (with its spec overridden by ``--set``), write
plan.json (and the plan's figures, and with ``--export`` its trajectory), print the summary
table; ``--show`` opens the figures in windows where a display exists.

The output folder is the run's: locked while it writes (a second run into it is refused), its
plan.json written last and listing every other file written with its SHA-256 (``outputs``,
which ``planner verify`` checks), and the files the previous run's plan.json listed that this run
did not write again removed (only while they are unchanged)."""

from __future__ import annotations

from pathlib import Path

from ..results.io import write_atomic
from ..viz.background import start as start_drawing
from .certifier import certified, start as start_certifier
from .common import (EXIT_OK, load_spec, out_dir, progress_printer, report_infeasible,
                     report_written, say, solve_or_partial, writable)
from .export import check_format, export_plan
from .outputs import folder_lock, manifest, plan_text, previous_outputs, remove_stale


def write(plan, out: Path, figures: bool, reproducible: bool = False,
          fmt: str = "png", drawing=None) -> list[Path]:
    """plan.FMT, phase.FMT, landscapes.FMT (and landscapes_2.FMT, ... for many steps) and
    timeline.FMT unless ``figures`` is false: drawn by ``drawing`` (a
    :class:`planner.viz.background.Drawing` started before planning and told the plan), else
    here. plan.json is written after them (:func:`save_plan`), listing them."""
    if figures and drawing is not None:
        return drawing.certified(plan)
    if figures:
        from ..viz.background import save_plan_figures   # matplotlib: loaded only to draw
        return save_plan_figures(plan, out, fmt=fmt)
    return []


def save_plan(plan, out: Path, others: list[Path], reproducible: bool = False) -> Path:
    """plan.json, last: with ``outputs``, the SHA-256 of every other file the run wrote."""
    return write_atomic(out / "plan.json", plan_text(plan.to_dict(reproducible),
                                                     manifest(out, others)))


def run(args) -> int:
    if args.export is not None:
        check_format(args.export, "--export")
    problem, source = load_spec(args.spec, args.overrides)
    out = writable(out_dir(args, problem))
    with folder_lock(out):         # the folder is this run's until it has written
        return _run(args, problem, source, out)


def _run(args, problem, source, out: Path) -> int:
    previous = previous_outputs(out)
    say(f"planning {problem.name} ({source})"
        + "".join(f" --set {item}" for item in args.overrides), args.quiet)
    for note in problem.notes:
        say(f"info: {note}", args.quiet)
    fmt = getattr(args, "figure_format", "png")
    # the figures' process loads matplotlib while this one plans, and draws while it certifies
    drawing = None if args.no_figures else start_drawing(out, fmt)
    certifier = None
    try:
        # loads the certificate's integrator while this plans (the drawing's pipe ends closed)
        certifier = start_certifier(drawing.ends() if drawing is not None else ())
        progress = progress_printer(args.quiet)
        plan, failure = solve_or_partial(problem, args.quiet, progress)
        if drawing is not None:
            drawing.planned(plan)
        progress.phase("certificate", "start")
        checked = certified(plan, certifier)   # an ok plan failing its certificate: infeasible
        progress.phase("certificate", "end")
        if failure is None and checked.status != plan.status:
            failure = checked.message
        if drawing is not None and checked.steps is not plan.steps:
            drawing.close()     # the fallback kept: its figures are drawn here
            drawing = None
        plan = checked
        if drawing is not None and args.export is not None and plan.steps:
            plan.trajectory()   # the export's, computed while the figures are drawn (kept)
        written = write(plan, out, not args.no_figures, args.reproducible, fmt, drawing)
    finally:
        if certifier is not None:
            certifier.close()
        if drawing is not None:
            drawing.close()
    if args.export is not None and plan.steps:
        written.append(export_plan(plan, out / f"trajectory.{args.export}", args.export))
    written.insert(0, save_plan(plan, out, written, args.reproducible))
    remove_stale(out, previous, written)      # the previous run's files not written again
    print(plan.summary())
    report_written(written)
    if getattr(args, "show", False):
        from ..viz.show import show_plan_figures     # matplotlib: loaded only to show
        say(show_plan_figures(plan), args.quiet)
    if failure is not None:
        return report_infeasible(failure)
    return EXIT_OK
