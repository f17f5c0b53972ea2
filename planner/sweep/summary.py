"""The sweep's closing summary: throughput and overhead, then a table of success rate, steps,
total cost and time per group of runs (by default per value of the varied texts, such as the
planner or the base spec)."""

from __future__ import annotations

import json
import statistics
from collections import Counter
from pathlib import Path
from typing import Any

from .results import Row
from .run import STATUSES

__all__ = ["group_rows", "summary_table", "throughput_line", "shown_value"]


def shown_value(value: Any) -> str:
    """A varied value as a table shows it: a spec file by its stem, a text as it is, anything
    else as JSON."""
    if isinstance(value, str):
        return Path(value).stem if value.endswith((".yaml", ".yml")) else value
    return "" if value is None else json.dumps(value)


def _median(values: list[float]) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def group_rows(rows: list[Row], keys: tuple[str, ...]) -> dict[tuple, list[Row]]:
    """Rows by their values of ``keys``, groups in order of first appearance."""
    groups: dict[tuple, list[Row]] = {}
    for row in rows:
        groups.setdefault(tuple(json.dumps(row.get(k), sort_keys=True) for k in keys),
                          []).append(row)
    return groups


def summary_table(rows: list[Row], keys: tuple[str, ...]) -> list[dict[str, Any]]:
    """One entry per group: its key values, runs, success rate, median steps, total cost and
    seconds (steps and cost of the ok runs)."""
    out = []
    for members in group_rows(rows, keys).values():
        ok = [r for r in members if r.get("status") == "ok"]
        out.append({**{k: members[0].get(k) for k in keys}, "runs": len(members),
                    "ok": len(ok), "success": len(ok) / len(members),
                    "steps": _median([r.get("steps") for r in ok]),
                    "total_cost": _median([r.get("total_cost") for r in ok]),
                    "seconds": _median([r.get("seconds") for r in members])})
    return out


def _f(value: float | None, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def format_table(rows: list[Row], keys: tuple[str, ...]) -> str:
    """The summary table as text."""
    entries = summary_table(rows, keys)
    head = [*keys, "runs", "ok", "steps", "total S", "seconds"]
    body = [[shown_value(e[k]) for k in keys] +
            [str(e["runs"]), f"{100 * e['success']:.0f}%", _f(e["steps"], ".1f"),
             _f(e["total_cost"], ".4g"), _f(e["seconds"], ".2f")] for e in entries]
    widths = [max(len(h), *(len(r[i]) for r in body)) if body else len(h)
              for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) if i < len(keys) else h.rjust(w)
                       for i, (h, w) in enumerate(zip(head, widths)))]
    lines += ["  ".join(c.ljust(w) if i < len(keys) else c.rjust(w)
                        for i, (c, w) in enumerate(zip(r, widths))) for r in body]
    return "\n".join(lines)


def status_line(rows: list[Row]) -> str:
    counts = Counter(r.get("status") for r in rows)
    return "status: " + ", ".join(f"{s} {counts[s]}" for s in STATUSES if counts[s])


def throughput_line(report) -> str:
    """Runs, workers, plans per second, worker utilisation and the overhead per run against
    the median run (a :class:`~planner.sweep.execute.SweepReport`)."""
    head = (f"sweep {report.sweep.name}: {len(report.sweep)} runs, {report.skipped} found done, "
            f"{report.ran} run now")
    if not report.ran:
        return head
    mine = [r.get("seconds") for r in report.rows[-report.ran:] if r.get("seconds")]
    typical = _median(mine) or 0.0
    share = report.overhead_per_run / typical if typical > 0 else 0.0
    return (f"{head} on {report.workers} worker(s) in {report.wall:.1f} s "
            f"(cluster start {report.startup:.1f} s): {report.rate:.2f} plans/s, worker "
            f"utilisation {100 * report.utilisation:.0f}%, overhead "
            f"{report.overhead_per_run:.3f} s per run ({100 * share:.1f}% of the median run, "
            f"{typical:.2f} s)")


# -- the summary figure's data ---------------------------------------------------------------
#: Panels at most in the summary figure (one per varied key), and lines at most per panel.
MAX_PANELS, MAX_LINES = 6, 10


def _numeric(values: list[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def summary_panels(rows: list[Row], columns: tuple[str, ...], metric: str,
                   groups: tuple[str, ...]) -> list[dict[str, Any]]:
    """For each varied key (at most :data:`MAX_PANELS`): the mean ``metric`` of the ok runs
    at each of its values, one line per value of another key (the first of ``groups``, else
    of ``columns``, with at most :data:`MAX_LINES` values), averaged over the other keys.

    Each panel: ``key``, ``x`` (its values, sorted when numeric), ``numeric``, ``line_key``
    (None for a single line) and ``lines`` (label -> list of means or None, along ``x``)."""
    ok = [r for r in rows if r.get("status") == "ok" and r.get(metric) is not None]
    panels = []
    for key in columns[:MAX_PANELS]:
        xs_all = [r.get(key) for r in rows]
        distinct = list({json.dumps(v, sort_keys=True): v for v in xs_all}.values())
        if len(distinct) > 1:           # runs without the key (other cases) are not on its axis
            distinct = [v for v in distinct if v is not None]
        numeric = _numeric(distinct)
        if numeric:
            distinct.sort()
        others = [k for k in (*groups, *columns) if k != key]
        line_key = None
        for k in others:
            count = len({json.dumps(r.get(k), sort_keys=True) for r in rows})
            if 1 < count <= MAX_LINES:
                line_key = k
                break
        labels = (list({json.dumps(r.get(line_key), sort_keys=True): r.get(line_key)
                        for r in rows}.values()) if line_key else [None])
        lines = {}
        for label in labels:
            ys = []
            for x in distinct:
                values = [r[metric] for r in ok if r.get(key) == x
                          and (line_key is None or r.get(line_key) == label)]
                ys.append(statistics.fmean(values) if values else None)
            lines[shown_value(label) if line_key else metric] = ys
        panels.append({"key": key, "x": distinct, "numeric": numeric, "line_key": line_key,
                       "lines": lines})
    return panels
