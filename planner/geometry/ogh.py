r"""Optimized geometric Hermite (OGH) curves and their composites (COH), docs/math.md section 1.

Angles are in radians. ``theta`` and ``phi`` are measured counter-clockwise from the chord
``p0 -> p1`` to the end tangents ``V0`` and ``V1`` (the paper's convention) and normalised to
``(-pi, pi]``; headings are absolute, counter-clockwise from +x. Points and lengths are in metres.

Every piece built here is a quadratic Bezier written in cubic Hermite form: with ``lambda`` and
``mu`` the two legs of its control polygon along the unit tangents ``V_start`` and ``V_end``,

.. math:: m_0 = 2 \lambda V_{start}, \qquad m_1 = 2 \mu V_{end},

so ``P''' = 0`` (zero curvature variation, the OGH optimum) and, when ``lambda, mu > 0`` and the
piece turns by less than ``pi``, it has no cusp, loop or inflection. A *turn* is the signed angle
from ``V_start`` to ``V_end``. Below ``L`` is the chord length and ``u(a) = (cos a, sin a)`` in
the chord frame.

Construction rules, tried in this order (:func:`coh_region` reports which one runs):

``"line"``
    ``theta = phi = 0`` (to 1e-13 rad): the straight segment, ``a0 = a1 = L`` (uniform speed).
``"C"`` (kind ``"ogh"``, one piece)
    ``theta * phi < 0`` and ``|theta| + |phi| <= pi - TURN_MARGIN``, and both closed-form legs
    ``L sin(phi)/sin(phi - theta)`` and ``-L sin(theta)/sin(phi - theta)`` are at least
    ``LEG_MARGIN * L``. The turn bound keeps the legs below ``L / sin(TURN_MARGIN)``.
``"S"`` (kind ``"coh2"``, mirrored mean tangent)
    Two pieces joined where the tangent is ``psi = -(theta + phi)/2``. With
    ``beta = (theta + phi)/2`` and ``delta = (theta - phi)/2`` the end legs are
    ``L / (4 cos(delta) cos(beta))`` and the two legs meeting at the joint are
    ``L / (4 cos(beta))`` each: since ``u(theta) + u(phi) = 2 cos(delta) u(beta)`` and
    ``u(beta) + u(-beta) = (2 cos(beta), 0)``, the polygon closes on ``(L, 0)``. The piece turns
    are ``-(3 theta + phi)/2`` and ``(theta + 3 phi)/2``. Used when ``cos(beta)`` and
    ``cos(delta)`` are at least ``COS_MARGIN`` (so every leg lies in ``[L/4, L/(4 COS_MARGIN^2)]``)
    and both turns have magnitude at most ``pi - TURN_MARGIN`` (and at least
    ``(|theta| + |phi|)/4`` when ``theta * phi < 0``, which happens near the axes, where a
    C-shaped datum has a too-short closed-form leg: there the S rule continues the same-sign
    S curves across the axis instead of a near-degenerate single OGH).
    Analytic in ``(theta, phi, L)``, so it also has a CasADi form.
``"wide-C"`` (kind ``"coh2"``)
    ``theta * phi < 0`` and not taken above (``|theta| + |phi|`` near or above ``pi``): the joint
    tangent is the bisector ``psi = (theta + phi)/2`` and each piece has equal legs, ``(a, a)``
    then ``(b, b)``, from the 2x2 system ``a (u(theta) + u(psi)) + b (u(psi) + u(phi)) = (L, 0)``.
    Used when ``LEG_MARGIN * L <= a, b <= LEG_MAX * L`` and the piece turn
    ``(|theta| + |phi|)/2`` is at most ``pi - TURN_MARGIN``.
``"three"`` (kind ``"coh3"``)
    Everything else. The middle piece is symmetric about the chord: it runs from joint tangent
    ``psi1 = sigma * g1`` to ``psi2 = -sigma * g2`` with ``g1, g2`` in ``[pi/6, 5 pi/12]`` and
    ``sigma = +-1`` (a cap or a cup). ``g1`` is the value in that interval that makes the first
    piece's turn closest to a right angle (the turn margin ``min(|t|, pi - |t|)`` is largest);
    likewise ``g2`` for the last piece; ``sigma`` is the sign whose smaller end-piece margin is
    larger (``+1`` on a tie). The end legs are ``L/8``; the two middle polygon legs ``c1, c2``
    solve ``c1 u(psi1) + c2 u(psi2) = (L, 0) - (L/8)(u(theta) + u(phi))`` exactly, and each is
    split equally between the two pieces sharing it. The right-hand side has direction within
    ``asin(1/4) < pi/12`` of the chord and length ``>= 3L/4``, so ``c1, c2 > 0.2 L``: every leg
    is at least ``L/10``, the middle turn lies in ``[pi/3, 5 pi/6]`` and the end-piece turns are
    at least ``pi/12`` away from ``0`` and ``pi`` (checked on a dense grid by the tests).
    Nothing is optimised for length: minimising polygon length drives joints onto the chord and
    legs to zero, the degenerate optimum docs/math.md section 1 warns about.

The rules are continuous inside each region; the curve jumps where the rule (or, for
``"three"``, the choice of ``sigma`` or of an end of the ``g`` interval) switches. Every point of
the ``(theta, phi)`` torus, including ``theta = phi = pi``, gets a valid curve.

Each rule's condition, polygon and assembly is written once and runs on numbers
(:func:`hermite_curve`, one curve), on numpy arrays (:func:`hermite_curves`, many curves of one
rule at once, as the path family builds them) and on CasADi expressions
(:func:`planner.geometry.ogh_symbolic.hermite_curve_casadi`, for the path NLP: a module of its
own, so that the numeric curves load without CasADi).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .backend import xp as _xp
from .hermite import HERMITE_TO_POWER, HermiteSegment, curvature, evaluate_power
from .path import ComPath

#: Smallest leg of a single OGH or a wide-C piece, as a fraction of the chord length [-].
LEG_MARGIN = 0.05
#: Largest leg of a wide-C piece, as a fraction of the chord length [-].
LEG_MAX = 4.0
#: Smallest allowed cos(beta) and cos(delta) of the S rule [-].
COS_MARGIN = 0.25
#: Every piece turn stays this far below pi (and, where stated, above 0) [rad].
TURN_MARGIN = math.pi / 12
#: End legs of the three-piece rule, as a fraction of the chord length [-].
THREE_END_LEG = 1.0 / 8.0
#: Interval of the three-piece joint angles g1, g2 measured from the chord [rad].
THREE_JOINT_RANGE = (math.pi / 6, 5 * math.pi / 12)
#: Chord-relative angles below this are zero (straight segment) [rad].
STRAIGHT_TOL = 1e-13

KINDS = ("line", "ogh", "coh2", "coh3")
_KIND_OF_REGION = {"line": "line", "C": "ogh", "S": "coh2", "wide-C": "coh2", "three": "coh3"}


# -- small helpers ---------------------------------------------------------------------------
def wrap_angle(angle: float) -> float:
    """Normalise an angle [rad] to ``(-pi, pi]``."""
    a = math.remainder(float(angle), 2 * math.pi)
    return math.pi if a == -math.pi else a


def _turn_margin(turn: float) -> float:
    """How far a piece turn [rad] is from 0 and from +-pi."""
    t = abs(wrap_angle(turn))
    return min(t, math.pi - t)


# -- the single OGH --------------------------------------------------------------------------
def ogh_scales(theta, phi, chord_length):
    """Closed-form OGH tangent magnitudes ``(a0, a1)`` [m] (zero curvature variation).

    .. math:: a_0 = \\frac{2 L \\sin\\phi}{\\sin(\\phi - \\theta)}, \\qquad
              a_1 = -\\frac{2 L \\sin\\theta}{\\sin(\\phi - \\theta)}

    Parameters
    ----------
    theta, phi
        Chord-relative tangent angles [rad]; numbers, numpy arrays or CasADi expressions.
    chord_length
        ``L = |p1 - p0|`` [m].

    Returns
    -------
    tuple
        ``(a0, a1)``; ``(L, L)`` for the straight case ``theta = phi = 0`` (numeric input).
        The single OGH is valid iff both are positive (:func:`is_single_ogh`).
    """
    xp = _xp(theta, phi, chord_length)
    if xp is np and np.ndim(theta) == 0 and np.ndim(phi) == 0:
        if abs(theta) <= STRAIGHT_TOL and abs(phi) <= STRAIGHT_TOL:
            return float(chord_length), float(chord_length)
    den = xp.sin(phi - theta)
    return 2 * chord_length * xp.sin(phi) / den, -2 * chord_length * xp.sin(theta) / den


def is_single_ogh(theta: float, phi: float, margin: float = 0.0) -> bool:
    """Whether one OGH piece fits: ``theta * phi < 0`` and ``|theta| + |phi| < pi``.

    Parameters
    ----------
    theta, phi
        Chord-relative tangent angles [rad] (normalised to ``(-pi, pi]`` here).
    margin
        Angular margin [rad]: both angles must be at least ``margin`` away from zero and
        ``|theta| + |phi|`` at most ``pi - margin``.

    Returns
    -------
    bool
        True also for the straight case ``theta = phi = 0``.
    """
    t, f = wrap_angle(theta), wrap_angle(phi)
    if abs(t) <= STRAIGHT_TOL and abs(f) <= STRAIGHT_TOL:
        return True
    return bool(t * f < 0 and min(abs(t), abs(f)) > margin and abs(t) + abs(f) < math.pi - margin)


# -- the region logic ------------------------------------------------------------------------
#: The construction rules in the order :func:`coh_region` tries them; :class:`CurveBatch`
#: records each curve's rule as an index into this tuple.
REGIONS = ("line", "C", "S", "wide-C", "three")
_PIECES = np.array([1, 1, 2, 2, 3])


def _first(a, b):
    """``min(a, b)`` with Python's semantics (``b`` only when ``b < a``), also elementwise."""
    return np.where(b < a, b, a)


def _last(a, b):
    """``max(a, b)`` with Python's semantics (``b`` only when ``b > a``), also elementwise."""
    return np.where(b > a, b, a)


# The conditions of the rules "line", "C", "S" and "wide-C", in the order they are tried, for
# wrapped chord-relative angles: numbers (coh_region, which stops at the first that holds) or
# numpy arrays (hermite_curves, every condition on every element).
def _line_ok(theta, phi):
    return (np.abs(theta) <= STRAIGHT_TOL) & (np.abs(phi) <= STRAIGHT_TOL)


def _c_ok(theta, phi):
    lam, mu = (0.5 * a for a in ogh_scales(theta, phi, 1.0))
    return ((theta * phi < 0) & (np.abs(theta) + np.abs(phi) <= math.pi - TURN_MARGIN)
            & (_first(lam, mu) >= LEG_MARGIN))


def _s_rule_ok(theta, phi):
    beta, delta = 0.5 * (theta + phi), 0.5 * (theta - phi)
    limit = math.pi - TURN_MARGIN
    turns = (np.abs(-(3 * theta + phi) / 2), np.abs((theta + 3 * phi) / 2))
    quarter = 0.25 * (np.abs(theta) + np.abs(phi))
    return ((np.cos(beta) >= COS_MARGIN) & (np.cos(delta) >= COS_MARGIN)
            & (turns[0] <= limit) & (turns[1] <= limit)
            & ((theta * phi >= 0) | ((turns[0] >= quarter) & (turns[1] >= quarter))))


def _wide_ok(theta, phi):
    a, b = _wide_legs(np, theta, phi)
    return ((theta * phi < 0) & (0.5 * (np.abs(theta) + np.abs(phi)) <= math.pi - TURN_MARGIN)
            & (LEG_MARGIN <= _first(a, b)) & (_last(a, b) <= LEG_MAX))


_RULE_CONDITIONS = (_line_ok, _c_ok, _s_rule_ok, _wide_ok)


def _wide_legs(xp, theta, phi):
    """Equal-leg lengths ``(a, b)`` of the wide-C rule in units of L."""
    psi = 0.5 * (theta + phi)
    ax, az = xp.cos(theta) + xp.cos(psi), xp.sin(theta) + xp.sin(psi)
    bx, bz = xp.cos(psi) + xp.cos(phi), xp.sin(psi) + xp.sin(phi)
    det = ax * bz - az * bx
    return bz / det, -az / det


def _three_choice(theta: float, phi: float) -> tuple[int, float, float]:
    """``(sigma, g1, g2)`` of the three-piece rule (see the module docstring)."""
    lo, hi = THREE_JOINT_RANGE

    def best(sigma: int, ideal_base: float, turn) -> tuple[float, float]:
        cands = [min(max(sigma * wrap_angle(ideal_base + s * math.pi / 2), lo), hi)
                 for s in (1, -1)]
        cands += [lo, hi]
        margins = [_turn_margin(turn(g)) for g in cands]
        k = int(np.argmax(margins))
        return cands[k], margins[k]

    options = []
    for sigma in (1, -1):
        g1, m1 = best(sigma, theta, lambda g: sigma * g - theta)
        g2, m3 = best(-sigma, phi, lambda g: phi + sigma * g)
        options.append((min(m1, m3), sigma, g1, g2))
    pick = options[0] if options[0][0] >= options[1][0] else options[1]
    return pick[1], pick[2], pick[3]


def _region_codes(t, f) -> np.ndarray:
    """Index into :data:`REGIONS` of the rule that runs for every element of the numpy arrays
    ``t``, ``f`` of wrapped chord-relative angles [rad] (the first condition that holds)."""
    t, f = np.asarray(t, dtype=float), np.asarray(f, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        holds = [ok(t, f) for ok in _RULE_CONDITIONS]
    return np.select(holds, range(len(holds)), len(holds))


def coh_region(theta: float, phi: float) -> str:
    """Which construction rule runs for chord-relative angles ``(theta, phi)`` [rad].

    Returns
    -------
    str
        ``"line"``, ``"C"`` (single OGH), ``"S"``, ``"wide-C"`` or ``"three"``; the module
        docstring states each rule and its validity margins.
    """
    t, f = wrap_angle(theta), wrap_angle(phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        for code, ok in enumerate(_RULE_CONDITIONS):
            if ok(t, f):
                return REGIONS[code]
    return REGIONS[-1]


# -- rules as control polygons in the chord frame --------------------------------------------
def _polygon(xp, region: str, theta, phi, params: tuple = ()):
    """Pieces ``(angle_start, angle_end, leg_start, leg_end)``, chord frame, legs in units of L."""
    if region == "line":
        return [(0.0, 0.0, 0.5, 0.5)]
    if region == "C":
        a0, a1 = ogh_scales(theta, phi, 1.0)
        return [(theta, phi, 0.5 * a0, 0.5 * a1)]
    if region == "S":
        beta, delta = 0.5 * (theta + phi), 0.5 * (theta - phi)
        end = 1.0 / (4 * xp.cos(delta) * xp.cos(beta))
        joint = 1.0 / (4 * xp.cos(beta))
        return [(theta, -beta, end, joint), (-beta, phi, joint, end)]
    if region == "wide-C":
        psi = 0.5 * (theta + phi)
        a, b = _wide_legs(xp, theta, phi)
        return [(theta, psi, a, a), (psi, phi, b, b)]
    if region == "three":
        sigma, g1, g2 = params
        psi1, psi2 = sigma * g1, -sigma * g2
        k = THREE_END_LEG
        rx = 1.0 - k * (xp.cos(theta) + xp.cos(phi))
        rz = -k * (xp.sin(theta) + xp.sin(phi))
        num = np if xp is np else math         # the joint angles are numbers (or arrays)
        det = num.sin(psi2 - psi1)
        c1 = (rx * num.sin(psi2) - rz * num.cos(psi2)) / det
        c2 = (num.cos(psi1) * rz - num.sin(psi1) * rx) / det
        return [(theta, psi1, k, 0.5 * c1), (psi1, psi2, 0.5 * c1, 0.5 * c2),
                (psi2, phi, 0.5 * c2, k)]
    raise ValueError(f"unknown construction rule {region!r}")


def _assemble(xp, p0, p1, polygon):
    """World-frame Hermite pieces ``(p0, p1, m0, m1)`` and legs [m] from a chord-frame polygon.

    ``p0``, ``p1`` are CasADi 2-vectors, or numpy arrays ``(2,)`` or ``(n, 2)`` (``n`` curves of
    one rule at once, the polygon's angles and legs then ``(n,)`` arrays); every vector comes
    out in the points' shape. The arithmetic is the same, element by element, for one curve and
    for many.
    """
    if xp is not np:              # CasADi symbols
        def comp(p, k):
            return p[k]

        def vec(a, b):
            return xp.vertcat(a, b)

        def scale(k, v):
            return k * v
    else:
        def comp(p, k):
            return p[..., k]

        def vec(a, b):          # a and b have one shape
            if np.ndim(a) == 0:
                return np.array([a, b], dtype=float)
            out = np.empty(np.shape(a) + (2,))
            out[..., 0], out[..., 1] = a, b
            return out

        def scale(k, v):
            return k * v if np.ndim(k) == 0 else k[..., None] * v

    dx, dz = comp(p1, 0) - comp(p0, 0), comp(p1, 1) - comp(p0, 1)
    length = xp.sqrt(dx * dx + dz * dz)
    ex, ez = dx / length, dz / length

    def u(angle):  # unit vector at chord-relative ``angle``, in world coordinates
        c, s = xp.cos(angle), xp.sin(angle)
        return vec(ex * c - ez * s, ez * c + ex * s)

    start = vec(comp(p0, 0), comp(p0, 1))
    pieces, legs = [], []
    for i, (alpha, beta, lam, mu) in enumerate(polygon):
        m0 = scale(2 * lam * length, u(alpha))
        m1 = scale(2 * mu * length, u(beta))
        end = vec(comp(p1, 0), comp(p1, 1)) if i == len(polygon) - 1 else start + 0.5 * (m0 + m1)
        pieces.append((start, end, m0, m1))
        legs += [lam * length, mu * length]
        start = end
    return pieces, legs


# -- the curve -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Curve:
    """An OGH (one piece) or COH (two or three OGH pieces) joined with G1 continuity.

    Parameters
    ----------
    segments
        The Hermite pieces in order; each unpacks as ``(p0, p1, m0, m1)`` numpy arrays [m].
    kind
        ``"line"``, ``"ogh"``, ``"coh2"`` or ``"coh3"``.
    region
        The construction rule that ran (see :func:`coh_region`).
    leg_lengths
        Control-polygon legs [m], two per piece (start leg, end leg); all positive when valid.
    variant
        What :func:`~planner.geometry.ogh_symbolic.hermite_curve_casadi` needs to rebuild the same rule symbolically:
        ``(region, k0, k1, *params)`` with ``k0, k1`` the turns of 2 pi added when normalising
        ``heading - chord angle``; ``params`` is ``(sigma, g1, g2)`` for ``"three"`` and the
        common sign of ``theta`` and ``phi`` for ``"S"``.
    """

    segments: tuple[HermiteSegment, ...]
    kind: str
    region: str = ""
    leg_lengths: tuple[float, ...] = ()
    variant: tuple = ()

    @property
    def n_pieces(self) -> int:
        return len(self.segments)

    def _piece(self, u) -> tuple[np.ndarray, np.ndarray]:
        u = np.asarray(u, dtype=float)
        i = np.clip(np.floor(u).astype(int), 0, self.n_pieces - 1)
        return i, u - i

    def evaluate(self, u, derivative: int = 0) -> np.ndarray:
        """Point (or ``derivative``-th derivative in the piece parameter) at ``u`` in
        ``[0, n_pieces]``, piece ``i`` covering ``[i, i + 1]``; shape ``(..., 2)`` [m]."""
        i, s = self._piece(u)
        coeffs = np.stack([seg.coefficients() for seg in self.segments])
        return evaluate_power(coeffs[i], s, derivative)

    def arc_length(self) -> float:
        """Total arc length [m]."""
        return float(sum(seg.arc_length() for seg in self.segments))

    def curvature(self, u) -> np.ndarray:
        """Signed curvature [1/m] at ``u`` in ``[0, n_pieces]``."""
        return curvature(self.evaluate(u, 1), self.evaluate(u, 2))

    def legs(self) -> np.ndarray:
        """Control-polygon leg lengths [m], two per piece; all > 0 for a valid curve."""
        return np.asarray(self.leg_lengths, dtype=float)

    def to_path(self) -> ComPath:
        """This curve as a :class:`~planner.geometry.path.ComPath` (meaningful when x-monotone)."""
        return ComPath(self.segments)


def _build(p0, p1, theta: float, phi: float, k0: int, k1: int) -> Curve:
    p0 = np.asarray(p0, dtype=float).reshape(2)
    p1 = np.asarray(p1, dtype=float).reshape(2)
    if not np.linalg.norm(p1 - p0) > 0.0:
        raise ValueError(f"p0 and p1 coincide ({p0.tolist()}): the chord has zero length")
    region = coh_region(theta, phi)
    if region == "three":
        params = _three_choice(theta, phi)
    elif region == "S":
        params = (float(_s_sign(theta, phi)),)
    else:
        params = ()
    pieces, legs = _assemble(np, p0, p1, _polygon(np, region, theta, phi, params))
    segments = tuple(HermiteSegment.make(*piece) for piece in pieces)
    return Curve(segments, _KIND_OF_REGION[region], region, tuple(float(v) for v in legs),
                 (region, k0, k1, *params))


def _s_sign(theta, phi):
    """The S rule's parameter: the common sign of same-sign data, 0 for the C-quadrant
    fallback (numbers or arrays)."""
    return np.where(theta * phi >= 0, np.sign(theta + phi), 0.0)


@dataclass(frozen=True, eq=False)
class CurveBatch:
    """Many OGH/COH curves as arrays, built at once by :func:`hermite_curves`.

    Curve ``k`` is the one :func:`hermite_curve` builds from the same data (:meth:`curve`
    makes that :class:`Curve`); its pieces are ``hermite[k, :n_pieces[k]]``.

    Attributes
    ----------
    hermite
        ``(n, 3, 4, 2)``: per piece the rows ``p0, p1, m0, m1`` [m]; NaN beyond a curve's pieces.
    legs
        ``(n, 6)``: the control-polygon legs [m], two per piece; NaN beyond.
    region
        ``(n,)``: each curve's construction rule, an index into :data:`REGIONS`.
    turns
        ``(n, 2)``: ``k0, k1`` of :attr:`Curve.variant`.
    params
        ``(n, 3)``: the rule's parameters of :attr:`Curve.variant` (``"S"``: the sign, then NaN;
        ``"three"``: ``sigma, g1, g2``; NaN for the other rules).
    """

    hermite: np.ndarray
    legs: np.ndarray
    region: np.ndarray
    turns: np.ndarray
    params: np.ndarray

    def __len__(self) -> int:
        return len(self.region)

    @property
    def n_pieces(self) -> np.ndarray:
        """Pieces of every curve, ``(n,)``."""
        return _PIECES[self.region]

    def coefficients(self, index) -> np.ndarray:
        """Power-basis coefficients ``(m, pieces, 4, 2)`` of the curves ``index`` (all with the
        same number of pieces): :meth:`HermiteSegment.coefficients` of every piece."""
        pieces = set(self.n_pieces[index].tolist())
        if len(pieces) != 1:
            raise ValueError(f"the curves have different numbers of pieces: {sorted(pieces)}")
        return HERMITE_TO_POWER @ self.hermite[index, :pieces.pop()]

    def curve(self, k: int) -> Curve:
        """Curve ``k`` as a :class:`Curve`."""
        code = int(self.region[k])
        region, n = REGIONS[code], int(_PIECES[code])
        segments = tuple(HermiteSegment.make(*self.hermite[k, j]) for j in range(n))
        p = self.params[k]
        params = ((float(p[0]),) if region == "S" else
                  (int(p[0]), float(p[1]), float(p[2])) if region == "three" else ())
        variant = (region, int(self.turns[k, 0]), int(self.turns[k, 1]), *params)
        return Curve(segments, _KIND_OF_REGION[region], region,
                     tuple(float(v) for v in self.legs[k, :2 * n]), variant)


def _wrap_angles(angles) -> np.ndarray:
    """:func:`wrap_angle` of every element: an angle in ``[-pi, pi]`` is kept as it is (``-pi``
    becomes ``pi``), exactly as ``math.remainder`` keeps it; the others are wrapped one by one."""
    a = np.asarray(angles, dtype=float)
    out = np.where(a == -math.pi, math.pi, a)
    far = np.abs(a) > math.pi
    if far.any():
        out[far] = [wrap_angle(v) for v in a[far].tolist()]
    return out


def hermite_curves(p0, p1, heading0: float, heading1: float) -> CurveBatch:
    """Many OGH/COH curves at once: curve ``k`` from ``p0[k]`` to ``p1[k]`` [m], ``(n, 2)``
    arrays (broadcast), with the absolute end headings [rad] shared by all.

    The same curves as :func:`hermite_curve` one by one, from the same formulas: the chord
    angles by ``math.atan2`` per curve, the rules' conditions (:func:`coh_region`) and
    :func:`_polygon`, :func:`_assemble` on arrays of every curve of one rule, and the
    three-piece rule's discrete choice per curve of that rule.
    """
    p0, p1 = np.broadcast_arrays(np.asarray(p0, dtype=float), np.asarray(p1, dtype=float))
    p0, p1 = p0.reshape(-1, 2), p1.reshape(-1, 2)
    n = len(p0)
    d = p1 - p0
    bad = ~(np.linalg.norm(d, axis=-1) > 0.0)
    if bad.any():
        at = p0[np.argmax(bad)].tolist()
        raise ValueError(f"p0 and p1 coincide ({at}): the chord has zero length")
    chord = np.array(list(map(math.atan2, d[:, 1].tolist(), d[:, 0].tolist())), dtype=float)
    raw0, raw1 = heading0 - chord, heading1 - chord
    t, f = _wrap_angles(raw0), _wrap_angles(raw1)
    turns = np.stack([np.rint((t - raw0) / (2 * math.pi)), np.rint((f - raw1) / (2 * math.pi))],
                     axis=-1).astype(int)
    region = _region_codes(t, f)
    params = np.full((n, 3), np.nan)
    hermite = np.full((n, 3, 4, 2), np.nan)
    legs = np.full((n, 6), np.nan)
    for code in np.unique(region).tolist():
        idx = np.flatnonzero(region == code)
        name = REGIONS[code]
        if name == "S":
            params[idx, 0] = _s_sign(t[idx], f[idx])
        elif name == "three":
            params[idx] = [_three_choice(a, b) for a, b in zip(t[idx].tolist(), f[idx].tolist())]
        rule = tuple(params[idx].T) if name == "three" else ()
        pieces, piece_legs = _assemble(np, p0[idx], p1[idx],
                                       _polygon(np, name, t[idx], f[idx], rule))
        for j, piece in enumerate(pieces):
            hermite[idx, j] = np.stack(piece, axis=1)
        legs[idx, :len(piece_legs)] = np.stack(np.broadcast_arrays(*piece_legs), axis=-1)
    return CurveBatch(hermite, legs, region, turns, params)


def ogh_curve(p0, p1, theta: float, phi: float) -> Curve:
    """The OGH/COH curve from ``p0`` to ``p1`` with chord-relative end angles [rad].

    Parameters
    ----------
    p0, p1
        End points [m], distinct.
    theta, phi
        Angles [rad] counter-clockwise from the chord ``p0 -> p1`` to ``V0`` and ``V1``.

    Returns
    -------
    Curve
        One piece for an OGH, two or three for a COH (rule in the module docstring).
    """
    t, f = wrap_angle(theta), wrap_angle(phi)
    k0, k1 = round((t - theta) / (2 * math.pi)), round((f - phi) / (2 * math.pi))
    return _build(p0, p1, t, f, k0, k1)


def _relative_angles(p0, p1, heading0: float, heading1: float) -> tuple[float, float, int, int]:
    chord = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
    raw0, raw1 = heading0 - chord, heading1 - chord
    t, f = wrap_angle(raw0), wrap_angle(raw1)
    return t, f, round((t - raw0) / (2 * math.pi)), round((f - raw1) / (2 * math.pi))


def hermite_curve(p0, p1, heading0: float, heading1: float) -> Curve:
    """The OGH/COH curve from ``p0`` to ``p1`` with absolute end headings [rad, ccw from +x].

    Converts the headings to chord-relative angles and builds as :func:`ogh_curve` does.
    """
    p0 = np.asarray(p0, dtype=float).reshape(2)
    p1 = np.asarray(p1, dtype=float).reshape(2)
    return _build(p0, p1, *_relative_angles(p0, p1, heading0, heading1))
