"""The ground of a simulation: the plan's terrain polyline as MuJoCo geoms, a box per piece.

Piece ``i`` (from vertex ``i`` to ``i + 1``) is the box ``ground{i}`` whose top face is that
piece exactly: its long axis along the piece, its centre :data:`THICKNESS` / 2 below the
piece's midpoint along the piece's normal. Neighbouring top faces meet at the vertex, so the
ground is the polyline itself: a riser (a steep piece) stays as steep as the terrain says, and
a vertex stays sharp. Every ground geom has the same Coulomb friction; no-step zones are ground
like any other (the plan keeps its feet off them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

#: Thickness of every ground box [m] (measured along the piece's normal).
THICKNESS = 0.2
#: Half width of the ground boxes across the plane of motion [m].
HALF_WIDTH = 0.5
#: Contact parameters of the ground: MuJoCo's ``solref`` (time constant [s], damping ratio)
#: and ``solimp`` (impedance 0.99 -> 0.999 over 1 mm): a stiff ground whose soft-contact
#: creep (proportional to 1 - impedance) stays below a tenth of a millimetre per stance.
SOLREF = (0.004, 1.0)
SOLIMP = (0.99, 0.999, 0.001)
#: Collision bits: ground geoms collide with the robot's (contype 1), never with each other.
GROUND_CONTYPE, GROUND_CONAFFINITY = 2, 1


@dataclass(frozen=True)
class Piece:
    """One ground box: its name, centre (x, z) [m], half length [m] and angle [rad] (of the
    piece, counter-clockwise from +x)."""

    name: str
    centre: tuple[float, float]
    half_length: float
    angle: float


def ground_pieces(terrain) -> tuple[Piece, ...]:
    """The boxes of ``terrain`` (a :class:`planner.Terrain`: its ``points``), one per piece."""
    pts = np.asarray(terrain.points, float)
    out = []
    for i in range(len(pts) - 1):
        (x0, z0), (x1, z1) = pts[i].tolist(), pts[i + 1].tolist()
        angle = math.atan2(z1 - z0, x1 - x0)
        nx, nz = -math.sin(angle), math.cos(angle)
        half = 0.5 * THICKNESS
        centre = (0.5 * (x0 + x1) - half * nx, 0.5 * (z0 + z1) - half * nz)
        out.append(Piece(f"ground{i}", centre, 0.5 * math.hypot(x1 - x0, z1 - z0), angle))
    return tuple(out)


def ground_xml(terrain, friction: float) -> str:
    """MJCF ``<geom>`` elements of the ground (for a ``<worldbody>``), friction ``friction``."""
    lines = []
    for p in ground_pieces(terrain):
        # a rotation by -angle about +y turns the box's x axis onto the piece's direction
        q = (math.cos(-0.5 * p.angle), 0.0, math.sin(-0.5 * p.angle), 0.0)
        lines.append(
            f'<geom name="{p.name}" type="box" pos="{p.centre[0]!r} 0 {p.centre[1]!r}" '
            f'quat="{q[0]!r} {q[1]!r} {q[2]!r} {q[3]!r}" '
            f'size="{p.half_length!r} {HALF_WIDTH} {0.5 * THICKNESS}" '
            f'friction="{float(friction)!r} 0.005 0.0001" contype="{GROUND_CONTYPE}" '
            f'conaffinity="{GROUND_CONAFFINITY}" priority="1" solref="{SOLREF[0]} {SOLREF[1]}" '
            f'solimp="{SOLIMP[0]} {SOLIMP[1]} {SOLIMP[2]}" rgba="0.55 0.5 0.42 1"/>')
    return "\n    ".join(lines)


def ground_ids(model) -> set[int]:
    """The geom ids of the ground in ``model`` (geoms named ``ground<i>``)."""
    out = set()
    for i in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) or ""
        if name.startswith("ground") and name[6:].isdigit():
            out.add(i)
    return out
