"""Polynomials of a few coefficients in Python floats (highest power first, as
:func:`numpy.polyval` takes them): the interpolant through a few points, its value and
derivative, and its real roots in an interval. For three to five points numpy's cost per call is
the whole work; these are its numbers (to rounding), without it.

Users: the Newton refinement's first stencil centre (:mod:`planner.step.newton`) and the lowest
point of each CoM path piece (:func:`planner.geometry.path.lowest_value`).
"""

from __future__ import annotations


def interpolating_polynomial(t, f) -> list[float]:
    """The coefficients (highest power first, as :func:`numpy.polyval` takes them) of the
    polynomial of degree ``len(t) - 1`` through the points ``(t, f)`` (distinct ``t`` of order
    one; ``numpy.polyfit``'s polynomial): Newton's divided differences, expanded."""
    t, c = [float(v) for v in t], [float(v) for v in f]
    n = len(t)
    for k in range(1, n):                  # c[i] = f[t_(i-k), ..., t_i]
        for i in range(n - 1, k - 1, -1):
            c[i] = (c[i] - c[i - 1]) / (t[i] - t[i - k])
    coef = [c[-1]]
    for k in range(n - 2, -1, -1):         # coef (t - t_k) + c_k
        coef = [a - t[k] * b for a, b in zip(coef + [0.0], [0.0] + coef)]
        coef[-1] += c[k]
    return coef


def polynomial_value(coef, u: float) -> float:
    """The polynomial ``coef`` (highest power first) at ``u``: :func:`numpy.polyval`'s Horner
    steps, from 0."""
    y = 0.0
    for c in coef:
        y = y * u + c
    return y


def polynomial_derivative(coef) -> list[float]:
    """The coefficients of the derivative (:func:`numpy.polyder`'s)."""
    m = len(coef) - 1
    return [c * (m - i) for i, c in enumerate(coef[:-1])]


def real_roots(coef, lo: float, hi: float) -> list[float]:
    """The roots in ``[lo, hi]`` where the polynomial ``coef`` (highest power first; leading
    zeros dropped) changes sign, ascending, to rounding.

    The roots of its derivative cut ``[lo, hi]`` into pieces on which it is monotone, so each
    piece holds at most one root, bracketed by the piece's ends and found by safeguarded Newton
    steps (bisection where a step leaves the bracket). A root where the polynomial only
    touches zero (a double root) is found only where its value rounds to zero: as a root of a
    derivative, it is no extremum anyway.
    """
    coef = [float(c) for c in coef]
    while coef and coef[0] == 0.0:
        coef = coef[1:]
    if len(coef) < 2:
        return []
    if len(coef) == 2:
        r = -coef[1] / coef[0]
        return [r] if lo <= r <= hi else []
    d = polynomial_derivative(coef)
    knots = [lo] + [r for r in real_roots(d, lo, hi) if lo < r < hi] + [hi]
    roots = []
    f_a = polynomial_value(coef, lo)
    for a, b in zip(knots[:-1], knots[1:]):
        f_b = polynomial_value(coef, b)
        if f_a == 0.0:
            if not roots or roots[-1] != a:
                roots.append(a)
        elif f_b != 0.0 and (f_a < 0.0) != (f_b < 0.0):
            roots.append(monotone_root(coef, d, a, b, f_a < 0.0))
        f_a = f_b
    if f_a == 0.0 and (not roots or roots[-1] != hi):
        roots.append(hi)
    return roots


def monotone_root(coef, d, a: float, b: float, rising: bool) -> float:
    """The root of ``coef`` in ``(a, b)``, where it is monotone and changes sign (negative at
    ``a`` when ``rising``): Newton steps from the middle, kept inside the shrinking bracket."""
    t = 0.5 * (a + b)
    for _ in range(100):
        f = polynomial_value(coef, t)
        if f == 0.0:
            return t
        if (f < 0.0) == rising:
            a = t
        else:
            b = t
        g = polynomial_value(d, t)
        nxt = t - f / g if g != 0.0 else 0.5 * (a + b)
        if not a < nxt < b:            # the step leaves the bracket: bisect
            nxt = 0.5 * (a + b)
            if not a < nxt < b:        # the bracket is down to two adjacent floats
                return nxt
        if abs(nxt - t) <= 2e-16 * max(1.0, abs(t)):
            return nxt
        t = nxt
    return t
