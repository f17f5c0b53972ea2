"""The run loop: a plan executed by a robot in MuJoCo, measured tick by tick.

The run goes in ticks of :data:`CONTROL_PERIOD` (2 ms; one engine step when the step is
longer). A tick's first engine step is ``mujoco.mj_step`` in its two halves (the engine's own
split, the same computation): ``mj_step1`` (positions, velocities, collisions at time t), the
controller's ``control`` on that state, the tick's measures, then ``mj_step2`` (forces,
constraint solver, integration); its other engine steps follow with the commands held, the
controller called again at each of its own ticks (``control_period`` of the controller or of
its :class:`~planner.sim.robots.RobotSpec`), and at every engine step while the controller's
``fine`` attribute is true (set by its last control: a touchdown may come within the tick). What a tick records belongs to the state at t:
the whole model's CoM and its velocity (``data.subtree_com[0]``, ``data.subtree_linvel[0]``
after ``mj_subtreeVel``), the reference in effect at t, the contacts of that state
(``mj_contactForce``: friction ratio, each foot's force, the stance), and the ground force on
the robot averaged over the tick's engine steps (the constraint force on the root's x and z
slides, ``qfrc_constraint``, the sum of the contact forces: the robot hangs on them), so that
``mass * (v(t + T) - v(t)) / T = F + mass * g`` holds row by row in sim.csv (``T`` the tick).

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
whose model has a body ``torso`` (pushes act on it), root slides ``rootx`` and ``rootz`` that
carry the whole robot (their constraint force is the ground force of sim.csv; without them it
is the sum of the contact forces at the tick's first engine step), foot geoms ``foot0`` and
``foot1`` (leg ``i`` lands on the footholds ``k`` with ``k % 2 == i``) and the ground of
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

import bisect
import math
import time
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import InfeasibleError, SpecError
from ..planners.replan import replan as replan_plan
from .ground import ground_ids
from .measures import MIN_AIR, MIN_NORMAL, ContactMeasures  # noqa: F401 (re-exported)
from .reference import FRAME_RATE, REFERENCE_DT, Reference, splice
from .replanning import ReplanTrigger, time_to_apex
from .result import GOAL_TOL, SimResult
from .robots import ROBOTS

#: Largest engine time step accepted [s] (``--timestep``).
MAX_TIMESTEP = 0.01
#: Default engine time step [s].
DEFAULT_TIMESTEP = 0.001
#: Fall: CoM height above the ground below this fraction of the planned one [-].
FALL_HEIGHT = 0.6
#: Fall: xd <= 0 this long before the goal [s].
STALL_TIME = 0.2
#: A row of sim.csv (and the run's measures) once per this period [s]; also the control tick
#: of a controller that names none (``control_period``): the engine steps in between hold
#: its commands.
CONTROL_PERIOD = 0.002


def substeps(timestep: float, period: float | None) -> int:
    """Engine steps per control tick: ``period / timestep`` rounded down, at least 1 (a tick,
    and so a row of sim.csv, at least every :data:`CONTROL_PERIOD`)."""
    period = CONTROL_PERIOD if period is None else min(float(period), CONTROL_PERIOD)
    return max(1, int(math.floor(period / timestep + 1e-9)))


@dataclass(frozen=True)
class Push:
    """A change of the CoM velocity by ``(dvx, dvz)`` [m/s] at time ``time`` [s]."""

    time: float
    dvx: float
    dvz: float = 0.0


def parse_push(text) -> Push:
    """``T:DVX[:DVZ]`` (seconds, m/s), or a tuple ``(T, DVX[, DVZ])``, as a :class:`Push`;
    ``SpecError`` otherwise."""
    given = isinstance(text, (tuple, list))
    parts = list(text) if given else str(text).split(":")
    try:
        if len(parts) not in (2, 3) or any(isinstance(p, bool) for p in parts):
            raise ValueError
        values = [float(p) for p in parts]
    except (TypeError, ValueError):
        if given:
            raise SpecError(f"push {text!r}: expected (T, DVX[, DVZ]) (seconds, m/s), e.g. "
                            "(1.2, -0.3)") from None
        raise SpecError(f"--push {text!r}: expected T:DVX[:DVZ] (seconds, m/s), e.g. "
                        f"--push 1.2:-0.3") from None
    if not all(math.isfinite(v) for v in values) or values[0] < 0:
        raise SpecError(f"{'push' if given else '--push'} {text!r}: the time must be >= 0 and "
                        "every value finite")
    return Push(*values)


def check_options(robot, timestep, friction, mass_error) -> None:
    """``SpecError`` (exit 2) for an unknown robot or a value out of range."""
    if isinstance(robot, str) and robot not in ROBOTS:
        raise SpecError(f"--robot {robot!r}: unknown robot; choose one of {', '.join(ROBOTS)}")
    if not (isinstance(timestep, (int, float)) and 0 < timestep <= MAX_TIMESTEP):
        raise SpecError(f"--timestep {timestep!r}: must lie in (0, {MAX_TIMESTEP}] s")
    if friction is not None and not (isinstance(friction, (int, float))
                                     and math.isfinite(friction) and friction > 0):
        raise SpecError(f"--friction {friction!r}: the friction coefficient must be a finite "
                        "number > 0")
    if not (isinstance(mass_error, (int, float)) and math.isfinite(mass_error)
            and mass_error > -1.0):
        raise SpecError(f"--mass-error {mass_error!r}: must be a finite number > -1 (the "
                        f"engine's mass is robot.mass * (1 + F))")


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
        :class:`Push` items (or ``"T:DVX[:DVZ]"`` strings, or ``(T, DVX[, DVZ])`` tuples).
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
    if isinstance(pushes, (str, Push)) or any(isinstance(p, (int, float)) for p in pushes):
        raise SpecError(f"pushes {pushes!r}: expected a list of pushes, e.g. [(1.2, -0.3)] or "
                        "['1.2:-0.3']")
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
    period = getattr(ctrl, "control_period", None)
    if period is None:
        period = getattr(spec, "control_period", None)
    loop = _Loop(plan, spec, model, data, ctrl, reference, pushes, replanner if replan else None,
                 period)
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


class _Loop(ContactMeasures):
    """The state of one run (module docstring); :meth:`run` steps it to the end."""

    def __init__(self, plan, spec, model, data, ctrl, reference, pushes, replanner,
                 period=None):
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
        # the ground's geoms; per geom the leg of a foot geom, else -1
        self._ground_set = frozenset(int(g) for g in self.ground)
        self._leg_list = [-1] * model.ngeom
        self._leg_list[self.feet[0]], self._leg_list[self.feet[1]] = 0, 1
        # the root slides carry the whole robot: their constraint force is the ground's on it
        names_j = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
                   for j in range(model.njnt)}
        self._root = ([int(model.joint(n).dofadr[0]) for n in ("rootx", "rootz")]
                      if {"rootx", "rootz"} <= names_j else None)
        self._tick_force = (0.0, 0.0)
        dt = float(model.opt.timestep)
        self.substeps = substeps(dt, CONTROL_PERIOD)
        self.control_every = min(substeps(dt, period), self.substeps)
        names = list(ctrl.commands())
        self.command_names = names
        self.width = 14 + len(names)
        self.push_force = [0.0, 0.0]        # [N] summed over the tick's engine steps
        self.count = 0
        self.stance = (-1, math.nan, math.nan)     # the last row's stance, contact x, z
        self.down: dict[int, float] = {}                # foothold index -> contact x, feet down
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
        self._cursor = (None, 0, None, None, None)    # reference, index, its t, x, z lists
        self.frames = []
        self._jac = np.zeros((3, model.nv))
        self._point = np.zeros(3)
        self._force = np.zeros(6)
        # the actuators on hinge joints, for max_joint_torque
        hinge = mujoco.mjtJoint.mjJNT_HINGE
        self._hinges = [a for a in range(model.nu)
                        if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
                        and model.jnt_type[model.actuator_trnid[a, 0]] == hinge]

    # -- per tick ---------------------------------------------------------------------------
    def run(self) -> float:
        """Step to the end of the reference, one row of sim.csv per tick of ``substeps``
        engine steps (:data:`CONTROL_PERIOD` at most): ``mj_step1``, the controller, the
        measures of the state at t, ``mj_step2``, then the tick's other engine steps, the
        controller called at every ``control_every``-th of them and its commands held in
        between; the row's force is the mean over the tick's engine steps (so that Newton's
        law holds from row to row). Rows are kept as tuples and stacked at the end."""
        m, d = self.model, self.data
        dt = m.opt.timestep
        sub, every = self.substeps, self.control_every
        end = self.reference.duration
        start = time.perf_counter()
        next_frame = 0.0
        prev = None
        names, hinges = self.command_names, self._hinges
        qfc = d.qfrc_constraint
        ix, iz = self._root if self._root is not None else (None, None)
        step1, step2, step, subvel = mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_step, \
            mujoco.mj_subtreeVel
        ctrl = self.ctrl
        control = ctrl.control
        values = getattr(ctrl, "command_values", None)
        com, vel = d.subtree_com[0], d.subtree_linvel[0]
        rows, slips = [], []
        add_row, add_slip = rows.append, slips.append
        contacts, forces, apex = self._contacts_before, self._contact_forces, self._apex
        while d.time < end - 0.5 * dt:
            step1(m, d)
            control(m, d)
            subvel(m, d)
            t = d.time
            x, _, z = com.tolist()
            xd, _, zd = vel.tolist()
            ref_x, ref_z = self._ref_xz(t)
            n_steps = 1
            while n_steps < sub and t + (n_steps + 0.5) * dt < end:
                n_steps += 1
            pairs = contacts(t, n_steps * dt)
            pushed = self._push(t, dt) if self.pushes else False
            if t >= next_frame:
                self.frames.append(self._frame(t, (ref_x, ref_z)))
                next_frame += 1.0 / FRAME_RATE
                if self.progress is not None:
                    self.progress(t, end)
            step2(m, d)
            if pushed:
                d.xfrc_applied[self.torso, :] = 0.0
            forces(pairs)
            if ix is not None:
                fx, fz = qfc[ix], qfc[iz]
            else:
                fx, fz = self._tick_force
            if names:
                if values is not None:
                    commands = values()
                else:
                    cmd = ctrl.commands()
                    commands = [cmd[k] for k in names]
            fine = getattr(ctrl, "fine", False)
            for j in range(1, n_steps):
                if j % every == 0 or self.pushes or fine:
                    step1(m, d)
                    if j % every == 0 or fine:
                        control(m, d)
                    inner = self.pushes and self._push(d.time, dt)
                    pushed = pushed or inner
                    step2(m, d)
                    if inner:
                        d.xfrc_applied[self.torso, :] = 0.0
                else:
                    step(m, d)
                if ix is None:              # no root slides: the tick's first step's contacts
                    continue
                fx += qfc[ix]
                fz += qfc[iz]
            if n_steps > 1 and ix is not None:
                fx /= n_steps
                fz /= n_steps
            foot = self.stance
            row = (t, x, z, xd, zd, ref_x, ref_z, foot[0], foot[1], foot[2], float(fx),
                   float(fz))
            push = self.push_force       # (0 but in the tick a push acts: its mean force)
            add_row((row + tuple(commands) if names else row)
                    + (push[0] / n_steps, push[1] / n_steps))
            push[0] = push[1] = 0.0
            add_slip(self.slip_max)
            self.count += 1
            if hinges:
                torque = max(abs(v) for v in d.actuator_force[hinges].tolist())
                if self.joint_torque is None or torque > self.joint_torque:
                    self.joint_torque = torque
            if self.down:
                apex(prev, t, x, xd)
            prev = (t, x, xd)
            if self._fallen(t, x, z, xd, ref_x, ref_z):
                break
            if self.trigger is not None and not pushed:     # a push shows from the next tick
                trigger = self.trigger
                if trigger.pushed or self.stance[0] not in trigger.checked:
                    self._maybe_replan(t, x, xd, pushed)
            # a phase-indexed controller's reference ends when the CoM reaches the plan's end
            end = self.reference.duration
        seconds = time.perf_counter() - start
        self.end_time = float(d.time)
        self.rows = np.array(rows, float).reshape(len(rows), self.width)
        self.slip_trace = np.array(slips, float)
        return seconds

    def _ref_xz(self, t):
        """The reference's CoM (x, z) at ``t``, as :meth:`Reference.at` interpolates it,
        found from the last tick's sample onwards (the run's time only grows). ``t`` is read
        in the reference's own time (:meth:`Reference.phase`: the plan where the CoM is, for
        a controller that sets the reference's phase clock)."""
        t = self.reference.phase(t)
        ref, i, ts, xs, zs = self._cursor
        if ref is not self.reference or t < ts[i]:
            ref = self.reference
            ts = ref.table[:, 0].tolist()
            xs, zs = ref.table[:, 1].tolist(), ref.table[:, 2].tolist()
            i = max(0, min(bisect.bisect_right(ts, t) - 1, len(ts) - 2))
        last = len(ts) - 2
        while i < last and ts[i + 1] <= t:
            i += 1
        self._cursor = (ref, i, ts, xs, zs)
        span = ts[i + 1] - ts[i]
        a = 0.0 if span <= 0.0 else min(max((t - ts[i]) / span, 0.0), 1.0)
        return xs[i] + a * (xs[i + 1] - xs[i]), zs[i] + a * (zs[i + 1] - zs[i])

    def _push(self, t, dt) -> bool:
        if not self.pushes or t < self.pushes[0].time - 1e-12:
            return False
        p = self.pushes.pop(0)
        fx, fz = self.mass * p.dvx / dt, self.mass * p.dvz / dt
        self.data.xfrc_applied[self.torso, 0] = fx
        self.data.xfrc_applied[self.torso, 2] = fz
        self.push_force[0] += fx            # the tick's push, its rows' push_fx, push_fz
        self.push_force[1] += fz
        self.applied.append({"time": float(t), "dvx": float(p.dvx), "dvz": float(p.dvz)})
        if self.trigger is not None:
            self.trigger.pushed = True
        return True

    def _height(self, x: float) -> float:
        """The terrain's height at ``x`` [m] (:meth:`Terrain.height`'s, in scalars)."""
        scalars = getattr(self.terrain, "_scalars", None)
        if scalars is None:
            return float(self.terrain.height(x))
        xs, slopes, zs = scalars
        k = min(max(bisect.bisect_right(xs, x) - 1, 0), len(slopes) - 1)
        return zs[k] + slopes[k] * (x - xs[k])

    def _fallen(self, t, x, z, xd, ref_x, ref_z) -> bool:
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
        if self.count % 5 == 0:
            height = z - self._height(x)
            planned = ref_z - self._height(ref_x)
            if height < FALL_HEIGHT * planned:
                self.fell = True
                self.reason = (f"fell: CoM {height:.3f} m above the ground at t = {t:.3f} s, "
                               f"below {FALL_HEIGHT:.0%} of the planned {planned:.3f} m")
                return True
        return False

    def _maybe_replan(self, t, x, xd, pushed) -> None:
        stance = int(self.stance[0])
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
                "ref": tuple(ref), "com": d.subtree_com[0][[0, 2]].tolist()}
