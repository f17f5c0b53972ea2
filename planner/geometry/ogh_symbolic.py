"""The curves of :mod:`planner.geometry.ogh` with symbolic end points, for the path NLP.

:func:`hermite_curve_casadi` builds, from CasADi 2-vectors, the same rule (condition, polygon,
assembly) as :func:`~planner.geometry.ogh.hermite_curve` builds from numbers, and
:func:`region_margins_casadi` the margins that keep each segment on its rule. CasADi is
imported here, so that the numeric curves (and ``planner verify``) load without it.
"""

from __future__ import annotations

import math

import casadi as ca

from .ogh import (_KIND_OF_REGION, COS_MARGIN, KINDS, LEG_MARGIN, LEG_MAX, TURN_MARGIN,
                  _assemble, _polygon, _wide_legs, ogh_scales)

__all__ = ["hermite_curve_casadi", "region_margins_casadi"]


def hermite_curve_casadi(p0, p1, heading0: float, heading1: float, kind: str,
                         variant: tuple | None = None):
    """The same curve with symbolic end points, for the path NLP.

    Parameters
    ----------
    p0, p1
        CasADi 2-vectors [m] (the heights may be NLP variables).
    heading0, heading1
        Absolute end headings [rad], numbers.
    kind
        ``"line"``, ``"ogh"``, ``"coh2"`` or ``"coh3"``, fixed (from the numeric curve at the warm
        start).
    variant
        ``Curve.variant`` of that numeric curve. Without it ``"ogh"`` uses the closed form,
        ``"coh2"`` the S rule and ``"line"`` the S rule too (which at ``theta = phi = 0`` is the
        straight segment split at its midpoint); ``"coh3"`` needs it (its joint angles are the
        warm start's, held fixed).

    Returns
    -------
    pieces : list
        ``(p0, p1, m0, m1)`` CasADi 2-vectors per piece.
    legs : list
        Leg expressions [m], two per piece; the curve is valid while they stay ``> 0`` (the NLP
        keeps them ``>= eps * L``; :func:`region_margins_casadi` keeps the rule itself).

    Notes
    -----
    Every rule has a symbolic form: ``"line"`` maps to the S rule (a line cannot stay straight
    when its end heights move); the S, wide-C and three-piece rules are analytic in
    ``(theta, phi, L)`` once their discrete choices are fixed.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if variant is None:
        if kind == "coh3":
            raise ValueError("kind 'coh3' needs the numeric curve's variant (its joint angles)")
        variant = ({"line": "S", "ogh": "C", "coh2": "S"}[kind], 0, 0)
    region, k0, k1, *params = variant
    if region == "line":
        region = "S"
    if _KIND_OF_REGION["line" if variant[0] == "line" else region] != kind:
        raise ValueError(f"variant {variant!r} does not match kind {kind!r}")
    theta, phi = _symbolic_angles(p0, p1, heading0, heading1, k0, k1)
    return _assemble(ca, p0, p1, _polygon(ca, region, theta, phi, tuple(params)))


def _symbolic_angles(p0, p1, heading0: float, heading1: float, k0: int, k1: int):
    chord = ca.atan2(p1[1] - p0[1], p1[0] - p0[0])
    return heading0 - chord + 2 * math.pi * k0, heading1 - chord + 2 * math.pi * k1


def region_margins_casadi(p0, p1, heading0: float, heading1: float, variant: tuple) -> list:
    """Expressions kept ``>= 0`` by the path NLP so that each segment keeps its rule.

    For ``"C"`` and same-sign ``"S"`` they are ``>= 0`` exactly where :func:`~planner.geometry.ogh.coh_region` still
    picks that rule, so the symbolic curve of :func:`hermite_curve_casadi` stays the curve that
    :func:`~planner.geometry.ogh.hermite_curve` builds; for the other rules they only keep the curve valid (the
    planner re-checks the rule after solving). ``"C"``: both closed-form legs
    ``>= LEG_MARGIN * L`` (which fixes the signs of ``theta`` and ``phi``) and the turn bound.
    ``"S"`` (same-sign data): the signs, ``cos(beta)``, ``cos(delta) >= COS_MARGIN`` and both
    turn bounds. ``"line"`` has none (the S rule covers
    its neighbourhood). ``"wide-C"``: both legs within ``[LEG_MARGIN, LEG_MAX] * L``;
    ``"three"``: its middle legs positive.
    """
    region, k0, k1, *params = variant
    if region == "line":
        return []
    theta, phi = _symbolic_angles(p0, p1, heading0, heading1, k0, k1)
    limit = math.pi - TURN_MARGIN
    if region == "C":              # both legs positive <=> the chord lies between the tangents
        a0, a1 = ogh_scales(theta, phi, 1.0)
        return [a0 / 2 - LEG_MARGIN, a1 / 2 - LEG_MARGIN, limit - ca.fabs(theta - phi)]
    if region == "S":
        beta, delta = 0.5 * (theta + phi), 0.5 * (theta - phi)
        out = [ca.cos(beta) - COS_MARGIN, ca.cos(delta) - COS_MARGIN,
               limit - ca.fabs(3 * theta + phi) / 2, limit - ca.fabs(theta + 3 * phi) / 2]
        if params and params[0]:       # the sign of same-sign data, recorded by the numeric rule
            out += [params[0] * theta, params[0] * phi]
        return out
    if region == "wide-C":
        a, b = _wide_legs(ca, theta, phi)
        return [a - LEG_MARGIN, b - LEG_MARGIN, LEG_MAX - a, LEG_MAX - b]
    pieces = _polygon(ca, region, theta, phi, tuple(params))
    return [pieces[1][2], pieces[1][3]]
