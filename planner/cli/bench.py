"""``planner bench [--quick] [--json FILE] [--baseline PATH]``: timings against baselines
(:mod:`planner.bench`), as a table on stdout and a JSON report.

The "Performance II" section ends the table: each target of the issue as a row (median, target,
pass/miss), the same measurement of the baseline release and the ratio baseline / now. The
baseline is the commit :data:`planner.bench.BASELINE_COMMIT`, checked out by ``git worktree add``
into a temporary folder (removed afterwards) when the package runs from a git checkout, or the
checkout given by ``--baseline PATH``; it is measured in child processes with PYTHONPATH at it,
in the same run, the two trees taking turns. A row the baseline cannot measure (an API it lacks) says so."""

from __future__ import annotations

from pathlib import Path

from .common import EXIT_OK, say, writable


def run(args) -> int:
    from .. import bench        # scipy and the baselines: loaded only to benchmark
    target = Path(args.json)
    writable(target.parent, field="--json")
    report = bench.run(quick=args.quick, progress=say, baseline=args.baseline)
    print(bench.format_report(report))
    print(f"wrote {bench.write_report(report, target)}")
    return EXIT_OK
