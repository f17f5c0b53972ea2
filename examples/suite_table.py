"""The benchmark suite's table: one row per terrain, one column group per planner.

    planner sweep problems/suite.yaml --out out/suite
    python examples/suite_table.py out/suite/results.csv

Per terrain (the suite names each case) and planner: the success rate over its runs (velocities
and seeds), the median steps and total S of the ok runs, and the median seconds per run; printed
as a Markdown table (the README's).
"""

from __future__ import annotations

import csv
import statistics
import sys
from pathlib import Path


def _median(values):
    values = [float(v) for v in values if v not in ("", None)]
    return statistics.median(values) if values else None


def table(rows: list[dict]) -> str:
    planners = list(dict.fromkeys(r["solver.planner"] for r in rows))
    terrains = list(dict.fromkeys(r["name"] for r in rows))
    head = ["terrain"] + [f"{p} {what}" for p in planners
                          for what in ("ok", "steps", "total S", "s/run")]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for terrain in terrains:
        cells = [terrain]
        for p in planners:
            mine = [r for r in rows if r["name"] == terrain and r["solver.planner"] == p]
            ok = [r for r in mine if r["status"] == "ok"]
            steps, cost = _median(r["steps"] for r in ok), _median(r["total_cost"] for r in ok)
            seconds = _median(r["seconds"] for r in mine)
            cells += [f"{len(ok)}/{len(mine)}", "-" if steps is None else f"{steps:.0f}",
                      "-" if cost is None else f"{cost:.3g}",
                      "-" if seconds is None else f"{seconds:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(path: str = "out/suite/results.csv") -> str:
    with open(Path(path), newline="") as fh:
        text = table(list(csv.DictReader(fh)))
    print(text)
    return text


if __name__ == "__main__":
    main(*sys.argv[1:2])
