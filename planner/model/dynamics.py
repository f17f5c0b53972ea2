"""Single-contact (inverted pendulum) dynamics on a preselected path (docs/math.md section 3).

Moment balance about the contact ``p = (p_x, p_z)`` for a point mass, eq. (5):

.. math:: \\ddot x = \\frac{(x - p_x)(\\ddot z + G)}{z - p_z}

and with the path ``z = g(x)`` it becomes explicit:

.. math:: \\ddot x = \\frac{(x - p_x)(g''(x)\\,\\dot x^2 + G)}{D(x)}, \\qquad
          D(x) = g(x) - p_z - (x - p_x)\\,g'(x)

``D > 0`` (the path's tangent line passes above the foot) and ``w = \\dot x^2 > 0`` are the
validity conditions. Functions here take plain arrays or CasADi expressions alike.
"""

from __future__ import annotations

G = 9.81  # [m/s^2] gravitational acceleration


def contact_lever(x, z, dz, px, pz):
    """D(x) = g(x) - p_z - (x - p_x) g'(x) [m]: the height of the tangent line above the foot."""
    return z - pz - (x - px) * dz


def sagittal_acceleration(x, xd, z, dz, d2z, px, pz):
    """xdd [m/s^2] from eq. (5)-(6) on the path, given g, g', g'' at x."""
    return sagittal_acceleration_w(x, xd**2, d2z, px, contact_lever(x, z, dz, px, pz))


def sagittal_acceleration_w(x, w, d2z, px, lever):
    """xdd [m/s^2] from eq. (6) given ``w = xd^2`` [m^2/s^2] and the lever ``D`` [m]."""
    return (x - px) * (d2z * w + G) / lever


def dw_dx(x, w, z, dz, d2z, px, pz):
    """d(xd^2)/dx = 2 xdd: the phase-curve ODE, linear in ``w = xd^2`` (scaling by 2 is exact,
    so this is eq. (6) to the last bit)."""
    return 2.0 * sagittal_acceleration_w(x, w, d2z, px, contact_lever(x, z, dz, px, pz))


def vertical_acceleration(w, xdd, dz, d2z):
    """zdd [m/s^2] = g'' xd^2 + g' xdd on the path, from ``w = xd^2`` [m^2/s^2].

    Takes ``w`` rather than ``xd``: the phase curves carry ``w``, and ``sqrt(w)**2 != w`` in
    floating point.
    """
    return d2z * w + dz * xdd


#: ``com_path.max_d2z: auto`` bounds ``|d2z/dx2|`` by this fraction of ``G / v_max^2``
#: (``v_max`` the gait's largest apex velocity), docs/math.md section 2: at apex speed the
#: path's bending then moves the vertical acceleration by at most half of gravity.
AUTO_D2Z_FRACTION = 0.5


def d2z_bound(max_d2z, gait=None) -> float | None:
    """The bound on ``|d2z/dx2|`` [1/m] a ``com_path.max_d2z`` value asks for: the number,
    None (no bound), or for ``"auto"`` :data:`AUTO_D2Z_FRACTION` ``* G / v_max^2`` of ``gait``."""
    if max_d2z != "auto":
        return None if max_d2z is None else float(max_d2z)
    if gait is None:
        raise ValueError("com_path.max_d2z is 'auto', which follows from the gait's apex "
                         "velocity: pass gait=problem.gait, or set max_d2z to a number or None")
    return AUTO_D2Z_FRACTION * G / float(gait.max_apex_velocity) ** 2
