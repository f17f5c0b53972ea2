"""The planner's exceptions: one base, a few precise kinds."""

from __future__ import annotations

from typing import Any


class PlannerError(Exception):
    """Base of every error the planner raises on purpose."""


class SpecError(PlannerError, ValueError):
    """A problem spec is unreadable or invalid.

    The message is one line: ``FILE: FIELD: what is wrong; how to fix it``.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.source = source
        self.field = field
        self.message = message
        prefix = ""
        if source:
            prefix += f"{source}: "
        if field:
            prefix += f"{field}: "
        super().__init__(prefix + message)


class InfeasibleError(PlannerError):
    """The problem is valid but cannot be planned.

    Parameters
    ----------
    message
        What failed and why (one line).
    step
        Index (1-based) of the footstep that failed, if the failure is in the footstep loop.
    reasons
        Mapping or list describing why each candidate failed.
    partial
        Whatever was planned before the failure (for instance a partial ``Plan``).
    """

    def __init__(self, message: str, *, step: int | None = None, reasons: Any = None,
                 partial: Any = None):
        self.step = step
        self.reasons = reasons
        self.partial = partial
        super().__init__(message)
