"""The planner's exceptions (one base, a few precise kinds), and the "did you mean" of their
messages: the closest known name to a misspelt one (a spec key, a choice, a planner's or a
shipped problem's name)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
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

    def __init__(self, message: str, *, step: int | None = None, reasons: object = None,
                 partial: object = None):
        self.step = step
        self.reasons = reasons
        self.partial = partial
        super().__init__(message)


def did_you_mean(word: Any, choices: Iterable[Any]) -> str:
    """`` (did you mean 'step_up'?)`` for the closest of ``choices`` to ``word`` (``-`` read as
    ``_``, case ignored), or ``""`` when none is close or ``word`` is not a string."""
    if not isinstance(word, str):
        return ""
    lowered = {str(c).lower(): str(c) for c in choices}
    near = difflib.get_close_matches(word.replace("-", "_").lower(), list(lowered), n=1,
                                     cutoff=0.6)
    return f" (did you mean {lowered[near[0]]!r}?)" if near else ""
