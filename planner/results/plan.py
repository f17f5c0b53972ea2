"""The result of planning: a ``Plan`` that carries its spec, path, steps, timings and solver
reports, serialises to plan.json (docs/spec.md, through :mod:`planner.results.serialize`) and
reloads from it."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry.path import ComPath
from ..step.contact import ContactMeasures
from .io import write_atomic
from .records import PathReport, StepRecord
from .report import plan_summary
from .serialize import plan_fields_from_dict, plan_to_dict
from .swing import Swing
from .trajectory import DEFAULT_DT, Contact, Trajectory, contact_schedule, plan_trajectory, \
    trajectory_swings


@dataclass(frozen=True, eq=False)
class Plan:
    """A footstep plan: CoM path, footholds, steps; ``status`` is "ok" or "infeasible"."""

    problem: Any                     # planner.Problem, or None when reloaded without spec
    name: str
    status: str
    path: ComPath
    steps: tuple[StepRecord, ...]
    first_foot: np.ndarray
    apex_velocity: float
    message: str = ""
    path_report: PathReport = PathReport("given")
    timings: dict[str, float] = field(default_factory=dict)
    verification: dict[str, Any] | None = None
    warnings: tuple[str, ...] = ()
    planner: str = "greedy"          # the registered planner that made it
    cost_name: str = "strain_energy"  # the step cost it minimised (StepCost.name)
    #: A user's limits the plan was planned under (the certificate checks them too); they are
    #: Python objects, not written to plan.json: a reloaded plan has none.
    limits: tuple = field(default=(), repr=False)
    #: The StepCost object it minimised (not written to plan.json: None when reloaded).
    cost: Any = field(default=None, repr=False)
    #: plan.json's ``contacts`` as read by :meth:`from_dict` (None: derived from the steps).
    recorded_contacts: tuple[Contact, ...] | None = field(default=None, repr=False)
    #: The plan to keep should this one fail its certificate (the nlp planner's: its warm
    #: start, dp's plan; :func:`planner.results.uncertified.certified_or_infeasible`); not
    #: written to plan.json, nor pickled (the processes that certify or draw a plan need it
    #: alone).
    fallback: Any = field(default=None, repr=False)

    @property
    def footholds(self) -> np.ndarray:
        """F0 then one foothold per step, shape (n+1, 2) [m]."""
        return np.array([self.first_foot] + [s.front for s in self.steps], float)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def source(self) -> dict[str, Any] | None:
        """The plan.json mapping it was loaded from: the document the certificate checks,
        field by field. None when planned in memory, and for a copy made with
        ``dataclasses.replace`` (a changed plan is certified as it now is)."""
        return self.__dict__.get("_source")

    @property
    def contact(self):
        """The worst contact margins over the steps
        (:class:`~planner.step.contact.ContactMeasures`), or None without measured steps."""
        return ContactMeasures.worst(s.contact for s in self.steps)

    @property
    def total_cost(self) -> float:
        return float(sum(s.cost for s in self.steps))

    @property
    def contacts(self) -> tuple[Contact, ...]:
        """The contact schedule (:class:`~planner.results.trajectory.Contact` per foothold, F0
        first): single contact, foothold k down from step k's transition to step k+1's [s from
        the apex over F0]; F0 from 0, the last foothold up to :attr:`duration`. A loaded plan
        gives its file's ``contacts``; otherwise they follow from the steps' times."""
        if self.recorded_contacts is not None:
            return self.recorded_contacts
        return contact_schedule(self.first_foot, self.steps)

    @property
    def duration(self) -> float:
        """[s] from the apex over F0 to the apex over the last foothold (the sum of the steps'
        ``t_back + t_front``)."""
        return float(contact_schedule(self.first_foot, self.steps)[-1].apex_time)

    def swings(self) -> tuple[Swing, ...]:
        """The swing foot's motions (:mod:`planner.results.swing`): one per foothold from F2 on,
        each from the foothold two before it; none without a problem (no terrain)."""
        return trajectory_swings(self)

    def trajectory(self, dt: float = DEFAULT_DT) -> Trajectory:
        """The plan in time, every ``dt`` seconds and at every apex and transition
        (:class:`~planner.results.trajectory.Trajectory`: CoM state and accelerations, stance
        foot, ground reaction force per unit mass, swing foot; SI units).

        Computed once per ``dt`` and kept (a Trajectory is read-only): the timeline figure and
        the export of the same plan share it. A copy made with ``dataclasses.replace`` computes
        its own."""
        kept = self.__dict__.setdefault("_trajectories", {})
        key = (type(dt), dt)
        if key not in kept:
            kept[key] = plan_trajectory(self, dt)
        return kept[key]

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the trajectories kept (:meth:`trajectory`): computed again where
        needed; and without its ``fallback``."""
        state = dict(self.__dict__)
        state.pop("_trajectories", None)
        state["fallback"] = None
        return state

    def to_dict(self, reproducible: bool = False) -> dict[str, Any]:
        """The plan.json mapping (docs/spec.md and plan.schema.json).

        Parameters
        ----------
        reproducible
            Write every timing [s] as 0.0 and leave out the ``timings`` block, so that the
            same spec gives the same plan.json byte for byte (the schema's ``seconds`` fields
            stay, as 0.0).
        """
        return plan_to_dict(self, reproducible)

    def to_json(self, reproducible: bool = False) -> str:
        """plan.json text; NaN or infinity anywhere raises ``ValueError`` (never written).

        ``reproducible``: see :meth:`to_dict`.
        """
        return json.dumps(self.to_dict(reproducible), indent=2, sort_keys=False,
                          allow_nan=False) + "\n"

    def save(self, path: str | os.PathLike, reproducible: bool = False) -> Path:
        """Write plan.json atomically (temporary file in the same folder, then rename).

        ``reproducible``: see :meth:`to_dict`.
        """
        return write_atomic(path, self.to_json(reproducible))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Plan":
        """Rebuild a plan from its plan.json mapping (the spec too, when it was saved); the
        mapping is kept as ``source``, what :meth:`verify` certifies."""
        plan = cls(**plan_fields_from_dict(data))
        object.__setattr__(plan, "_source", data)
        return plan

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Plan":
        with open(path, encoding="utf-8") as fh:
            return cls.from_dict(json.load(fh))

    def verify(self) -> "Plan":
        """This plan with its certificate (:func:`planner.certify.certificate.verify_plan`) attached.

        A loaded plan is certified as its document (``source``) says, an in-memory one as
        :meth:`to_dict` says."""
        # the certificate judges plans: it sits above them and loads on first use
        from ..certify.certificate import verify_plan
        return replace(self, verification=verify_plan(self))

    def summary(self) -> str:
        """A text table of the steps."""
        return plan_summary(self)

    def plot(self, **kwargs):
        """Figure of terrain, corridor, path, footholds and transitions (see planner.viz.plots)."""
        # matplotlib loads on first use: planning never needs it.
        from ..viz.plots import plot_plan  # noqa: PLC0415
        return plot_plan(self, **kwargs)
