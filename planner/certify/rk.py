"""The certificate's time integrator: an adaptive explicit Runge-Kutta method, Dormand and
Prince's 8th-order pair with 5th- and 3rd-order error estimators and a 7th-order dense output
(DOP853; Hairer, Norsett and Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
section II.10), with terminal events located on the dense output (docs/math.md section 8).

One step from ``(t, y)`` with step ``h`` takes the 12 stages ``k_i = f(t + c_i h, y + h sum_j
a_ij k_j)`` (``k_1 = f(t, y)``, the last evaluation of the step before) and ``y1 = y + h sum_i
b_i k_i`` (order 8). Its error is estimated from two embedded combinations of the same stages,
``e5 = h sum_i (b_i - bhat_i) k_i`` (``bhat`` of order 5) and ``e3 = h sum_i (b_i - bhh_i) k_i``
(``bhh`` of order 3, on stages 1, 9 and 12), each component scaled by ``sk = atol + rtol *
max(|y|, |y1|)``:

.. math:: \\mathrm{err} = \\frac{E_5}{\\sqrt{n\\,(E_5 + 0.01\\,E_3)}}, \\qquad
          E_p = \\sum_i (e_{p,i} / sk_i)^2

an estimate of order 8 in ``h``, the step being accepted when ``err <= 1`` and the next one
taken as ``h * min(6, max(1/3, 0.9 err^(-1/8)))`` (no growth right after a rejection). An
accepted step costs 12 evaluations (11 stages and ``f(t + h, y1)``, which is also the next
step's first stage) plus 3 for the dense output, a rejected one 11, the start 2 (``f(t0, y0)``
and one Euler step, to choose the first step from the scale of ``f`` and its change).

The dense output on each step is a polynomial of degree 7 in ``theta = (t - t_old) / h``,
built from the step's stages and three more (``c = 0.1, 0.2, 7/9``): ``y`` and ``h f`` at both
ends, of order 7 in between, and so continuous (with its derivative) from step to step. A
terminal event ``g(t, y)`` that changes sign across an accepted step in its direction is located
on that polynomial (regula falsi on the bracket with the Illinois rule, to a few ulps of ``t``:
:func:`planner.certify.brackets.illinois`); the integration then ends there, the step's knot
moved back to the event.

The stages are computed in plain Python floats, component by component: the integrator is
meant for small systems (the certificate's has two components).

The coefficients below are the method's published ones (the ``c``, ``a`` and ``b`` of the pair,
the error estimators' ``b - bhat`` and ``bhh``, the dense output's), written as a tableau;
``tests/certify/test_rk.py`` checks them against the order conditions of every rooted tree
up to order 8 (dense output: 7 at every ``theta``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .brackets import illinois

__all__ = ["DenseOutput", "Event", "Solution", "TooManyEvaluations", "evaluate_many",
           "integrate"]

_SQRT6 = math.sqrt(6.0)

#: Nodes c_1 .. c_16 (stages 1-12 of the step, 13 = the step's end, 14-16 for the dense output).
C = np.array([
    0.0,
    (6.0 - _SQRT6) / 30.0 * 4.0 / 9.0,      # 0.0526001519587677318785587544488
    (6.0 - _SQRT6) / 30.0 * 2.0 / 3.0,      # 0.0789002279381515978178381316732
    (6.0 - _SQRT6) / 30.0,                  # 0.118350341907227396726757197510
    (6.0 + _SQRT6) / 30.0,                  # 0.281649658092772603273242802490
    1.0 / 3.0, 0.25, 4.0 / 13.0, 127.0 / 195.0, 0.6, 6.0 / 7.0, 1.0,
    1.0,
    0.1, 0.2, 7.0 / 9.0,
])

#: The stages' coefficients a_ij, row i (1-based) -> {j: a_ij}.
_A_ROWS = {
    2: {1: 5.26001519587677318785587544488e-2},
    3: {1: 1.97250569845378994544595329183e-2, 2: 5.91751709536136983633785987549e-2},
    4: {1: 2.95875854768068491816892993775e-2, 3: 8.87627564304205475450678981324e-2},
    5: {1: 2.41365134159266685502369798665e-1, 3: -8.84549479328286085344864962717e-1,
        4: 9.24834003261792003115737966543e-1},
    6: {1: 3.7037037037037037037037037037e-2, 4: 1.70828608729473871279604482173e-1,
        5: 1.25467687566822425016691814123e-1},
    7: {1: 3.7109375e-2, 4: 1.70252211019544039314978060272e-1,
        5: 6.02165389804559606850219397283e-2, 6: -1.7578125e-2},
    8: {1: 3.70920001185047927108779319836e-2, 4: 1.70383925712239993810214054705e-1,
        5: 1.07262030446373284651809199168e-1, 6: -1.53194377486244017527936158236e-2,
        7: 8.27378916381402288758473766002e-3},
    9: {1: 6.24110958716075717114429577812e-1, 4: -3.36089262944694129406857109825,
        5: -8.68219346841726006818189891453e-1, 6: 2.75920996994467083049415600797e1,
        7: 2.01540675504778934086186788979e1, 8: -4.34898841810699588477366255144e1},
    10: {1: 4.77662536438264365890433908527e-1, 4: -2.48811461997166764192642586468,
         5: -5.90290826836842996371446475743e-1, 6: 2.12300514481811942347288949897e1,
         7: 1.52792336328824235832596922938e1, 8: -3.32882109689848629194453265587e1,
         9: -2.03312017085086261358222928593e-2},
    11: {1: -9.3714243008598732571704021658e-1, 4: 5.18637242884406370830023853209,
         5: 1.09143734899672957818500254654, 6: -8.14978701074692612513997267357,
         7: -1.85200656599969598641566180701e1, 8: 2.27394870993505042818970056734e1,
         9: 2.49360555267965238987089396762, 10: -3.0467644718982195003823669022},
    12: {1: 2.27331014751653820792359768449, 4: -1.05344954667372501984066689879e1,
         5: -2.00087205822486249909675718444, 6: -1.79589318631187989172765950534e1,
         7: 2.79488845294199600508499808837e1, 8: -2.85899827713502369474065508674,
         9: -8.87285693353062954433549289258, 10: 1.23605671757943030647266201528e1,
         11: 6.43392746015763530355970484046e-1},
}
#: The 8th-order weights b_i (stages 1-12); stage 13 is the step's end, ``a_13,j = b_j``.
_B = {1: 5.42937341165687622380535766363e-2, 6: 4.45031289275240888144113950566,
      7: 1.89151789931450038304281599044, 8: -5.8012039600105847814672114227,
      9: 3.1116436695781989440891606237e-1, 10: -1.52160949662516078556178806805e-1,
      11: 2.01365400804030348374776537501e-1, 12: 4.47106157277725905176885569043e-2}
_A_ROWS[13] = dict(_B)
#: The dense output's three extra stages.
_A_ROWS[14] = {1: 5.61675022830479523392909219681e-2, 7: 2.53500210216624811088794765333e-1,
               8: -2.46239037470802489917441475441e-1, 9: -1.24191423263816360469010140626e-1,
               10: 1.5329179827876569731206322685e-1, 11: 8.20105229563468988491666602057e-3,
               12: 7.56789766054569976138603589584e-3, 13: -8.298e-3}
_A_ROWS[15] = {1: 3.18346481635021405060768473261e-2, 6: 2.83009096723667755288322961402e-2,
               7: 5.35419883074385676223797384372e-2, 8: -5.49237485713909884646569340306e-2,
               11: -1.08347328697249322858509316994e-4, 12: 3.82571090835658412954920192323e-4,
               13: -3.40465008687404560802977114492e-4, 14: 1.41312443674632500278074618366e-1}
_A_ROWS[16] = {1: -4.28896301583791923408573538692e-1, 6: -4.69762141536116384314449447206,
               7: 7.68342119606259904184240953878, 8: 4.06898981839711007970213554331,
               9: 3.56727187455281109270669543021e-1, 13: -1.39902416515901462129418009734e-3,
               14: 2.9475147891527723389556272149, 15: -9.15095847217987001081870187138}
#: b - bhat: the 5th-order error estimator's weights (stages 1-12).
_E5 = {1: 0.1312004499419488073250102996e-1, 6: -0.1225156446376204440720569753e1,
       7: -0.4957589496572501915214079952, 8: 0.1664377182454986536961530415e1,
       9: -0.3503288487499736816886487290, 10: 0.3341791187130174790297318841,
       11: 0.8192320648511571246570742613e-1, 12: -0.2235530786388629525884427845e-1}
#: bhh: the 3rd-order weights of the second estimator (stages 1, 9, 12).
_BHH = {1: 31.0 / 127.0, 9: 12675.0 / 17272.0, 12: 3.0 / 136.0}
#: The dense output's coefficients d_4 .. d_7 (stages 1-16).
_D_ROWS = (
    {1: -0.84289382761090128651353491142e1, 6: 0.56671495351937776962531783590,
     7: -0.30689499459498916912797304727e1, 8: 0.23846676565120698287728149680e1,
     9: 0.21170345824450282767155149946e1, 10: -0.87139158377797299206789907490,
     11: 0.22404374302607882758541771650e1, 12: 0.63157877876946881815570249290,
     13: -0.88990336451333310820698117400e-1, 14: 0.18148505520854727256656404962e2,
     15: -0.91946323924783554000451984436e1, 16: -0.44360363875948939664310572000e1},
    {1: 0.10427508642579134603413151009e2, 6: 0.24228349177525818288430175319e3,
     7: 0.16520045171727028198505394887e3, 8: -0.37454675472269020279518312152e3,
     9: -0.22113666853125306036270938578e2, 10: 0.77334326684722638389603898808e1,
     11: -0.30674084731089398182061213626e2, 12: -0.93321305264302278729567221706e1,
     13: 0.15697238121770843886131091075e2, 14: -0.31139403219565177677282850411e2,
     15: -0.93529243588444783865713862664e1, 16: 0.35816841486394083752465898540e2},
    {1: 0.19985053242002433820987653617e2, 6: -0.38703730874935176555105901742e3,
     7: -0.18917813819516756882830838328e3, 8: 0.52780815920542364900561016686e3,
     9: -0.11573902539959630126141871134e2, 10: 0.68812326946963000169666922661e1,
     11: -0.10006050966910838403183860980e1, 12: 0.77771377980534432092869265740,
     13: -0.27782057523535084065932004339e1, 14: -0.60196695231264120758267380846e2,
     15: 0.84320405506677161018159903784e2, 16: 0.11992291136182789328035130030e2},
    {1: -0.25693933462703749003312586129e2, 6: -0.15418974869023643374053993627e3,
     7: -0.23152937917604549567536039109e3, 8: 0.35763911791061412378285349910e3,
     9: 0.93405324183624310003907691704e2, 10: -0.37458323136451633156875139351e2,
     11: 0.10409964950896230045147246184e3, 12: 0.29840293426660503123344363579e2,
     13: -0.43533456590011143754432175058e2, 14: 0.96324553959188282948394950600e2,
     15: -0.39177261675615439165231486172e2, 16: -0.14972683625798562581422125276e3},
)

STAGES = 16


def _vector(entries: dict[int, float], size: int = STAGES) -> np.ndarray:
    v = np.zeros(size)
    for j, value in entries.items():
        v[j - 1] = value
    return v


#: The full tableau (16 x 16, strictly lower triangular), the weights and estimators (16,).
A = np.stack([_vector(_A_ROWS.get(i, {})) for i in range(1, STAGES + 1)])
B = _vector(_B)
E5 = _vector(_E5)
E3 = B - _vector(_BHH)
D = np.stack([_vector(row) for row in _D_ROWS])
ORDER = 8
DENSE_ORDER = 7



def _sparse(row: np.ndarray) -> tuple[tuple[int, float], ...]:
    return tuple((j, float(v)) for j, v in enumerate(row) if v != 0.0)


# The tableau's nonzero entries, as plain floats: the stages are computed component by component
# in Python (fast for the small systems the certificate integrates, 2 components).
_ROWS = [_sparse(A[i, :i]) for i in range(STAGES)]
_B_ROW, _E5_ROW, _E3_ROW = _sparse(B[:12]), _sparse(E5[:12]), _sparse(E3[:12])
_D_SPARSE = [_sparse(row) for row in D]
_SAFETY = 0.9
_MIN_FACTOR, _MAX_FACTOR = 1.0 / 3.0, 6.0
_EPS = float(np.finfo(float).eps)


class TooManyEvaluations(Exception):
    """The right-hand side would be evaluated more than ``max_evaluations`` times."""

    def __init__(self, evaluations: int) -> None:
        super().__init__(f"more than {evaluations} right-hand-side evaluations")
        self.evaluations = evaluations


@dataclass(frozen=True)
class Event:
    """A terminal event: the integration ends where ``fun(t, y)`` crosses zero in
    ``direction`` (+1 upward, -1 downward, 0 either way)."""

    fun: Callable[[float, Sequence[float]], float]      # (t, y as n floats) -> a number
    direction: float = 0.0


class DenseOutput:
    """The piecewise polynomial through the accepted steps: ``y(t)`` of shape ``(n,) + t.shape``.

    Piece ``k`` covers ``[knots[k], knots[k + 1]]`` (its own step ``h[k]``, longer than the
    knots' spacing on a last step cut back at an event); times outside the knots are
    extrapolated from the first or last piece.
    """

    def __init__(self, knots: np.ndarray, t_old: np.ndarray, h: np.ndarray,
                 coeffs: np.ndarray) -> None:
        self.knots, self.t_old, self.h = knots, t_old, h
        self.coeffs = coeffs          # (pieces, 8, n): the nested form's r_1 .. r_8

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        flat = t.reshape(-1)
        k = np.searchsorted(self.knots, flat, side="right") - 1
        k = np.clip(k, 0, len(self.t_old) - 1)
        s = ((flat - self.t_old[k]) / self.h[k])[:, None]
        r = self.coeffs[k]
        y = _nested(r, s, 1.0 - s)
        return y.T.reshape(y.shape[1:] + t.shape)


def evaluate_many(outputs: Sequence[DenseOutput], times: Sequence[np.ndarray]) -> list[np.ndarray]:
    """``[outputs[i](times[i]) for i ...]`` (1-D times), the polynomials evaluated in one go."""
    pieces, t_all = [], []
    offset = 0
    for o, t in zip(outputs, times):
        t = np.asarray(t, float).reshape(-1)
        k = np.clip(np.searchsorted(o.knots, t, side="right") - 1, 0, len(o.t_old) - 1)
        pieces.append(k + offset)
        t_all.append(t)
        offset += len(o.t_old)
    if not outputs:
        return []
    k = np.concatenate(pieces)
    t_old = np.concatenate([o.t_old for o in outputs])
    h = np.concatenate([o.h for o in outputs])
    coeffs = np.concatenate([o.coeffs for o in outputs])
    s = ((np.concatenate(t_all) - t_old[k]) / h[k])[:, None]
    y = _nested(coeffs[k], s, 1.0 - s).T
    return np.split(y, np.cumsum([t.size for t in t_all])[:-1], axis=1)


def _nested(r: np.ndarray, s, s1):
    """y(theta) of the dense output's nested form, ``r = (r_1 .. r_8)`` on axis -2."""
    inner = r[..., 4, :] + s * (r[..., 5, :] + s1 * (r[..., 6, :] + s * r[..., 7, :]))
    return r[..., 0, :] + s * (r[..., 1, :] + s1 * (r[..., 2, :] + s * (r[..., 3, :] + s1 * inner)))


@dataclass(frozen=True)
class Solution:
    """An integration's outcome.

    ``status`` is ``"event"`` (ended by event number ``event`` at ``t_event``, ``y_event``),
    ``"end"`` (reached ``t_end`` without one) or ``"failed"`` (the step size fell to rounding:
    ``message``). ``t`` are the knots (every accepted step's end, the last one moved back to the
    event), ``y`` the states there (shape ``(len(t), n)``), ``sol`` the dense output and
    ``evaluations`` the right-hand side's evaluations.
    """

    t: np.ndarray
    y: np.ndarray
    sol: DenseOutput
    status: str
    event: int | None
    t_event: float | None
    y_event: np.ndarray | None
    evaluations: int
    steps: int
    rejected: int
    message: str = ""


def integrate(fun: Callable, t0: float, y0, t_end: float, rtol: float, atol,
              events: Sequence[Event] = (), max_evaluations: int | None = None) -> Solution:
    """Integrate ``y' = fun(t, y)`` from ``(t0, y0)`` towards ``t_end > t0`` (module docstring).

    Parameters
    ----------
    fun
        The right-hand side: ``fun(t, y)`` (``y`` a list of n floats) returns n numbers.
    rtol, atol
        Relative and absolute tolerances; ``atol`` a number or one per component.
    events
        Terminal :class:`Event` s; the first one crossed ends the integration.
    max_evaluations
        Raise :class:`TooManyEvaluations` instead of evaluating ``fun`` more often than this.

    The stages are computed in plain Python floats, component by component: the integrator is
    meant for small systems (the certificate's has two components).
    """
    y = [float(v) for v in np.asarray(y0, float).reshape(-1)]
    n = len(y)
    comps = range(n)
    atol_v = [float(v) for v in np.broadcast_to(np.asarray(atol, float), (n,))]
    t = float(t0)
    t_end = float(t_end)
    if not t_end > t:
        raise ValueError("integrate runs forward: t_end must exceed t0")
    cap = math.inf if max_evaluations is None else max_evaluations
    count = 0

    def f(tt: float, yy: list[float]) -> list[float]:
        nonlocal count
        if count >= cap:
            raise TooManyEvaluations(count)
        count += 1
        return [float(v) for v in fun(tt, yy)]

    def combine(row, scale: float, base=None) -> list[float]:
        """base + scale * sum_j a_j k_j over ``row``'s (j, a_j), component by component."""
        acc = [0.0] * n
        for jj, a in row:
            kj = K[jj]
            for c in comps:
                acc[c] += a * kj[c]
        if base is None:
            return [scale * v for v in acc]
        return [b + scale * v for b, v in zip(base, acc)]

    K: list[list[float]] = [[0.0] * n for _ in range(STAGES)]
    K[0] = f(t, y)
    h = _first_step(f, t, y, K[0], t_end - t, rtol, atol_v)
    g_old = [float(ev.fun(t, y)) for ev in events]
    knots, states, olds, steps, pieces = [t], [y], [], [], []
    rejected, last_rejected = 0, False
    status, message, event, t_ev, y_ev = "end", "", None, None, None
    while t < t_end:
        if not h >= 10.0 * _EPS * max(1.0, abs(t)):        # also a NaN step
            status = "failed"
            message = f"step size {h:.3g} s at t = {t:.17g} s fell to rounding"
            break
        last = h >= t_end - t
        if last:
            h = t_end - t
        for i in range(1, 12):
            K[i] = f(t + C[i] * h, combine(_ROWS[i], h, y))
        y_new = combine(_B_ROW, h, y)
        d5, d3 = combine(_E5_ROW, 1.0), combine(_E3_ROW, 1.0)
        e5 = e3 = 0.0
        for c in comps:
            sk = atol_v[c] + rtol * max(abs(y[c]), abs(y_new[c]))
            e5 += (d5[c] / sk) ** 2
            e3 += (d3[c] / sk) ** 2
        deno = e5 + 0.01 * e3
        err = 0.0 if deno == 0.0 else h * e5 / math.sqrt(n * deno)   # NaN: rejected
        if not err <= 1.0:                       # rejected (also a NaN estimate)
            rejected += 1
            last_rejected = True
            h *= max(_MIN_FACTOR, _SAFETY * err ** (-1.0 / ORDER)) if err < math.inf \
                else _MIN_FACTOR
            continue
        t_new = t_end if last else t + h
        K[12] = f(t_new, y_new)
        for i in range(13, STAGES):
            K[i] = f(t + C[i] * h, combine(_ROWS[i], h, y))
        r1 = [b - a for a, b in zip(y, y_new)]
        r2 = [h * k - d for k, d in zip(K[0], r1)]
        r3 = [d - h * k - e for d, k, e in zip(r1, K[12], r2)]
        r = [y, r1, r2, r3] + [combine(row, h) for row in _D_SPARSE]
        # events: the first one crossed in its direction during this step
        g_new = [float(ev.fun(t_new, y_new)) for ev in events]
        hits = []
        for k, ev in enumerate(events):
            if _crossed(g_old[k], g_new[k], ev.direction):
                hits.append((_locate(ev.fun, r, t, h, t_new, g_old[k], g_new[k]), k))
        olds.append(t)
        steps.append(h)
        pieces.append(r)
        if hits:
            t_ev, event = min(hits)
            y_ev = y_new if t_ev == t_new else _nested_point(r, (t_ev - t) / h)
            knots.append(t_ev)
            states.append(y_ev)
            status = "event"
            break
        knots.append(t_new)
        states.append(y_new)
        factor = _SAFETY * err ** (-1.0 / ORDER) if err > 0.0 else _MAX_FACTOR
        factor = min(_MAX_FACTOR, max(_MIN_FACTOR, factor))
        if last_rejected:
            factor = min(factor, 1.0)
        last_rejected = False
        t, y, h = t_new, y_new, h * factor
        K[0] = K[12]
        g_old = g_new
    if not pieces:      # nothing accepted: a constant piece at the start
        olds, steps = [float(t0)], [1.0]
        pieces = [[states[0]] + [[0.0] * n] * 7]
    sol = DenseOutput(np.array(knots), np.array(olds), np.array(steps),
                      np.array(pieces, float).reshape(len(pieces), 8, n))
    return Solution(np.array(knots), np.array(states, float).reshape(len(states), n), sol,
                    status, event, t_ev, None if y_ev is None else np.array(y_ev, float),
                    count, len(knots) - 1, rejected, message)


def _nested_point(r: list[list[float]], s: float) -> list[float]:
    """The dense output's nested form at one theta, ``r`` = (r_1 .. r_8) as lists."""
    s1 = 1.0 - s
    return [r0 + s * (v1 + s1 * (v2 + s * (v3 + s1 * (v4 + s * (v5 + s1 * (v6 + s * v7))))))
            for r0, v1, v2, v3, v4, v5, v6, v7 in zip(*r)]


def _first_step(f, t: float, y: list[float], f0: list[float], span: float, rtol: float,
                atol: list[float]) -> float:
    """The first step [s] from the scale of ``y`` and ``f`` and the change of ``f`` over one
    explicit Euler step (one evaluation): ``(0.01 / max(|f'|, |f|))^(1/8)`` in the tolerances'
    norm, at most 100 times the Euler step and the whole span."""
    sk = [a + rtol * abs(v) for a, v in zip(atol, y)]
    dnf = sum((v / w) ** 2 for v, w in zip(f0, sk))
    dny = sum((v / w) ** 2 for v, w in zip(y, sk))
    h = 1e-6 if dnf <= 1e-10 or dny <= 1e-10 else 0.01 * math.sqrt(dny / dnf)
    h = min(h, span)
    f1 = f(t + h, [v + h * d for v, d in zip(y, f0)])
    der2 = math.sqrt(sum(((b - a) / w) ** 2 for a, b, w in zip(f0, f1, sk))) / h
    der12 = max(abs(der2), math.sqrt(dnf))
    h1 = max(1e-6, h * 1e-3) if der12 <= 1e-15 else (0.01 / der12) ** (1.0 / ORDER)
    return min(100.0 * h, h1, span)


def _crossed(g0: float, g1: float, direction: float) -> bool:
    """Whether an event function going from ``g0`` to ``g1`` crossed zero in ``direction``."""
    up = g0 <= 0.0 <= g1
    down = g0 >= 0.0 >= g1
    if direction > 0:
        return up and g0 != g1
    if direction < 0:
        return down and g0 != g1
    return (up or down) and g0 != g1


def _locate(fun, r: list[list[float]], t: float, h: float, t_new: float, g0: float,
            g1: float) -> float:
    """The time in ``[t, t_new]`` where ``fun(tau, y(tau))`` (``y`` the step's dense output)
    crosses zero, given its values ``g0``, ``g1`` at the ends, of opposite sign (or one zero):
    the end on the crossing's far side (where ``fun`` has the sign of ``g1``, or is zero) of the
    bracket closed to a few ulps of ``t`` (:func:`planner.certify.brackets.illinois`)."""
    def value(tau: float) -> float:
        return float(fun(tau, _nested_point(r, (tau - t) / h)))

    return illinois(value, t, t_new, g0, g1)[1]
