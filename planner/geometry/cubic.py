"""A cubic in the power basis, ``c0 + c1 s + c2 s^2 + c3 s^3``, for every backend (docs/math.md
section 1).

Every function takes the four coefficients and the parameter as separate arguments and uses
plain arithmetic only, so the same code evaluates numpy arrays (any broadcastable shapes),
Python floats and CasADi ``SX``/``MX``/``DM`` expressions. Each formula is written once here,
with its operations in one fixed order; callers that need the same bits must call the same form.

Three forms exist, because the planner's results depend on the order of the floating-point
operations, not only on the value:

Horner (:func:`value`, :func:`first`, :func:`second`, :func:`third`, :func:`evaluate`)
    At any ``s``: the CoM path, the corridor checks, the phase curves, the CasADi window.
End forms (:func:`end_derivatives`)
    ``P'`` and ``P''`` at ``s = 0`` and ``s = 1`` as sums of coefficients (no multiplication by
    ``s``): the exact end checks of quadratic pieces (x-monotonicity, the ``d2z/dx2`` bound).
Power rows (:func:`value_at_powers`, :func:`first_at_powers`)
    At many fixed ``s`` at once from precomputed rows ``s^k``: one matrix product per
    coefficient, as the CoM path NLP samples every piece.
Derivative rows (:func:`derivative_rows`)
    The value and the first two derivatives at many ``s`` at once: the rows of coefficients
    that take the powers ``(1, s, s^2, s^3)`` of each sample to them, one matrix product for
    all three (and for both coordinates of a piece), as the phase curves sample the path
    (:attr:`planner.geometry.path.ComPath.derivative_rows`).
"""

from __future__ import annotations


def value(c0, c1, c2, c3, s):
    """The cubic at ``s``: ``c0 + s (c1 + s (c2 + s c3))`` (Horner)."""
    return c0 + s * (c1 + s * (c2 + s * c3))


def first(c0, c1, c2, c3, s):
    """First derivative in ``s``: ``c1 + s (2 c2 + 3 s c3)``."""
    return c1 + s * (2 * c2 + 3 * s * c3)


def second(c0, c1, c2, c3, s):
    """Second derivative in ``s``: ``2 c2 + 6 s c3``."""
    return 2 * c2 + 6 * s * c3


def third(c0, c1, c2, c3, s):
    """Third derivative in ``s``: ``6 c3`` (plus ``0 s``, so that it broadcasts like ``s``)."""
    return 6 * c3 + 0 * s


def evaluate(c0, c1, c2, c3, s, derivative: int = 0):
    """The ``derivative``-th s-derivative of the cubic at ``s`` (0 beyond the third).

    Raises
    ------
    ValueError
        ``derivative`` is negative.
    """
    if derivative < 0:
        raise ValueError(f"derivative must be >= 0, got {derivative}")
    if derivative > 3:
        return 0 * c0 + 0 * s
    return (value, first, second, third)[derivative](c0, c1, c2, c3, s)


def end_derivatives(c0, c1, c2, c3):
    """``((P'(0), P''(0)), (P'(1), P''(1)))`` as sums of coefficients.

    ``P'(0) = c1``, ``P''(0) = 2 c2``, ``P'(1) = c1 + 2 c2 + 3 c3``, ``P''(1) = 2 c2 + 6 c3``.
    Not bit-identical to :func:`first` and :func:`second` at ``s = 1`` (another association).
    """
    return (c1, 2 * c2), (c1 + 2 * c2 + 3 * c3, 2 * c2 + 6 * c3)


def power_rows(s):
    """The rows ``(1, s, s^2, s^3)`` of numpy samples ``s`` (1-D), each of shape ``(1, n)``."""
    return tuple(s[None, :] ** k for k in range(4))


def value_at_powers(c0, c1, c2, c3, rows):
    """The cubic at every sample of :func:`power_rows` ``rows``: ``sum_k c_k @ rows[k]``.

    The coefficients are column vectors ``(d, 1)`` (numpy or CasADi); the result is ``(d, n)``.
    """
    return c0 @ rows[0] + c1 @ rows[1] + c2 @ rows[2] + c3 @ rows[3]


def first_at_powers(c0, c1, c2, c3, rows):
    """First derivative at every sample of ``rows``: ``c1 @ 1 + 2 c2 @ s + 3 c3 @ s^2``."""
    return c1 @ rows[0] + 2 * c2 @ rows[1] + 3 * c3 @ rows[2]


def derivative_rows(c0, c1, c2, c3):
    """The rows ``(value, first, second)`` of the cubic against the powers ``(1, s, s^2, s^3)``:
    ``(c0, c1, c2, c3)``, ``(c1, 2 c2, 3 c3, 0)`` and ``(2 c2, 6 c3, 0, 0)``."""
    return ((c0, c1, c2, c3), (c1, 2 * c2, 3 * c3, 0 * c3), (2 * c2, 6 * c3, 0 * c3, 0 * c3))
