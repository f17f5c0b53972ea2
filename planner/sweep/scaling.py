"""How a sweep scales with its workers: the same runs on 1 and on N workers of an embedded
cluster, plans per second, parallel efficiency and the scheduling overhead per run
(``planner bench`` prints it).

Efficiency from 1 to N workers = (plans/s on N) / (N x plans/s on 1); the overhead per run is
the workers' time outside the runs themselves (scheduling, transfer, the client writing rows
and plans, workers idle at the end) divided by the runs, against the median run's own time.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..problems import PROBLEMS_DIR
from .execute import cluster_client, run_sweep
from .spec import load_sweep

__all__ = ["ScalingRow", "measure_scaling", "format_scaling", "SCALING_SWEEP"]

#: The measured sweep: the suite's rough ground at a few seeds and velocities, greedy (a typical
#: plan of about 0.1-0.5 s).
SCALING_SWEEP = """\
name: scaling
base: {base}
vary:
  terrain.seed: {seeds}
  gait.apex_velocity: [0.8, 1.0, 1.2]
  solver.planner: [greedy]
"""


@dataclass(frozen=True)
class ScalingRow:
    workers: int
    runs: int
    wall: float                 # [s] first submission to last result
    rate: float                 # plans per second
    efficiency: float           # rate / (workers x the 1-worker rate)
    overhead_per_run: float     # [s]
    median_run: float           # [s] the runs' own median time
    startup: float              # [s] starting the cluster

    @property
    def overhead_share(self) -> float:
        return self.overhead_per_run / self.median_run if self.median_run > 0 else 0.0


def measure_scaling(seeds: int = 8, workers: tuple[int, ...] = (1, 2),
                    progress=None) -> list[ScalingRow]:
    """Run the :data:`SCALING_SWEEP` of ``3 x seeds`` runs once per worker count (a fresh
    folder, a fresh cluster each); a warm-up run first in each (the workers' imports and NLP
    builds are not the sweep's overhead)."""
    rows, base_rate = [], None
    with tempfile.TemporaryDirectory(prefix="planner-scaling-") as tmp:
        folder = Path(tmp)
        text = SCALING_SWEEP.format(base=PROBLEMS_DIR / "suite" / "rough.yaml",
                                    seeds=list(range(1, seeds + 1)))
        (folder / "scaling.yaml").write_text(text)
        (folder / "warm.yaml").write_text(text.replace(f"{list(range(1, seeds + 1))}",
                                                       "[101, 102]"))
        for n in workers:
            if progress is not None:
                progress(f"sweep scaling: {3 * seeds} runs on {n} worker(s)")
            with cluster_client(workers=n) as (client, _):
                run_sweep(load_sweep(folder / "warm.yaml"), folder / f"warm{n}", client=client)
                report = run_sweep(load_sweep(folder / "scaling.yaml"), folder / f"out{n}",
                                   client=client)
            seconds = sorted(r["seconds"] for r in report.rows if r.get("seconds"))
            median = seconds[len(seconds) // 2] if seconds else 0.0
            if base_rate is None:
                base_rate = report.rate / n
            rows.append(ScalingRow(n, report.ran, report.wall, report.rate,
                                   report.rate / (n * base_rate) if base_rate else 0.0,
                                   report.overhead_per_run, median, report.startup))
    return rows


def format_scaling(rows: list[ScalingRow]) -> str:
    lines = ["workers  runs  wall [s]  plans/s  efficiency  overhead/run [s]  of median run"]
    for r in rows:
        lines.append(f"{r.workers:7d}  {r.runs:4d}  {r.wall:8.2f}  {r.rate:7.2f}  "
                     f"{100 * r.efficiency:9.0f}%  {r.overhead_per_run:16.4f}  "
                     f"{100 * r.overhead_share:12.1f}%")
    return "\n".join(lines)
