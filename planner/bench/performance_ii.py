"""Performance II: the targets of that issue, one row each (median, target, pass/miss), this tree
and the baseline release :data:`~planner.bench.baseline.BASELINE_COMMIT` measured alike in child
processes of the same run, and the three scaling tables of its report section."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from .baseline import BASELINE_COMMIT, baseline_checkout, probe_in_turns, process_times, target_row
from .plans import SEQUENCE_SPEC, family_spec, greedy_spec, plan_steps_table
from .timing import ROOT, _ms


#: How much longer than a bare ``python -c pass`` ``planner --help`` may take [s]: 1.5 T1 of
#: issue "Performance III" (T1 = 0.10 s, one naive scipy evaluation of the strain energy).
HELP_ABOVE_BARE = 0.15


def performance_ii(quick: bool, baseline: str | os.PathLike | None = None,
                   say: Callable[[str], None] = lambda msg: None) -> dict:
    """The targets of "Performance II" (rows of :func:`target_row`), this tree and the baseline
    release measured alike in child processes in this run, taking turns
    (:func:`probe_in_turns`, :func:`process_times`), and the plan-time-vs-steps table of the
    36-step problem (the other two scaling tables come with :func:`run`)."""
    reps = 1 if quick else 5
    greedy, family = greedy_spec(), family_spec()
    with baseline_checkout(baseline) as (base_root, base_what), \
            tempfile.TemporaryDirectory() as tmp:
        roots = {"now": ROOT} if base_root is None else {"now": ROOT, "base": base_root}
        say(f"Performance II: baseline {base_what} ...")
        runs = [{"kind": "greedy", "spec": greedy, "repeats": reps}]
        if not quick:
            runs += [{"kind": "family", "spec": family, "repeats": 7},
                     {"kind": "dp", "spec": SEQUENCE_SPEC, "repeats": reps},
                     {"kind": "nlp", "spec": SEQUENCE_SPEC, "repeats": reps}]
        rounds = 1 if quick else reps
        say(f"  greedy 36-step plan, CoM family, dp, nlp in child processes, {rounds} "
            f"round(s), {' and '.join(roots)} taking turns ...")
        res = probe_in_turns(roots, runs, rounds)
        say("  import planner, planner --help, planner solve as whole processes ...")
        spec_file = Path(tmp) / "rough_6m.yaml"
        spec_file.write_text(yaml.safe_dump(greedy, sort_keys=False))
        solve_args = ["-m", "planner", "solve", str(spec_file), "--out", str(Path(tmp) / "out")]
        imports = process_times(roots, ["-c", "import planner"], 3 if quick else 9)
        helps = process_times(roots, ["-m", "planner", "--help"], 3 if quick else 9)
        bare = process_times({"now": ROOT}, ["-c", "pass"], 3)["now"]["times"]
        no_figs = process_times(roots, solve_args + ["--no-figures"], 1 if quick else 5)
        figs = None if quick else process_times(roots, solve_args, 3)
        steps_table = [] if quick else plan_steps_table(say)
    skipped, missing = ({"unavailable": "not run with --quick"},
                        {"unavailable": f"not measured: {base_what}"})
    now = lambda key: res["now"].get(key, skipped)
    base = lambda key: res["base"].get(key, skipped) if "base" in res else missing
    pick = lambda d, name: skipped if d is None else d.get(name, missing)
    now_g = now("greedy")
    rows = [target_row("import planner (whole process)", 0.25, imports["now"],
                       pick(imports, "base"), note=f"bare interpreter {np.median(bare):.3f} s"),
            target_row("planner --help (whole process)", float(np.median(bare)) + HELP_ABOVE_BARE,
                       helps["now"], pick(helps, "base"),
                       note=f"target: the bare interpreter + {HELP_ABOVE_BARE:.2f} s"),
            target_row(f"greedy plan, {now_g.get('steps', '?')} steps, in process", 0.3, now_g,
                       base("greedy"), note=f"first plan in its process {now_g['first']:.2f} s"
                       if "first" in now_g else ""),
            target_row("planner solve --no-figures (whole process)", 1.0, no_figs["now"],
                       pick(no_figs, "base")),
            target_row("planner solve with figures (whole process)", 2.0, pick(figs, "now"),
                       pick(figs, "base")),
            target_row("foothold refinement per step", 0.001, now_g, base("greedy"),
                       key="refine", note="StepRecord.nlp.seconds of the greedy plans"),
            target_row("CoM family, 4 free waypoints x 41 heights", 0.050, now("family"),
                       base("family")),
            target_row("dp, same problem and CoM path", 0.5, now("dp"), base("dp")),
            target_row("nlp, same problem and CoM path", 1.0, now("nlp"), base("nlp"))]
    return {"baseline": {"commit": BASELINE_COMMIT, "source": base_what,
                         "measured": base_root is not None},
            "rows": rows, "plan_steps": steps_table}



def format_performance_ii(perf: dict, scaling: dict) -> list[str]:
    """The Performance II section: one row per target, then the three scaling tables."""
    base = perf["baseline"]
    lines = [f"Performance II: medians of this run; baseline {base['commit']} "
             f"({base['source']}) measured in the same run, ratio = baseline / now"]
    head = (f"{'target':44s} {'median':>10s} {'min':>10s} {'n':>3s} {'target':>9s} result "
            f"{'baseline':>10s} {'ratio':>7s}")
    lines += [head, "-" * len(head)]
    for r in perf["rows"]:
        ratio = "-" if r["ratio"] is None else f"{r['ratio']:.2f}x"
        notes = "; ".join(x for x in (r["note"], r["baseline_note"] and
                                      f"baseline: {r['baseline_note']}") if x)
        lines.append(f"{r['name']:44s} {_ms(r['median']):>10s} {_ms(r['minimum']):>10s} "
                     f"{r['repeats']:3d} {_ms(r['target']):>9s} {r['verdict'] or '-':6s} "
                     f"{_ms(r['baseline_median']):>10s} {ratio:>7s}  {notes}")
    if perf.get("plan_steps"):
        lines += ["", "  plan time vs steps (36-step problem, greedy; linear: ms/step flat)"]
        lines += [f"  {r['steps']:4d} steps  {_ms(r['median_s']):>10s}  {r['per_step_ms']:7.1f} "
                  f"ms/step" for r in perf["plan_steps"]]
    lines += ["", "  landscape time vs candidates (12 nodes; at 1 candidate, the fixed cost of an "
              "evaluation: a refinement's floor)"]
    lines += [f"  {r['candidates']:6d} candidates  {_ms(r['median_s']):>10s}  "
              f"{r['per_candidate_us']:7.1f} us/candidate" for r in scaling["landscape_candidates"]]
    lines += ["", "  dp time vs candidates in reach (36-step problem's terrain, one velocity)"]
    lines += [f"  {r['candidates_in_reach']:6d} candidates  {_ms(r['median_s']):>10s}  "
              f"{1e3 * r['median_s'] / r['candidates_in_reach']:7.2f} ms/candidate"
              for r in scaling["dp_candidates"]]
    return lines

