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

import gc
import os
import pickle
from dataclasses import replace

from ..certify import certificate
from ..certify.ode import load_integrator
from ..results.uncertified import certified_or_infeasible
from ..viz.processes import Channel, can_fork, cpus, receive

__all__ = ["Certifier", "certified", "start"]

def start(others=()) -> "Certifier | None":
    """A :class:`Certifier` started now; None where the plan is certified in this process.
    ``others``: file descriptors of this process's other children (their pipe ends), closed in
    the certifying process."""
    if not can_fork() or cpus() < 2:
        return None
    try:
        return Certifier(others)
    except OSError:
        return None


def certified(plan, certifier: "Certifier | None" = None):
    """``plan`` certified (by ``certifier`` if there is one), as ``certified_or_infeasible``."""
    if certifier is not None:
        return certifier.certified(plan)
    return certified_or_infeasible(plan)


class Certifier(Channel):
    """The certifying process (module docstring)."""

    def __init__(self, others=()) -> None:
        super().__init__(_serve, others=others)

    def certified(self, plan):
        """``plan`` with its certificate, marked infeasible if it is "ok" and fails it."""
        if plan.verification is None and self.pid is not None:
            try:       # (the plan alone: a fallback is certified here, should it be needed)
                self.send(plan)
                report = self.answer()
                if report:
                    plan = replace(plan, verification=pickle.loads(report))
            except Exception:   # noqa: BLE001 (no pickle, the process gone): certified here
                pass
            finally:
                self.close()
        return certified_or_infeasible(plan)


def _serve(store: int, commands: int, report: int, parents) -> None:
    """The certifying process: the integrator loaded, then the plan received and certified;
    ``parents``: the other ends of its pipes and the other children's, closed here, so that each
    end is held by one process."""
    for fd in parents:
        os.close(fd)
    load_integrator()
    gc.freeze()     # the modules loaded: never traversed
    gc.enable()     # off in a forked child (viz.processes.fork); the certificate makes cycles
    plan = receive(commands, store)
    # looked up at each call, as Plan.verify does
    data = pickle.dumps(certificate.verify_plan(plan), protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(data)
    while view:
        view = view[os.write(report, view):]
