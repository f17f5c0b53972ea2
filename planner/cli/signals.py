"""Signals and pipes for the command line: SIGINT and SIGTERM as exceptions, a closed stdout.

Inside :func:`signals_raise`:

- SIGINT (Ctrl-C) raises :class:`KeyboardInterrupt` and the run ends with one line
  ``interrupted`` and exit status 130;
- SIGTERM raises :class:`Terminated` and the run ends with one line ``terminated`` and exit
  status 143, after the ``finally`` blocks have run (a file being written leaves no temporary
  file behind);
- a closed stdout pipe (``planner solve ... | head -1``) ends quietly with exit status 141
  (:func:`stdout_closed`).

:func:`planner.cli.main.main` runs every command inside it, the command's module imported
there too (numpy, scipy, CasADi load with the command that needs them). This module imports
only the standard library.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator

#: Exit statuses of the signals and pipes (128 + the signal's number, the shells' convention).
EXIT_INTERRUPTED, EXIT_BROKEN_PIPE, EXIT_TERMINATED = 130, 141, 143


class Terminated(BaseException):
    """SIGTERM arrived: raised in the main thread, like :class:`KeyboardInterrupt` for SIGINT,
    so that ``finally`` blocks and context managers clean up (not an ``Exception``: no
    ``except Exception`` swallows it)."""


#: The signals that arrived inside :func:`signals_raise`. CasADi turns an exception raised
#: inside an Ipopt solve into a failed solve (and a warning) and carries on: a signal that
#: comes while CasADi runs is only remembered, and sent again shortly, until it lands in
#: Python code, where it raises (:func:`raise_if_signalled` raises it too).
_caught: list[int] = []
_active = threading.Event()
#: Set once the closing line is printed: later signals (resent ones, a second Ctrl-C) are
#: ignored, so that the run ends with exactly one line.
_closing = threading.Event()
#: How long to wait before sending again a signal that came while CasADi ran [s].
_RESEND_AFTER = 0.02


def _in_casadi(frame) -> bool:
    return frame is not None and str(frame.f_globals.get("__name__", "")).startswith("casadi")


def _resend(signum: int) -> None:
    if _active.is_set():
        os.kill(os.getpid(), signum)


def _handle(signum, frame) -> None:
    if _closing.is_set():
        return
    _caught.append(signum)
    if _in_casadi(frame):
        timer = threading.Timer(_RESEND_AFTER, _resend, (signum,))
        timer.daemon = True
        timer.start()
        return
    raise_if_signalled()


def raise_if_signalled() -> None:
    """Raise the :class:`KeyboardInterrupt` or :class:`Terminated` of a signal that arrived
    inside :func:`signals_raise` (once more, in case a library swallowed it); else nothing."""
    if _caught:
        if _caught[-1] == signal.SIGTERM:
            raise Terminated(signal.SIGTERM)
        raise KeyboardInterrupt


@contextlib.contextmanager
def signals_raise() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` and SIGINT
    :class:`KeyboardInterrupt` (both remembered for :func:`raise_if_signalled`); the previous
    handlers come back after it. A signal already handled otherwise, or ignored (a parent that
    ignores it is obeyed), is left alone, as is everything outside the main thread."""
    usual = {signal.SIGTERM: signal.SIG_DFL, signal.SIGINT: signal.default_int_handler}
    installed = []
    if threading.current_thread() is threading.main_thread() and not _active.is_set():
        for signum, handler in usual.items():
            if signal.getsignal(signum) is handler:
                signal.signal(signum, _handle)
                installed.append((signum, handler))
    if installed:
        _caught.clear()
        _closing.clear()
        _active.set()
    try:
        yield
    finally:
        if installed:
            _active.clear()
            _caught.clear()
        for signum, handler in installed:
            signal.signal(signum, handler)


def stdout_closed() -> int:
    """stdout is a closed pipe: point it at /dev/null so that nothing more fails on it (the
    Python documentation's recipe for SIGPIPE), print nothing; returns exit status 141."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):   # stdout without a file descriptor
        pass
    return EXIT_BROKEN_PIPE


def say_last(line: str, status: int) -> int:
    """Print the one closing ``line`` on stderr (nothing if stderr is gone), after which
    signals are ignored; returns ``status``."""
    _active.clear()
    _closing.set()
    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
    return status
