"""What the commands say about the plans they read and the files they write: the line of a
partial plan (exit 3), the export format that follows the file name."""

from __future__ import annotations

from pathlib import Path

from ..errors import SpecError

__all__ = ["partial_line", "export_format"]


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
