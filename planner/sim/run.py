"""The run loop: a plan executed by a robot in MuJoCo, measured step by step.

Each engine step is ``mujoco.mj_step`` in its two halves (the engine's own split, the same
computation): ``mj_step1`` (positions, velocities, collisions at time t), the controller's
``control`` on that state, then ``mj_step2`` (forces, constraint solver, integration). What a
step records belongs to the state at t: the whole model's CoM and its velocity
(``data.subtree_com[0]``, ``data.subtree_linvel[0]`` after ``mj_subtreeVel``), the reference in
effect at t, and the contact forces the solver found for that state (``mj_contactForce``), so
that ``mass * (v(t + dt) - v(t)) / dt = F(t) + mass * g`` holds row by row in sim.csv.

What it detects (:data:`GOAL_TOL`, :data:`MIN_AIR`, :data:`FALL_HEIGHT`, :data:`STALL_TIME`):

* touchdown: a foot's contact with the ground begins after at least MIN_AIR seconds in the
  air (or for the first time); leg ``i`` lands on the footholds ``k`` with ``k % 2 == i`` in
  turn, and the first contact point is the foothold's ``actual``;
* slip: the velocity of the foot's material point at the contact (``mj_jac`` at the contact
  point) projected on the ground's tangent, integrated while the contact lasts; ``slip`` is the
  largest distance so reached (rolling of a round foot moves no material point: excluded);
* fall: the CoM's height above the ground below FALL_HEIGHT of the planned height above the
  ground at the same time; or ``xd <= 0`` for STALL_TIME seconds before the goal; or any robot
  geom but a foot touching the ground. The run stops at a fall;
* apex: the CoM passing over the stance foot's contact point (the measured velocity there);
* the goal: the run lasts the plan's duration; it reached the goal when the CoM is then within
  GOAL_TOL of the plan's final x (or beyond it).

The robot interface (what the loop needs of a robot, :class:`~planner.sim.robots.RobotSpec` in
:data:`~planner.sim.robots.ROBOTS`): a model builder ``build(plan, *, friction, mass_error)``
whose model has a body ``torso`` (pushes act on it), foot geoms ``foot0`` and ``foot1`` (leg
``i`` lands on the footholds ``k`` with ``k % 2 == i``) and the ground of
:func:`~planner.sim.ground.ground_xml` (geoms ``ground<i>``); and a controller
``controller(plan, model, reference)`` meeting :class:`~planner.sim.controller.Controller`.
``max_leg_force`` is the largest total contact force [N] on one foot (the engine's, every
robot alike) and ``max_joint_torque`` the largest torque [N m] of an actuator on a hinge joint
(null for a robot without one). Optional: a controller attribute ``trunk_pitch_max`` [rad]
(sim.json ``trunk_pitch {max}``, else null) and the robot's ``replan_threshold``. Nothing else
of a robot is read.

A push ``(T, dvx, dvz)`` is a force ``mass * dv / dt`` on ``torso`` during the one step at the
first engine time ``>= T``: the whole model's momentum changes by ``mass * dv``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import InfeasibleError, SpecError
from ..planners.replan import replan as replan_plan
from .ground import ground_ids
from .reference import FRAME_RATE, REFERENCE_DT, Reference, splice
from .replanning import ReplanTrigger, time_to_apex
from .result import GOAL_TOL, SimResult
from .robots import ROBOTS

#: Largest engine time step accepted [s] (``--timestep``).
MAX_TIMESTEP = 0.01
#: Default engine time step [s].
DEFAULT_TIMESTEP = 0.001
#: Seconds a foot must be in the air before a new contact counts as a touchdown.
MIN_AIR = 0.05
#: Fall: CoM height above the ground below this fraction of the planned one [-].
FALL_HEIGHT = 0.6
#: Fall: xd <= 0 this long before the goal [s].
STALL_TIME = 0.2
#: Normal force below which a contact's friction ratio is not counted [N].
MIN_NORMAL = 1.0


@dataclass(frozen=True)
class Push:
    """A change of the CoM velocity by ``(dvx, dvz)`` [m/s] at time ``time`` [s]."""

    time: float
    dvx: float
    dvz: float = 0.0


def parse_push(text: str) -> Push:
    """``T:DVX[:DVZ]`` (seconds, m/s) as a :class:`Push`; ``SpecError`` otherwise."""
    parts = str(text).split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        values = [float(p) for p in parts]
    except ValueError:
        raise SpecError(f"--push {text!r}: expected T:DVX[:DVZ] (seconds, m/s), e.g. "
                        f"--push 1.2:-0.3") from None
    if not all(math.isfinite(v) for v in values) or values[0] < 0:
        raise SpecError(f"--push {text!r}: the time must be >= 0 and every value finite")
    return Push(*values)


def check_options(robot, timestep, friction, mass_error) -> None:
    """``SpecError`` (exit 2) for an unknown robot or a value out of range."""
    if isinstance(robot, str) and robot not in ROBOTS:
        raise SpecError(f"--robot {robot!r}: unknown robot; choose one of {', '.join(ROBOTS)}")
    if not (isinstance(timestep, (int, float)) and 0 < timestep <= MAX_TIMESTEP):
        raise SpecError(f"--timestep {timestep!r}: must lie in (0, {MAX_TIMESTEP}] s")
    if friction is not None and not (isinstance(friction, (int, float))
                                     and math.isfinite(friction) and friction > 0):
        raise SpecError(f"--friction {friction!r}: the friction coefficient must be > 0")
    if not (isinstance(mass_error, (int, float)) and math.isfinite(mass_error)
            and mass_error > -1.0):
        raise SpecError(f"--mass-error {mass_error!r}: must be > -1 (the engine's mass is "
                        f"robot.mass * (1 + F))")


def ground_friction(plan, friction) -> float:
    """``friction`` if given, else ``robot.friction``, else 1.0."""
    if friction is not None:
        return float(friction)
    mu = plan.problem.robot.friction
    return 1.0 if mu is None else float(mu)


def simulate(plan, robot="point", *, controller=None, timestep: float = DEFAULT_TIMESTEP,
             friction: float | None = None, mass_error: float = 0.0, pushes=(),
             replanner=None, replan: bool = True,
             reference_dt: float = REFERENCE_DT, progress=None) -> SimResult:
    """Execute ``plan`` with ``robot`` (a name in :data:`~planner.sim.robots.ROBOTS` or a
    :class:`~planner.sim.robots.RobotSpec`) in MuJoCo; returns the :class:`SimResult`.

    Parameters
    ----------
    plan
        A :class:`planner.Plan` with its spec (the terrain is the ground).
    controller
        A :class:`~planner.sim.controller.Controller` to use instead of the robot's own, or a
        callable ``(plan, model, reference) -> Controller``.
    timestep
        Engine step [s], in (0, 0.01].
    friction
        Friction of the ground (default ``robot.friction``, 1.0 where that is null).
    mass_error
        The engine's mass is ``robot.mass * (1 + mass_error)``; the controller knows
        ``robot.mass`` only.
    pushes
        :class:`Push` items (or ``"T:DVX[:DVZ]"`` strings).
    replanner
        ``(plan, stance, x, xd) -> Plan``, called when the run leaves its plan
        (:mod:`planner.sim.replanning`); None: :func:`planner.replan`. The run lasts until
        the end of the plan it follows last.
    replan
        False: never replan, the plan is kept (tracking feedback only; ``--no-replan``;
        recorded in sim.json).
    progress
        Called as ``progress(t, duration)`` [s] at every animation frame of the run (the
        simulated time and the plan's duration, as it stands after a replan).
    """
    check_options(robot, timestep, friction, mass_error)
    if plan.problem is None:
        raise SpecError("the plan has no spec (its terrain is the ground): save plans with "
                        "their spec (planner solve does)")
    if not plan.ok:
        raise SpecError(f"plan {plan.name!r} is {plan.status}: only a feasible plan is "
                        f"simulated")
    spec = ROBOTS[robot] if isinstance(robot, str) else robot
    pushes = sorted((p if isinstance(p, Push) else parse_push(p) for p in pushes),
                    key=lambda p: p.time)
    mu = ground_friction(plan, friction)
    wall0 = time.perf_counter()
    model = spec.build(plan, friction=mu, mass_error=mass_error)
    model.opt.timestep = float(timestep)
    data = mujoco.MjData(model)
    reference = Reference.from_plan(plan, reference_dt)
    ctrl = (controller or spec.controller)
    if isinstance(ctrl, type) or not hasattr(ctrl, "control"):
        ctrl = ctrl(plan, model, reference)
    ctrl.reset(model, data)
    replanner = replan_plan if replanner is None else replanner
    loop = _Loop(plan, spec, model, data, ctrl, reference, pushes, replanner if replan else None)
    loop.progress = progress
    step_wall = loop.run()
    total_mass = float(np.sum(model.body_mass))
    return SimResult.from_run(loop, spec=spec, model=model, plan=plan, mass=total_mass,
                              timestep=float(timestep), friction=mu,
                              mass_error=float(mass_error),
                              wall_seconds=time.perf_counter() - wall0, step_seconds=step_wall,
                              replanning={"enabled": bool(replan),
                                          "threshold": float(spec.replan_threshold),
                                          "replanner": None if replanner is None else
                                          getattr(replanner, "__name__", type(replanner).__name__)},
                              controller=getattr(ctrl, "name", type(ctrl).__name__))


class _Loop:
    """The state of one run (module docstring); :meth:`run` steps it to the end."""

    def __init__(self, plan, spec, model, data, ctrl, reference, pushes, replanner):
        self.plan, self.spec, self.model, self.data = plan, spec, model, data
        self.ctrl, self.reference, self.pushes = ctrl, reference, list(pushes)
        self.trigger = (ReplanTrigger(replanner, plan, threshold=spec.replan_threshold)
                        if replanner is not None else None)
        #: ``progress(t, duration)`` at every animation frame (:func:`simulate`), or None.
        self.progress = None
        self.terrain = plan.problem.terrain
        self.mass = float(np.sum(model.body_mass))
        self.torso = model.body("torso").id
        self.ground = ground_ids(model)
        self.feet = [model.geom(f"foot{i}").id for i in (0, 1)]
        self.foot_body = [model.geom_bodyid[g] for g in self.feet]
        self.body_of = {g: model.geom_bodyid[g] for g in range(model.ngeom)}
        names = list(ctrl.commands())
        self.command_names = names
        self._rows, self._slips = [], []    # per step; arrays once the run ends
        self.rows = np.zeros((0, 12 + len(names)))
        self.slip_trace = np.zeros(0)
        self.count = 0
        self.last = None                    # the last row
        self.touchdowns = []     # (foothold, t, x, z)
        self.next_foothold = [0, 1]
        self.air_since = [-math.inf, -math.inf]
        self.touching = [False, False]
        self.current = [-1, -1]   # foothold each foot stands on while in contact
        self.slip_vec = [[0.0, 0.0], [0.0, 0.0]]
        self.slip_max = 0.0
        self.friction_ratio = 0.0
        self.leg_force = 0.0                # [N] largest contact force on one foot
        self.joint_torque = None            # [N m] largest |torque| of a hinge actuator
        self.apexes, self.applied, self.replans = [], [], []
        self.fell, self.reason = False, ""
        self.stall_since = None
        self._end = None
        self.frames = []
        self._jac = np.zeros((3, model.nv))
        self._force = np.zeros(6)
        # the actuators on hinge joints, for max_joint_torque
        hinge = mujoco.mjtJoint.mjJNT_HINGE
        self._hinges = [a for a in range(model.nu)
                        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
                        and model.jnt_type[model.actuator_trnid[a, 0]] == hinge]
        self._foot_force = [[0.0, 0.0], [0.0, 0.0]]

    # -- per step ---------------------------------------------------------------------------
    def run(self) -> float:
        m, d = self.model, self.data
        dt = m.opt.timestep
        end = self.reference.duration
        start = time.perf_counter()
        next_frame = 0.0
        prev = None
        names, hinges = self.command_names, self._hinges
        while d.time < end - 0.5 * dt:
            mujoco.mj_step1(m, d)
            self.ctrl.control(m, d)
            mujoco.mj_subtreeVel(m, d)
            t = d.time
            com, vel = d.subtree_com[0], d.subtree_linvel[0]
            x, z, xd, zd = float(com[0]), float(com[2]), float(vel[0]), float(vel[2])
            ref = self.reference.at(t)
            self._contacts_before(t, dt)
            pushed = self._push(t, dt)
            if t >= next_frame:
                self.frames.append(self._frame(t, ref))
                next_frame += 1.0 / FRAME_RATE
                if self.progress is not None:
                    self.progress(t, end)
            mujoco.mj_step2(m, d)
            d.xfrc_applied[self.torso, :] = 0.0
            fx, fz, foot = self._contact_forces()
            cmd = self.ctrl.commands()
            self.last = row = [t, x, z, xd, zd, ref.x, ref.z, foot[0], foot[1], foot[2], fx, fz,
                               *[cmd[k] for k in names]]
            self._rows.append(row)
            self._slips.append(self.slip_max)
            self.count += 1
            for fxz in self._foot_force:
                force = math.hypot(fxz[0], fxz[1])
                if force > self.leg_force:
                    self.leg_force = force
            if hinges:
                torque = max(abs(v) for v in d.actuator_force[hinges].tolist())
                if self.joint_torque is None or torque > self.joint_torque:
                    self.joint_torque = torque
            self._apex(prev, t, x, xd)
            prev = (t, x, xd)
            if self._fallen(t, x, z, xd, ref):
                break
            if self.trigger is not None and not pushed:     # a push shows from the next step
                self._maybe_replan(t, x, xd, pushed)
            # a phase-indexed controller's reference ends when the CoM reaches the plan's end
            end = self.reference.duration
        seconds = time.perf_counter() - start
        width = 12 + len(names)
        self.rows = np.array(self._rows, float).reshape(-1, width)
        self.slip_trace = np.array(self._slips, float)
        return seconds

    def _contacts_before(self, t, dt) -> None:
        """Touchdowns and slip from the contacts of the state at ``t``."""
        m, d = self.model, self.data
        touch = [None, None]
        if d.ncon:
            con = d.contact
            for i, (g1, g2) in enumerate(con.geom.tolist()):
                if g1 in self.ground or g2 in self.ground:
                    other = g2 if g1 in self.ground else g1
                    if other in self.feet:
                        touch[self.feet.index(other)] = (con.pos[i], con.frame[i, :3])
                    elif not self.fell:
                        self.fell = True
                        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or str(other)
                        self.reason = f"fell: {name} touched the ground at t = {t:.3f} s"
        for leg in (0, 1):
            c = touch[leg]
            if c is None:
                if self.touching[leg]:
                    self.air_since[leg] = t
                self.touching[leg] = False
                self.current[leg] = -1
                continue
            if not self.touching[leg]:
                if t - self.air_since[leg] >= MIN_AIR:     # a touchdown, not a bounce
                    k = self.next_foothold[leg]
                    self.next_foothold[leg] += 2
                    self.touchdowns.append((k, t, float(c[0][0]), float(c[0][2])))
                    self.slip_vec[leg] = [0.0, 0.0]
                self.current[leg] = self.next_foothold[leg] - 2
                self.touching[leg] = True
            mujoco.mj_jac(m, d, self._jac, None, c[0], self.foot_body[leg])
            vx, _vy, vz = (self._jac @ d.qvel).tolist()
            nx, _ny, nz = c[1].tolist()
            vn = vx * nx + vz * nz
            sv = self.slip_vec[leg]
            sv[0] += dt * (vx - vn * nx)
            sv[1] += dt * (vz - vn * nz)
            self.slip_max = max(self.slip_max, math.hypot(sv[0], sv[1]))

    def _contact_forces(self):
        """Total ground reaction force on the robot [N] of the last solve, and the stance
        (foothold, contact x, z) of the latest foot down."""
        m, d = self.model, self.data
        fx = fz = 0.0
        stance = (-1, math.nan, math.nan)
        latest = -1
        per_foot = self._foot_force
        per_foot[0][:] = per_foot[1][:] = (0.0, 0.0)
        if not d.ncon:
            return fx, fz, stance
        con = d.contact
        frames, pos = con.frame, con.pos
        for i, (g1, g2) in enumerate(con.geom.tolist()):
            ground_first = g1 in self.ground
            if not (ground_first or g2 in self.ground):
                continue
            mujoco.mj_contactForce(m, d, i, self._force)
            f = frames[i].reshape(3, 3).T @ self._force[:3]      # on geom2, by geom1 (world)
            if not ground_first:
                f = -f
            fx += float(f[0])
            fz += float(f[2])
            normal = float(self._force[0])
            if normal > MIN_NORMAL:
                tangent = math.hypot(self._force[1], self._force[2])
                self.friction_ratio = max(self.friction_ratio, tangent / normal)
            other = g2 if ground_first else g1
            if other in self.feet:
                leg = self.feet.index(other)
                per_foot[leg][0] += float(f[0])
                per_foot[leg][1] += float(f[2])
                if self.current[leg] > latest:
                    latest = self.current[leg]
                    stance = (latest, float(pos[i, 0]), float(pos[i, 2]))
        return fx, fz, stance

    def _push(self, t, dt) -> bool:
        if not self.pushes or t < self.pushes[0].time - 1e-12:
            return False
        p = self.pushes.pop(0)
        self.data.xfrc_applied[self.torso, 0] = self.mass * p.dvx / dt
        self.data.xfrc_applied[self.torso, 2] = self.mass * p.dvz / dt
        self.applied.append({"time": float(t), "dvx": float(p.dvx), "dvz": float(p.dvz)})
        if self.trigger is not None:
            self.trigger.pushed = True
        return True

    def _apex(self, prev, t, x, xd) -> None:
        k, fx = int(self.last[7]), self.last[8]
        if k < 0 or math.isnan(fx):
            return
        if not self.apexes and t <= 2.5 * self.model.opt.timestep and abs(x - fx) < 2e-3:
            # the plan starts over F0: its first apex, measured at the first contact
            self.apexes.append({"stance": k, "time": float(t), "x": float(fx), "xd": float(xd)})
            return
        if prev is None or not (prev[1] < fx <= x):
            return
        if self.apexes and self.apexes[-1]["stance"] == k:
            return
        a = (fx - prev[1]) / (x - prev[1])
        self.apexes.append({"stance": k, "time": float(prev[0] + a * (t - prev[0])),
                            "x": float(fx), "xd": float(prev[2] + a * (xd - prev[2]))})

    def _fallen(self, t, x, z, xd, ref) -> bool:
        if self.fell:
            return True
        if self._end is None or self._end[0] is not self.reference:
            self._end = (self.reference, self.reference.at(self.reference.duration).x)
        end_x = self._end[1]
        if xd > 0.0 or x >= end_x - GOAL_TOL:
            self.stall_since = None
        else:
            self.stall_since = t if self.stall_since is None else self.stall_since
            if t - self.stall_since >= STALL_TIME:
                self.fell = True
                self.reason = (f"fell: stalled, xd <= 0 for {STALL_TIME} s at x = {x:.3f} m, "
                               f"t = {t:.3f} s")
                return True
        if self.count % 10 == 0:
            height = z - float(self.terrain.height(x))
            planned = ref.z - float(self.terrain.height(ref.x))
            if height < FALL_HEIGHT * planned:
                self.fell = True
                self.reason = (f"fell: CoM {height:.3f} m above the ground at t = {t:.3f} s, "
                               f"below {FALL_HEIGHT:.0%} of the planned {planned:.3f} m")
                return True
        return False

    def _maybe_replan(self, t, x, xd, pushed) -> None:
        stance = int(self.last[7])
        if stance < 0 or not self.trigger.due(t, self.reference, stance, x, xd):
            return
        started = time.perf_counter()
        try:
            out = self.trigger.check(t, self.reference, stance, x, xd)
        except InfeasibleError as exc:   # unrecoverable: the plan is kept, the run goes on
            self.replans.append({"time": float(t), "stance": stance, "steps": 0,
                                 "seconds": time.perf_counter() - started,
                                 "reason": f"failed: {exc}"})
            return
        if out is None:
            return
        new, record = out
        tau = time_to_apex(new.path, self.reference.footholds[stance], x, xd)
        self.reference = splice(self.reference, new, stance, t, tau)
        self.ctrl.set_plan(new, stance)
        self.replans.append(record)

    def _frame(self, t, ref) -> dict:
        d = self.data
        return {"t": float(t), "torso": d.xpos[self.torso][[0, 2]].tolist(),
                "feet": [d.geom_xpos[g][[0, 2]].tolist() for g in self.feet],
                "ref": (ref.x, ref.z), "com": d.subtree_com[0][[0, 2]].tolist()}
