"""The report's first sections: the landscape of many candidates (exact phase) and its accuracy
on the straight-path case, its baselines (scipy ``solve_ivp`` + ``brentq``, the perturbation
method at the Euler step count reaching 1e-6 m), the foothold NLP and the plans on the rough
terrain, the whole-sequence planners, ``import planner`` and ``planner solve`` as subprocesses,
and the scaling tables (landscape time against candidates and nodes)."""

from __future__ import annotations

from dataclasses import asdict
from typing import Callable

import numpy as np

from ..step.landscape import cost_landscape
from ..step.model import StepModel
from .cases import (
    BACK,
    BENCH_NODES,
    TRANSITION_TARGET,
    V_BACK,
    V_FRONT,
    _feet,
    analytic_energy,
    analytic_transition,
    ivp_landscape,
    landscape_accuracy,
    perturbation_steps_for,
    straight_case,
    time_landscape,
)
from .plans import nlp_rows, plan_rows, sequence_rows, subprocess_rows
from .timing import Row, _row, measure


def core_sections(quick: bool, say: Callable[[str], None]) -> dict:
    """Sections 1-5 of the report (rows, accuracy, plan, nlp, scaling), JSON-ready."""
    reps = 3 if quick else 15
    count = 200 if quick else 1000
    rows: list[Row] = []
    accuracy = {}

    say("landscape accuracy against the closed form ...")
    for n in (BENCH_NODES, 20):
        accuracy[f"exact_{n}_nodes"] = landscape_accuracy(n, count=200)
    say(f"landscape of {count} candidates ...")
    fast = time_landscape(count, BENCH_NODES, reps)
    default = time_landscape(count, 20, reps)

    say("baseline: solve_ivp + brentq, candidate by candidate ...")
    sub = 3 if quick else 40
    feet = _feet(count)[np.linspace(0, count - 1, sub).astype(int)]
    ivp_times = measure(lambda: ivp_landscape(feet), 1 if quick else 3, warmup=0) * (count / sub)
    x_ivp, S_ivp = ivp_landscape(feet)
    x_ref = analytic_transition(feet)
    accuracy["solve_ivp_rtol_1e-10"] = {
        "transition_error_m": float(np.max(np.abs(x_ivp - x_ref))),
        "energy_rel_error": float(np.max(np.abs(S_ivp / analytic_energy(feet, x_ref) - 1.0))),
        "candidates_measured": sub}
    ivp = _row(f"baseline solve_ivp+brentq x{count}", ivp_times,
               note=f"measured on {sub} candidates, scaled x{count / sub:.1f}")

    # Euler needs ~1e5 nodes per curve here: the candidates go in chunks that fit in memory
    # (each node holds ~15 doubles), and one chunk's time is scaled to the whole landscape.
    say("baseline: perturbation method, doubling the Euler steps to 1e-6 m ...")
    chunk = 4 if quick else 10
    steps, err = perturbation_steps_for(TRANSITION_TARGET, chunk,
                                        most=8000 if quick else 2**22)
    accuracy["perturbation"] = {"steps": steps, "transition_error_m": err,
                                "candidates_measured": chunk}
    model_p = StepModel(phase="perturbation", perturbation_steps=steps)
    pert_feet, path = _feet(chunk), straight_case()
    pert = measure(lambda: cost_landscape(path, BACK, pert_feet, V_BACK, V_FRONT, model_p),
                   1 if quick else 3, warmup=0) * (count / chunk)
    pert_row = _row(f"baseline perturbation ({steps} steps) x{count}", pert,
                    note=f"chunks of {chunk} candidates: one chunk x{count / chunk:.0f}"
                         + (", capped below 1e-6 m (--quick)" if err > TRANSITION_TARGET else ""))

    rows.append(_row(f"landscape x{count}, exact, {BENCH_NODES} nodes", fast, target=0.020,
                     baseline=ivp.name, ratio=ivp.median / float(np.median(fast)),
                     note=f"vs perturbation {pert_row.median / float(np.median(fast)):.0f}x"))
    rows.append(_row(f"landscape x{count}, exact, 20 nodes (default)", default, target=0.020,
                     baseline=ivp.name, ratio=ivp.median / float(np.median(default))))
    rows += [ivp, pert_row]

    say("plans on the rough terrain ...")
    plan_r, plan_info, plan, problem, plan_scaling = plan_rows(2 if quick else 7, quick)
    say("foothold NLP ...")
    nlp_r, nlp_info = nlp_rows(plan, problem, 1 if quick else 3)
    rows += nlp_r + plan_r
    say("whole-sequence planners on a 6 m rough terrain ...")
    seq_r, dp_scaling = sequence_rows(1 if quick else 3, quick)
    rows += seq_r
    say("import and planner solve in subprocesses ...")
    rows += subprocess_rows(2 if quick else 5, quick)

    say("scaling tables ...")
    cand_scaling = []
    for n in ((1, 10, 100, 1000) if quick else (1, 10, 30, 100, 300, 1000, 3000, 10000)):
        t = time_landscape(n, BENCH_NODES, reps if n <= 3000 else max(3, reps // 3))
        cand_scaling.append({"candidates": n, "median_s": float(np.median(t)),
                             "min_s": float(t.min()),
                             "per_candidate_us": 1e6 * float(np.median(t)) / n})
    node_scaling = []
    for n in ((8, 12, 20) if quick else (8, 10, 12, 16, 20, 24, 32, 40)):
        t = time_landscape(count, n, reps)
        acc = landscape_accuracy(n, count=200)
        node_scaling.append({"nodes": n, "median_s": float(np.median(t)), "min_s": float(t.min()),
                             **{k: v for k, v in acc.items() if k != "nodes"}})
    return {"candidates": count, "bench_nodes": BENCH_NODES,
            "rows": [dict(asdict(r), verdict=r.verdict) for r in rows],
            "accuracy": accuracy, "plan": plan_info, "nlp": nlp_info,
            "scaling": {"landscape_candidates": cand_scaling, "landscape_nodes": node_scaling,
                        "plan_steps": plan_scaling, "dp_candidates": dp_scaling}}
