"""The walker's controller: a whole-body QP at every control tick (docs/walker.md).

At each tick the controller copies the engine's state (qpos, qvel) into its own model of the
walker, built with the *planned* mass (a mass error stays a real mismatch), and reads from it
the mass matrix (``mj_fullM``), the bias forces (``qfrc_bias``), the contact and swing-foot
Jacobians (``mj_jac``, ``mj_jacDot``) and the CoM (``subtree_com``, ``mj_jacSubtreeCom``). The
contacts themselves are the engine's: a swing foot switches to support when the engine reports
it touching the ground near its planned touchdown (never on the clock alone), and a support
foot lifts off on the plan's clock only once the other foot carries.

The QP (:mod:`planner.sim.wbc`) is over the joint accelerations and the support feet's contact
forces. Constraints: the three unactuated rows of ``M qdd + h = S^T tau + J_c^T f`` (the torques
are eliminated: ``tau = S (M qdd + h - J_c^T f)``), the support contacts rolling without
sliding (``J_c qdd + Jdot_c qd = -k v_c``), linearised friction cones and ``|tau| <= tau_max``.
Tasks: the total contact force ``m (a_ref + K_p e + K_d e' - g)`` (the CoM acceleration of the
plan plus PD feedback), the trunk pitch held at 0 (strong in double support), the swing foot's
centre on the plan's swing path (acceleration plus PD), in double support each foot's share of
the force as planned, and a weak joint-velocity damping and posture term. With a QP period
longer than the run loop's tick (``Gains.control_period``), the ticks between two QPs refresh
the torques from the last QP's accelerations and forces at the current state
(``Gains.refresh``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ..model.dynamics import G
from .walker_model import ACTUATED, build_walker, dims_for, pose
from .replanning import time_to_apex
from .walker_reference import WalkerReference, splice_walker
from .wbc import DEFAULT_SOLVER, FALLBACK_SOLVER, TickQP, solve_qp

#: Contact normal force [N] above which a foot counts as touching down.
TOUCH_FORCE = 5.0
#: A swing foot may touch down this long [s] before its planned touchdown at the earliest.
EARLY_TOUCH = 0.06
#: [s] double support the reference inserts at each transition of a plan without one.
DEFAULT_DOUBLE_SUPPORT = 0.08
#: Speed [m/s] at which a late foot keeps descending past its planned touchdown.
LATE_DESCENT = 0.3
#: The walker's replan trigger [-] (:attr:`planner.sim.robots.RobotSpec.replan_threshold`):
#: its apex velocity predicted at the check in nominal runs is up to 3.5 % off the plan's with
#: the instant switch and up to 5.5 % with 0.1 s of double support (at the first stance; the
#: CoM velocity tracking error of a point foot, +-4-8 cm/s over a step, docs/walker.md), so
#: the point robot's 2 % would replan every step of a nominal walk, and 5 % the first.
REPLAN_THRESHOLD = 0.07
#: :meth:`WalkerController._touching` when no foot touches.
_NO_TOUCH = ((False, None, None), (False, None, None))


@dataclass(frozen=True)
class Gains:
    """Feedback gains [1/s^2, 1/s] and task weights [-] of the walker's QP (docs/walker.md)."""

    com_kp: float = 100.0
    com_kd: float = 20.0
    pitch_kp: float = 200.0
    pitch_kd: float = 30.0
    swing_kp: float = 900.0
    swing_kd: float = 60.0
    contact_kv: float = 20.0          # contact velocity damping [1/s]
    w_com: float = 10.0
    w_pitch_single: float = 0.3
    w_pitch_double: float = 3.0
    w_swing: float = 1.0
    w_share: float = 1.0
    w_posture: float = 0.02
    posture_kd: float = 10.0
    knee_rest: float = 0.6            # [rad] the swing knee's posture target
    friction_safety: float = 0.8      # the QP's friction cone is this share of robot.friction
    torque_safety: float = 0.95       # and its torque limits this share of the motors'
    min_load: float = 0.02            # a support foot presses with at least this share of mg
    control_period: float = 0.002     # [s] one QP per period; the torques are held between
    refresh: bool = True              # or refreshed from the QP's solution at every tick


@dataclass
class TickStats:
    """Per-tick numbers the tests and the benchmark read."""

    qp_seconds: list = field(default_factory=list)
    residuals: list = field(default_factory=list)
    failures: int = 0
    touchdowns: list = field(default_factory=list)    # (leg, time [s], planned touchdown [s])


def _normal(terrain, x: float) -> np.ndarray:
    s = float(terrain.slope(x))
    return np.array([-s, 1.0]) / math.hypot(1.0, s)


def rest_offset(terrain, x: float, radius: float) -> np.ndarray:
    """Where a round foot of ``radius`` [m] resting at the terrain point of ``x`` [m] has its
    centre, relative to that point [m]: ``radius`` along the normal on a piece; at a vertex
    along the bisector of the two pieces' normals, ``radius / cos(d/2)`` far in a hollow
    (``d`` the turn of the slope there: the foot touches both pieces) and ``radius`` on a
    crest (it touches the vertex)."""
    h = 1e-7
    left, right = _normal(terrain, x - h), _normal(terrain, x + h)
    if float(left @ right) > 1.0 - 1e-12:
        return radius * _normal(terrain, x)
    mid = left + right
    mid /= np.linalg.norm(mid)
    hollow = float(terrain.slope(x + h)) > float(terrain.slope(x - h))
    return mid * (radius / float(mid @ left) if hollow else radius)


class WalkerController:
    """Whole-body QP controller of the walker (module docstring); meets the run loop's
    Controller protocol (``reset``, ``control``, ``commands``, ``set_plan``).

    Parameters
    ----------
    plan
        The :class:`~planner.results.plan.Plan` to follow.
    model
        The engine's model (only its names are read; the dynamics come from the controller's
        own model of the planned robot).
    reference
        Unused beyond the protocol: the controller reads the plan through its own
        :class:`~planner.sim.walker_reference.WalkerReference`.
    double_support
        [s] double support inserted at each transition of a plan without one (0: none).
    solver
        qpsolvers backend name.
    """

    name = "walker"

    def __init__(self, plan, model=None, reference=None, *,
                 double_support: float = DEFAULT_DOUBLE_SUPPORT,
                 solver: str = DEFAULT_SOLVER, gains: Gains = Gains()):

        self.plan, self.gains, self.solver = plan, gains, solver
        self.dims = dims_for(plan, 0.0)
        self.own = build_walker(self.dims)
        self.own_data = mujoco.MjData(self.own)
        self.terrain = plan.problem.terrain
        friction = plan.problem.robot.friction
        self.mu = gains.friction_safety * (float(friction) if friction is not None else 1.0)
        self.tau_max = gains.torque_safety * self.dims.torque_limits
        self.min_normal = gains.min_load * self.dims.mass * G     # [N] on a support foot
        self.double_support = double_support
        self.ref = WalkerReference(plan, double_support)
        self.stats = TickStats()
        nv = self.own.nv
        self._M = np.zeros((nv, nv))
        self._Dt = [np.zeros((nv + 2 * nl, nv)) for nl in (0, 1, 2)]
        self._jac_buf = np.zeros((3, nv))
        self._jj = np.zeros((6, nv))       # a point's Jacobian (rows x, y, z) and its rate
        self._lim = self.dims.torque_limits
        self._neg_lim = -self._lim
        self._point_buf = np.zeros(3)
        self._layouts = {}
        self._rest_cache = {}
        self._last_legs = None
        self._shank = [self.own.body(f"shank{i}").id for i in (0, 1)]
        self._site = [self.own.site(f"foot{i}").id for i in (0, 1)]
        self._dof = [int(self.own.joint(n).dofadr[0]) for n in ACTUATED]
        self._S = np.zeros((len(ACTUATED), self.own.nv))      # selects the actuated dofs
        self._S[np.arange(len(ACTUATED)), self._dof] = 1.0
        if self._dof != list(range(3, self.own.nv)):     # the QP's row blocks assume it
            raise ValueError(f"walker model: actuated dofs {self._dof}, expected 3..6 after "
                             f"the root's x, z, pitch")
        self._last = None
        self._ctrl = np.zeros(len(ACTUATED))
        self._t_last = -math.inf
        self._foot_geoms = None
        self._force = np.zeros(6)
        self.trunk_pitch_max = 0.0      # [rad] the largest |trunk pitch| seen (sim.json)
        self.state = (0.0, 0.0, 0.0)    # t, x, xd of the whole model's CoM at the last control

    @property
    def control_period(self) -> float:
        """[s] one QP per tick (the run loop calls :meth:`control` once a tick)."""
        return self.gains.control_period

    # -- the protocol -----------------------------------------------------------------------
    def reset(self, model, data) -> None:
        """Stand on F0 with the CoM at the plan's start state, leg 1 in the air (or on F1
        when the reference starts on both feet), zero trunk pitch; prepare the contact
        bookkeeping."""

        target = self.ref.at(0.0)
        r = self.dims.foot_radius
        f0 = self.ref.footholds[0]
        centre0 = f0 + rest_offset(self.terrain, float(f0[0]), r)
        if self.ref.start_on_both:
            f1 = self.ref.footholds[1]
            centre1 = f1 + rest_offset(self.terrain, float(f1[0]), r)
        else:
            centre1 = target.swing[0] + np.array([0.0, r])
        data.qpos[:] = pose(target.com, [centre0, centre1], self.dims)
        data.qvel[:] = self._velocities(data.qpos, target.com_vel, centre0)
        mujoco.mj_forward(model, data)
        self.support = [True, self.ref.start_on_both]
        self.foothold = [0, 1]
        self._t_last = -math.inf
        self._foot_geoms = [model.geom(f"foot{i}").id for i in (0, 1)]
        self.stats = TickStats()
        self.trunk_pitch_max = 0.0

    def _velocities(self, qpos, com_vel, contact_centre) -> np.ndarray:
        """qvel with the CoM at ``com_vel``, no pitch rate, foot 0 rolling on the ground at
        rest and foot 1 still in the air."""

        m, d = self.own, self.own_data
        d.qpos[:] = qpos
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        rows = [self._com_jac(), np.eye(m.nv)[2:3],
                self._point_jac(0, contact_centre - np.array([0.0, self.dims.foot_radius])),
                self._point_jac(1, d.site_xpos[self._site[1]][[0, 2]])]
        A = np.vstack(rows)
        b = np.concatenate([com_vel, [0.0], np.zeros(4)])
        return np.linalg.solve(A, b)

    def commands(self) -> dict[str, float]:
        """The last commanded joint torques [N m] (``tau_hip0`` ...)."""
        return {f"tau_{n}": float(v) for n, v in zip(ACTUATED, self._ctrl)}

    def set_plan(self, plan, from_foothold: int) -> None:
        """Follow ``plan`` (replanned from foothold ``from_foothold``) from the next swing:
        its reference is spliced into the run's at the last control time, the new plan's apex
        over that foothold placed by the phase curve through the last measured state
        (:func:`planner.sim.replanning.time_to_apex`), as the point robot does; the swing in
        the air is retargeted to the new foothold without a jump
        (:func:`~planner.sim.walker_reference.splice_walker`)."""
        t, x, xd = self.state
        tau = time_to_apex(plan.path, self.ref.footholds[from_foothold], x, xd)
        self.ref = splice_walker(self.ref, plan, from_foothold, t, tau)
        self.plan = plan

    # -- the engine's contacts --------------------------------------------------------------
    def _touching(self, model, data):
        """Per foot: whether it pushes on the ground more than :data:`TOUCH_FORCE`, the mean
        contact point (x, z) [m] and the mean contact normal (x, z), unit (None, None: no
        contact)."""

        ncon = data.ncon
        if not ncon:
            return _NO_TOUCH
        force = self._force
        f0, f1 = self._foot_geoms
        con = data.contact
        out = None
        pos, frame = None, None
        for i, (g1, g2) in enumerate(con.geom.tolist()):
            if g1 == f0 or g2 == f0:
                leg, sign = 0, (1.0 if g2 == f0 else -1.0)
            elif g1 == f1 or g2 == f1:
                leg, sign = 1, (1.0 if g2 == f1 else -1.0)
            else:
                continue
            if out is None:
                out = [[0.0, 0.0, 0.0, 0.0, 0.0, 0], [0.0, 0.0, 0.0, 0.0, 0.0, 0]]
                pos, frame = con.pos.tolist(), con.frame.tolist()
            mujoco.mj_contactForce(model, data, i, force)
            o = out[leg]
            p, fr = pos[i], frame[i]
            o[0] += float(force[0])
            o[1] += p[0]
            o[2] += p[2]
            o[3] += sign * fr[0]
            o[4] += sign * fr[2]
            o[5] += 1
        if out is None:
            return _NO_TOUCH
        res = []
        for fn, px, pz, nx, nz, count in out:
            if count:
                norm = math.hypot(nx, nz)
                res.append((fn > TOUCH_FORCE, (px / count, pz / count),
                            (nx / norm, nz / norm)))
            else:
                res.append((False, None, None))
        return res

    # -- Jacobians of the controller's model ------------------------------------------------
    def _com_jac(self) -> np.ndarray:

        jac = np.zeros((3, self.own.nv))
        mujoco.mj_jacSubtreeCom(self.own, self.own_data, jac, 0)
        return jac[[0, 2]]

    def _point_jac(self, leg: int, point, dot: bool = False) -> np.ndarray:
        jacp, p = self._jac_buf, self._point_buf
        p[0], p[2] = point[0], point[1]
        fn = mujoco.mj_jacDot if dot else mujoco.mj_jac
        fn(self.own, self.own_data, jacp, None, p, self._shank[leg])
        return jacp[0::2].copy()

    # -- one tick ---------------------------------------------------------------------------
    def _layout(self, legs: tuple, swings: tuple, shares: tuple) -> TickQP:
        """The preallocated QP of one configuration (support legs, swing legs, legs with a
        load-share row), its constant rows written once: the CoM rows on the contact forces,
        the pitch row, the share rows, the posture rows and the cones' bounds."""
        key = (legs, swings, shares)
        qp = self._layouts.get(key)
        if qp is not None:
            return qp
        gn, nv, mass = self.gains, self.own.nv, self.dims.mass
        nl, na = len(legs), len(self._dof)
        n = nv + 2 * nl
        rows = (2 if legs else 0) + 1 + 2 * len(swings) + len(shares) + na
        qp = TickQP(n, na, 3 * nl, 3 + 2 * nl, rows)
        W, k = qp.W, 0
        if legs:
            for j in range(nl):
                W[0, nv + 2 * j] = W[1, nv + 2 * j + 1] = gn.w_com / mass
            k = 2
        W[k, 2] = gn.w_pitch_double if nl == 2 else gn.w_pitch_single
        k += 1 + 2 * len(swings)
        for leg in shares:
            W[k, nv + 2 * legs.index(leg) + 1] = gn.w_share / mass
            k += 1
        W[k:k + na, :nv] = gn.w_posture * self._S
        for j in range(nl):
            qp.upper[2 * na + 3 * j + 2] = -self.min_normal
        self._layouts[key] = qp
        return qp

    def _rest(self, x: float) -> np.ndarray:
        """:func:`rest_offset` at foothold ``x`` [m], computed once per foothold."""
        off = self._rest_cache.get(x)
        if off is None:
            off = self._rest_cache[x] = rest_offset(self.terrain, x, self.dims.foot_radius)
        return off

    def control(self, model, data) -> None:
        """Set ``data.ctrl`` for ``data.time``: one QP per :attr:`Gains.control_period`."""
        pitch = float(data.qpos[2])
        if abs(pitch) > self.trunk_pitch_max:
            self.trunk_pitch_max = abs(pitch)
        mujoco.mj_subtreeVel(model, data)
        t = float(data.time)
        self.state = (t, float(data.subtree_com[0, 0]), float(data.subtree_linvel[0, 0]))
        if t < self._t_last + self.gains.control_period - 1e-9:
            if not (self.gains.refresh and self._refresh(model, data, t)):
                data.ctrl[:] = self._ctrl
            return
        self._t_last = t

        m, d, gn = self.own, self.own_data, self.gains
        d.qpos[:] = data.qpos
        d.qvel[:] = data.qvel
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        target = self.ref.at(t)
        touch = self._touching(model, data)
        self._update_support(t, target, touch)

        nv, r = m.nv, self.dims.foot_radius
        support = self.support
        legs = tuple(leg for leg in (0, 1) if support[leg])
        swings = tuple(leg for leg in (0, 1) if not support[leg])
        shares = ()
        if len(legs) == 2 and len(target.support) == 2:
            shares = tuple(leg for leg in legs if any(s % 2 == leg for s in target.support))
        qp = self._layout(legs, swings, shares)
        nl, na = len(legs), len(self._dof)
        C, upper, lower, W, c = qp.C, qp.upper, qp.lower, qp.W, qp.c
        mi = qp.mi
        M = self._M
        mujoco.mj_fullM(m, d, M)
        h, qd, site_xpos = d.qfrc_bias, d.qvel, d.site_xpos
        jj, point = self._jj, self._point_buf
        jac, jdot, Jrows = jj[:3], jj[3:], jj[0:3:2]
        Dt = self._Dt[nl]              # [M, -Jc^T]^T: the dynamics rows of u = (qdd, f),
        Dt[:nv] = M                    # stored transposed (M is symmetric)
        qdl = qd.tolist()

        # contacts: the lowest point of each support foot, rolling without sliding
        eq_c = mi + 3
        for j, leg in enumerate(legs):
            cx, _cy, cz = site_xpos[self._site[leg]].tolist()
            nrm = touch[leg][2]
            if nrm is None:
                nrm = _normal(self.terrain, cx)
            nx, nz = float(nrm[0]), float(nrm[1])
            point[0], point[2] = cx - r * nx, cz - r * nz
            mujoco.mj_jac(m, d, jac, None, point, self._shank[leg])
            mujoco.mj_jacDot(m, d, jdot, None, point, self._shank[leg])
            row = eq_c + 2 * j
            C[row:row + 2, :nv] = Jrows
            np.negative(Jrows, out=Dt[nv + 2 * j:nv + 2 * j + 2])
            # the material point under a rolling foot accelerates towards the foot's centre
            # by w^2 r (w the shank's rate): ask that of it, not zero (which presses the foot
            # into the ground and sets the soft contact ringing)
            w = qdl[2] + qdl[self._dof[2 * leg]] + qdl[self._dof[2 * leg + 1]]
            w2r = w * w * r
            vx, _vy, vz, jdx, _jdy, jdz = (jj @ qd).tolist()
            upper[row] = -(jdx - w2r * nx) - gn.contact_kv * vx
            upper[row + 1] = -(jdz - w2r * nz) - gn.contact_kv * vz
            # friction cone rows (tangent t = (nz, -nx)): t f <= mu n f, -t f <= mu n f,
            # n f >= min_normal
            cone = 2 * na + 3 * j
            col = nv + 2 * j
            mu = self.mu
            C[cone:cone + 3, col:col + 2] = ((nz - mu * nx, -nx - mu * nz),
                                            (-nz - mu * nx, nx - mu * nz), (-nx, -nz))

        # equalities: the unactuated dynamics rows; inequalities: the torque limits
        D = Dt.T
        C[mi:mi + 3] = D[:3]
        upper[mi:mi + 3] = -h[:3]
        lower[mi:] = upper[mi:]
        T = D[3:]                              # tau = T u + S h
        Sh = h[3:]
        C[:na] = T
        np.negative(T, out=C[na:2 * na])
        np.subtract(self.tau_max, Sh, out=upper[:na])
        np.add(self.tau_max, Sh, out=upper[na:2 * na])

        # the tasks (their constant rows in the layout)
        k = 0
        if legs:     # the CoM: total contact force = m (a_ref + PD - g)
            com, com_vel = d.subtree_com[0], d.subtree_linvel[0]
            tc, tv, ta = target.com, target.com_vel, target.com_acc
            wc = gn.w_com
            c[0] = wc * (ta[0] + gn.com_kp * (tc[0] - com[0]) + gn.com_kd * (tv[0] - com_vel[0]))
            c[1] = wc * (ta[1] + gn.com_kp * (tc[1] - com[2]) + gn.com_kd * (tv[1] - com_vel[2])
                         + G)
            k = 2
        c[k] = W[k, 2] * (-gn.pitch_kp * d.qpos[2] - gn.pitch_kd * qd[2])     # trunk pitch
        k += 1
        for leg in swings:          # the swing foot
            p_ref, v_ref, a_ref = self._swing_target(leg, t, target)
            centre = site_xpos[self._site[leg]]
            point[0], point[2] = centre[0], centre[2]
            mujoco.mj_jac(m, d, jac, None, point, self._shank[leg])
            mujoco.mj_jacDot(m, d, jdot, None, point, self._shank[leg])
            vx, _vy, vz, jdx, _jdy, jdz = (jj @ qd).tolist()
            ws = gn.w_swing
            W[k:k + 2, :nv] = Jrows
            if ws != 1.0:
                W[k:k + 2, :nv] *= ws
            c[k] = ws * (a_ref[0] + gn.swing_kp * (p_ref[0] - point[0])
                         + gn.swing_kd * (v_ref[0] - vx) - jdx)
            c[k + 1] = ws * (a_ref[1] + gn.swing_kp * (p_ref[1] - point[2])
                             + gn.swing_kd * (v_ref[1] - vz) - jdz)
            k += 2
        # double support: each foot's planned share of the vertical load (the horizontal
        # forces are left to the CoM and pitch tasks: a foot's share of the plan's force,
        # pointed as the plan's total, would turn the trunk)
        for leg in shares:
            i = next(i for i, s in enumerate(target.support) if s % 2 == leg)
            c[k] = gn.w_share * target.forces[i][1]
            k += 1
        # posture: damp the leg joints, keep a swing knee bent
        b = c[k:k + na]
        np.multiply(qd[3:], -gn.w_posture * gn.posture_kd, out=b)
        for leg in swings:
            i = 2 * leg + 1
            b[i] += gn.w_posture * gn.pitch_kp * 0.25 * (gn.knee_rest - d.qpos[self._dof[i]])

        t0 = time.perf_counter()
        if self.solver == DEFAULT_SOLVER:
            sol = qp.solve(warm=legs == self._last_legs)
        else:
            sol = solve_qp(qp.dense().problem(), self.solver)
        if not sol.ok:      # the other backend, then without the torque limits (the motors
            self.stats.failures += 1     # clip), the contacts kept
            sol = solve_qp(qp.dense().problem(), FALLBACK_SOLVER)
        if not sol.ok:
            sol = solve_qp(qp.dense(torque=False).problem(), self.solver)
        self.stats.qp_seconds.append(time.perf_counter() - t0)
        self._last_legs = legs if sol.ok else None
        if sol.u is None:       # hold the torques; nothing for :meth:`_refresh` until a QP
            self._last = None   # solves again (the last solved QP's forces and legs are stale)
            data.ctrl[:] = self._ctrl
            return
        self.stats.residuals.append(sol.primal_residual)
        tau = T @ sol.u + Sh
        self._ctrl = np.minimum(np.maximum(tau, self._neg_lim), self._lim)
        # (an inaccurate last resort is applied this once, not refreshed from until a QP solves)
        self._last = (sol.u, legs, tau) if sol.ok else None
        data.ctrl[:] = self._ctrl

    def _refresh(self, model, data, t: float) -> bool:
        """Between two QPs: the torques of the last QP's accelerations and contact forces
        through the equations of motion at the current state, ``tau = S (M qdd + h - J_c^T
        f)`` (the contact Jacobians at the support feet's current lowest points). False when
        there is nothing to refresh (no QP yet, or the last QP failed: the caller then holds
        the torques, as the failed QP did); when the support changed since the QP, a QP now."""
        if self._last is None:
            return False
        touch = self._touching(model, data)
        before = list(self.support)
        self._update_support(t, None, touch)
        if self.support != before:
            self._t_last = -math.inf
            self.control(model, data)
            return True
        u, legs, _tau = self._last
        m, d = self.own, self.own_data
        d.qpos[:] = data.qpos
        d.qvel[:] = data.qvel
        mujoco.mj_forward(m, d)
        M, nv, r = self._M, m.nv, self.dims.foot_radius
        mujoco.mj_fullM(m, d, M)
        tau = M[3:] @ u[:nv] + d.qfrc_bias[3:]
        jac, point = self._jac_buf, self._point_buf
        for j, leg in enumerate(legs):
            cx, _cy, cz = d.site_xpos[self._site[leg]].tolist()
            nrm = touch[leg][2]
            if nrm is None:
                nrm = _normal(self.terrain, cx)
            point[0], point[2] = cx - r * float(nrm[0]), cz - r * float(nrm[1])
            mujoco.mj_jac(m, d, jac, None, point, self._shank[leg])
            tau -= jac[0::2, 3:].T @ u[nv + 2 * j:nv + 2 * j + 2]
        self._ctrl = np.minimum(np.maximum(tau, self._neg_lim), self._lim)
        data.ctrl[:] = self._ctrl
        return True

    # -- support bookkeeping ----------------------------------------------------------------
    def _update_support(self, t: float, target, touch) -> None:
        for leg in (0, 1):
            other = 1 - leg
            if self.support[leg]:
                k = self.foothold[leg]
                if (t >= self.ref.liftoffs[k] - 1e-9 and k + 1 < len(self.ref.footholds)
                        and self.support[other] and touch[other][0]):
                    self.support[leg] = False          # lift-off on the clock
                    self.foothold[leg] = self.foothold[leg] + 2
            else:
                k = self.foothold[leg]
                if k >= len(self.ref.footholds):
                    continue
                due = self.ref.touchdowns[k]
                if touch[leg][0] and t >= due - EARLY_TOUCH:
                    self.support[leg] = True
                    self.stats.touchdowns.append((leg, t, float(due)))

    def _swing_target(self, leg: int, t: float, target):
        """Position, velocity, acceleration of a swing foot's centre [m, m/s, m/s^2]."""
        k = self.foothold[leg]
        if target.swing_leg == leg and target.swing is not None and (
                target.swing_foothold in (k, -1)):
            p, v, a = target.swing
            end = self.ref.footholds[k] if k < len(self.ref.footholds) else p
            return p + self._rest(float(end[0])), v, a
        if k < len(self.ref.footholds):         # late: keep descending onto the foothold
            f = self.ref.footholds[k]
            late = max(0.0, t - float(self.ref.touchdowns[k]))
            p = f + self._rest(float(f[0])) - np.array([0.0, LATE_DESCENT * late])
            return p, np.array([0.0, -LATE_DESCENT]), np.zeros(2)
        centre = self.own_data.site_xpos[self._site[leg]][[0, 2]]
        return centre, np.zeros(2), np.zeros(2)
