"""The bench's report as text and JSON: the table of the first sections, Performance II, the
sweeps and each registered family's rows (:func:`format_family`)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..results.io import write_atomic
from .performance_ii import format_performance_ii
from .sweeps import format_sweep
from .timing import _ms


def format_report(report: dict) -> str:
    m = report["machine"]
    lines = [f"planner bench{' --quick' if report['quick'] else ''}: {m['platform']}, "
             f"{m['cpu_count']} cpus, python {m['python']}, numpy {m['numpy']}, "
             f"scipy {m['scipy']}, casadi {m['casadi']}", ""]
    if "rows" not in report:            # one family alone (planner bench --only NAME)
        for name, family in report.get("families", {}).items():
            lines += [*format_family(name, family), ""]
        return "\n".join(lines).rstrip("\n")
    head = (f"{'benchmark':44s} {'median':>10s} {'min':>10s} {'n':>3s} {'vs base':>8s} "
            f"{'target':>9s}  result")
    lines += [head, "-" * len(head)]
    for r in report["rows"]:
        ratio = f"{r['ratio']:.0f}x" if r["ratio"] else "-"
        lines.append(f"{r['name']:44s} {_ms(r['median']):>10s} {_ms(r['minimum']):>10s} "
                     f"{r['repeats']:3d} {ratio:>8s} {_ms(r['target']):>9s}  {r['verdict']:4s} "
                     f"{r['note']}")
    lines += ["", "accuracy (straight path vs closed form; curved = bump vs 40 nodes x 4 panels)"]
    for name, acc in report["accuracy"].items():
        parts = ", ".join(f"{k} {v:.2e}" if isinstance(v, float) else f"{k} {v}"
                          for k, v in acc.items())
        lines.append(f"  {name}: {parts}")
    sc = report["scaling"]
    lines += ["", f"landscape time vs candidates ({report['bench_nodes']} nodes; at 1 candidate, "
              "the fixed cost of an evaluation)"]
    lines += [f"  {r['candidates']:6d}  {_ms(r['median_s']):>10s}  "
              f"{r['per_candidate_us']:7.1f} us/candidate" for r in sc["landscape_candidates"]]
    lines += ["", f"landscape time vs nodes ({report['candidates']} candidates)",
              "  nodes    median   transition err  S rel err   curved tr err  curved S rel err"]
    lines += [f"  {r['nodes']:5d} {_ms(r['median_s']):>10s}   {r['transition_error_m']:.1e} m"
              f"      {r['energy_rel_error']:.1e}     {r['curved_transition_error_m']:.1e} m"
              f"      {r['curved_energy_rel_error']:.1e}" for r in sc["landscape_nodes"]]
    lines += ["", "plan time vs steps (rough terrain, grid + NLP, NLP built in every plan)"]
    lines += [f"  {r['steps']:4d}  {_ms(r['median_s']):>10s}" for r in sc["plan_steps"]]
    if sc.get("dp_candidates"):
        lines += ["", "dp time vs candidates in reach (6 m rough terrain, constant velocity)"]
        lines += [f"  grid {r['grid_step_m']:.4f} m  {r['candidates_in_reach']:5d} candidates  "
                  f"{_ms(r['median_s']):>10s}" for r in sc["dp_candidates"]]
    n = report["nlp"]
    lines += ["", f"NLP: {n['pieces']} pieces, {n['node_constraints']} node constraints, "
              f"{n['solves_per_step']:.2f} solves/step ({n['solves_per_step_without_pruning']:.2f} "
              f"without pruning)"]
    if report.get("performance_ii"):
        lines += ["", *format_performance_ii(report["performance_ii"], sc)]
    if report.get("sweep"):
        lines += ["", *format_sweep(report["sweep"])]
    for name, family in report.get("families", {}).items():
        lines += ["", *format_family(name, family)]
    return "\n".join(lines)


def _value(row: dict, key: str) -> str:
    value = row.get(key)
    if value is None:
        return "-"
    unit = row.get("unit", "")
    return f"{value:.3g} {unit}".strip()


def format_family(name: str, family: dict) -> list[str]:
    """One registered family's section: each row's median [s], its value in the row's own unit
    (T1, a ratio, a real-time factor ...), the target in that unit, pass/miss and the note; a
    family that failed says why."""
    lines = [family.get("title", name)]
    if "error" in family:
        return lines + [f"  not measured: {family['error']}"]
    head = (f"{'row':58s} {'median':>10s} {'value':>12s} {'target':>12s} result")
    lines += [head, "-" * len(head)]
    for r in family["rows"]:
        target = r.get("target_value")
        lines.append(f"{r['name']:58s} {_ms(r.get('median')):>10s} {_value(r, 'value'):>12s} "
                     f"{_value(r, 'target_value') if target is not None else '-':>12s} "
                     f"{r.get('verdict') or '-':6s} {r.get('note', '')}")
    return lines


def write_report(report: dict, target: str | os.PathLike) -> Path:
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    return write_atomic(target, json.dumps(report, indent=2) + "\n")

