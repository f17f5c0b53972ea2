"""Sweeps (not with ``--quick``): the same sweep on an embedded Dask cluster of 1 and of 2 worker
processes, its plans per second, parallel efficiency and scheduling overhead
(:mod:`planner.sweep.scaling`)."""

from __future__ import annotations

import os
from dataclasses import asdict
from typing import Callable

from ..sweep.scaling import measure_scaling

#: Targets of the sweep section: efficiency from 1 to 2 workers, overhead per run / median run.
SWEEP_EFFICIENCY, SWEEP_OVERHEAD = 0.80, 0.05


def sweep_section(say: Callable[[str], None] = lambda msg: None, seeds: int = 8) -> dict:
    """The same sweep on 1 and on 2 workers (:func:`planner.sweep.scaling.measure_scaling`)."""
    workers = (1, 2) if (os.cpu_count() or 1) >= 2 else (1,)
    rows = measure_scaling(seeds=seeds, workers=workers, progress=say)
    return {"rows": [dict(asdict(r), overhead_share=r.overhead_share) for r in rows],
            "efficiency_target": SWEEP_EFFICIENCY, "overhead_target": SWEEP_OVERHEAD}


def format_sweep(sweep: dict) -> list[str]:
    """The sweep section: plans per second per worker count, efficiency and overhead."""
    eff_t, over_t = sweep["efficiency_target"], sweep["overhead_target"]
    lines = [f"sweep on an embedded Dask cluster ({sweep['rows'][0]['runs']} greedy plans of the "
             "suite's rough ground per worker count)",
             "  workers  plans/s  efficiency  overhead/run  of median run  result"]
    for r in sweep["rows"]:
        ok = (r["efficiency"] >= eff_t or r["workers"] == 1) and r["overhead_share"] <= over_t
        lines.append(f"  {r['workers']:7d}  {r['rate']:7.2f}  {100 * r['efficiency']:9.0f}%  "
                     f"{1e3 * r['overhead_per_run']:9.1f} ms  {100 * r['overhead_share']:12.1f}%"
                     f"  {'pass' if ok else 'miss'} (targets: efficiency >= {100 * eff_t:.0f}%, "
                     f"overhead <= {100 * over_t:.0f}% of the median run "
                     f"{1e3 * r['median_run']:.0f} ms)")
    return lines

