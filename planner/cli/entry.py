"""The ``planner`` console script (``[project.scripts]`` in pyproject.toml).

:func:`planner.cli.main.main` (here :func:`run`) handles SIGINT, SIGTERM and a closed stdout
from before the chosen command's module is imported (:mod:`planner.cli.signals`): the modules
imported until then (the package's ``__init__``, :mod:`planner.cli.main`, its common helpers)
are light, standard library only, so a Ctrl-C during them is the interpreter's own.
"""

from __future__ import annotations

import sys

from .main import main as run

__all__ = ["main", "run"]


def main() -> None:
    """The ``planner`` console script: :func:`run` on ``sys.argv[1:]``, its exit status."""
    sys.exit(run())
