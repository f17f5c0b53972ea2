"""A cache per thread: solver objects (CasADi ``nlpsol``, cvxpy problems) are not thread-safe, so
each thread builds and keeps its own; pure read-only data may use ``functools.lru_cache``."""

from __future__ import annotations

import functools
import threading
from typing import Callable, TypeVar

F = TypeVar("F", bound=Callable)


def per_thread_cache(maxsize: int | None = 32) -> Callable[[F], F]:
    """Like ``functools.lru_cache(maxsize)``, but every thread has a cache of its own."""
    def decorate(fn: F) -> F:
        local = threading.local()

        @functools.wraps(fn)
        def cached(*args, **kwargs):
            table = getattr(local, "cached", None)
            if table is None:
                table = local.cached = functools.lru_cache(maxsize)(fn)
            return table(*args, **kwargs)

        def cache_clear() -> None:
            """Empty the calling thread's cache."""
            if getattr(local, "cached", None) is not None:
                local.cached.cache_clear()

        cached.cache_clear = cache_clear
        return cached  # type: ignore[return-value]
    return decorate
