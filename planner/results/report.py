"""Text tables for the command line: plan summaries and grid-vs-NLP comparisons.

Numbers print clean: a value below :data:`NOISE` in magnitude (rounding noise, such as a flat
step's S of 1e-31) prints as 0, a value that rounds to zero never as "-0.0000", and counts
agree with their nouns ("1 piece", "2 pieces")."""

from __future__ import annotations

from ..yaml_io import printable


def _table(headers: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h)
              for i, h in enumerate(headers)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))
    out = [line(headers), line(["-" * w for w in widths])]
    out += [line(r) for r in rows]
    return "\n".join(out)


#: Values smaller in magnitude than this are rounding noise and print as 0 (a cost of 1e-31,
#: a coordinate of -1e-17): no table shows "-0.0000" or "1e-31" for a value that is zero.
NOISE = 1e-12


def clean(v: float) -> float:
    """``v`` with rounding noise (``|v| < NOISE``) and the sign of a negative zero dropped."""
    v = float(v)
    return 0.0 if abs(v) < NOISE else v


def num(v, fmt: str = ".4f") -> str:
    """``v`` formatted with ``fmt`` after :func:`clean`, and never as a negative zero (a value
    that rounds to zero at ``fmt``'s precision prints unsigned)."""
    if v is None:
        return "-"
    v = clean(v)
    if v != v:          # NaN
        return "nan"
    text = format(v, fmt)
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def plural(n: int, word: str) -> str:
    """``"1 piece"``, ``"2 pieces"``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _f(v, fmt=".4f") -> str:
    return num(v, fmt)


def cost_symbol(plan) -> str:
    """How tables and figures name the plan's step cost: ``S`` for the strain energy, else the
    cost's own name."""
    return "S" if plan.cost_name == "strain_energy" else plan.cost_name


def plan_summary(plan) -> str:
    """Steps with footholds, costs, transitions and timings, then the totals."""
    rows = []
    for s in plan.steps:
        rows.append([str(s.index), num(s.back[0]), num(s.front[0]), num(s.front[1]),
                     num(s.front[0] - s.back[0]), num(s.cost, ".6g"), num(s.transition.x),
                     num(s.transition.xdot),
                     _f(None if s.grid is None else s.grid.seconds * 1e3, ".1f"),
                     _f(None if s.nlp is None else s.nlp.seconds * 1e3, ".1f"),
                     "-" if s.nlp is None else s.nlp.status])
    symbol = cost_symbol(plan)
    unit = cost_unit(symbol)
    head = ["step", "from x [m]", "to x [m]", "to z [m]", "length [m]",
            f"cost {symbol}" + (f" [{unit}]" if unit else ""), "x_tp [m]", "xd_tp [m/s]",
            "grid ms", "nlp ms", "nlp status"]
    # the per-step search columns only where the planner used has them (greedy's grid and
    # foothold NLP; dp and the whole-sequence NLP have none per step)
    keep = [j for j in range(len(head)) if j < len(head) - 3 or any(r[j] != "-" for r in rows)]
    head, rows = [head[j] for j in keep], [[r[j] for j in keep] for r in rows]
    rep = plan.path_report
    lines = [f"problem {printable(plan.name)}: {plan.status}"
             + (f" ({printable(plan.message)})" if plan.message else ""),
             ("CoM path: not planned (straight chords through the waypoints shown), "
              if not rep.planned else "CoM path: ")
             + f"{plural(len(plan.path.segments), 'piece')}, length {num(plan.path.length)} m"
             + (f" (family {rep.family_length:.4f} m" if rep.family_length else "")
             + (f", NLP {rep.nlp_length:.4f} m)" if rep.nlp_length else
                (")" if rep.family_length else ""))
             + (f", max |g''| {rep.max_abs_d2z:.3g} 1/m" if rep.max_abs_d2z is not None else ""),
             _table(head, rows),
             f"{plural(len(plan.steps), 'step')}, total cost {num(plan.total_cost, '.6g')}, "
             + ", ".join(f"{k} {v:.3f} s" for k, v in plan.timings.items())]
    if plan.verification is not None:
        lines.append(verification_line(plan))
    for w in plan.warnings:
        lines.append(f"warning: {w}")
    return "\n".join(lines)


def verification_line(plan) -> str:
    """What the certificate says holds: ``verification: ok`` only for a plan that reaches its
    goal; for a plan cut short, how far it is certified and where and why it stopped."""
    ok = bool(plan.verification.get("ok"))
    if plan.status == "ok":
        return "verification: " + ("ok" if ok else "FAILED")
    n = len(plan.steps)
    where = f"step {n + 1}" if n else "the CoM path" if not plan.path_report.planned \
        else "step 1"
    why = f": {printable(plan.message)}" if plan.message else ""
    if n and ok:
        return f"partial plan, certified up to step {n}, {plan.status} at {where}{why}"
    if n:
        return (f"partial plan, {plural(n, 'step')}, its certificate FAILED, {plan.status} at "
                f"{where}{why}")
    return f"no step planned; {plan.status} at {where}{why}"


def comparison_table(rows, symbol: str = "S") -> str:
    """Grid vs NLP per step (:class:`~planner.results.records.CompareRow` from
    :func:`planner.planners.compare.compare_plan`)."""
    unit = cost_unit(symbol)
    u = f" [{unit}]" if unit else ""
    head = ["step", "grid x [m]", f"grid {symbol}{u}", "grid ms", "nlp x [m]", f"nlp {symbol}{u}",
            "nlp ms", "status", "improvement", "spacing to match"]
    body = []
    for r in rows:
        body.append([str(r.step), num(r.grid_x, ".5f"), num(r.grid_cost, ".6g"),
                     num(r.grid_seconds * 1e3, ".1f"), num(r.nlp_x, ".5f"),
                     num(r.nlp_cost, ".6g"), num(r.nlp_seconds * 1e3, ".1f"), r.nlp_status,
                     num(r.improvement, ".3g"),
                     "-" if r.matching_spacing is None else
                     (f"{r.matching_spacing:.2e} m" if r.matched else
                      f"< {r.matching_spacing:.2e} m")])
    return _table(head, body)


def cost_unit(symbol: str) -> str:
    """The unit of a step cost shown in tables and figures: S [1/(m s^2)] (docs/math.md
    section 5); a cost of the user's own has no known unit."""
    return "1/(m s^2)" if symbol == "S" else ""


def planner_table(rows, symbol: str = "S") -> str:
    """The planners side by side (:class:`~planner.results.records.PlannerRow` from
    :func:`planner.planners.compare.compare_planners`), then one line per row that did not
    plan: why (infeasible, refused) or that its planner is not registered (skipped)."""
    unit = cost_unit(symbol)
    head = ["planner", "search", "steps", f"total {symbol}" + (f" [{unit}]" if unit else ""),
            "mean speed [m/s]", "time [s]", "vs best", "certified", "status"]
    body = []
    for r in rows:
        steps = "-" if r.status == "skipped" else (str(r.steps) if r.ok else f"{r.steps}*")
        body.append([printable(r.label), r.foot_search, steps,
                     _f(r.total_cost, ".6g"), _f(r.mean_speed, ".4f"),
                     "-" if r.status == "skipped" else f"{r.seconds:.3f}",
                     _f(r.ratio, ".4f"),
                     "-" if r.certified is None else ("yes" if r.certified else "NO"),
                     r.status])
    lines = [_table(head, body)]
    if any(r.status in ("infeasible", "refused", "error") for r in rows):
        lines.append("* steps planned before the failure")
    lines += [printable(f"{r.label}: {r.status}: {r.message}") for r in rows if not r.ok]
    return "\n".join(lines)
