""""Did you mean": the closest known name to a misspelt one (a spec key, a choice, a shipped
problem's name)."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any


def did_you_mean(word: Any, choices: Iterable[Any]) -> str:
    """`` (did you mean 'step_up'?)`` for the closest of ``choices`` to ``word`` (``-`` read as
    ``_``, case ignored), or ``""`` when none is close or ``word`` is not a string."""
    if not isinstance(word, str):
        return ""
    lowered = {str(c).lower(): str(c) for c in choices}
    near = difflib.get_close_matches(word.replace("-", "_").lower(), list(lowered), n=1,
                                     cutoff=0.6)
    return f" (did you mean {lowered[near[0]]!r}?)" if near else ""
