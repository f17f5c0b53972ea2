"""The ``point`` robot: the plan's model made physical, and its controller.

The model (MJCF built in :func:`build`). A body ``torso`` (a point mass on two slide joints
``rootx``, ``rootz``: it translates in the x-z plane and cannot pitch) carries two telescopic
legs. Leg ``i`` is a hip pivot ``hip{i}`` (a hinge about y at the torso's centre; its upper
part ``leg{i}`` of :data:`UPPER_MASS`) and a slide joint ``knee{i}`` along the leg that moves
the lower part ``shank{i}`` (:data:`FOOT_MASS`) with the foot ``foot{i}`` at its end, a sphere
of radius ``robot.foot_radius`` (or :data:`POINT_FOOT_RADIUS` when that is 0: a point foot).
Both legs together weigh 2 (UPPER_MASS + FOOT_MASS) = 0.2 kg, 0.67 % of the default 30 kg (in
proportion for another ``robot.mass``: :func:`~planner.sim.point_model.part_masses`); the
torso the rest of ``robot.mass * (1 + mass_error)``. Actuators: ``thrust{i}`` pushes along leg
``i`` (a force on ``knee{i}``, positive away from the foot), ``hip{i}`` turns the leg (a torque,
used only while the leg swings). With its hip torque at zero a stance leg is a free pivot and
a massless strut: the engine can push the body only along the line from the foot to the hip,
the plan's model.

The controller (:class:`PointController`): phase-indexed, the CoM held on its path. At each
control the measured CoM x sets the reference's phase clock: the plan is read where the CoM is
(:meth:`~planner.sim.reference.Reference.at_x`), not at the engine's time, and the contact
schedule by x (:meth:`~planner.sim.reference.Reference.planned_support`: a foothold is down
from its touchdown ``x_td`` to its lift-off ``x_lo``). Nothing tracks x in time: a pushed CoM
keeps its new speed; only a new plan's footholds and support switches change it.

Stance legs: the path-holding force law of :mod:`planner.sim.tracking` from the measured state
alone, each leg pushing along itself from its contact point (the foot's centre less its seat)
to the hip, in double support with the plan's load share ``sigma(x)``:

    T_j = m lambda_j |h - p_j|,   lambda_b = (1 - sigma) Lambda,   lambda_f = sigma Lambda,
    Lambda = (G + g'' xd^2 - KP e - KD e') / (L_z - g' L_x),   e = z - g(x)

with ``m`` the planned mass (``robot.mass``), ``(x, z, xd, zd)`` the whole model's CoM and its
velocity (``data.subtree_com[0]``, ``data.subtree_linvel[0]``), ``g`` the plan's CoM path
(sampled every :data:`PATH_STEP`), ``KP = 900 1/s^2``, ``KD = 60 1/s``. A leg pushes only while
its foot is in contact; its hip torque is 0 (a free pivot).

Swing leg: the foot's centre follows the plan's swing path at the plan's time of the measured x
(its velocity scaled by ``xd / xd_plan``, its acceleration by the square), offset to where the
round foot sits on its foothold (:func:`foot_seat`: on a vertex, on the bisector of the pieces'
normals, so that in a valley it touches both) and :data:`LAND_DEPTH` into the ground at the
end; a computed-torque servo of the hip angle and the leg length: the reference joint
accelerations through the engine's mass matrix (``mj_fullM``), PD at :data:`SWING_OMEGA` = 80
rad/s (critically damped, scaled by the joint inertia) and the bias forces (``qfrc_bias``). A
swing the plan leaves too little time for lifts off earlier
(:func:`planner.sim.reference.early_lifts`).

In the engine (``PointController(engine_pd=True)``, not the default): the actuators are
affine, ``force = ctrl - kp q - kd qd`` on the joint's position and velocity, so that each
leg's stiffness and damping act at every 1 ms engine step while the controller runs once per 2
ms tick (:data:`CONTROL_PERIOD_PD`): ``ctrl = cmd + kp q + kd qd`` gives the command exactly
at the control. A swing leg: its servo's gains ``M_ii SWING_OMEGA^2``, ``M_ii 2 SWING_OMEGA``;
a stance leg: the path law's derivative by the leg's length, ``m share KP`` and ``m share KD``
(``share`` its part of the load), its hip 0, its thrust kept >= 0 by the actuator's force
range between controls too. While a free foot is within :data:`FINE_GAP` of the plane of the
foothold it lands on, the controller asks for a control at every engine step (``fine``): a
touchdown switches its leg to stance within the step.

Support switch: as the CoM passes a foothold's ``x_td`` its leg takes the load once its foot is
in contact or within :data:`SWITCH_GAP` = 3 mm of the ground (its thrust waits for the
contact); the old leg keeps the load until then. A foot late for its touchdown keeps
descending at :data:`PROBE_SPEED`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..model.dynamics import G
from .point_model import (FOOT_MASS, LEG_REST, POINT_FOOT_RADIUS, TORSO_RADIUS,  # noqa: F401
                          UPPER_MASS, VERTEX_TOL, build, foot_radius, foot_seat, leg_mass)
from .reference import splice
from .replanning import time_to_apex
from .tracking import KD, KP, double_support_share

#: Sample step of the CoM path's table of (g, g', g'') [m] (its linear interpolation is off
#: by at most g'' h^2 / 8, about 3e-8 m).
PATH_STEP = 5e-4
#: The swing's clock runs at most this many times the plan's pace [-].
MAX_RATE = 3.0
#: Natural frequency of the swing leg's joint servos [rad/s] (critically damped).
SWING_OMEGA = 80.0
#: Speed at which a foot late for its touchdown keeps descending [m/s].
PROBE_SPEED = 0.1
#: The swing foot's path runs this far below the plan's (into the ground at its end) so that
#: the foot is in contact by its planned touchdown [m].
LAND_DEPTH = 0.0005
#: At its planned touchdown a foot this close to the ground takes the load (its leg, a
#: massless strut, closes the gap within a step) [m].
SWITCH_GAP = 0.003
#: The controller's tick when the legs' stiffness and damping act in the engine's actuators
#: (``PointController(engine_pd=True)``) [s]: once per run-loop tick.
CONTROL_PERIOD_PD = 0.002
#: A free foot this close to the foothold it lands on asks for a control at every engine
#: step (``PointController.fine``: its touchdown switches it to a stance leg at once) [m].
FINE_GAP = 0.005
#: The controller's commands (sim.csv's columns after fz, before the push's), in order: thrust
#: [N] along each leg, torque [N m] at each hip.
COMMANDS = ("thrust0", "thrust1", "hip0", "hip1")


class PointController:
    """Phase-indexed, path-holding control of the point robot (module docstring).

    Parameters
    ----------
    plan
        The plan it executes (its spec gives the planned mass and the terrain).
    model
        The engine model of :func:`build`.
    reference
        The :class:`~planner.sim.reference.Reference` of the plan.
    """

    name = "point path-holding, phase-indexed"

    def __init__(self, plan, model, reference, kp: float = KP, kd: float = KD,
                 engine_pd: bool = False) -> None:
        self.plan, self.reference = plan, reference
        #: True: the legs' stiffness and damping in the engine's affine actuators, the
        #: controller once per 2 ms tick (module docstring; measured, not the default: the
        #: 36-step rough walk at double support 0 drifts 2 % off its apex speed); False (the
        #: default): at every engine step, forces only.
        self.engine_pd = bool(engine_pd)
        self.control_period = CONTROL_PERIOD_PD if self.engine_pd else None
        self._biasprm = model.actuator_biasprm
        self._gains = [0.0] * 8      # per command: stiffness, damping (COMMANDS' order)
        self._limited = model.actuator_forcelimited
        #: Whether the run loop should call :meth:`control` at every engine step until the next
        #: tick (a touchdown may come within it); set at each control.
        self.fine = False
        self._share = {}             # leg -> its share of the stance load at the last control
        if self.engine_pd:
            for i in (0, 1):
                model.actuator_forcerange[model.actuator(f"thrust{i}").id] = (0.0, 1e9)
        self.mass = float(plan.problem.robot.mass)
        self.terrain = plan.problem.terrain
        self.kp, self.kd = float(kp), float(kd)
        self.radius = foot_radius(plan)
        self.torso = model.body("torso").id
        self.foot_geom = [model.geom(f"foot{i}").id for i in (0, 1)]
        self.foot_body = [model.body(f"shank{i}").id for i in (0, 1)]
        self.hip_dof = [model.joint(f"hip{i}").dofadr[0] for i in (0, 1)]
        self.knee_dof = [model.joint(f"knee{i}").dofadr[0] for i in (0, 1)]
        self.hip_q = [model.joint(f"hip{i}").qposadr[0] for i in (0, 1)]
        self.knee_q = [model.joint(f"knee{i}").qposadr[0] for i in (0, 1)]
        self.root_q = [model.joint("rootx").qposadr[0], model.joint("rootz").qposadr[0]]
        self.root_dof = [model.joint("rootx").dofadr[0], model.joint("rootz").dofadr[0]]
        self._normals = {}
        self._mass_matrix = np.zeros((model.nv, model.nv))
        self._cmd = [0.0, 0.0, 0.0, 0.0]      # thrust0, thrust1, hip0, hip1 (COMMANDS)
        self._blends, self._supports = {}, {}
        self._data, self._views = None, None
        order = [model.actuator(n).id for n in COMMANDS]
        self._act_order = None if order == list(range(model.nu)) else order
        self._x_touch = reference.x_touch.tolist()
        self.support = (0,)
        self.path = plan.path
        self._path_table = None
        self.state = (0.0, 0.0, 0.0)   # t, x, xd at the last control

    # -- geometry -------------------------------------------------------------------------
    def _seat(self, k: int) -> tuple[float, float, float, float, float]:
        """``(fx, fz, nx, nz, d)``: foothold ``k`` (the last one for ``k`` past the end) and
        its :func:`foot_seat` (cached, as Python floats)."""
        seat = self._normals.get(k)
        if seat is None:
            feet = self.reference.footholds
            fx, fz = feet[min(k, len(feet) - 1)].tolist()
            seat = self._normals[k] = (fx, fz) + foot_seat(self.terrain, fx, self.radius)
        return seat

    def _foot_normal(self, k: int) -> tuple[float, float]:
        return self._seat(k)[2:4]

    def _blend(self, k: int) -> tuple:
        """The seats a swing onto foothold ``k`` blends (lift-off foothold's, landing one's)
        and their x (cached)."""
        out = self._blends.get(k)
        if out is None:
            n = len(self.reference.footholds)
            a, b = self._seat(max(k - 2, 0)), self._seat(min(k, n - 1))
            out = self._blends[k] = (a[2], a[3], a[4], b[2], b[3], b[4], a[0], b[0])
        return out

    def _swing_target(self, ref) -> tuple[float, float, float, float]:
        """Foot centre target (x, z) and velocity of the swing reference: the swing path
        offset towards the foot's seat, blended from the lift-off foothold's to the landing
        one's, LAND_DEPTH into the ground at the end."""
        (px, pz), (vx, vz) = ref.swing_pos, ref.swing_vel
        return self._swing_point(ref.swing_to, px, pz) + (vx, vz)

    def _swing_point(self, k: int, px: float, pz: float) -> tuple[float, float]:
        """The foot centre's target for the swing path's point ``(px, pz)`` onto ``k``."""
        nax, naz, nad, nbx, nbz, nbd, xa, xb = self._blend(k)
        c = 0.0 if xb <= xa else min(max((px - xa) / (xb - xa), 0.0), 1.0)
        nx, nz = (1 - c) * nax + c * nbx, (1 - c) * naz + c * nbz
        norm = math.hypot(nx, nz)
        r = (1 - c) * nad + c * nbd - LAND_DEPTH
        return px + r * nx / norm, pz + r * nz / norm

    def _stance_target(self, k: int, depth: float = 0.0) -> tuple[float, float]:
        fx, fz, nx, nz, d = self._seat(k)
        return fx + (d - depth) * nx, fz + (d - depth) * nz

    @staticmethod
    def _leg_joints(hip, foot) -> tuple[float, float]:
        """Hip angle [rad] and knee extension [m] that put the foot centre at ``foot``."""
        rx, rz = foot[0] - hip[0], foot[1] - hip[1]
        return math.atan2(-rx, -rz), math.hypot(rx, rz) - LEG_REST

    # -- the protocol -----------------------------------------------------------------------
    def reset(self, model, data) -> None:
        """The plan's initial state: the CoM at the plan's start with its velocity, leg 0 on F0
        at rest, leg 1 on its swing towards F1 at the swing's velocity."""
        ref = self.reference.at_time(self.reference.start)
        mujoco.mj_resetData(model, data)
        self.support = (ref.stance,)
        target = np.array([ref.x, ref.z])
        hip = target.copy()
        for _ in range(4):    # the legs' mass moves the CoM off the hip: iterate
            self._place(model, data, hip, ref)
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            com = data.subtree_com[0][[0, 2]]
            hip += target - com
        self._place(model, data, hip, ref)
        vel = np.array([ref.xd, ref.zd])
        hip_v = vel.copy()
        for _ in range(4):
            self._place_velocity(model, data, hip_v, ref)
            mujoco.mj_forward(model, data)
            mujoco.mj_subtreeVel(model, data)
            hip_v += vel - data.subtree_linvel[0][[0, 2]]
        self._place_velocity(model, data, hip_v, ref)
        mujoco.mj_forward(model, data)

    def _feet_targets(self, ref, hip):
        stance_leg = ref.stance % 2
        out = {stance_leg: (self._stance_target(ref.stance), (0.0, 0.0))}
        for k in self.reference.planned_support(ref.x):
            out[k % 2] = (self._stance_target(k), (0.0, 0.0))
        if len(out) == 2:
            return out
        if ref.swing_leg >= 0:
            x, z, vx, vz = self._swing_target(ref)
            out[ref.swing_leg] = ((x, z), (vx, vz))
        elif ref.stance2 >= 0:
            out[ref.stance2 % 2] = (self._stance_target(ref.stance2), (0.0, 0.0))
        else:
            out.setdefault(1 - stance_leg, ((hip[0], hip[1] - 0.8), (0.0, 0.0)))
        return out

    def _place(self, model, data, hip, ref) -> None:
        data.qpos[self.root_q[0]], data.qpos[self.root_q[1]] = hip
        for leg, (foot, _v) in self._feet_targets(ref, hip).items():
            q_hip, q_knee = self._leg_joints(hip, foot)
            data.qpos[self.hip_q[leg]], data.qpos[self.knee_q[leg]] = q_hip, q_knee

    def _place_velocity(self, model, data, hip_v, ref) -> None:
        data.qvel[:] = 0.0
        data.qvel[self.root_dof[0]], data.qvel[self.root_dof[1]] = hip_v
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        hip = data.xpos[self.torso][[0, 2]]
        for leg, (_foot, fv) in self._feet_targets(ref, hip).items():
            jac = self._foot_jacobian(model, data, leg)
            dofs = [self.hip_dof[leg], self.knee_dof[leg]]
            rel = np.array(fv) - jac[:, self.root_dof] @ np.asarray(hip_v)
            data.qvel[dofs] = np.linalg.solve(jac[:, dofs], rel)

    def _foot_jacobian(self, model, data, leg) -> np.ndarray:
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jac(model, data, jacp, None, data.geom_xpos[self.foot_geom[leg]],
                      self.foot_body[leg])
        return jacp[[0, 2]]

    def _down(self, data, touch, k: int) -> bool:
        """Whether the foot due on foothold ``k`` can take the load: in contact, or within
        SWITCH_GAP of the ground along its normal."""
        leg = k % 2
        if touch[leg]:
            return True
        if SWITCH_GAP <= 0.0:
            return False
        foot_x, _, foot_z = data.geom_xpos[self.foot_geom[leg]].tolist()
        fx, fz, nx, nz, seat = self._seat(k)
        gap = (foot_x - fx) * nx + (foot_z - fz) * nz - seat
        return gap <= SWITCH_GAP

    def _bind(self, data) -> None:
        """The engine arrays a control reads and writes (views, fixed for ``data``)."""
        self._data = data
        self._views = (data.subtree_com[0], data.subtree_linvel[0], data.xpos[self.torso],
                       data.geom_xpos, data.qpos, data.qvel, data.qfrc_bias, data.ctrl)

    def control(self, model, data) -> None:
        if data is not self._data:
            self._bind(data)
        com, vel, torso, geom_xpos, qpos, qvel, bias, ctrl = self._views
        t = data.time
        mujoco.mj_subtreeVel(model, data)
        x, _, z = com.tolist()
        xd, _, zd = vel.tolist()
        reference = self.reference
        # the plan where the CoM is (phase-indexed): the clock set to x, the plan read there
        motion = reference.motion_at(reference.follow(t, x))
        self.state = (t, x, xd)
        foot0, foot1 = self.foot_geom
        touch0 = touch1 = False
        if data.ncon:
            # the engine lists a pair only when it touches (margin 0: dist <= 0)
            for g1, g2 in data.contact.geom.tolist():
                if g1 == foot0 or g2 == foot0:
                    touch0 = True
                if g1 == foot1 or g2 == foot1:
                    touch1 = True
        touch = (touch0, touch1)
        planned = reference.planned_support(x)
        if len(planned) == 1:
            k = planned[0]
            support = planned if touch[k % 2] or self._down(data, touch, k) else ()
        else:
            support = tuple(k for k in planned if touch[k % 2] or self._down(data, touch, k))
        if not support:          # the new foot late: the one down before keeps the load
            support = (max(self.support),)
        self.support = support
        hx, _, hz = torso.tolist()
        thrusts = self._stance_thrusts(geom_xpos, support, x, z, xd, zd, hx, hz)
        # the plan's pace at x: the swing's clock runs at xd / xd_plan
        ref_xd = motion[0]
        rate = xd / ref_xd if ref_xd > 1e-6 else 1.0
        rate = min(max(rate, 0.0), MAX_RATE)
        cmd = self._cmd
        rows = None
        fine = False
        for leg in (0, 1):
            if leg in thrusts and touch[leg]:
                cmd[leg], cmd[2 + leg] = thrusts[leg], 0.0
                continue
            if rows is None:
                mm = self._mass_matrix
                mujoco.mj_fullM(model, data, mm)
                rows = (mm.tolist(), qpos.tolist(), qvel.tolist(), bias.tolist())
            cmd[leg], cmd[2 + leg] = self._swing(leg, motion, x, xd, hx, hz, rate, planned, rows)
            if self.engine_pd and not fine:
                fine = self._near_ground(geom_xpos, leg, motion, planned)
        self.fine = fine
        if self.engine_pd:
            self._engine_pd(model, thrusts, touch, rows, qpos, qvel, cmd)
            return
        if self._act_order is None:
            ctrl[:] = cmd
        else:
            ctrl[self._act_order] = cmd

    def _near_ground(self, geom_xpos, leg, motion, planned) -> bool:
        """Whether the free leg's foot is within :data:`FINE_GAP` of the foothold it lands
        on (its touchdown may come before the next control)."""
        k = -1
        for j in planned:
            if j % 2 == leg:
                k = j
                break
        if k < 0:
            if motion[3] != leg:
                return False
            k = motion[4]
        foot_x, _, foot_z = geom_xpos[self.foot_geom[leg]].tolist()
        fx, fz, nx, nz, seat = self._seat(k)
        return (foot_x - fx) * nx + (foot_z - fz) * nz - seat <= FINE_GAP

    def _engine_pd(self, model, thrusts, touch, rows, qpos, qvel, cmd) -> None:
        """The commands as the engine's affine actuators ``force = ctrl - kp q - kd qd``:
        the stiffness and damping of each leg's joints act at every engine step, the force
        at this control is ``cmd`` exactly. A stance leg: the path law's feedback along the
        leg, ``kp = m share KP``, ``kd = m share KD`` (the thrust's derivative by the leg's
        length at the hip, its share ``1 - sigma`` or ``sigma`` of the load); a swing leg:
        its servo's, ``M_ii SWING_OMEGA^2`` and ``M_ii 2 SWING_OMEGA``."""
        gains = self._gains
        share = self._share
        ww, w2 = SWING_OMEGA * SWING_OMEGA, 2 * SWING_OMEGA
        for leg in (0, 1):
            kn, h = self.knee_dof[leg], self.hip_dof[leg]
            if leg in thrusts and touch[leg]:
                s = self.mass * share.get(leg, 1.0)
                gains[2 * leg], gains[2 * leg + 1] = s * self.kp, s * self.kd
                gains[4 + 2 * leg] = gains[5 + 2 * leg] = 0.0
            else:
                mm = rows[0]
                gains[2 * leg], gains[2 * leg + 1] = mm[kn][kn] * ww, mm[kn][kn] * w2
                gains[4 + 2 * leg], gains[5 + 2 * leg] = mm[h][h] * ww, mm[h][h] * w2
        if rows is not None:
            qpos, qvel = rows[1], rows[2]
        else:
            qpos, qvel = qpos.tolist(), qvel.tolist()
        qs = (qpos[self.knee_q[0]], qpos[self.knee_q[1]], qpos[self.hip_q[0]],
              qpos[self.hip_q[1]])
        vs = (qvel[self.knee_dof[0]], qvel[self.knee_dof[1]], qvel[self.hip_dof[0]],
              qvel[self.hip_dof[1]])
        kps, kds = gains[0::2], gains[1::2]
        values = [c + kp * q + kd * v for c, kp, kd, q, v in zip(cmd, kps, kds, qs, vs)]
        # a stance leg only pushes (T >= 0), at every engine step too: its force range
        limits = [1 if (i in thrusts and touch[i]) else 0 for i in (0, 1)]
        bias, ctrl, limited = self._biasprm, self._views[7], self._limited
        order = self._act_order
        if order is None:
            bias[:, 1:3] = [(-kp, -kd) for kp, kd in zip(kps, kds)]
            ctrl[:] = values
            limited[:2] = limits
        else:
            for i, a in enumerate(order):
                bias[a, 1], bias[a, 2] = -kps[i], -kds[i]
                ctrl[a] = values[i]
                if i < 2:
                    limited[a] = limits[i]

    def _table(self) -> tuple:
        """``(x0, spacing, count, (g, g', g''))``: the CoM path sampled every
        :data:`PATH_STEP` (one vectorised evaluation, made on first use)."""
        if self._path_table is None:
            lo, hi = float(self.path.x_breaks[0]), float(self.path.x_breaks[-1])
            xs = np.linspace(lo, hi, max(2, int(math.ceil((hi - lo) / PATH_STEP)) + 1))
            vals = [np.asarray(v, float).ravel().tolist() for v in self.path.derivatives(xs)]
            self._path_table = (lo, (hi - lo) / (len(xs) - 1), len(xs), vals)
        return self._path_table

    def _path_at(self, x: float) -> tuple[float, float, float]:
        """``(g, g', g'')`` of the CoM path at ``x``: linear between the samples of
        :meth:`_table`."""
        lo, h, n, (g, dg, d2g) = self._table()
        u = (x - lo) / h
        i = min(max(int(u), 0), n - 2)
        a = min(max(u - i, 0.0), 1.0)
        j = i + 1
        return (g[i] + a * (g[j] - g[i]), dg[i] + a * (dg[j] - dg[i]),
                d2g[i] + a * (d2g[j] - d2g[i]))

    def _support_terms(self, support) -> tuple:
        """Per stance foothold of ``support``: its leg's foot geom and the foot's seat offset
        ``(d nx, d nz)``; and the double support's ``(x_td, x_lo)`` (None in single support)
        (cached)."""
        out = self._supports.get(support)
        if out is None:
            feet = []
            for k in support:
                _fx, _fz, nx, nz, d = self._seat(k)
                feet.append((self.foot_geom[k % 2], d * nx, d * nz))
            span = None
            if len(support) == 2:
                back = support[0]
                span = (float(self.reference.x_touch_plan[back + 1]),
                        float(self.reference.x_lift_plan[back]))
            out = self._supports[support] = (tuple(feet), span)
        return out

    def _stance_thrusts(self, geom_xpos, support, x, z, xd, zd, hx, hz) -> dict[int, float]:
        """Thrust [N] of each stance leg: the path-holding force law of
        :func:`planner.sim.tracking.path_force` and :func:`~planner.sim.tracking.leg_thrusts`
        (the same operations, in scalars), the double support's load share by x."""
        lo, h, n, (gs, dgs, d2gs) = self._path_table or self._table()   # _path_at(x) inline
        u = (x - lo) / h
        i = min(max(int(u), 0), n - 2)
        a = min(max(u - i, 0.0), 1.0)
        j = i + 1
        g, dg, d2g = (gs[i] + a * (gs[j] - gs[i]), dgs[i] + a * (dgs[j] - dgs[i]),
                      d2gs[i] + a * (d2gs[j] - d2gs[i]))
        terms = self._supports.get(support)
        feet, span = self._support_terms(support) if terms is None else terms
        need = G + d2g * xd * xd - self.kp * (z - g) - self.kd * (zd - dg * xd)
        mass = self.mass
        if span is None:
            geom, dnx, dnz = feet[0]
            cx, _, cz = geom_xpos[geom].tolist()
            lx, lz = hx - (cx - dnx), hz - (cz - dnz)
            den = lz - dg * lx
            lam = need / den if den > 1e-9 else 0.0
            self._share = {}
            return {support[0] % 2: mass * max(0.0, lam) * math.hypot(lx, lz)}
        sigma = double_support_share(x, span[0], span[1], self.reference.profile)
        (gb, bnx, bnz), (gf, fnx, fnz) = feet
        bx, _, bz = geom_xpos[gb].tolist()
        fx, _, fz = geom_xpos[gf].tolist()
        bx, bz = hx - (bx - bnx), hz - (bz - bnz)
        fx, fz = hx - (fx - fnx), hz - (fz - fnz)
        sb = 1.0 - sigma
        lx = sb * bx + sigma * fx
        lz = sb * bz + sigma * fz
        den = lz - dg * lx
        lam = need / den if den > 1e-9 else 0.0
        self._share = {support[0] % 2: sb, support[1] % 2: sigma}
        return {support[0] % 2: mass * max(0.0, sb * lam) * math.hypot(bx, bz),
                support[1] % 2: mass * max(0.0, sigma * lam) * math.hypot(fx, fz)}

    def _swing(self, leg, motion, x, xd, hx, hz, rate, planned, rows) -> tuple[float, float]:
        """Computed-torque servo of the free leg's joints towards its reference foot point:
        the joint accelerations of the reference motion (hip on the CoM reference, foot on
        the swing path, both at the plan's pace ``rate`` at x) through the engine's mass
        matrix, plus PD at SWING_OMEGA, plus the bias forces. ``motion`` is
        :meth:`~planner.sim.reference.Reference.motion_at`'s, ``rows`` the mass matrix,
        qpos, qvel and the bias forces as lists; returns the thrust and hip torque."""
        _xd, ref_xdd, ref_zdd, swing_leg, swing_to, px, pz, vx, vz, ax, az = motion
        due = [k for k in planned if k % 2 == leg]
        if swing_leg == leg and not due:
            blend = self._blends.get(swing_to)       # self._swing_point, inline
            nax, naz, nad, nbx, nbz, nbd, xa, xb = (self._blend(swing_to) if blend is None
                                                    else blend)
            c = 0.0 if xb <= xa else min(max((px - xa) / (xb - xa), 0.0), 1.0)
            nx, nz = (1 - c) * nax + c * nbx, (1 - c) * naz + c * nbz
            norm = math.hypot(nx, nz)
            r = (1 - c) * nad + c * nbd - LAND_DEPTH
            fx, fz = px + r * nx / norm, pz + r * nz / norm
            vx, vz = rate * vx, rate * vz
            if not (math.isfinite(ax) and math.isfinite(az)):
                ax = az = 0.0
            ax, az = rate * rate * ax, rate * rate * az
        else:
            ax = az = 0.0
            if due:
                # due on the ground but not yet in contact: keep descending onto the foothold
                k = due[0]
                past = x - self._x_touch[k]
                late = max(0.0, past / xd) if xd > 1e-6 and math.isfinite(past) else 0.0
                fx, fz = self._stance_target(k, PROBE_SPEED * late)
                nx, nz = self._foot_normal(k)
                vx, vz = -PROBE_SPEED * nx, -PROBE_SPEED * nz
            else:
                fx, fz, vx, vz = hx, hz - 0.8, 0.0, 0.0
        mm, qpos, qvel, bias = rows
        rx, rz = fx - hx, fz - hz                     # self._leg_joints, inline
        q_hip, q_knee = math.atan2(-rx, -rz), math.hypot(rx, rz) - LEG_REST
        # the reference joint rates and accelerations of the foot relative to the hip
        # (foot at -l (sin q, cos q) from the hip, l = LEG_REST + knee)
        s, c = math.sin(q_hip), math.cos(q_hip)
        length = LEG_REST + q_knee
        root0, root1 = self.root_dof
        rvx, rvz = vx - qvel[root0], vz - qvel[root1]
        cxdd, czdd = rate * rate * ref_xdd, rate * rate * ref_zdd
        rax, raz = ax - cxdd, az - czdd
        ld = -(rvx * s + rvz * c)
        qd_hip = -(rvx * c - rvz * s) / length
        qd_knee = ld
        qdd_knee = length * qd_hip * qd_hip - (rax * s + raz * c)
        qdd_hip = -((rax * c - raz * s) + 2.0 * ld * qd_hip) / length
        h, kn = self.hip_dof[leg], self.knee_dof[leg]
        ww, w2 = SWING_OMEGA * SWING_OMEGA, 2 * SWING_OMEGA
        err = q_hip - qpos[self.hip_q[leg]]
        err = (err + math.pi) % (2 * math.pi) - math.pi
        row = mm[h]
        torque = (row[h] * qdd_hip + row[kn] * qdd_knee + row[root0] * cxdd + row[root1] * czdd
                  + row[h] * (ww * err + w2 * (qd_hip - qvel[h])) + bias[h])
        err = q_knee - qpos[self.knee_q[leg]]
        row = mm[kn]
        thrust = (row[h] * qdd_hip + row[kn] * qdd_knee + row[root0] * cxdd + row[root1] * czdd
                  + row[kn] * (ww * err + w2 * (qd_knee - qvel[kn])) + bias[kn])
        return thrust, torque

    def commands(self) -> dict[str, float]:
        """``thrust0, thrust1`` [N] along the legs and ``hip0, hip1`` [N m] at the hips."""
        return dict(zip(COMMANDS, self._cmd))

    def command_values(self) -> list[float]:
        """:meth:`commands`' values in its order (:data:`COMMANDS`), a new list."""
        return self._cmd[:]

    def set_plan(self, plan, from_foothold: int) -> None:
        """Follow ``plan`` from foothold ``from_foothold`` on: the reference is spliced where
        the CoM is (:func:`planner.sim.reference.splice` in the reference's own time), the new
        plan's apex over that foothold placed by the phase curve through the last measured
        state (:func:`planner.sim.replanning.time_to_apex`)."""
        t, x, xd = self.state
        tau = time_to_apex(plan.path, self.reference.footholds[from_foothold], x, xd)
        self.reference = splice(self.reference, plan, from_foothold, t, tau)
        self.plan = plan
        self._normals, self._blends, self._supports = {}, {}, {}
        self._x_touch = self.reference.x_touch.tolist()
