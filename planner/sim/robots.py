"""The robots a plan can be simulated with, by name: :data:`ROBOTS`.

Each :class:`RobotSpec` builds its MuJoCo model on the plan's ground and makes its
controller; ``planner simulate --robot NAME`` and :func:`planner.simulate` look robots up here.
A new robot registers itself with one entry.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from . import point, walker_control, walker_model
from .replanning import THRESHOLD


@dataclass(frozen=True)
class RobotSpec:
    """A simulated robot.

    Attributes
    ----------
    name
        Its name (``--robot``).
    dof
        Degrees of freedom of its model (``model.nv``).
    build
        ``build(plan, *, friction, mass_error) -> mujoco.MjModel``: the robot on the plan's
        ground, total mass ``robot.mass * (1 + mass_error)``.
    controller
        ``controller(plan, model, reference) -> Controller``: its controller, built with the
        planned mass ``robot.mass`` (:class:`~planner.sim.controller.Controller`).
    leg_mass
        Mass of one leg [kg] (sim.json ``robot.leg_mass`` reports both legs together).
    description
        One line for docs and ``--help``.
    replan_threshold
        Relative difference of the predicted apex velocity from the plan's that triggers a
        replan (:mod:`planner.sim.replanning`): above the robot's own tracking error, so that a
        nominal run replans nothing (a push always replans).
    prepare
        ``prepare(problem) -> (problem, notes)``: the spec ``planner simulate SPEC --robot
        NAME`` plans for this robot (the walker: its feet's ``robot.foot_radius`` when the spec
        sets none, so that footholds keep it from turning terrain vertices, and its shank's
        keep-out before risers), with one line per change; None: the spec as it is.
    control_period
        [s] the controller's tick: the run loop calls it once a tick and holds its commands
        over the engine steps between (a controller's own ``control_period`` attribute
        wins). The point robot's forces-only controller runs at every 1 ms engine step: at
        2 ms its CoM error doubled on flat ground and it stalled on rough (with its legs'
        stiffness and damping in the engine, ``PointController(engine_pd=True)``, it names its
        own 2 ms tick).
    """

    name: str
    dof: int
    build: Callable
    controller: Callable
    leg_mass: Callable[[object], float]
    description: str = ""
    replan_threshold: float = THRESHOLD
    control_period: float | None = None
    prepare: Callable | None = None


ROBOTS: dict[str, RobotSpec] = {
    "point": RobotSpec("point", 6, point.build, point.PointController,
                       lambda plan: point.leg_mass(float(plan.problem.robot.mass)),
                       "a point mass on two telescopic legs with point feet (the plan's model)",
                       control_period=0.001),
    "walker": RobotSpec("walker", 7, walker_model.build, walker_control.WalkerController,
                        walker_model.leg_mass,
                        "an articulated planar biped (trunk pitch, hip and knee per leg, round "
                        "feet) under a whole-body QP",
                        walker_control.REPLAN_THRESHOLD,
                        prepare=walker_model.prepare_problem),
}
