"""The ``planner`` command line: phase-space planning of CoM paths and footholds.

    planner solve SPEC [--out DIR] [--no-figures] [--quiet] [--reproducible]
                                             plan; writes DIR/plan.json and figures; summary
    planner compare SPEC [--out DIR]         grid search vs NLP optimum, step by step
    planner problems                         the shipped problems, by name
    planner figures [--out DIR]              the counterparts of the paper's Figs. 1-8
    planner animate SPEC [--out DIR]         the CoM moving along its path in time
    planner bench [--quick] [--json FILE]    timings against baselines
    planner verify PLAN.json                 certify a written plan again
    planner export PLAN.json [--format F]    the plan in time: csv, npz or json
    planner sweep SWEEP.yaml [--workers N]   many plans in parallel on Dask; results table
    planner --version                        the package's version

SPEC is a YAML file, or the name of a shipped problem (a file that exists wins). One module
per sub-command (``planner.cli.solve`` ...) registers its parser and runs it; it is imported
only when its command is chosen (:data:`SUBCOMMANDS`), so that ``planner --help``, ``planner
problems`` and a command's ``--help`` start without CasADi, matplotlib or the planners.

Exit status: 0 solved, 2 bad input (one line naming file, field and fix; also an output path
that cannot be written), 3 infeasible (which step and why; the partial plan is still written),
1 internal error, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM), 141 stdout closed
(``planner ... | head``: no message). Signals are handled from before the command's module
is imported (:mod:`planner.cli.signals`).
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import os
import sys
import traceback
import warnings

from .. import __version__
from ..errors import InfeasibleError, SpecError
from .common import (
    EXIT_INFEASIBLE,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_SPEC,
    printable,
)
from .signals import (
    EXIT_TERMINATED,
    Terminated,
    raise_if_signalled,
    say_last,
    signals_raise,
    stdout_closed,
)

__all__ = ["main", "build_parser", "SUBCOMMANDS", "command_help", "EXIT_OK", "EXIT_INTERNAL",
           "EXIT_SPEC", "EXIT_INFEASIBLE", "EXIT_INTERRUPTED"]

#: The sub-commands, in the order ``planner --help`` lists them. A command NAME is the module
#: ``planner.cli.NAME``: its ``register(sub)`` adds its parser (``sub.add_parser(NAME,
#: help=...)``) and sets ``func``, its runner (args -> exit status). A new command is its name
#: here and its module.
SUBCOMMANDS = ("solve", "compare", "problems", "figures", "animate", "bench", "verify", "export",
               "sweep")

DESCRIPTION = "Phase-space planning of CoM paths and footholds over rough planar terrain."


def command_module(name: str) -> str:
    """The module of the sub-command ``name``."""
    return f"{__package__}.{name}"


def command_help(name: str) -> str:
    """The line of ``name`` in ``planner --help``, read from its module's source without
    importing it: the ``help=`` of its ``add_parser(name, ...)`` call, else the first line of
    the module's docstring, else nothing."""
    spec = importlib.util.find_spec(command_module(name))
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return ""
    with open(spec.origin, encoding="utf-8") as f:
        tree = ast.parse(f.read(), spec.origin)
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "add_parser" and node.args
                and isinstance(node.args[0], ast.Constant) and node.args[0].value == name):
            for kw in node.keywords:
                if kw.arg == "help" and isinstance(kw.value, ast.Constant):
                    return str(kw.value.value)
    doc = ast.get_docstring(tree) or ""
    return doc.strip().split("\n", 1)[0]


class _LazySubcommands(argparse._SubParsersAction):  # noqa: SLF001 - add_subparsers(action=...)
    """Sub-parsers listed by name and line, each replaced by the parser its module registers
    once it is chosen (the module is imported only then)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        #: The listed commands not loaded yet: name -> their index in the listing.
        self.unloaded: dict[str, int] = {}

    def add_listed(self, name: str, line: str | None) -> None:
        """List ``name`` (with its ``line`` in ``planner --help``) without importing it."""
        self.unloaded[name] = len(self._choices_actions)
        self.add_parser(name, help=line)

    def load(self, name: str) -> argparse.ArgumentParser:
        """The parser of ``name``, registered by its module (imported now, once)."""
        if name in self.unloaded:
            module = importlib.import_module(command_module(name))
            module.register(self)
        return self._name_parser_map[name]

    def add_parser(self, name, **kwargs):
        index = self.unloaded.get(name)
        if index is None or name not in self._name_parser_map:
            return super().add_parser(name, **kwargs)
        # the command's own parser replaces the listed one, in the same place
        del self.unloaded[name]
        order = list(self._name_parser_map)
        del self._name_parser_map[name]
        listed = self._choices_actions[index]
        kwargs.setdefault("help", listed.help)
        parser = super().add_parser(name, **kwargs)
        self._choices_actions[index] = self._choices_actions.pop()
        parsers = dict(self._name_parser_map)
        self._name_parser_map.clear()
        self._name_parser_map.update((n, parsers[n]) for n in order if n in parsers)
        self._name_parser_map.update(parsers)
        return parser

    def __call__(self, parser, namespace, values, option_string=None):
        if values:
            self.load(values[0])
        super().__call__(parser, namespace, values, option_string)


def build_parser(load: bool = False) -> argparse.ArgumentParser:
    """The parser of every sub-command of :data:`SUBCOMMANDS`, each listed by its line; the
    chosen one's module is imported (and its parser registered) when arguments are parsed, or
    every one of them now with ``load``."""
    parser = argparse.ArgumentParser(prog="planner", description=DESCRIPTION,
                                     epilog="SPEC: a YAML file or a shipped problem's name "
                                            "(planner problems)")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    parser.add_argument("--version", action="version", version=f"planner {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, action=_LazySubcommands)
    for name in SUBCOMMANDS:
        sub.add_listed(name, command_help(name))
    if load:
        for name in SUBCOMMANDS:
            sub.load(name)
    return parser


def _parse(argv: list[str] | None) -> argparse.Namespace:
    try:
        return build_parser().parse_args(argv)
    except SystemExit:
        sys.stdout.flush()      # --help: a closed pipe shows here, not at the interpreter's exit
        raise


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (``sys.argv[1:]`` by default); returns the exit status.

    While it runs, SIGINT and SIGTERM raise exceptions (:func:`planner.cli.signals.signals_raise`)
    that end it with one line and exit status 130 or 143; every line it prints about a failure
    is escaped by :func:`~planner.cli.common.printable`.
    """
    # Figures are files here: a non-interactive backend unless the user chose one.
    os.environ.setdefault("MPLBACKEND", "Agg")
    with signals_raise():
        try:
            return _run(_parse(argv))
        except BrokenPipeError:
            return stdout_closed()
        except KeyboardInterrupt:
            return say_last("interrupted", EXIT_INTERRUPTED)
        except Terminated:
            return say_last("terminated", EXIT_TERMINATED)


def _output_path(exc: OSError) -> str | None:
    """The path an OS error is about: the target of a rename (``os.replace(tmp, target)``),
    else its file."""
    name = exc.filename2 if exc.filename2 is not None else exc.filename
    return None if name is None else os.fsdecode(name)


def _run(args: argparse.Namespace) -> int:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            status = args.func(args)
        raise_if_signalled()    # a signal a solver swallowed still ends the run
        sys.stdout.flush()      # a closed pipe shows here, not at the interpreter's exit
        return status
    except SpecError as exc:
        print(printable(exc), file=sys.stderr)
        return EXIT_SPEC
    except InfeasibleError as exc:
        print(printable(f"infeasible: {exc}"), file=sys.stderr)
        return EXIT_INFEASIBLE
    except BrokenPipeError:
        raise
    except OSError as exc:
        path = _output_path(exc)
        if path is None:
            return _internal(args, exc)
        print(printable(f"{path}: cannot write or read it ({exc.strerror or exc}); remove "
                        "what is in the way, fix its permissions, or choose another --out "
                        "folder"), file=sys.stderr)
        return EXIT_SPEC
    except Exception as exc:  # noqa: BLE001 - the last line of defence: no bare tracebacks
        return _internal(args, exc)


def _internal(args: argparse.Namespace, exc: BaseException) -> int:
    if args.debug:
        traceback.print_exc()
    print(printable(f"planner: internal error: {type(exc).__name__}: {exc} "
                    f"(rerun with --debug for the traceback)"), file=sys.stderr)
    return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
