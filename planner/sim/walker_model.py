"""The ``walker``: an articulated planar biped in MJCF, built in code from the plan.

The trunk hangs on three root joints (``rootx``, ``rootz`` slides and the ``rooty`` pitch
hinge); each leg ``i`` in {0, 1} has a hip hinge ``hip<i>`` on the trunk, a thigh ``thigh<i>``,
a knee hinge ``knee<i>``, a shank ``shank<i>`` and a round foot, the sphere geom ``foot<i>`` at
the shank's end. Every hinge turns about +y, so a positive angle turns a link's downward axis
towards -x: a positive knee angle bends the knee forwards (as a human knee), a negative hip
angle swings the thigh forwards. Seven degrees of freedom, one motor (a torque limit) per
hinge of the legs.

Dimensions and masses (docs/walker.md): the masses are fractions of the planned mass
``robot.mass`` times ``1 + mass_error`` (the engine's robot is the real one, the controller's is
built with ``mass_error = 0``); the legs carry :data:`LEG_FRACTION` of it. The legs are long
enough to hold the trunk at the plan's CoM heights (``robot.com_offset`` above the terrain) with
bent knees: :func:`leg_reach` says how far a foot reaches.

Every robot geom collides with the ground geoms and none with another robot geom (the
collision bits of :mod:`planner.sim.ground`), so a thigh, shank or trunk touching the ground is
a fall the run loop can see.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..model.dynamics import G
from .ground import GROUND_CONAFFINITY, GROUND_CONTYPE, ground_xml

#: Foot radius [m] when the plan's ``robot.foot_radius`` is 0 (a point foot cannot be built).
DEFAULT_FOOT_RADIUS = 0.025
#: Share of the total mass in each body [-]: trunk, one thigh, one shank (the legs: 12 %).
TRUNK_FRACTION, THIGH_FRACTION, SHANK_FRACTION = 0.88, 0.036, 0.024
LEG_FRACTION = 2.0 * (THIGH_FRACTION + SHANK_FRACTION)
#: Thigh and shank length [m] (hip to knee, knee to the foot's centre).
THIGH_LENGTH, SHANK_LENGTH = 0.5, 0.5
#: Height of the trunk's centre of mass above the hips [m]; trunk box (depth, width, height) [m].
TRUNK_COM_HEIGHT = 0.2
TRUNK_BOX = (0.25, 0.25, 0.5)
#: Motor torque limits [N m] at the hips and the knees.
HIP_TORQUE, KNEE_TORQUE = 250.0, 250.0
#: Knee range [rad] (bent forwards only) and the links' collision radius [m].
KNEE_RANGE = (0.0, 2.6)
LINK_RADIUS = 0.02
#: Hinge armature [kg m^2] (the motors' rotor inertia, part of the engine's mass matrix).
ARMATURE = 0.01
#: The feet's contact (MuJoCo ``solref``, ``solimp``; the feet's geom priority 2, above the
#: ground's 1, makes them the contact's): a slightly softer foot than the ground's stiff
#: contact, whose loaded contact sits a fraction of a millimetre deep, so that it does not
#: break at the engine's creep and ring on re-contact (with the ground's own parameters a
#: stance foot left the ground for one step every ~30 ms, 5-6 mm of slip over a run).
FOOT_SOLREF = (0.006, 1.0)
FOOT_SOLIMP = (0.95, 0.99, 0.001)
#: Joint names in qpos / qvel order (the root first), and the actuated ones in ctrl order.
JOINTS = ("rootx", "rootz", "rooty", "hip0", "knee0", "hip1", "knee1")
ACTUATED = ("hip0", "knee0", "hip1", "knee1")


@dataclass(frozen=True)
class WalkerDims:
    """The walker's dimensions [m] and masses [kg] (``mass`` the total)."""

    mass: float
    foot_radius: float
    thigh: float = THIGH_LENGTH
    shank: float = SHANK_LENGTH

    @property
    def trunk_mass(self) -> float:
        return TRUNK_FRACTION * self.mass

    @property
    def thigh_mass(self) -> float:
        return THIGH_FRACTION * self.mass

    @property
    def shank_mass(self) -> float:
        return SHANK_FRACTION * self.mass

    @property
    def leg_mass(self) -> float:
        """Both legs [kg]."""
        return LEG_FRACTION * self.mass

    @property
    def torque_limits(self) -> np.ndarray:
        """[N m] per actuated joint, in :data:`ACTUATED` order."""
        return np.array([HIP_TORQUE, KNEE_TORQUE, HIP_TORQUE, KNEE_TORQUE])


def dims_for(plan, mass_error: float = 0.0) -> WalkerDims:
    """The walker of ``plan``: total mass ``robot.mass * (1 + mass_error)`` [kg], the foot radius
    ``robot.foot_radius`` (:data:`DEFAULT_FOOT_RADIUS` when it is 0) [m]."""
    robot = plan.problem.robot
    radius = float(robot.foot_radius) if robot.foot_radius > 0 else DEFAULT_FOOT_RADIUS
    return WalkerDims(mass=float(robot.mass) * (1.0 + float(mass_error)), foot_radius=radius)


#: The riser keep-out (:func:`riser_keep_out`): the stance shank's forward lean at lift-off
#: [rad] (40-50 degrees measured on stairs), and the slope [-] above which a rising piece is
#: a riser.
SHANK_LEAN, RISER_SLOPE = math.radians(50.0), 1.0


def riser_keep_out(terrain, foot_radius: float = DEFAULT_FOOT_RADIUS,
                   lean: float = SHANK_LEAN) -> tuple[tuple[float, float], ...]:
    """x-intervals [m] before each rising riser where the walker's stance shank, leaning
    ``lean`` forwards at the end of its stance, would touch the riser's top corner: a riser
    (consecutive pieces steeper than :data:`RISER_SLOPE`, rising) of height ``H`` from its
    foot to its top corner at ``x_t`` keeps footholds out of ``(x_t - D, x_t)``, ``D = (H - r)
    tan(lean) + rho / cos(lean)`` (``r`` the foot radius, ``rho`` the links' radius): about
    10 cm for 8 cm stairs (docs/walker.md)."""
    pts = np.asarray(terrain.points, float)
    slopes = np.diff(pts[:, 1]) / np.diff(pts[:, 0])
    out, k = [], 0
    while k < len(slopes):
        if slopes[k] <= RISER_SLOPE:
            k += 1
            continue
        j = k
        while j + 1 < len(slopes) and slopes[j + 1] > RISER_SLOPE:
            j += 1
        height = float(pts[j + 1, 1] - pts[k, 1])
        top = float(pts[j + 1, 0])
        depth = max(height - foot_radius, 0.0) * math.tan(lean) + LINK_RADIUS / math.cos(lean)
        out.append((top - depth, top))
        k = j + 1
    return tuple(out)


def prepare_problem(problem):
    """The spec ``planner simulate SPEC --robot walker`` plans: ``robot.foot_radius`` the
    walker's (:data:`DEFAULT_FOOT_RADIUS`) when the spec sets none, and the riser keep-out
    (:func:`riser_keep_out`) added to the terrain's no-step zones; and one line per change.
    A problem prepared so already is left as it is, with no line (a walker's plan.json)."""
    notes, robot, terrain = [], problem.robot, problem.terrain
    if not robot.foot_radius > 0:
        robot = dataclasses.replace(robot, foot_radius=DEFAULT_FOOT_RADIUS)
        notes.append(f"planning with robot.foot_radius = {DEFAULT_FOOT_RADIUS:g} m (the walker's "
                     f"feet; the spec sets none)")
    zones = riser_keep_out(terrain, float(robot.foot_radius)) if hasattr(terrain, "points") \
        else ()
    kept = set(map(tuple, terrain.no_step))
    zones = tuple(z for z in zones if z not in kept)
    if zones:
        terrain = type(terrain)(terrain.points, tuple(terrain.no_step) + zones)
        notes.append("planning with the walker's shank keep-out before "
                     f"{len(zones)} riser(s): no foothold in "
                     + ", ".join(f"[{a:.3f}, {b:.3f}]" for a, b in zones) + " m")
    return dataclasses.replace(problem, robot=robot, terrain=terrain), notes


def leg_reach(dims: WalkerDims) -> float:
    """Largest hip-to-foot-centre distance [m] (the knee straight)."""
    return dims.thigh + dims.shank


def _rod(mass: float, length: float) -> str:
    """Inertial element of a slender rod hanging down from its body's origin."""
    i = mass * (length**2 / 12.0 + LINK_RADIUS**2 / 4.0)
    return (f'<inertial pos="0 0 {-length / 2:.6g}" mass="{mass:.6g}" '
            f'diaginertia="{i:.6g} {i:.6g} {mass * LINK_RADIUS**2 / 2:.6g}"/>')


def _leg(i: int, d: WalkerDims) -> str:
    shank_end = d.shank - d.foot_radius
    return f"""
      <body name="thigh{i}">
        <joint name="hip{i}" type="hinge" axis="0 1 0"/>
        {_rod(d.thigh_mass, d.thigh)}
        <geom name="thigh{i}" type="capsule" fromto="0 0 0 0 0 {-d.thigh:.6g}"
              size="{LINK_RADIUS}" contype="{GROUND_CONAFFINITY}" conaffinity="{GROUND_CONTYPE}" mass="0"/>
        <body name="shank{i}" pos="0 0 {-d.thigh:.6g}">
          <joint name="knee{i}" type="hinge" axis="0 1 0" limited="true"
                 range="{KNEE_RANGE[0]} {KNEE_RANGE[1]}"/>
          {_rod(d.shank_mass, d.shank)}
          <geom name="shank{i}" type="capsule" fromto="0 0 0 0 0 {-shank_end:.6g}"
                size="{0.8 * LINK_RADIUS:.6g}" contype="{GROUND_CONAFFINITY}" conaffinity="{GROUND_CONTYPE}" mass="0"/>
          <geom name="foot{i}" type="sphere" pos="0 0 {-d.shank:.6g}"
                size="{d.foot_radius:.6g}" contype="{GROUND_CONAFFINITY}" conaffinity="{GROUND_CONTYPE}" mass="0"
                condim="3" priority="2" solref="{FOOT_SOLREF[0]} {FOOT_SOLREF[1]}"
                solimp="{FOOT_SOLIMP[0]} {FOOT_SOLIMP[1]} {FOOT_SOLIMP[2]}"/>
          <site name="foot{i}" pos="0 0 {-d.shank:.6g}"/>
        </body>
      </body>"""


def walker_mjcf(d: WalkerDims, *, ground: str = "", timestep: float = 0.001,
                friction: float = 1.0) -> str:
    """MJCF text of the walker on ``ground`` (MJCF geoms for the worldbody, "" for none).

    ``timestep`` [s] is the engine's step and ``friction`` [-] the feet's sliding friction
    (the ground's geoms carry the same value: MuJoCo uses the larger of the two).
    """
    bx, by, bz = TRUNK_BOX
    it = d.trunk_mass / 12.0
    inertia = (it * (by**2 + bz**2), it * (bx**2 + bz**2), it * (bx**2 + by**2))
    hip_h = leg_reach(d)
    motors = "\n    ".join(
        f'<motor name="{j}" joint="{j}" ctrllimited="true" ctrlrange="{-lim!r} {lim!r}"/>'
        for j, lim in zip(ACTUATED, d.torque_limits.tolist()))
    return f"""<mujoco model="walker">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{timestep!r}" gravity="0 0 {-G!r}" cone="elliptic" impratio="10"/>
  <default>
    <geom friction="{float(friction)!r} 0.005 0.0001" rgba="0.55 0.6 0.7 1"/>
    <joint armature="0"/>
  </default>
  <worldbody>
    {ground}
    <body name="torso" pos="0 0 {hip_h:.6g}">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 {TRUNK_COM_HEIGHT:.6g}" mass="{d.trunk_mass:.6g}"
                diaginertia="{inertia[0]:.6g} {inertia[1]:.6g} {inertia[2]:.6g}"/>
      <geom name="torso" type="box" pos="0 0 {bz / 2:.6g}" size="{bx / 2} {by / 2} {bz / 2}"
            contype="{GROUND_CONAFFINITY}" conaffinity="{GROUND_CONTYPE}" mass="0"/>
      {_leg(0, d)}
      {_leg(1, d)}
    </body>
  </worldbody>
  <actuator>
    {motors}
  </actuator>
</mujoco>"""


def with_armature(xml: str) -> str:
    """``xml`` with the hinge armature :data:`ARMATURE` on every leg hinge."""
    for name in ACTUATED:
        xml = xml.replace(f'<joint name="{name}" type="hinge"',
                          f'<joint name="{name}" type="hinge" armature="{ARMATURE}"')
    return xml


def build_walker(d: WalkerDims, *, ground: str = "", timestep: float = 0.001,
                 friction: float = 1.0):
    """The compiled ``mujoco.MjModel`` of :func:`walker_mjcf` (armature included)."""

    return mujoco.MjModel.from_xml_string(with_armature(
        walker_mjcf(d, ground=ground, timestep=timestep, friction=friction)))


def build(plan, *, friction: float, mass_error: float = 0.0):
    """The walker of ``plan`` on the plan's ground (the registry's ``build``): total mass
    ``robot.mass * (1 + mass_error)`` [kg], every ground geom's friction ``friction`` [-]."""
    if not mass_error > -1.0:
        raise ValueError(f"mass_error {mass_error!r} leaves no mass; give a value above -1")
    return build_walker(dims_for(plan, mass_error),
                        ground=ground_xml(plan.problem.terrain, friction), friction=friction)


def leg_mass(plan) -> float:
    """Mass of one leg [kg] of the planned walker."""
    return 0.5 * dims_for(plan).leg_mass


# -- the pose: analytic inverse kinematics of a leg ------------------------------------------

def leg_angles(hip, foot, pitch: float, d: WalkerDims) -> tuple[float, float]:
    """Hip and knee angles [rad] that put the foot's centre at ``foot`` (x, z) [m] with the hip
    at ``hip`` and the trunk pitched by ``pitch`` [rad], knee bent forwards.

    A link of angle ``a`` (from the trunk's downward axis) points along ``(-sin a, -cos a)``:
    ``foot - hip = L1 u(pitch + hip) + L2 u(pitch + hip + knee)``. Out of reach, the leg is
    stretched straight towards the foot.
    """
    dx, dz = float(foot[0] - hip[0]), float(foot[1] - hip[1])
    dist = math.hypot(dx, dz)
    c = (dist**2 - d.thigh**2 - d.shank**2) / (2.0 * d.thigh * d.shank)
    knee = math.acos(min(1.0, max(-1.0, c)))
    phi = math.atan2(-dx, -dz)                     # the angle of the hip-to-foot line
    beta = math.atan2(d.shank * math.sin(knee), d.thigh + d.shank * math.cos(knee))
    return phi - beta - pitch, knee


def link_points(hip, hip_angle: float, knee: float, pitch: float, d: WalkerDims):
    """Knee and foot-centre positions (x, z) [m] of a leg (the forward map of
    :func:`leg_angles`)."""
    a1, a2 = pitch + hip_angle, pitch + hip_angle + knee
    knee_p = np.array([hip[0] - d.thigh * math.sin(a1), hip[1] - d.thigh * math.cos(a1)])
    foot_p = knee_p + np.array([-d.shank * math.sin(a2), -d.shank * math.cos(a2)])
    return knee_p, foot_p


def com_offset(hip_angles, knees, pitch: float, d: WalkerDims) -> np.ndarray:
    """The whole model's CoM minus the hip position (x, z) [m] for the given joint angles."""
    hip = np.zeros(2)
    # the trunk's CoM is TRUNK_COM_HEIGHT along the trunk's up axis (sin pitch, cos pitch)
    total = d.trunk_mass * TRUNK_COM_HEIGHT * np.array([math.sin(pitch), math.cos(pitch)])
    for h, k in zip(hip_angles, knees):
        knee_p, foot_p = link_points(hip, h, k, pitch, d)
        total = total + d.thigh_mass * 0.5 * knee_p + d.shank_mass * 0.5 * (knee_p + foot_p)
    return total / d.mass


def pose(com, feet, d: WalkerDims, pitch: float = 0.0, iterations: int = 30) -> np.ndarray:
    """qpos (:data:`JOINTS` order) with the whole CoM at ``com`` (x, z) [m] and foot ``i``'s
    centre at ``feet[i]`` [m] (fixed-point iteration on the hip position, converged to 1e-12 m
    in a handful of iterations for a bent leg)."""
    com = np.asarray(com, float)
    hip = com - np.array([0.0, TRUNK_COM_HEIGHT * TRUNK_FRACTION])
    for _ in range(iterations):
        angles = [leg_angles(hip, f, pitch, d) for f in feet]
        new = com - com_offset([a[0] for a in angles], [a[1] for a in angles], pitch, d)
        done = np.max(np.abs(new - hip)) < 1e-13
        hip = new
        if done:
            break
    angles = [leg_angles(hip, f, pitch, d) for f in feet]
    # the torso body's origin is the hip; it starts at height leg_reach(d) in the MJCF
    return np.array([hip[0], hip[1] - leg_reach(d), pitch,
                     angles[0][0], angles[0][1], angles[1][0], angles[1][1]])
