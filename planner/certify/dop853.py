"""scipy's DOP853 without the rest of :mod:`scipy.integrate`: its ``solve_ivp`` loop with
terminal events, for the certificate (:mod:`planner.certify.ode`).

``import scipy.integrate`` runs that package's ``__init__``, which loads every integrator,
``scipy.optimize``, ``scipy.special`` and (through scipy's array-API layer) ``numpy.testing``
and ``numpy.f2py``: about three quarters of ``planner solve --no-figures``'s imports. The
certificate needs one class of it, ``DOP853`` (``scipy/integrate/_ivp/rk.py``, with the
``base``, ``common`` and ``dop853_coefficients`` modules beside it). :func:`dop853_class` loads
those four files of the installed scipy, unchanged, as the submodules of a private package
(:data:`PRIVATE`) whose folder is scipy's ``_ivp``, so that their relative imports find each
other and scipy's own ``__init__`` files do not run (``common.py``'s import of
``scipy.sparse``, which DOP853 never uses, deferred to its first use: :data:`DEFERRED_IMPORTS`); once ``scipy.integrate`` is loaded anyway
(a figure, a test), its ``DOP853`` is the one used. Should scipy's layout change, the public
``scipy.integrate.DOP853`` is loaded instead: slower, the same numbers.

:func:`solve_ivp` is ``scipy.integrate.solve_ivp(fun, (t0, t_end), y0, method="DOP853",
rtol=rtol, atol=atol, dense_output=True, events=events)`` for terminal events (each stops the
integration at its first crossing) step for step: the same solver calls, the same event
detection on each accepted step, each root by :func:`brentq` (a transcription of scipy's
``brentq``, its C code, to ``xtol = rtol = 4 eps``) on the step's dense output, the last knot
moved back to the event. tests/certify/test_dop853.py checks it against ``solve_ivp``.
"""

from __future__ import annotations

import builtins
import importlib
import importlib.machinery
import importlib.util
import math
import os
import sys
import threading
from typing import Callable, Sequence

import numpy as np

__all__ = ["PRIVATE", "IvpResult", "brentq", "dop853_class", "solve_ivp"]

#: The private package that holds the four files of scipy's ``integrate/_ivp`` it needs.
PRIVATE = "_planner_scipy_dop853"
#: Machine epsilon, as scipy's ``_ivp.common.EPS``.
EPS = float(np.finfo(float).eps)
#: scipy's messages of a finished integration (``scipy.integrate._ivp.ivp.MESSAGES``).
MESSAGES = {0: "The solver successfully reached the end of the integration interval.",
            1: "A termination event occurred."}

_LOCK = threading.Lock()
_CLASS: list = []


def dop853_class():
    """scipy's ``DOP853`` solver class (see the module's docstring for where it comes from)."""
    loaded = sys.modules.get("scipy.integrate._ivp.rk")
    if loaded is not None:
        return loaded.DOP853
    with _LOCK:
        if not _CLASS:
            _CLASS.append(_load_private())
    return _CLASS[0]


def _load_private():
    try:
        spec = importlib.util.find_spec("scipy")
        roots = list(spec.submodule_search_locations or ()) if spec else []
        folder = next(os.path.join(r, "integrate", "_ivp") for r in roots
                      if os.path.isfile(os.path.join(r, "integrate", "_ivp", "rk.py")))
        package = sys.modules.get(PRIVATE)
        if package is None:
            package = importlib.util.module_from_spec(
                importlib.machinery.ModuleSpec(PRIVATE, None, is_package=True))
            package.__path__ = [folder]
            sys.modules[PRIVATE] = package
        if f"{PRIVATE}.common" not in sys.modules:
            _load_deferring(f"{PRIVATE}.common", os.path.join(folder, "common.py"),
                            DEFERRED_IMPORTS)
        return importlib.import_module(f"{PRIVATE}.rk").DOP853
    except (StopIteration, ImportError, AttributeError, OSError):
        for name in [m for m in sys.modules if m == PRIVATE or m.startswith(PRIVATE + ".")]:
            del sys.modules[name]
        return importlib.import_module("scipy.integrate").DOP853


#: What scipy's ``_ivp/common.py`` imports only for the implicit methods' Jacobians (``find``,
#: ``coo_matrix`` in ``num_jac``), which DOP853 never calls: imported when first called.
#: (``scipy.sparse`` loads scipy's array-API layer, and with it ``numpy.testing`` and
#: ``numpy.f2py``: half of what was left of the certificate's imports.)
DEFERRED_IMPORTS = frozenset({"scipy.sparse"})


class _Deferred:
    """A module imported when one of its functions is first called."""

    def __init__(self, name: str) -> None:
        self._name = name

    def __getattr__(self, attr: str):
        name = self._name

        def call(*args, **kwargs):
            return getattr(importlib.import_module(name), attr)(*args, **kwargs)
        return call


def _load_deferring(name: str, path: str, deferred: frozenset):
    """The module ``name`` from the file ``path``, its ``import`` statements of ``deferred``
    modules given :class:`_Deferred` ones (through that module's own ``__import__``: nothing
    outside it changes)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    real = builtins.__import__

    def imports(what, globals=None, locals=None, fromlist=(), level=0):
        if level == 0 and what in deferred:
            return _Deferred(what)
        return real(what, globals, locals, fromlist, level)

    module.__builtins__ = dict(vars(builtins), __import__=imports)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


class IvpResult:
    """What ``scipy.integrate.solve_ivp`` returns, of it what the certificate reads: ``t``
    (knots), ``y`` (n, knots), ``interpolants`` (one dense output per accepted step),
    ``t_events`` and ``y_events`` (one array per event), ``status`` (0 end, 1 event, -1
    failed), ``message`` and ``nfev``."""

    __slots__ = ("t", "y", "interpolants", "t_events", "y_events", "status", "message", "nfev")

    def __init__(self, t, y, interpolants, t_events, y_events, status, message, nfev):
        self.t, self.y, self.interpolants = t, y, interpolants
        self.t_events, self.y_events = t_events, y_events
        self.status, self.message, self.nfev = status, message, nfev


def brentq(f: Callable[[float], float], xa: float, xb: float, xtol: float, rtol: float,
           maxiter: int = 100) -> float:
    """A root of ``f`` in ``[xa, xb]`` (``f(xa)``, ``f(xb)`` of opposite signs) by Brent's
    method: scipy's ``brentq`` (``scipy/optimize/Zeros/brentq.c``), operation for operation.

    Raises
    ------
    ValueError
        ``f(xa)`` and ``f(xb)`` have the same sign, or ``f`` is NaN somewhere it is taken.
    RuntimeError
        No convergence in ``maxiter`` iterations.
    """
    def value(x: float) -> float:
        fx = float(f(x))
        if fx != fx:
            raise ValueError(f"The function value at x={x} is NaN; solver cannot continue.")
        return fx

    xpre, xcur = float(xa), float(xb)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = value(xpre), value(xcur)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:                                  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:                                             # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry                       # a good short step
            else:
                spre = scur = sbis                            # bisect
        else:
            spre = scur = sbis                                # bisect
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = value(xcur)
    raise RuntimeError(f"brentq: no convergence in {maxiter} iterations")


def _active(g: list, g_new: list, direction: np.ndarray) -> np.ndarray:
    """The events crossed on a step (scipy's ``find_active_events``)."""
    g, g_new = np.asarray(g), np.asarray(g_new)
    up = (g <= 0) & (g_new >= 0)
    down = (g >= 0) & (g_new <= 0)
    either = up | down
    mask = up & (direction > 0) | down & (direction < 0) | either & (direction == 0)
    return np.nonzero(mask)[0]


def solve_ivp(fun: Callable, t0: float, t_end: float, y0, rtol: float, atol,
              events: Sequence[Callable] = ()) -> IvpResult:
    """``scipy.integrate.solve_ivp(fun, (t0, t_end), y0, method="DOP853", rtol=rtol,
    atol=atol, dense_output=True, events=events)`` with every event terminal (its first
    crossing ends the integration); each event may carry a ``direction`` attribute."""
    t0, t_end = float(t0), float(t_end)
    solver = dop853_class()(fun, t0, y0, t_end, vectorized=False, rtol=rtol, atol=atol)
    ts, ys, interpolants = [t0], [y0], []
    direction = np.array([float(getattr(e, "direction", 0)) for e in events])
    g = [e(t0, y0) for e in events]
    t_events = [[] for _ in events]
    y_events = [[] for _ in events]
    status, message = None, None
    while status is None:
        message = solver.step()
        if solver.status == "finished":
            status = 0
        elif solver.status == "failed":
            status = -1
            break
        t_old, t, y = solver.t_old, solver.t, solver.y
        sol = solver.dense_output()
        interpolants.append(sol)
        if len(events):
            g_new = [e(t, y) for e in events]
            active = _active(g, g_new, direction)
            if active.size > 0:
                # every event is terminal: the earliest root ends the integration
                roots = np.asarray([brentq(lambda s, e=events[i]: e(s, sol(s)), t_old, t,
                                           4 * EPS, 4 * EPS) for i in active])
                order = np.argsort(roots) if t > t_old else np.argsort(-roots)
                first, root = int(active[order][0]), roots[order][0]
                t_events[first].append(root)
                y_events[first].append(sol(root))
                status, t = 1, root
                y = sol(t)
            g = g_new
        if len(ts) > 1 and ts[-1] == t:
            interpolants.pop()
        else:
            ts.append(t)
            ys.append(y)
    return IvpResult(np.array(ts), np.vstack(ys).T, interpolants,
                     [np.asarray(te) for te in t_events], [np.asarray(ye) for ye in y_events],
                     status, MESSAGES.get(status, message), solver.nfev)
