"""Set-up of the embedded cluster's worker processes (a Dask preload): they ignore SIGINT.

A Ctrl-C in a terminal reaches its whole process group, the workers too; the sweep's own
process handles it (it closes the cluster and ends with ``interrupted``), so the workers leave
it to that process instead of each printing a traceback."""

from __future__ import annotations

import signal
import threading


def dask_setup(worker) -> None:     # noqa: ARG001 - Dask's preload hook
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
