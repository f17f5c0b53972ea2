"""The benchmark suite's table: one row per terrain, one column group per planner.

    planner sweep problems/suite.yaml --out out/suite
    python examples/suite_table.py out/suite/results.csv

Per terrain (the suite names each case) and planner: the success rate over its runs (velocities
and seeds), the median steps and total S of the ok runs, and the median seconds per run; printed
as a Markdown table.

Without an argument it runs a small part of the suite itself, through the Python API
(``planner.sweep.run_sweep`` on an embedded Dask cluster), and tabulates that.
"""

from __future__ import annotations

import csv
import statistics
import sys
import tempfile
from pathlib import Path

from planner.problems import PROBLEMS_DIR
from planner.sweep import load_sweep, run_sweep

#: The small part of the suite run without an argument: three terrains, two planners.
DEMO = """\
name: suite_demo
cases:
  - {{base: {suite}/flat.yaml, name: flat}}
  - {{base: {suite}/block.yaml, name: block}}
  - {{base: {suite}/rough.yaml, name: rough_0.03, terrain.amplitude: 0.03}}
vary:
  gait.apex_velocity: [0.8, 1.2]
  solver.planner: [greedy, dp]
"""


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


def main(path: str | None = None) -> str:
    with tempfile.TemporaryDirectory() as tmp:
        if path is None:
            spec = Path(tmp) / "demo.yaml"
            spec.write_text(DEMO.format(suite=PROBLEMS_DIR / "suite"))
            report = run_sweep(load_sweep(spec), Path(tmp) / "out", workers=2)
            print(f"{report.ran} runs on {report.workers} workers: {report.rate:.2f} plans/s")
            path = Path(tmp) / "out" / "results.csv"
        with open(Path(path), newline="") as fh:
            text = table(list(csv.DictReader(fh)))
    print(text)
    return text


if __name__ == "__main__":
    main(*sys.argv[1:2])
