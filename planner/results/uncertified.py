"""An "ok" plan whose certificate fails is not handed out as ok: it is marked infeasible, with
the checks that failed in its message (``planner solve`` and ``planner sweep`` alike), unless
it carries a fallback that passes (the nlp planner's warm start, dp's plan), which is then
kept with a warning saying why."""

from __future__ import annotations

from dataclasses import replace

from .plan import Plan

__all__ = ["certified_or_infeasible"]


def certified_or_infeasible(plan: Plan) -> Plan:
    """``plan`` with its certificate attached; an "ok" plan that fails it comes back marked
    infeasible, its message listing the failed checks and where to look, unless its
    ``fallback`` passes: that plan comes back instead, with a warning naming the failed
    checks."""
    if plan.verification is None:
        plan = plan.verify()
    if not plan.ok or plan.verification.get("ok", False):
        return plan
    failed = [f"{name} {c.get('value')} (must be {c.get('sense')} {c.get('tolerance')})"
              for name, c in plan.verification.get("checks", {}).items()
              if c.get("enforced") and not c.get("ok")]
    if plan.fallback is not None:
        kept = certified_or_infeasible(plan.fallback)
        if kept.ok:
            return replace(kept, warnings=(*kept.warnings, (
                f"the {plan.planner} plan (total {plan.cost_name} {plan.total_cost:.6g}) fails "
                f"its certificate: {', '.join(failed) or 'see its verification'}; kept its "
                f"warm start's plan (total {kept.cost_name} {kept.total_cost:.6g}), which "
                "passes")))
    message = f"the plan fails its certificate: {', '.join(failed) or 'see verification'}; "
    solver = None if plan.problem is None else plan.problem.solver
    if solver is not None and (solver.phase, solver.transition) != ("exact", "root"):
        message += ("use solver.phase: exact and solver.transition: root, or a finer "
                    "solver.grid_step")
    else:   # the exact methods already: the fault is not the method's approximation
        message += ("the exact methods were used already, so the failed check and its field "
                    "locate the fault (planner verify on plan.json repeats it)")
    return replace(plan, status="infeasible", message=message)
