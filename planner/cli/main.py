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
    planner schema [--out FILE]              the JSON Schema of a spec (editor completion)
    planner replan PLAN.json --stance K --x X --xd XD [--out DIR]
                                             a new plan from the measured CoM state
    planner simulate SPEC|PLAN.json [--robot R]  the plan executed by a robot in MuJoCo
    planner --version                        the package's version

SPEC is a YAML file, or the name of a shipped problem (a file that exists wins). The
sub-commands are the table :data:`planner.cli.commands.COMMANDS` (name, module, help line,
arguments); one module per sub-command (``planner.cli.solve`` ...) runs it and is imported only
when its command runs, so that ``planner --help``, a command's ``--help`` and ``planner
problems`` start without CasADi, matplotlib, scipy.integrate or the planners.

Exit status: 0 solved, 2 bad input (one line naming file, field and fix; also an output path
that cannot be written), 3 infeasible (which step and why; the partial plan is still written),
1 internal error, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM), 141 stdout closed
(``planner ... | head``: no message). Signals are handled from before the command's module
is imported (:mod:`planner.cli.signals`).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import traceback
import warnings
import zlib

from .. import __version__
from ..errors import InfeasibleError, SpecError, did_you_mean
from .commands import COMMANDS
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

__all__ = ["main", "build_parser", "SUBCOMMANDS", "EXIT_OK", "EXIT_INTERNAL", "EXIT_SPEC",
           "EXIT_INFEASIBLE", "EXIT_INTERRUPTED"]

#: The sub-commands' names, in the order ``planner --help`` lists them (:data:`COMMANDS`).
SUBCOMMANDS = tuple(c.name for c in COMMANDS)

DESCRIPTION = "Phase-space planning of CoM paths and footholds over rough planar terrain."


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit status 2: the command, what
    is wrong and where its help is (argparse's own print the usage block first)."""

    #: The command line being parsed (:func:`_parse` sets it): an unknown flag after a
    #: sub-command is the top parser's error, but the sub-command's help lists the flags.
    argv: tuple = ()

    def error(self, message: str):
        prog = self.prog
        if prog == "planner":
            prog = next((f"planner {a}" for a in self.argv if a in SUBCOMMANDS), prog)
            wrong = re.match(r"argument command: invalid choice: '([^']*)'", message)
            if wrong:       # a misspelt command: the nearest one named, not all listed
                near = did_you_mean(wrong.group(1), SUBCOMMANDS)
                message = (f"unknown command {wrong.group(1)!r}{near}; choose one of: "
                           f"{', '.join(SUBCOMMANDS)}")
        self.exit(EXIT_SPEC, printable(f"{prog}: {message} (see {prog} --help)") + "\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command of :data:`COMMANDS`; each sets ``func``, its runner
    (args -> exit status), which imports the command's module when it runs."""
    parser = OneLineParser(prog="planner", description=DESCRIPTION,
                           epilog="SPEC: a YAML file or a shipped problem's name "
                                  "(planner problems)")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    parser.add_argument("--version", action="version", version=f"planner {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for c in COMMANDS:
        p = sub.add_parser(c.name, help=c.help, description=c.description or c.help,
                           epilog=c.epilog)
        c.add_arguments(p)
        p.set_defaults(func=c.run)
    return parser


def help_texts(columns: int) -> dict[str, str]:
    """What ``planner --help`` (key ``""``) and ``planner NAME --help`` print on a terminal
    ``columns`` wide: :mod:`planner.cli.helptext` ships them for :data:`HELP_COLUMNS`."""
    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(columns)      # (argparse reads the width from the terminal)
    try:
        parser = build_parser()
        texts = {"": parser.format_help()}
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        texts.update({name: p.format_help() for name, p in sub.choices.items()})
        return texts
    finally:
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved


#: The terminal width the shipped help texts are for (a pipe's, and a common terminal's).
HELP_COLUMNS = 80
#: The modules that build the parser, whose sources the shipped help texts are of.
PARSER_SOURCES = ("commands.py", "main.py")


def parser_sources_crc(folder: str | None = None) -> int:
    """CRC-32 of :data:`PARSER_SOURCES` in ``folder`` (this package's by default), one after
    the other (:func:`planner.cli.entry.sources_crc` computes the same without this module)."""
    folder = os.path.dirname(os.path.abspath(__file__)) if folder is None else folder
    crc = 0
    for name in PARSER_SOURCES:
        with open(os.path.join(folder, name), "rb") as fh:
            crc = zlib.crc32(fh.read(), crc)
    return crc


def helptext_source(columns: int = HELP_COLUMNS) -> str:
    """The source of :mod:`planner.cli.helptext` (``python -m planner.cli.main --help-module
    > planner/cli/helptext.py`` writes it; tests/cli/test_helptext.py checks it is current)."""
    texts = help_texts(columns)
    lines = ['"""The help texts of ``planner --help`` and ``planner NAME --help``, as argparse '
             'formats them',
             f'on a terminal {columns} columns wide under Python {sys.version_info[0]}.'
             f'{sys.version_info[1]}: generated by',
             '``python -m planner.cli.main --help-module`` (do not edit; '
             'tests/cli/test_helptext.py checks',
             'they are current), printed by :mod:`planner.cli.entry` without building the '
             'parser."""',
             "",
             f"COLUMNS = {columns}",
             f"PYTHON = {tuple(sys.version_info[:2])!r}",
             "#: CRC-32 of the parser's sources (planner/cli/commands.py, then main.py): "
             "texts of other",
             "#: sources are not printed (planner.cli.entry.shipped_help).",
             f"SOURCES_CRC = {parser_sources_crc()}",
             "#: Each text's lines (joined by newlines, the text ends with one).",
             "TEXTS = {"]
    for name, text in texts.items():
        lines.append(f"    {name!r}: (")
        lines += [f"        {line!r}," for line in text.split("\n")]
        lines.append("    ),")
    lines += ["}", ""]
    return "\n".join(lines)


#: Options whose value may start with "-" and a digit (argparse takes such a value for an
#: option, and says "expected one argument": ``--push -1:0.3``); given as ``--push=-1:0.3``
#: their value reaches its own check and message.
SIGNED_VALUES = ("--push",)


def _joined(argv: list[str]) -> list[str]:
    """``argv`` with ``OPTION VALUE`` of :data:`SIGNED_VALUES` joined as ``OPTION=VALUE`` where
    VALUE starts with "-" and a digit or a point."""
    out, i = [], 0
    while i < len(argv):
        if (argv[i] in SIGNED_VALUES and i + 1 < len(argv) and len(argv[i + 1]) > 1
                and argv[i + 1][0] == "-" and (argv[i + 1][1].isdigit() or argv[i + 1][1] == ".")):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _parse(argv: list[str] | None) -> argparse.Namespace:
    argv = _joined(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser()
    parser.argv = tuple(argv)
    try:
        return parser.parse_args(argv)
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
    if sys.argv[1:] == ["--help-module"]:
        sys.stdout.write(helptext_source())
        sys.exit(0)
    sys.exit(main())
