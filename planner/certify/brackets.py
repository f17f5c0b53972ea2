"""Roots on brackets, one or many at once: the certificate's safeguarded Illinois method.

The certificate closes brackets on crossings to a few ulps: the instants the swing foot passes
over the terrain's vertices (:mod:`planner.certify.schedule`, all of a plan's at once) use
:func:`illinois`.

A bracket ``[lo, hi]`` carries a function's values ``flo``, ``fhi`` at its ends, of opposite
sign. A step of regula falsi puts a point ``m`` where the chord through the ends crosses zero,
and ``m`` replaces the end whose sign it shares. The Illinois rule halves the value at an end
kept twice in a row, so that an end on the convex side of the function moves too (superlinear
convergence instead of linear). Two safeguards keep it from stalling: ``m`` is at least a
rounding of the bracket's coordinate inside it (so that an end which has reached the zero is
joined by the other), and a bisection replaces the chord where the last two steps did not halve
the bracket. The bracket is closed when two roundings wide.

The same arithmetic runs on numbers (one bracket, in Python's floats: the integrator locates one
event at a time, where numpy's fixed cost per call would be several times the search's own) and
on arrays (entry by entry, in numpy); :func:`_where`, :func:`_any` and :func:`_quiet` are the
only places that tell them apart.
"""

from __future__ import annotations

from contextlib import nullcontext
from typing import Callable

import numpy as np

__all__ = ["MAX_ITERATIONS", "illinois"]

#: Steps of :func:`illinois` at most (a bracket of doubles closes in a few dozen bisections).
MAX_ITERATIONS = 200
_EPS = float(np.finfo(float).eps)


def _where(cond, a, b):
    """``a`` where ``cond`` holds, else ``b``: entry by entry on arrays, one choice on numbers."""
    if isinstance(cond, np.ndarray):
        return np.where(cond, a, b)
    return a if cond else b


def _any(cond) -> bool:
    """Whether ``cond`` holds anywhere (an array) or at all (a number's comparison)."""
    return bool(cond.any()) if isinstance(cond, np.ndarray) else bool(cond)


def _quiet(values):
    """A context in which numpy does not warn of arithmetic on ``values`` giving NaN or inf
    (a closed bracket's 0 / 0: :func:`_next_point` replaces it); nothing on numbers, where the
    open bracket's values of opposite sign never divide by zero."""
    if isinstance(values, np.ndarray):
        return np.errstate(invalid="ignore", divide="ignore", over="ignore")
    return nullcontext()


def _rounding(lo, hi):
    """A rounding of a bracket's coordinate: ``2 eps max(|lo|, |hi|)``, the least step a new
    point keeps from either end (a bracket is closed at two of them)."""
    a, b = abs(lo), abs(hi)
    return 2.0 * _EPS * _where(a > b, a, b)


def _next_point(lo, hi, flo, fhi, tol, slow):
    """A step's new point in each bracket: where the chord through its ends crosses zero (the
    midpoint where the bracket is ``slow`` to shrink, or the chord is no number), at least
    ``tol`` inside."""
    mid = 0.5 * (lo + hi)
    with _quiet(lo):
        chord = hi - fhi * (hi - lo) / (fhi - flo)
    m = _where(slow | (chord != chord), mid, chord)
    m = _where(m < lo + tol, lo + tol, m)
    return _where(m > hi - tol, hi - tol, m)


def _values(v):
    """A bracket's numbers as a Python float (one bracket) or a float array (many)."""
    return float(v) if np.ndim(v) == 0 else np.asarray(v, float)


def illinois(fun: Callable, lo, hi, flo, fhi, max_iterations: int = MAX_ITERATIONS):
    """The brackets ``[lo, hi]`` closed on a zero of ``fun`` (module docstring).

    Parameters
    ----------
    fun
        The function: ``fun(m)`` is its value at ``m``, a number for one bracket, or for arrays
        an array of values, entry ``i`` that of bracket ``i``'s own function at ``m[i]``.
    lo, hi
        The brackets' ends, ``lo < hi``: numbers (one bracket) or arrays of one shape.
    flo, fhi
        ``fun``'s values there: of opposite sign on each bracket, or one of them zero. A bracket
        without a sign change (or with a NaN) is returned as it is; a NaN met on the way ends
        its bracket's search where it is.
    max_iterations
        Steps at most (:data:`MAX_ITERATIONS`); a bracket still open after them is returned as
        far as it got.

    Returns
    -------
    (near, far)
        The ends of each closed bracket: ``near`` on ``lo``'s side of the zero (``fun`` of the
        sign of ``flo`` there), ``far`` on ``hi``'s side (of the sign of ``fhi``, or zero), at
        most ``4 eps max(|lo|, |hi|)`` apart (a few ulps). Where ``fun`` is zero at an end or at
        a step's point, both are that point. Floats for numbers, arrays for arrays.
    """
    lo, hi, flo, fhi = (_values(v) for v in (lo, hi, flo, fhi))
    side = _where(fhi < 0.0, -1.0, 1.0)       # fun's sign on hi's side: flo < 0 < fhi below
    flo, fhi = flo * side, fhi * side
    at_lo = (flo == 0.0) & (fhi != 0.0)       # a zero at lo: the bracket is that point
    hi, fhi = _where(at_lo, lo, hi), _where(at_lo, 0.0, fhi)
    moved_lo = moved_hi = False               # the end the last step moved
    before, last = np.inf, np.inf             # the widths two steps ago and one step ago
    for _ in range(max_iterations):
        width = hi - lo
        tol = _rounding(lo, hi)
        going = (width > 2.0 * tol) & (flo < 0.0) & (fhi > 0.0)
        if not _any(going):
            break
        m = _where(going, _next_point(lo, hi, flo, fhi, tol, width > 0.5 * before), hi)
        before, last = last, width
        fm = fun(m) * side
        to_hi = going & (fm >= 0.0)           # on hi's side, or the zero: the new hi
        to_lo = going ^ to_hi                 # below zero, or not a number: the new lo
        flo = _where(to_hi & moved_hi, 0.5 * flo, flo)      # lo kept twice: halved
        fhi = _where(to_lo & moved_lo, 0.5 * fhi, fhi)      # hi kept twice: halved
        hi, fhi = _where(to_hi, m, hi), _where(to_hi, fm, fhi)
        lo, flo = _where(to_lo, m, lo), _where(to_lo, fm, flo)
        moved_lo, moved_hi = to_lo, to_hi
    return _where(fhi == 0.0, hi, lo), hi
