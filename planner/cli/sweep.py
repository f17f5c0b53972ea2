"""``planner sweep SWEEP.yaml [--out DIR] [--workers N] [--scheduler ADDRESS] [--retry-errors]
[--dry-run] [--no-figures] [--quiet]``: run every run of a sweep file on Dask (an embedded
local cluster by default), append its rows to DIR/results.csv and DIR/results.parquet, its
plans to DIR/plans/, print the summary and draw DIR/summary.png. A re-run with the same DIR
skips the finished runs (docs/sweep.md)."""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import SpecError
from ..sweep.estimate import estimate_sweep
from ..sweep.execute import default_workers, pending_runs, run_sweep
from ..sweep.progress import stderr_progress
from ..sweep.results import ResultStore
from ..sweep.spec import load_sweep
from ..sweep.summary import format_table, status_line, summary_panels, throughput_line
from .common import EXIT_OK, report_written, say, writable

#: What planner sweep writes into --out (besides plans/).
OUTPUTS = ("results.csv", "results.parquet", "summary.png")


def run(args) -> int:
    sweep = load_sweep(args.sweep)
    if args.workers is not None and args.scheduler is not None:
        raise SpecError("applies to the embedded cluster only; with --scheduler the cluster's "
                        "own workers run the sweep: leave --workers out", field="--workers")
    if args.workers is not None and args.workers < 1:
        raise SpecError(f"{args.workers} workers; give at least 1", field="--workers")
    out = Path(args.out) if args.out else Path("out") / _safe(sweep.name)
    if args.dry_run:
        store = ResultStore(out, sweep.columns)
        finished = store.open() if (out / "results.csv").exists() else {}
        todo = pending_runs(sweep, finished, args.retry_errors, out)
        print(f"sweep {sweep.name}: {len(sweep)} runs over {', '.join(sweep.columns)}; "
              f"{len(sweep) - todo.count} done in {out}, {todo.count} to run")
        return EXIT_OK
    writable(out, files=OUTPUTS)
    where = (f"the Dask scheduler at {args.scheduler}" if args.scheduler else
             f"a local Dask cluster of {args.workers or default_workers()} worker process(es)")
    say(f"sweep {sweep.name} ({sweep.source}): {len(sweep)} runs on {where}", args.quiet)
    if not args.quiet:              # (the runs already done in the folder are skipped)
        guess = estimate_sweep(sweep)
        if guess is not None:
            say(guess.line(None if args.scheduler else args.workers or default_workers()))
    report = run_sweep(sweep, out, workers=args.workers, scheduler=args.scheduler,
                       retry_errors=args.retry_errors,
                       progress=lambda total, skipped: stderr_progress(total, skipped,
                                                                       args.quiet))
    if report.torn_header:
        say(f"{out / 'results.csv'}: wrote again its torn header ({report.repaired} bytes) that "
            "an interrupted sweep left; it held no row", args.quiet)
    elif report.repaired:
        say(f"{out / 'results.csv'}: cut off a torn last row ({report.repaired} bytes) that an "
            "interrupted sweep left; its run was done again", args.quiet)
    if report.other_rows:
        say(f"{out / 'results.csv'} also holds {report.other_rows} row(s) of runs no longer in "
            "the sweep file: kept there, left out of the summary", args.quiet)
    print(throughput_line(report))
    print(status_line(report.rows))
    if sweep.group_by:
        print(format_table(report.rows, sweep.group_by))
    written = list(report.written)
    if not args.no_figures and report.rows:
        from ..viz.background import command_line_style   # noqa: PLC0415 - only to draw
        panels = summary_panels(report.rows, sweep.columns, sweep.metric, sweep.group_by)
        with command_line_style():          # files only (Agg, chosen before pyplot): no window
            from ..viz.sweep import save_sweep_summary  # noqa: PLC0415 - matplotlib: only to draw
            written.append(save_sweep_summary(panels, sweep.metric, out / "summary.png",
                                              title=f"sweep {sweep.name}"))
    report_written(written)
    return EXIT_OK


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).lstrip(".") or "sweep"
