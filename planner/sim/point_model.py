"""The ``point`` robot's MuJoCo model and the geometry of its feet on the ground.

:func:`build` writes the model (MJCF, described in :mod:`planner.sim.point`): a torso on two
slide joints, two telescopic legs (a hip hinge and a slide along the leg each) with a round
foot, and one affine actuator per joint (``force = ctrl + biasprm . (0, q, qd)``; with its
bias at zero, a force or torque motor). :func:`foot_seat` is where a round foot sits on a
foothold.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ..model.dynamics import G
from .ground import GROUND_CONAFFINITY, GROUND_CONTYPE, ground_xml
#: Masses of a leg's upper and lower part [kg] of a robot of :data:`REFERENCE_MASS`; a robot of
#: another ``robot.mass`` has them in proportion (both legs 0.67 % of the robot, whatever it
#: weighs: :func:`part_masses`).
UPPER_MASS, FOOT_MASS = 0.05, 0.05
REFERENCE_MASS = 30.0
#: Radius of the foot sphere when ``robot.foot_radius`` is 0 [m].
POINT_FOOT_RADIUS = 0.0005
#: Rest length of a leg, hip to foot centre, at ``knee = 0`` [m].
LEG_REST = 1.0
#: Radius of the torso's collision sphere [m] (it touching the ground is a fall).
TORSO_RADIUS = 0.08


def foot_radius(plan) -> float:
    r = float(getattr(plan.problem.robot, "foot_radius", 0.0) or 0.0)
    return r if r > 0.0 else POINT_FOOT_RADIUS


def part_masses(robot_mass: float = REFERENCE_MASS) -> tuple[float, float]:
    """A leg's upper and lower part [kg] for ``robot.mass`` ``robot_mass`` [kg]."""
    return (UPPER_MASS * robot_mass / REFERENCE_MASS, FOOT_MASS * robot_mass / REFERENCE_MASS)


def leg_mass(robot_mass: float = REFERENCE_MASS) -> float:
    """Mass of one leg [kg] for ``robot.mass`` ``robot_mass`` [kg]: its parts' sum."""
    return sum(part_masses(robot_mass))


def build(plan, *, friction: float, mass_error: float = 0.0) -> mujoco.MjModel:
    """The point robot on the plan's ground (module docstring); total mass
    ``robot.mass * (1 + mass_error)``, every ground geom's friction ``friction``."""
    planned = float(plan.problem.robot.mass)
    total = planned * (1.0 + float(mass_error))
    upper, lower = part_masses(planned)
    torso = total - 2.0 * leg_mass(planned)
    if torso <= 0.0:
        raise ValueError(f"robot.mass {total:g} kg leaves nothing for the body after the legs' "
                         f"{2 * leg_mass(planned):g} kg")
    r = foot_radius(plan)
    mu = float(friction)
    legs = []
    for i in (0, 1):
        legs.append(f"""
      <body name="leg{i}">
        <joint name="hip{i}" type="hinge" axis="0 1 0"/>
        <geom name="upper{i}" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.012"
              mass="{upper!r}" contype="0" conaffinity="0" rgba="0.2 0.3 0.7 1"/>
        <body name="shank{i}" pos="0 0 -{LEG_REST}">
          <joint name="knee{i}" type="slide" axis="0 0 -1"/>
          <geom name="shin{i}" type="capsule" fromto="0 0 0 0 0 0.5" size="0.007" mass="0"
                contype="0" conaffinity="0" rgba="0.3 0.4 0.8 1"/>
          <geom name="foot{i}" type="sphere" size="{r!r}" mass="{lower!r}"
                friction="{mu!r} 0.005 0.0001" contype="{GROUND_CONAFFINITY}"
                conaffinity="{GROUND_CONTYPE}" rgba="0.1 0.1 0.1 1"/>
        </body>
      </body>""")
    xml = f"""<mujoco model="point">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.001" gravity="0 0 {-G!r}" cone="elliptic" impratio="10"/>
  <worldbody>
    {ground_xml(plan.problem.terrain, mu)}
    <body name="torso">
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <geom name="torso" type="sphere" size="{TORSO_RADIUS}" mass="{torso!r}"
            contype="{GROUND_CONAFFINITY}" conaffinity="{GROUND_CONTYPE}" rgba="0.8 0.3 0.2 1"/>
      {''.join(legs)}
    </body>
  </worldbody>
  <actuator>
    <general name="thrust0" joint="knee0" biastype="affine" biasprm="0 0 0"/>
    <general name="thrust1" joint="knee1" biastype="affine" biasprm="0 0 0"/>
    <general name="hip0" joint="hip0" biastype="affine" biasprm="0 0 0"/>
    <general name="hip1" joint="hip1" biastype="affine" biasprm="0 0 0"/>
  </actuator>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def _normal(terrain, x: float) -> tuple[float, float]:
    s = float(terrain.slope(x))
    k = 1.0 / math.hypot(1.0, s)
    return -s * k, k


#: A foothold this close to a terrain vertex [m] sits on the vertex (:func:`foot_seat`).
VERTEX_TOL = 1e-6


def foot_seat(terrain, x: float, radius: float) -> tuple[float, float, float]:
    """Where a round foot of ``radius`` sits on the foothold at ``x``: the unit direction
    ``(nx, nz)`` from the foothold to the foot's centre and the distance ``d`` [m] along it.

    On a piece: its normal, ``d = radius``. On a vertex: the bisector ``b`` of the two
    pieces' normals; in a valley the foot touches both pieces (``d = radius / (b . n)``), on
    a crest it touches the vertex itself (``d = radius``). A foot placed by the normal of one
    piece would touch only that piece, and the leg's force, inside the two pieces' cones
    together, may lie outside that one's.
    """
    pts = np.asarray(terrain.points, float)
    i = int(np.searchsorted(pts[:, 0], x))
    for j in (i - 1, i):
        if 0 < j < len(pts) - 1 and abs(pts[j, 0] - x) <= VERTEX_TOL:
            (x0, z0), (x1, z1), (x2, z2) = pts[j - 1], pts[j], pts[j + 1]
            s1, s2 = (z1 - z0) / (x1 - x0), (z2 - z1) / (x2 - x1)
            n1 = np.array([-s1, 1.0]) / math.hypot(1.0, s1)
            n2 = np.array([-s2, 1.0]) / math.hypot(1.0, s2)
            b = n1 + n2
            b /= np.linalg.norm(b)
            d = radius / float(b @ n1) if s2 > s1 else radius
            return float(b[0]), float(b[1]), float(d)
    nx, nz = _normal(terrain, x)
    return nx, nz, float(radius)
