"""The run loop's per-tick contact measures (:mod:`planner.sim.run`): touchdowns, slip, the
ground force, the stance and the apexes, from the engine's contacts of the tick's state.

A mixin of the run loop's state (``model``, ``data``, the feet, the ground geoms and the
per-leg bookkeeping set up by :class:`planner.sim.run._Loop`); the contacts are scanned once
per tick, their points, frames and the foot's velocity read as Python floats.
"""

from __future__ import annotations

import math
from operator import mul

import mujoco

#: Seconds a foot must be in the air before a new contact counts as a touchdown.
MIN_AIR = 0.05
#: Normal force below which a contact's friction ratio is not counted [N].
MIN_NORMAL = 1.0


class ContactMeasures:
    """The contact measures of one tick (module docstring)."""

    def _contacts_before(self, t, dt):
        """Touchdowns and slip (over the tick of ``dt`` seconds) from the contacts of the
        state at ``t``; returns the ground contacts (:meth:`_contact_forces` reads their
        forces after the solve): per contact its index, leg (-1: not a foot), whether the
        ground is the pair's first geom, its point and frame (lists); None without any."""
        d = self.data
        touching = self.touching
        if not d.ncon:
            if touching[0] or touching[1]:
                for leg in (0, 1):
                    if touching[leg]:
                        self.air_since[leg] = t
                    touching[leg] = False
                    self.current[leg] = -1
            return None
        ground, leg_of = self._ground_set, self._leg_list
        con = d.contact
        pairs = []
        touch = [None, None]
        positions = frames = None
        for i, (g1, g2) in enumerate(con.geom.tolist()):
            if g1 in ground:
                other, first = g2, True
            elif g2 in ground:
                other, first = g1, False
            else:
                continue
            if positions is None:
                positions, frames = con.pos.tolist(), con.frame.tolist()
            leg = leg_of[other]
            pairs.append((i, leg, first, positions[i], frames[i]))
            if leg >= 0:
                touch[leg] = i
            elif not self.fell:
                self.fell = True
                m = self.model
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other) or str(other)
                self.reason = f"fell: {name} touched the ground at t = {t:.3f} s"
        qvel = None
        for leg in (0, 1):
            c = touch[leg]
            if c is None:
                if touching[leg]:
                    self.air_since[leg] = t
                touching[leg] = False
                self.current[leg] = -1
                continue
            pos = positions[c]
            if not touching[leg]:
                if t - self.air_since[leg] >= MIN_AIR:     # a touchdown, not a bounce
                    k = self.next_foothold[leg]
                    self.next_foothold[leg] += 2
                    self.touchdowns.append((k, t, pos[0], pos[2]))
                    self.slip_vec[leg] = [0.0, 0.0]
                self.current[leg] = self.next_foothold[leg] - 2
                touching[leg] = True
            point, jac = self._point, self._jac
            point[0], point[1], point[2] = pos
            mujoco.mj_jac(self.model, d, jac, None, point, self.foot_body[leg])
            if qvel is None:
                qvel = d.qvel.tolist()
            jx, _jy, jz = jac.tolist()
            vx, vz = sum(map(mul, jx, qvel)), sum(map(mul, jz, qvel))
            nx, _ny, nz = frames[c][:3]
            vn = vx * nx + vz * nz
            sv = self.slip_vec[leg]
            sv[0] += dt * (vx - vn * nx)
            sv[1] += dt * (vz - vn * nz)
            slip = math.hypot(sv[0], sv[1])
            if slip > self.slip_max:
                self.slip_max = slip
        return pairs or None

    def _contact_forces(self, pairs) -> None:
        """Per ground contact of the last solve (``pairs`` of :meth:`_contacts_before`): the
        friction ratio, each foot's total force (``max_leg_force``) and the stance (foothold,
        contact x, z) of the latest foot down."""
        stance = (-1, math.nan, math.nan)
        if not pairs:
            self.down = {}
            self.stance, self._tick_force = stance, (0.0, 0.0)
            return
        m, d = self.model, self.data
        latest = -1
        down = self.down = {}
        per_foot = [[0.0, 0.0], [0.0, 0.0]]
        force = self._force
        total_x = total_z = 0.0
        no_root = self._root is None
        current = self.current
        for i, leg, ground_first, pos, frame in pairs:
            mujoco.mj_contactForce(m, d, i, force)
            fn, f1, f2 = force[:3].tolist()
            if no_root or leg >= 0:      # on geom2 by geom1, in the world: the frame's rows
                nx, _, nz, t1x, _, t1z, t2x, _, t2z = frame
                sign = 1.0 if ground_first else -1.0
                gx = sign * (fn * nx + f1 * t1x + f2 * t2x)
                gz = sign * (fn * nz + f1 * t1z + f2 * t2z)
                if no_root:
                    total_x += gx
                    total_z += gz
            if fn > MIN_NORMAL:
                tangent = math.hypot(f1, f2)
                if tangent > self.friction_ratio * fn:
                    self.friction_ratio = tangent / fn
            if leg >= 0:
                foot = per_foot[leg]
                foot[0] += gx
                foot[1] += gz
                k = current[leg]
                if k not in down:
                    down[k] = pos[0]
                if k > latest:
                    latest = k
                    stance = (latest, pos[0], pos[2])
        self._tick_force = (total_x, total_z)
        for fx, fz in per_foot:
            force = math.hypot(fx, fz)
            if force > self.leg_force:
                self.leg_force = force
        self.stance = stance

    def _apex(self, prev, t, x, xd) -> None:
        """An apex over each foot on the ground that the CoM passes (in double support the
        CoM may pass the back foot after the front one is down)."""
        down = self.down
        for k in (sorted(down) if len(down) > 1 else down):
            fx = down[k]
            if k < 0 or fx != fx:
                continue
            apexes = self.apexes
            if apexes and (apexes[-1]["stance"] == k
                           or (len(apexes) > 1 and apexes[-2]["stance"] == k)):
                continue
            if not apexes and t <= 2.5 * self.model.opt.timestep and abs(x - fx) < 2e-3:
                # the plan starts over F0: its first apex, measured at the first contact
                apexes.append({"stance": k, "time": float(t), "x": fx, "xd": float(xd)})
                continue
            if prev is None or not (prev[1] < fx <= x):
                continue
            a = (fx - prev[1]) / (x - prev[1])
            apexes.append({"stance": k, "time": float(prev[0] + a * (t - prev[0])),
                           "x": fx, "xd": float(prev[2] + a * (xd - prev[2]))})
