"""The ``planner`` command line.

    planner solve SPEC.yaml [--out DIR] [--reproducible]
                                             plan; writes DIR/plan.json and figures; summary
    planner compare SPEC.yaml [--out DIR]    grid search vs NLP optimum, step by step

Exit status: 0 solved, 2 bad input (one line naming file, field and fix), 3 infeasible (which
step and why; the partial plan is still written), 1 internal error.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
import traceback
import warnings
from pathlib import Path

EXIT_OK, EXIT_INTERNAL, EXIT_SPEC, EXIT_INFEASIBLE = 0, 1, 2, 3


def _progress_printer(quiet: bool):
    if quiet:
        return None
    started = time.perf_counter()

    def show(i, step):
        print(f"  step {i:3d}: foot x={step.front[0]:+.4f} z={step.front[1]:+.4f}  "
              f"S={step.cost:.4g}  ({time.perf_counter() - started:.2f} s)", file=sys.stderr,
              flush=True)
    return show


def _out_dir(args, problem) -> Path:
    """``--out``, or out/<problem name> with the name reduced to a plain folder name."""
    if args.out:
        return Path(args.out)
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", problem.name).lstrip(".") or "problem"
    return Path("out") / safe


def _writable(out: Path) -> Path:
    """Create the output folder now, before any planning, or fail as bad input (exit 2)."""
    from ..errors import SpecError
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not os.access(out, os.W_OK):
            raise PermissionError(13, "not writable")
    except OSError as exc:
        raise SpecError(f"cannot write to {str(out)!r} ({exc.strerror or exc}); "
                        f"choose a writable folder", field="--out") from exc
    return out


def _solve_or_partial(problem, quiet: bool):
    from ..errors import InfeasibleError
    from ..planners.greedy import solve
    try:
        return solve(problem, progress=_progress_printer(quiet)), None
    except InfeasibleError as exc:
        return exc.partial, exc


def _write(plan, out: Path, figures: bool, reproducible: bool = False) -> list[Path]:
    written = [plan.save(out / "plan.json", reproducible=reproducible)]
    if figures:
        from ..viz.plots import save_plan_figures
        written += save_plan_figures(plan, out)
    return written


def _uncertified(plan):
    """An "ok" plan that fails its certificate, marked infeasible with the failed checks."""
    from dataclasses import replace
    failed = [f"{name} {c.get('value')} (must be {c.get('sense')} {c.get('tolerance')})"
              for name, c in plan.verification.get("checks", {}).items()
              if c.get("enforced") and not c.get("ok")]
    message = (f"the plan fails its certificate: {', '.join(failed) or 'see verification'}; "
               "use solver.phase: exact and solver.transition: root, or a finer "
               "solver.grid_step")
    return replace(plan, status="infeasible", message=message)


def cmd_solve(args) -> int:
    from ..spec.loader import load_problem
    problem = load_problem(args.spec)
    out = _writable(_out_dir(args, problem))
    if not args.quiet:
        print(f"planning {problem.name} ({args.spec})", file=sys.stderr, flush=True)
    plan, failure = _solve_or_partial(problem, args.quiet)
    if getattr(plan, "verification", None) is None and hasattr(plan, "verify"):
        plan = plan.verify()
    if failure is None and plan.ok and not plan.verification.get("ok", False):
        plan = _uncertified(plan)
        failure = plan.message
    written = _write(plan, out, not args.no_figures, args.reproducible)
    print(plan.summary())
    print("wrote " + ", ".join(str(p) for p in written))
    if failure is not None:
        print(f"infeasible: {failure}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def cmd_compare(args) -> int:
    from dataclasses import replace

    from ..planners.compare import compare_plan
    from ..results.report import comparison_table
    from ..spec.loader import load_problem
    problem = load_problem(args.spec)
    problem = replace(problem, solver=replace(problem.solver, foot_search="nlp"))
    out = _writable(_out_dir(args, problem))
    plan, failure = _solve_or_partial(problem, args.quiet)
    if not plan.steps:
        print(f"infeasible: {failure}", file=sys.stderr)
        return EXIT_INFEASIBLE
    if not args.quiet:
        print("measuring the grid spacing that matches the NLP at each step ...", file=sys.stderr)
    rows = compare_plan(plan, measure_spacing=not args.no_spacing)
    print(comparison_table(rows))
    import json

    from ..results.plan import atomic_target, write_atomic
    from ..viz.plots import plot_comparison
    written = [write_atomic(out / "compare.json", json.dumps(rows, indent=2) + "\n")]
    fig = plot_comparison(plan, rows)
    try:
        with atomic_target(out / "compare.png") as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        import matplotlib.pyplot as plt
        plt.close(fig)
    written.append(out / "compare.png")
    print("wrote " + ", ".join(str(p) for p in written))
    if failure is not None:
        print(f"infeasible: {failure}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="planner", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", help="plan a problem and write plan.json and figures")
    p.add_argument("spec", help="problem spec (YAML)")
    p.add_argument("--out", help="output folder (default out/<problem name>)")
    p.add_argument("--no-figures", action="store_true", help="write plan.json only")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--reproducible", action="store_true",
                   help="write every timing in plan.json as 0 (and no timings block): the same "
                        "spec gives the same plan.json byte for byte")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("compare", help="grid search vs NLP optimum, step by step")
    p.add_argument("spec", help="problem spec (YAML)")
    p.add_argument("--out", help="output folder (default out/<problem name>)")
    p.add_argument("--no-spacing", action="store_true",
                   help="skip measuring the grid spacing needed to match the NLP")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_compare)
    for register in _extensions():
        register(sub)
    return parser


def _extensions():
    """Further sub-commands (figures, animate, bench) registered by their modules."""
    from ..viz import animate
    from .. import bench
    from ..viz import figures
    return [figures.register_cli, animate.register_cli, bench.register_cli]


def main(argv: list[str] | None = None) -> int:
    from ..errors import InfeasibleError, SpecError
    # Figures are files here: a non-interactive backend unless the user chose one.
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return args.func(args)
    except SpecError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_SPEC
    except InfeasibleError as exc:
        print(f"infeasible: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - the last line of defence: no bare tracebacks
        if args.debug:
            traceback.print_exc()
        print(f"planner: internal error: {type(exc).__name__}: {exc} "
              f"(rerun with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
