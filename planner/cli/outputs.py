"""What the commands say about the plans they read and the files they write: the line of a
partial plan (exit 3), the export format that follows the file name, and an output folder that
is one run's: held by a lock while the run writes, its plan.json listing every other file the
run wrote with its SHA-256 (``outputs``), the previous run's files it did not write again
removed (only those, and only while they are what that run wrote).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import stat
from collections.abc import Iterator, Sequence
from pathlib import Path

from ..errors import SpecError

try:
    import fcntl
except ImportError:                                  # pragma: no cover - not on POSIX
    fcntl = None

__all__ = ["partial_line", "export_format", "folder_lock", "manifest", "previous_outputs",
           "remove_stale", "output_problems", "plan_text"]

#: The files a run may list in ``outputs`` and so remove again: plan.json's own folder, the
#: names ``planner solve`` writes (figures in any format, the exported trajectory).
OUTPUT_NAME = re.compile(r"trajectory\.(csv|npz|json)|"
                         r"(plan|phase|landscapes(_\d+)?|timeline)\.(png|pdf|svg)")
#: Largest previous plan.json read for its ``outputs`` [bytes].
MAX_MANIFEST_BYTES = 256 * 1024 * 1024


def partial_line(plan, certified: bool = True) -> str:
    """The one line of an infeasible (partial) plan: how many steps it has (certified, when
    ``certified``), where planning stopped and why."""
    k = len(plan.steps)
    where = f"step {k + 1}" if plan.path_report.planned or k else "the CoM path"
    held = f"certified up to step {k}" if certified else f"{k} steps, its certificate fails"
    reason = plan.message or "no reason recorded"
    return f"partial plan, {held}, infeasible at {where}: {reason}"


def export_format(fmt: str | None, out: str | None, formats: tuple[str, ...],
                  default: str = "csv") -> str:
    """The export format: ``--format``, else the extension of ``--out`` (``fi.npz``: npz), else
    ``default``. Both given and disagreeing, or an ``--out`` extension no format has with no
    ``--format``, is bad input naming the flag."""
    suffix = Path(out).suffix.lower().lstrip(".") if out else ""
    if fmt is None:
        if not suffix:
            return default
        if suffix not in formats:
            raise SpecError(f"the extension .{suffix} of {out!r} is no export format; name the "
                            f"file .{' or .'.join(formats)}, or give --format", field="--out")
        return suffix
    if suffix and suffix in formats and suffix != fmt:
        raise SpecError(f"--format {fmt} disagrees with the extension of {out!r}; give one of "
                        f"them, or make them agree", field="--format")
    return fmt


# -- one run's folder -----------------------------------------------------------------------------
@contextlib.contextmanager
def folder_lock(folder: Path, field: str = "--out") -> Iterator[None]:
    """Hold an advisory lock on ``folder`` itself (no file left in it; the system drops it when
    the process ends, however) while a run writes into it: a second run into the same folder
    is refused (exit 2) rather than mixing its files with the first's."""
    if fcntl is None:                                # pragma: no cover - not on POSIX
        yield
        return
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            raise SpecError(f"another planner run is writing into {str(folder)!r}; wait for it "
                            "or give another folder", field=field) from exc
        try:
            yield
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def manifest(folder: Path, paths: Sequence[Path]) -> list[dict[str, str]]:
    """plan.json's ``outputs``: ``{path, sha256}`` of every file in ``paths`` (names relative to
    ``folder``, plan.json itself left out), in order."""
    out = []
    for p in paths:
        p = Path(p)
        if p.name != "plan.json":
            out.append({"path": p.name, "sha256": sha256(p)})
    return out


def plan_text(document: dict, outputs: list[dict[str, str]]) -> str:
    """plan.json text of ``document`` with its ``outputs`` (as :meth:`Plan.to_json`)."""
    return json.dumps({**document, "outputs": outputs}, indent=2, allow_nan=False) + "\n"


def _entries(data) -> list[tuple[str, str]] | None:
    """``outputs`` as (name, sha256) pairs, or None when it is not a list of such entries."""
    items = data.get("outputs") if isinstance(data, dict) else None
    if not isinstance(items, list):
        return None
    pairs = []
    for item in items:
        if not (isinstance(item, dict) and isinstance(item.get("path"), str)
                and isinstance(item.get("sha256"), str)):
            return None
        pairs.append((item["path"], item["sha256"]))
    return pairs


def previous_outputs(folder: Path) -> list[tuple[str, str]]:
    """The ``outputs`` of the plan.json in ``folder`` (the previous run's), [] without one."""
    path = folder / "plan.json"
    try:
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_MANIFEST_BYTES:
            return []
        data = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return []
    return _entries(data) or []


def remove_stale(folder: Path, previous: list[tuple[str, str]],
                 written: Sequence[Path]) -> list[Path]:
    """Remove the files of the previous run's ``outputs`` that this run did not write again:
    only plain names a run writes (:data:`OUTPUT_NAME`), only regular files, and only while
    their SHA-256 is still the one recorded (a file a user changed or put there is kept)."""
    kept = {Path(p).name for p in written}
    removed = []
    for name, digest in previous:
        if name in kept or not OUTPUT_NAME.fullmatch(name):
            continue
        path = folder / name
        with contextlib.suppress(OSError):
            if stat.S_ISREG(os.lstat(path).st_mode) and sha256(path) == digest:
                path.unlink()
                removed.append(path)
    return removed


def output_problems(data: dict, folder: Path) -> tuple[list[str], list[str]]:
    """Why the files beside a plan.json are not the ones its run wrote: one line per ``outputs``
    entry changed or not a plain name in the folder, and apart one line per entry missing (a
    plan.json copied alone: nothing beside it is another run's); ([], []) when all are its
    own, or the plan has no ``outputs`` (written by ``planner sweep``, or an older release)."""
    if "outputs" not in data:
        return [], []
    pairs = _entries(data)
    if pairs is None:
        return ["outputs: not a list of {path, sha256} entries; write the plan again with "
                "planner solve"], []
    lines, missing = [], []
    for k, (name, digest) in enumerate(pairs):
        where = f"outputs[{k}] {name!r}"
        if not OUTPUT_NAME.fullmatch(name):
            lines.append(f"{where}: not a file planner solve writes into the plan's folder")
            continue
        path = folder / name
        try:
            if not stat.S_ISREG(os.lstat(path).st_mode):
                lines.append(f"{where}: not a regular file")
            elif sha256(path) != digest:
                lines.append(f"{where}: not the file this plan's run wrote (its SHA-256 "
                             "differs: another run's, or changed since); run planner solve "
                             "again")
        except FileNotFoundError:
            missing.append(f"{where}: not beside the plan, so not checked")
        except OSError as exc:
            lines.append(f"{where}: cannot read it ({exc.strerror or exc})")
    return lines, missing
