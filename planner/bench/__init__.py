"""Performance benchmarks with their baselines: ``planner bench [--quick] [--json FILE]``.

Every figure is the median (and minimum) of repeated wall-clock runs on this machine; a ratio
compares with a baseline measured in the same run. Nothing here is asserted: the numbers are
reported, with the accuracy each method reached on the analytic reference.

The room holds one module per benchmark family and may import every floor of the package below
the command line (:mod:`planner.cli.bench` imports it, nothing else does):

- :mod:`~planner.bench.cases`: the straight-path case of docs/math.md sections 3-4 (transition
  and energy in closed form), the landscape's accuracy and time, the scipy ``solve_ivp`` +
  ``brentq`` reference candidate by candidate and the perturbation method's step count.
- :mod:`~planner.bench.plans`: the foothold NLP and plans on the rough terrain, the
  whole-sequence planners on :data:`SEQUENCE_SPEC`, ``planner solve`` as a subprocess.
- :mod:`~planner.bench.sections`: the report's first sections and scaling tables from those two.
- :mod:`~planner.bench.baseline` and :mod:`~planner.bench.performance_ii`: the Performance II
  targets, this tree and the baseline release :data:`BASELINE_COMMIT` in child processes of the
  same run, taking turns, with the ratio baseline / now.
- :mod:`~planner.bench.sweeps`: the same sweep on 1 and 2 Dask workers (not with ``--quick``).
- :mod:`~planner.bench.timing`: :class:`Row`, :func:`measure` and the machine of a report.
- :mod:`~planner.bench.performance_iii`: the rows of "Performance III" in seconds and T1 (one
  naive evaluation), the simulation's real-time factor and the replanning time; registered as
  the family ``performance_iii``.
- :mod:`~planner.bench.double_support`: dp with and without double support, whole process, and
  the force's largest jump on ``step_up`` (a registered family).
- :mod:`~planner.bench.push_recovery`: the largest push the point robot survives on each
  shipped problem, each way, with and without replanning (a registered family).
- the registered families, :data:`FAMILIES`, each a section of its own.

Extra families
--------------
:data:`FAMILIES` lists ``(name, measure)`` pairs run after the sections above, in order;
``measure(quick, say)`` (``say``: a progress callback taking one line) returns a list of rows,
each a dict with ``name`` and ``median`` [s] (or None, with a ``note`` saying why) and
optionally ``minimum``, ``repeats``, ``value`` and ``target_value`` in the row's ``unit``
(T1, a ratio, a real-time factor ...), ``verdict`` ("pass", "miss" or ""), ``note``, or a dict
``{"title": ..., "rows": [...]}`` to name the section. A family registers by appending its pair,
e.g. ``FAMILIES.append(("simulation", planner.sim.benchmark.bench_rows))``. The report holds
``report["families"][name] = {"title", "rows"}``, or ``{"error": why}`` for a family that raised.
"""

from __future__ import annotations

import os
import traceback
from typing import Callable

from .baseline import (
    BASELINE_COMMIT,
    PROBE,
    baseline_checkout,
    package_env,
    probe,
    probe_in_turns,
    process_times,
    target_row,
)
from .cases import (
    analytic_energy,
    analytic_transition,
    bump_case,
    ivp_candidate,
    ivp_landscape,
    straight_case,
)
from .double_support import double_support_rows
from .push_recovery import push_recovery_rows
from .performance_ii import format_performance_ii, performance_ii
from .performance_iii import PAPER_METHODS_SPEC, markdown, performance_iii, t1_seconds
from .plans import PROBLEMS_DIR, SEQUENCE_SPEC, family_spec, greedy_spec, rough_problem
from .report import format_family, format_report, write_report
from .sections import core_sections
from .sweeps import format_sweep, sweep_section
from .timing import ROOT, Row, machine, measure

__all__ = ["run", "format_report", "write_report", "FAMILIES", "SEQUENCE_SPEC", "BASELINE_COMMIT",
           "Row", "measure", "machine", "ROOT", "PROBE", "PROBLEMS_DIR", "analytic_energy",
           "analytic_transition", "bump_case", "ivp_candidate", "ivp_landscape", "straight_case",
           "baseline_checkout", "package_env", "probe", "probe_in_turns", "process_times",
           "target_row", "performance_ii", "format_performance_ii", "family_spec", "greedy_spec",
           "rough_problem", "format_family", "sweep_section", "format_sweep", "core_sections",
           "performance_iii", "t1_seconds", "PAPER_METHODS_SPEC", "markdown"]

#: The extra benchmark families, ``(name, measure(quick, say) -> rows)``, run in this order after
#: the report's fixed sections (see the module docstring for the rows' keys).
FAMILIES: list[tuple[str, Callable]] = [("performance_iii", performance_iii),
                                        ("double_support", double_support_rows),
                                        ("push_recovery", push_recovery_rows)]


def run_family(name: str, measure_rows: Callable, quick: bool,
               say: Callable[[str], None]) -> dict:
    """One family's section: ``{"title", "rows"}``, or ``{"title", "error"}`` with the exception's
    last line when it raised (the rest of the bench still runs and the table says so)."""
    try:
        out = measure_rows(quick, say)
    except Exception as exc:  # noqa: BLE001 - a failing family is reported, the bench goes on
        say(f"  {name} failed: {''.join(traceback.format_exception_only(exc)).strip()}")
        return {"title": name, "error": f"{type(exc).__name__}: {exc}"}
    if isinstance(out, dict):
        return {"title": out.get("title", name), "rows": list(out["rows"])}
    return {"title": name, "rows": list(out)}


def run(quick: bool = False, progress: Callable[[str], None] | None = None,
        baseline: str | os.PathLike | None = None, only: str | None = None) -> dict:
    """All benchmarks; returns the JSON-ready report. ``baseline``: a checkout of the baseline
    release for Performance II (default: :data:`BASELINE_COMMIT` in a temporary git worktree).
    ``only``: the name of one family of :data:`FAMILIES`, run alone (no fixed sections)."""
    say = progress or (lambda msg: None)
    names = [name for name, _ in FAMILIES]
    if only is not None and only not in names:
        raise ValueError(f"--only: no benchmark family {only!r}; use one of {names}")
    report = {"machine": machine(), "quick": quick}
    if only is None:
        report.update(core_sections(quick, say))
        report["performance_ii"] = performance_ii(quick, baseline, say)
        report["sweep"] = None if quick else sweep_section(say)
    report["families"] = {}
    for name, measure_rows in FAMILIES:
        if only is not None and name != only:
            continue
        say(f"{name} ...")
        report["families"][name] = run_family(name, measure_rows, quick, say)
    return report
