"""The ``planner`` console script (``[project.scripts]`` in pyproject.toml) and ``python -m
planner``.

``planner --help``, ``planner NAME --help`` and ``planner --version`` print what argparse would,
from the texts :mod:`planner.cli.helptext` ships (formatted for its terminal width and Python
version, the usual case of a pipe or an 80-column terminal, from the parser's sources as they
are: their CRC-32 is checked): they import neither argparse nor the parser's modules. Any other command line, or another width, goes to
:func:`planner.cli.main.main`, which handles SIGINT, SIGTERM and a closed stdout from before
the chosen command's module is imported (:mod:`planner.cli.signals`): the modules imported
until then (the package's ``__init__``, :mod:`planner.cli.main`, its common helpers) are light,
standard library only, so a Ctrl-C during them is the interpreter's own.
"""

from __future__ import annotations

import os
import sys
import zlib

from .. import __version__

__all__ = ["main", "run", "shipped_help", "sources_crc", "terminal_columns"]

_HELP_FLAGS = ("-h", "--help")


def terminal_columns() -> int:
    """The terminal width argparse formats for (:func:`shutil.get_terminal_size`'s columns:
    ``COLUMNS``, else stdout's terminal, else 80), without importing :mod:`shutil`."""
    try:
        columns = int(os.environ["COLUMNS"])
    except (KeyError, ValueError):
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns
        except (AttributeError, ValueError, OSError):
            columns = 0
    return columns or 80


def shipped_help(argv: list[str]) -> str | None:
    """What ``planner ARGV`` prints when it only asks for help or the version, from the shipped
    texts; None when the command line does more, or the shipped texts are not this terminal's
    or this Python's."""
    if argv == ["--version"]:
        return f"planner {__version__}\n"
    if len(argv) == 1 and argv[0] in _HELP_FLAGS:
        name = ""
    elif len(argv) == 2 and argv[1] in _HELP_FLAGS and not argv[0].startswith("-"):
        name = argv[0]
    else:
        return None
    from . import helptext        # (only for a help request: the texts are 20 kB)
    lines = helptext.TEXTS.get(name)
    if (lines is None or helptext.PYTHON != tuple(sys.version_info[:2])
            or helptext.COLUMNS != terminal_columns() or helptext.SOURCES_CRC != sources_crc()):
        return None
    return "\n".join(lines)


#: The modules that build the parser (:data:`planner.cli.main.PARSER_SOURCES`).
_PARSER_SOURCES = ("commands.py", "main.py")


def sources_crc() -> int | None:
    """CRC-32 of the parser's sources beside this module, as the shipped texts record it
    (:func:`planner.cli.main.parser_sources_crc`): texts of an edited parser are not printed;
    None when a source cannot be read."""
    folder = os.path.dirname(os.path.abspath(__file__))
    crc = 0
    try:
        for name in _PARSER_SOURCES:
            with open(os.path.join(folder, name), "rb") as fh:
                crc = zlib.crc32(fh.read(), crc)
    except OSError:
        return None
    return crc


def run(argv: list[str] | None = None) -> int:
    """``planner ARGV`` (``sys.argv[1:]`` by default): its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    text = shipped_help(argv)
    if text is None:
        from .main import main as run_parsed   # argparse and the command table: loaded here
        return run_parsed(argv)
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        from .signals import stdout_closed      # (planner --help | head: no message)
        return stdout_closed()
    return 0


def main() -> None:
    """The ``planner`` console script: :func:`run` on ``sys.argv[1:]``, its exit status."""
    sys.exit(run())
