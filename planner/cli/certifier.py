"""The certificate of ``planner solve``'s plan, computed by a process that loads the certificate's
integrator while this one plans.

The certificate integrates with scipy's ``solve_ivp`` (DOP853); importing ``scipy.integrate``
loads every integrator, scipy.optimize and scipy.special, about half a second, as long as a
third of a short plan. :func:`start` forks a certifying process before planning (Linux, more
than one CPU, no other thread: :func:`planner.viz.processes.can_fork`; otherwise it returns
None and the plan is certified here, as :func:`certified` does without one). That process
imports the integrator (:func:`planner.certify.ode.load_integrator`) while this one plans,
then waits for the plan; :meth:`Certifier.certified` sends it (pickled, through an unnamed
temporary file) and attaches the certificate the other process computed
(:func:`planner.certify.certificate.verify_plan`, the function :meth:`Plan.verify` calls: the
same checks on the same numbers, a pickled plan's arrays being its own bit for bit), then marks
an "ok" plan failing it infeasible (:func:`planner.results.uncertified.certified_or_infeasible`).
Should the certifying process fail or the plan not pickle, the plan is certified here, which
raises what the certificate raises. So this process imports scipy.integrate only where the plan
is certified here: one CPU, another thread running, no process to be had, the certifying
process failed or the plan did not pickle.
"""

from __future__ import annotations

import contextlib
import gc
import os
import pickle
import struct
import tempfile
from dataclasses import replace
from functools import partial

from ..certify import certificate
from ..certify.ode import load_integrator
from ..results.uncertified import certified_or_infeasible
from ..viz.processes import can_fork, cpus, exit_status, fork, stop

__all__ = ["Certifier", "certified", "start"]

#: Where the pickled plan lies in the shared file: its length [bytes] (at offset 0).
_HEADER = struct.Struct("=Q")


def start(others=()) -> "Certifier | None":
    """A :class:`Certifier` started now; None where the plan is certified in this process.
    ``others``: file descriptors of this process's other children (their pipe ends), closed in
    the certifying process."""
    if not can_fork() or cpus() < 2:
        return None
    try:
        certifier = Certifier(others)
    except OSError:
        return None
    return certifier if certifier.pid is not None else None


def certified(plan, certifier: "Certifier | None" = None):
    """``plan`` certified (by ``certifier`` if there is one), as ``certified_or_infeasible``."""
    if certifier is not None:
        return certifier.certified(plan)
    return certified_or_infeasible(plan)


class Certifier:
    """The certifying process (module docstring)."""

    def __init__(self, others=()) -> None:
        self.pid: int | None = None
        self._commands = self._results = None
        self._store = tempfile.TemporaryFile()
        theirs = report = None
        try:
            theirs, self._commands = os.pipe()
            self._results, report = os.pipe()
            self.pid = fork(partial(_serve, self._store.fileno(), theirs, report,
                                    (self._commands, self._results, *others)))
        except BaseException:   # nothing left open: no pipe, no file, no process
            self.close()
            raise
        finally:
            for fd in (theirs, report):
                if fd is not None:
                    os.close(fd)

    def certified(self, plan):
        """``plan`` with its certificate, marked infeasible if it is "ok" and fails it."""
        if plan.verification is None and self.pid is not None:
            try:
                data = pickle.dumps(plan, protocol=pickle.HIGHEST_PROTOCOL)
                os.pwrite(self._store.fileno(), data, 0)
                os.write(self._commands, _HEADER.pack(len(data)))
                report = _read_all(self._results)
                status, self.pid = exit_status(self.pid), None
                if status == 0 and report:
                    plan = replace(plan, verification=pickle.loads(report))
            except Exception:   # noqa: BLE001 (no pickle, the process gone): certified here
                pass
            finally:
                self.close()
        return certified_or_infeasible(plan)

    def close(self) -> None:
        """Stop the certifying process, if it still runs."""
        if self.pid is not None:
            stop(self.pid)
            self.pid = None
        for fd in (self._commands, self._results):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._commands = self._results = None
        self._store.close()


def _read_all(fd: int) -> bytes:
    chunks = []
    while chunk := os.read(fd, 65536):
        chunks.append(chunk)
    return b"".join(chunks)


def _receive(commands: int, store: int):
    """The plan sent; EOFError once the parent closed its end without sending one."""
    header = b""
    while len(header) < _HEADER.size:
        chunk = os.read(commands, _HEADER.size - len(header))
        if not chunk:
            raise EOFError("no plan sent")
        header += chunk
    (length,) = _HEADER.unpack(header)
    data = b""
    while len(data) < length:
        chunk = os.pread(store, length - len(data), len(data))
        if not chunk:
            raise EOFError("plan cut short")
        data += chunk
    return pickle.loads(data)


def _serve(store: int, commands: int, report: int, parents) -> None:
    """The certifying process: the integrator loaded, then the plan received and certified;
    ``parents``: the other ends of its pipes and the other children's, closed here, so that each
    end is held by one process."""
    for fd in parents:
        os.close(fd)
    load_integrator()
    gc.freeze()     # the modules loaded: never traversed
    gc.enable()     # off in a forked child (viz.processes.fork); the certificate makes cycles
    plan = _receive(commands, store)
    # looked up at each call, as Plan.verify does
    data = pickle.dumps(certificate.verify_plan(plan), protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(data)
    while view:
        view = view[os.write(report, view):]
