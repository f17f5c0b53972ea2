r"""The graph ``z = g(x)`` of a plane curve ``(X(s), Z(s))`` with ``X' > 0`` (docs/math.md
section 3).

.. math:: g' = \frac{Z'}{X'}, \qquad g'' = \frac{Z'' X' - Z' X''}{X'^3}

from the curve's first and second s-derivatives. Plain arithmetic only: the same functions
serve numpy arrays and CasADi expressions (the CoM path, the phase curves in both backends, the
path's ``d2z/dx2`` bound in the CoM path checks and NLP).
"""

from __future__ import annotations


def slope(dx_ds, dz_ds):
    """``g' = Z'/X'`` [-]."""
    return dz_ds / dx_ds


def cross(dx_ds, dz_ds, d2x_ds2, d2z_ds2):
    """``Z'' X' - Z' X''``: the cross product ``P' x P''``, the numerator of ``g''``."""
    return d2z_ds2 * dx_ds - dz_ds * d2x_ds2


def second_derivative(dx_ds, dz_ds, d2x_ds2, d2z_ds2):
    """``g'' = (Z'' X' - Z' X'') / X'^3`` [1/m]. (``X'^3`` as two products: numpy's power
    costs several times more on large arrays, for the same number to about an ulp.)"""
    return cross(dx_ds, dz_ds, d2x_ds2, d2z_ds2) / (dx_ds * dx_ds * dx_ds)


def derivatives(dx_ds, dz_ds, d2x_ds2, d2z_ds2):
    """``(g', g'')`` of the graph from ``X', Z', X'', Z''``."""
    return slope(dx_ds, dz_ds), second_derivative(dx_ds, dz_ds, d2x_ds2, d2z_ds2)
