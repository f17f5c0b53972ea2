"""``planner bench [--quick] [--json FILE]``: timings against baselines (:mod:`planner.bench`),
as a table on stdout and a JSON report."""

from __future__ import annotations

from pathlib import Path

from .. import bench
from .common import EXIT_OK, say, writable

DEFAULT_JSON = str(Path("out") / "bench.json")


def register(sub) -> None:
    p = sub.add_parser("bench", help="time the landscape, the NLP and plans against baselines")
    p.add_argument("--quick", action="store_true", help="small sizes, a few repeats (< 20 s)")
    p.add_argument("--json", default=DEFAULT_JSON,
                   help=f"where to write the JSON report (default {DEFAULT_JSON})")
    p.set_defaults(func=run)


def run(args) -> int:
    target = Path(args.json)
    writable(target.parent, field="--json")
    report = bench.run(quick=args.quick, progress=say)
    print(bench.format_report(report))
    print(f"wrote {bench.write_report(report, target)}")
    return EXIT_OK
