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

DEFAULT_JSON = str(Path("out") / "bench.json")

EPILOG = ("Performance II rows: import planner and planner solve (with and without figures) as "
          "whole processes on the 36-step problem (planner.bench.SEQUENCE_SPEC, greedy), the "
          "greedy plan in process, foothold refinement per step, the CoM family (4 free "
          "waypoints x 41 heights), dp and nlp; then plan time vs steps, landscape time vs "
          "candidates and dp time vs candidates in reach. --quick: one repeat, no figures row.")


def register(sub) -> None:
    p = sub.add_parser("bench", help="time the landscape, the NLP and plans against baselines",
                       description=__doc__.split("\n\n", 1)[1].replace("``", ""),
                       epilog=EPILOG)
    p.add_argument("--quick", action="store_true", help="small sizes, a few repeats")
    p.add_argument("--json", default=DEFAULT_JSON,
                   help=f"where to write the JSON report (default {DEFAULT_JSON})")
    p.add_argument("--baseline", metavar="PATH", default=None,
                   help="a checkout of the baseline release for Performance II (default: "
                        "git worktree add of the start commit into a temporary folder)")
    p.set_defaults(func=run)


def run(args) -> int:
    from .. import bench        # scipy and the baselines: loaded only to benchmark
    target = Path(args.json)
    writable(target.parent, field="--json")
    report = bench.run(quick=args.quick, progress=say, baseline=args.baseline)
    print(bench.format_report(report))
    print(f"wrote {bench.write_report(report, target)}")
    return EXIT_OK
