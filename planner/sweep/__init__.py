"""Sweeps: many plans of one base problem with varied spec values, run in parallel on Dask and
tabulated (``planner sweep``; docs/sweep.md).

    from planner.sweep import load_sweep, run_sweep
    report = run_sweep(load_sweep("problems/suite.yaml"), "out/suite", workers=2)

:mod:`.spec` reads sweep files and expands their runs, :mod:`.run` is one run as a worker
executes it, :mod:`.results` the results.csv journal and results.parquet, :mod:`.execute` the
Dask cluster and the loop that feeds it, :mod:`.progress` the progress line, :mod:`.summary`
the closing table and the summary figure's data, :mod:`.scaling` the same runs on 1 and N
workers (``planner bench``), :mod:`.worker_init` the workers' set-up (they ignore SIGINT),
:mod:`.estimate` the work a sweep will take, estimated before it starts.

It may import the planners, the results, the spec and every room below them (Dask, pyarrow);
the summary figure itself is drawn by :mod:`planner.viz.sweep`, so nothing here needs
matplotlib.
"""

from .execute import SweepReport, run_sweep
from .results import FIELDS, ResultStore
from .spec import Run, Sweep, load_sweep

__all__ = ["load_sweep", "run_sweep", "Sweep", "Run", "SweepReport", "ResultStore", "FIELDS"]
