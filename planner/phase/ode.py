r"""The phase-curve ODE in the path parameter and its closed form (docs/math.md section 3).

On a path piece ``(X(σ), Z(σ))`` the phase variable ``w = xd^2`` obeys the linear ODE

.. math:: \frac{dw}{dσ} = a(σ)\,w + b(σ), \qquad
          b = \frac{2 X' (x - p_x)\,G}{D}, \qquad a = \frac{b\,g''}{G},

so with ``f = 2 X' (x - p_x) / D`` (:func:`factor`), ``a = f g''`` (:func:`rate`),
``b = f G``, ``A = \int a`` and ``E = e^{-A}``:

.. math:: w = e^{A}\Big(w_0 + \int e^{-A} b\Big) = \frac{w_0 + C}{E}, \qquad
          C = \int E\,f\,G \quad (:func:`forcing`, :func:`closed_form`).

The integrals are the caller's (Chebyshev-Lobatto panels, numerically or as CasADi matrix
products). Every function is plain arithmetic, for numpy arrays and CasADi expressions alike:
:mod:`planner.phase.curves` and :mod:`planner.phase.symbolic` both use them.
"""

from __future__ import annotations

import numpy as np

from ..geometry.backend import xp
from ..model.dynamics import G


def factor(dx_dsigma, x, px, lever):
    """``f = 2 X' (x - p_x) / D``: the factor shared by ``a = f g''`` and ``b = f G``.

    ``dx_dsigma`` is ``X'`` [m per unit σ], ``x`` and ``px`` [m], ``lever`` the contact lever
    ``D`` [m] (callers guard ``D > 0``).
    """
    return 2 * dx_dsigma * (x - px) / lever


def rate(f, d2z):
    """``a = f g''`` [1 per unit σ]: the coefficient of ``w`` in the ODE."""
    return f * d2z


def forcing(f, decay):
    """The integrand ``E b = E f G`` of ``C`` [m^2/s^2 per unit σ], ``decay = E = e^{-A}``.

    The numpy and CasADi forms multiply the three factors in different orders,
    ``(f G) E`` and ``(E f) G``: the planned footsteps depend on both orders to the last bit
    (the grid search on the first, the foothold NLP on the second), so each backend keeps its
    own, side by side here.
    """
    if xp(f, decay) is np:
        return f * G * decay
    return decay * f * G


def closed_form(w0, decay, integral):
    """``w = (w0 + C) / E`` [m^2/s^2] from the apex value ``w0 = v^2``, ``E = e^{-A}`` and
    ``C`` (the integral of :func:`forcing`)."""
    return (w0 + integral) / decay
