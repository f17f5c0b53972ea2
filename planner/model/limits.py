"""Kinematic and physical limits of a footstep, one small function each.

Every function works elementwise on numpy arrays and on CasADi expressions alike, so that the
grid search and the foothold NLP see exactly the same feasibility. Each returns an *excess*:
the limit holds where the excess is <= 0.
"""

from __future__ import annotations

from .dynamics import G


def step_window_excess(back_x, front_x, step_min: float, step_max: float):
    """How far the horizontal step length lies outside [step_min, step_max] [m] (two excesses)."""
    length = front_x - back_x
    return step_min - length, length - step_max


def leg_length_excess(x, z, px, pz, leg_length: float):
    """Squared foot-to-CoM distance minus the squared leg length [m^2] at each CoM node."""
    return (x - px) ** 2 + (z - pz) ** 2 - leg_length**2


def contact_force_components(x, z, px, pz, zdd, terrain_slope):
    """Normal and tangential contact force per unit mass [m/s^2] on a terrain of slope ``m``.

    For the point-mass pendulum the force points along the leg (eq. (5) has no moment about the
    contact): ``F = (zdd + G)/(z - p_z) * (x - p_x, z - p_z)``.
    """
    scale = (zdd + G) / (z - pz)
    fx, fz = scale * (x - px), scale * (z - pz)
    norm = (1.0 + terrain_slope**2) ** 0.5
    normal = (fz - terrain_slope * fx) / norm
    tangential = (fx + terrain_slope * fz) / norm
    return normal, tangential


def unilateral_excess(normal):
    """The contact must push: excess -f_n [m/s^2] (<= 0 when the foot pushes on the ground)."""
    return -normal


def friction_excess(normal, tangential, mu: float):
    """Coulomb cone as a smooth excess: f_t^2 - mu^2 f_n^2 [m^2/s^4] (with f_n >= 0 separately)."""
    return tangential**2 - (mu * normal) ** 2
