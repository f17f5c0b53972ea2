"""What the sub-commands share when they run: exit statuses, the spec, the output folder, and
planning with progress lines that keeps the partial plan of an infeasible problem (their
arguments: :mod:`planner.cli.commands`).

Importing it is light (the standard library and :mod:`planner.errors`): ``planner --help``
imports it (for the exit statuses). The spec readers (PyYAML) and the planners (numpy,
scipy, CasADi) are imported by the functions that use them, on first use.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InfeasibleError, SpecError
from ..results.io import NotRegularFile, refuse_irregular     # (the standard library only)
from .kinds import kind_of, wrong_kind

if TYPE_CHECKING:
    from ..spec.model import Problem

EXIT_OK, EXIT_INTERNAL, EXIT_SPEC, EXIT_INFEASIBLE, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


def printable(text) -> str:
    """``str(text)`` with non-printable characters escaped
    (:func:`planner.yaml_io.printable`)."""
    from ..yaml_io import printable as escaped     # PyYAML: loaded with the first line
    return escaped(text)


def solve(problem: Problem, progress=None, **options):
    """:func:`planner.solve` (the planners load with the first plan)."""
    from ..planners import solve as plan     # numpy, scipy, CasADi: loaded to plan
    return plan(problem, progress=progress, **options)


# -- the spec and the output folder ---------------------------------------------------------------
def load_spec(spec: str, overrides: Sequence[str] = ()) -> tuple[Problem, Path]:
    """The problem a spec argument names, and its file: a path that exists, else a shipped
    problem's name (:func:`planner.problems.resolve_spec`).

    ``overrides`` (``--set KEY=VALUE`` items) edit the file's mapping before it is validated
    (:func:`planner.overrides.apply_overrides`); messages still name the file, and the
    problem keeps the file's stem as its default name. A validation error about an overridden
    key says which ``--set`` gave it.
    """
    from ..planners.budget import load_problem   # the spec readers and the budget:
    from ..overrides import apply_overrides  # loaded with the first spec
    from ..problems import resolve_spec       # (idem)
    from ..yaml_io import read_yaml          # (idem)
    path = resolve_spec(spec)
    if not overrides:
        try:
            return load_problem(path), path
        except SpecError as exc:
            _refuse_other(path, exc)
            raise
    raw = read_yaml(path, os.fspath(path))
    if not isinstance(raw, Mapping):
        return load_problem(path), path      # raises: the loader says what the file is
    if kind_of(raw) not in (None, "spec"):
        _refuse_other(path, None)
    mapping = apply_overrides(raw, overrides)
    try:
        return load_problem(mapping, source=path), path
    except SpecError as exc:
        item = _override_of(exc.field, overrides)
        if item is None:
            raise
        error = SpecError(f"{exc} (from --set {printable(item)})")
        error.source, error.field = exc.source, exc.field
        raise error from exc


def _refuse_other(path: Path, cause: SpecError | None) -> None:
    """Raise a one-line SpecError when ``path`` holds another kind of file (a plan.json, a
    sim.json, a compare.json, a sweep file: :mod:`planner.cli.kinds`) where a spec was
    wanted."""
    from ..yaml_io import read_yaml          # PyYAML (a JSON file is YAML)
    try:
        kind = kind_of(read_yaml(path, os.fspath(path)))
    except SpecError:
        return
    if kind not in (None, "spec"):
        raise SpecError(wrong_kind(path, kind, "a problem spec") + "; this command wants a spec "
                        "YAML or a shipped problem's name (planner problems)") from cause


def _override_of(field: str | None, overrides: Sequence[str]) -> str | None:
    """The last ``--set`` item whose key is ``field``, inside it or around it."""
    if not field:
        return None
    for item in reversed(overrides):
        key = item.partition("=")[0].strip()
        if any(a == b or a.startswith(b + ".") or a.startswith(b + "[")
               for a, b in ((field, key), (key, field))):
            return item
    return None


def out_dir(args: argparse.Namespace, problem: Problem) -> Path:
    """``--out``, or out/<problem name> with the name reduced to a plain folder name."""
    if args.out:
        return Path(args.out)
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", problem.name).lstrip(".") or "problem"
    return Path("out") / safe


#: What the planning commands write into ``--out``: solve plan.json, the figures of
#: :func:`planner.viz.plots.save_plan_figures` (plan, phase, landscapes, landscapes_2, ...,
#: timeline) in png, pdf or svg, and the exported trajectory; compare compare.json, compare and
#: compare_steps figures.
OUTPUT_FILES = re.compile(r"(plan|compare)\.json|trajectory\.(csv|npz|json)|"
                          r"(plan|phase|landscapes(_\d+)?|timeline|compare|compare_steps)"
                          r"\.(png|pdf|svg)")


def writable(out: Path, field: str = "--out", files: tuple[str, ...] | None = None) -> Path:
    """Create the output folder now, before any planning, or fail as bad input (exit 2).

    Also refused: ``out`` a file, and a folder, FIFO, device or socket in the place of one of
    ``files`` inside it (by default, for ``--out``, any name :data:`OUTPUT_FILES` matches): no
    file is renamed onto what is not a regular file.
    """
    if out.exists() and not out.is_dir():
        raise SpecError(f"{str(out)!r} is a file, not a folder; give a folder (new or "
                        "existing)", field=field)
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not os.access(out, os.W_OK):
            raise PermissionError(13, "not writable")
    except OSError as exc:
        raise SpecError(f"cannot write to {str(out)!r} ({exc.strerror or exc}); "
                        f"choose a writable folder", field=field) from exc
    if files is None:
        files = () if field != "--out" else tuple(
            entry.name for entry in os.scandir(out) if OUTPUT_FILES.fullmatch(entry.name))
    for name in files:
        target = out / name
        try:
            refuse_irregular(target)     # a link is replaced, not followed
        except NotRegularFile as exc:
            raise SpecError(f"{str(target)!r} is {exc.kind}, where the file {name} is to be "
                            f"written; remove it or choose another {field} folder",
                            field=field) from exc
    return out


# -- planning -------------------------------------------------------------------------------------
def say(message: str, quiet: bool = False) -> None:
    """A progress line on stderr (none when ``quiet``), non-printable characters escaped."""
    if not quiet:
        print(printable(message), file=sys.stderr, flush=True)


def progress_printer(quiet: bool):
    """The ``progress`` of :func:`planner.solve` (:class:`planner.cli.progress.SolveProgress`):
    each phase as it starts and ends with its time, each greedy step as it is chosen, a bar per
    phase on a terminal (none when ``quiet``); it also raises again a Ctrl-C or SIGTERM that a
    solver swallowed, so that planning stops at the next step."""
    from .progress import SolveProgress     # tqdm: loaded to plan
    return SolveProgress(quiet)


def solve_or_partial(problem: Problem, quiet: bool, progress=None):
    """``(plan, None)``, or ``(partial plan, InfeasibleError)`` when planning fails part-way.

    An infeasible problem without any partial plan re-raises (exit 3). Unless ``quiet``, a
    whole-sequence planner's search has its progress line too (:mod:`planner.cli.heartbeat`)."""
    from .heartbeat import Heartbeat     # numpy (the estimate): loaded to plan
    progress = progress_printer(quiet) if progress is None else progress
    try:
        if quiet:
            return solve(problem, progress=progress), None
        with Heartbeat(problem, lambda line: say(line)):
            return solve(problem, progress=progress), None
    except InfeasibleError as exc:
        if exc.partial is None:
            raise
        return exc.partial, exc
    finally:
        if hasattr(progress, "close"):
            progress.close()


def report_written(paths) -> None:
    """The closing ``wrote ...`` line on stdout."""
    print(printable("wrote " + ", ".join(str(p) for p in paths)))


def report_infeasible(failure) -> int:
    """The ``infeasible: ...`` line on stderr; returns exit status 3."""
    print(printable(f"infeasible: {failure}"), file=sys.stderr)
    return EXIT_INFEASIBLE
