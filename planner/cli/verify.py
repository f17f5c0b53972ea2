"""``planner verify PLAN.json [--quiet]``: certify a written plan again, from the file alone.

Exit status: 0 when the certificate holds, 3 when it does not (one line per failed check on
stderr: the check, the plan.json field, the value and its tolerance; one line per field that is
missing or not of its type), when a file its ``outputs`` lists is not the one its run wrote
(SHA-256; one that is not beside it, as in a plan.json copied alone, gets a ``note:`` line
only: nothing beside the plan is another run's), and for a partial plan (status infeasible:
"partial plan, certified up to step k, infeasible at step k+1: why"), 2 when the file cannot
be read as a plan (missing, not a regular file, over :data:`MAX_PLAN_BYTES`, not JSON, not a
plan object, a ``schema_version`` this release does not read).
"""

from __future__ import annotations

import json
import os
import stat
import sys
from pathlib import Path

from ..certify.certificate import failure_lines, verify_document
from ..errors import SpecError
from ..results.plan import Plan
from ..results.serialize import unreadable_version
from .common import EXIT_INFEASIBLE, EXIT_OK, EXIT_SPEC, printable, say
from .kinds import PLAN_KEYS, kind_of, wrong_kind
from .outputs import output_problems, partial_line

#: Largest plan.json read [bytes]: 256 MiB (a plan of thousands of steps with their landscapes
#: is tens of MB); a larger file is refused before it is read.
MAX_PLAN_BYTES = 256 * 1024 * 1024


def _read_bytes(path: Path) -> tuple[bytes | None, str]:
    """The file's bytes, or None and why not: only a regular file of at most
    :data:`MAX_PLAN_BYTES` is read (a FIFO, a device such as /dev/zero or a socket is refused
    before it is read; the open does not block)."""
    def irregular(mode: int) -> str:
        kind = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else
                "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
                "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
        return f"{path}: cannot read: {kind}, not a regular file; give a plan.json file"

    try:
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):
            return None, irregular(mode)
        # Non-blocking: a file swapped for a FIFO after the check cannot hang the open.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with open(fd, "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                return None, irregular(info.st_mode)
            if info.st_size > MAX_PLAN_BYTES:
                return None, (f"{path}: cannot read: {info.st_size} bytes, over the "
                              f"{MAX_PLAN_BYTES} byte limit of a plan.json")
            raw = fh.read(MAX_PLAN_BYTES + 1)
    except OSError as exc:
        return None, f"{path}: cannot read: {exc.strerror or exc}{_shipped_hint(path, exc)}"
    if len(raw) > MAX_PLAN_BYTES:
        return None, f"{path}: cannot read: over the {MAX_PLAN_BYTES} byte limit of a plan.json"
    return raw, ""


def read(path: Path) -> tuple[dict | None, str]:
    """The plan.json mapping, or None and why it is not one."""
    raw, why = _read_bytes(path)
    if raw is None:
        return None, why
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        return None, f"{path}: cannot read: {exc}"
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        kind = _yaml_kind(text)
        return None, (_spec_given(path) if kind == "spec" else
                      wrong_kind(path, kind, "a plan.json") if kind is not None else
                      f"{path}: not JSON: {exc}")
    if not isinstance(data, dict) or not all(k in data for k in PLAN_KEYS):
        kind = kind_of(data)
        if kind == "spec":
            return None, _spec_given(path)
        if kind is not None:
            return None, wrong_kind(path, kind, "a plan.json")
        return None, f"{path}: not a plan object (plan.json needs {', '.join(PLAN_KEYS)})"
    version = unreadable_version(data)
    if version is not None:
        return None, f"{path}: {version}"
    return data, ""


def _yaml_kind(text: str) -> str | None:
    """The kind of file ``text`` reads as in YAML (:func:`planner.cli.kinds.kind_of`)."""
    from ..yaml_io import parse_text   # PyYAML: only for a file that is not a plan
    try:
        return kind_of(parse_text(text))
    except Exception:  # noqa: BLE001 - any unreadable text: no kind
        return None


def _shipped_hint(path: Path, exc: OSError) -> str:
    """For a missing file named as a shipped problem: how to get its plan.json."""
    from ..problems import shipped_problems     # (PyYAML: only for a missing file)
    name = str(path)
    if not isinstance(exc, FileNotFoundError) or name not in shipped_problems():
        return ""
    return (f"; {name} is a shipped problem's name, not a plan.json: run planner solve {name}, "
            f"then give out/{name}/plan.json")


def _spec_given(path: Path) -> str:
    """The line for a problem spec given where a plan.json is wanted."""
    return (f"{path}: this is a problem spec, not a plan.json; this command reads the "
            f"plan.json that planner solve writes: run planner solve {path}, then give "
            "out/<problem name>/plan.json")


def read_plan(path: Path) -> tuple[Plan, dict]:
    """The :class:`Plan` of a plan.json and the file's mapping; :class:`SpecError` (exit 2, one
    line) when the file is no readable plan."""
    data, why = read(path)
    if data is None:
        raise SpecError(why)
    try:
        return Plan.from_dict(data), data
    except Exception as exc:  # noqa: BLE001 - any unreadable field: the file is not a plan
        raise SpecError(f"{path}: not a readable plan: {type(exc).__name__}: {exc}; write it "
                        "again with planner solve") from exc


def _document_report(data: dict, why: str) -> dict:
    """The certificate of the document alone (:func:`verify_document`), for a plan.json that
    :meth:`Plan.from_dict` cannot rebuild: it fails, naming every field missing or not of its
    type (and ``why``, when it names none)."""
    failed = {"value": None, "tolerance": None, "sense": "<=", "ok": False, "enforced": True,
              "note": why}
    try:
        report = verify_document(data)
    except Exception as exc:  # noqa: BLE001 - never a traceback for a hostile document
        failed["note"] = f"{why}; the certificate could not read it: {type(exc).__name__}: {exc}"
        return {"ok": False, "checks": {"plan": failed}}
    if report["ok"]:
        report["ok"] = False
        report["checks"]["plan"] = failed
    return report


def run(args) -> int:
    path = Path(args.plan)
    data, why = read(path)
    if data is None:
        print(why, file=sys.stderr)
        return EXIT_SPEC
    plan = None
    try:
        plan = Plan.from_dict(data).verify()
        report = plan.verification
    except Exception as exc:  # noqa: BLE001 - a field the plan cannot be rebuilt from
        # the certificate reads the document itself, field by field, and names what is wrong
        report = _document_report(data, f"not a readable plan: {type(exc).__name__}: {exc}")
    # files beside it not its run's (refused), and files of its run not beside it (said)
    foreign, missing = output_problems(data, path.parent)
    for line in missing:
        say(f"note: {path}: {line}", args.quiet)
    if report["ok"] and (plan is None or plan.ok) and not foreign:
        say(f"{path}: certificate holds ({len(report['checks'])} checks, "
            f"{report['seconds']:.3f} s)", args.quiet)
        return EXIT_OK
    for line in failure_lines(report):
        print(f"{path}: {line}", file=sys.stderr)
    for line in foreign:
        print(printable(f"{path}: {line}"), file=sys.stderr)
    if plan is not None and not plan.ok:
        # a partial plan: what it holds is certified, but it is no plan to the goal
        print(printable(f"{path}: {partial_line(plan, report['ok'])}"), file=sys.stderr)
    return EXIT_INFEASIBLE
