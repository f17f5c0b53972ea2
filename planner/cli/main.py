"""The ``planner`` command line: phase-space planning of CoM paths and footholds.

    planner solve SPEC [--out DIR] [--no-figures] [--quiet] [--reproducible]
                                             plan; writes DIR/plan.json and figures; summary
    planner compare SPEC [--out DIR]         grid search vs NLP optimum, step by step
    planner problems                         the shipped problems, by name
    planner figures [--out DIR]              the counterparts of the paper's Figs. 1-8
    planner animate SPEC [--out DIR]         the CoM moving along its path in time
    planner bench [--quick] [--json FILE]    timings against baselines

SPEC is a YAML file, or the name of a shipped problem (a file that exists wins). One module
per sub-command (``planner.cli.solve`` ...) registers its parser and runs it.

Exit status: 0 solved, 2 bad input (one line naming file, field and fix), 3 infeasible (which
step and why; the partial plan is still written), 1 internal error, 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
import warnings

from ..errors import InfeasibleError, SpecError
from . import animate, bench, compare, figures, problems, solve, verify
from .common import EXIT_INFEASIBLE, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_SPEC

__all__ = ["main", "build_parser", "SUBCOMMANDS", "EXIT_OK", "EXIT_INTERNAL", "EXIT_SPEC",
           "EXIT_INFEASIBLE", "EXIT_INTERRUPTED"]

#: The sub-command modules, in the order ``planner --help`` lists them.
SUBCOMMANDS = (solve, compare, problems, figures, animate, bench, verify)

DESCRIPTION = "Phase-space planning of CoM paths and footholds over rough planar terrain."


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command; each sets ``func``, its runner (args -> exit status)."""
    parser = argparse.ArgumentParser(prog="planner", description=DESCRIPTION,
                                     epilog="SPEC: a YAML file or a shipped problem's name "
                                            "(planner problems)")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (``sys.argv[1:]`` by default); returns the exit status."""
    # Figures are files here: a non-interactive backend unless the user chose one.
    os.environ.setdefault("MPLBACKEND", "Agg")
    args = build_parser().parse_args(argv)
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
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - the last line of defence: no bare tracebacks
        if args.debug:
            traceback.print_exc()
        print(f"planner: internal error: {type(exc).__name__}: {exc} "
              f"(rerun with --debug for the traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
