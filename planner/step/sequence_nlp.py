"""The whole-sequence NLP: Ipopt over every foothold after F0, the apex velocities and the step
transitions of a plan at once (docs/math.md section 7).

Variables: each foothold's global path coordinate ``sigma_k`` (its x is X(sigma_k), its z the
line of the terrain piece it stays on), each step's transition coordinate, and the apex velocity
over every foothold (fixed by equal bounds where the gait gives it). A step is a set of CasADi
Functions of its five variables (:class:`StepFunctions`: cost, constraint rows and their exact
derivatives), with its path window, its two terrain lines and the limits' numbers as inputs.
They are mapped over the steps of each window size in one MX graph, and Ipopt's gradient,
Jacobian and Hessian are assembled from the steps' own. Every step sees the path through a
window of its own (first piece and size from the feet's ranges, :func:`sequence_windows`), as
the per-step foothold NLP does; the NLP is built once per structure and thread and re-solved
with parameters.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..caching import per_thread_cache
from ..geometry.path import ComPath
from ..model.dynamics import contact_lever, sagittal_acceleration_w, vertical_acceleration
from ..model.limits import Limit, Stance
from ..phase.symbolic import PathWindow
from .costs import NoSymbolicForm, StepCost, StrainEnergy
from .foot_nlp import _LEVER_MIN, _W_MIN, IPOPT_DEFAULTS

#: The margins (order, D, w, the stance and step limits) must be at least this [in their own
#: units]: Ipopt (with its bound relaxation off) ends within its tolerance of an active bound,
#: on either side, and the exact re-evaluation rejects any excess above 0.
CONSTRAINT_MARGIN = 1e-9

#: Ipopt options of the sequence NLP over the foothold NLP's: started at the warm start (not
#: pushed 1% into the interior of the bounds, which moved the footholds off the piece ends
#: the warm start stands on, and a large initial barrier parameter then lost it), with the
#: monotone barrier update (the adaptive one diverged from warm starts on shipped problems),
#: and no relaxation of the bounds (the answer must satisfy the limits as the exact
#: evaluation checks them).
SEQUENCE_IPOPT = {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-8,
                  "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6,
                  "ipopt.slack_bound_push": 1e-6, "ipopt.slack_bound_frac": 1e-6,
                  "ipopt.bound_relax_factor": 0.0}


@dataclass(frozen=True)
class SequenceSetup:
    """What one whole-sequence solve needs besides the path (N steps, N+1 footholds).

    ``first`` (2,) is F0 [m] and ``first_slope`` the terrain slope under it; ``lines`` (N, 2)
    the ``(slope, intercept)`` of the terrain piece each foothold after F0 stays on, and
    ``x_bounds`` (N, 2) its x-range there [m]; ``v_bounds`` (N+1, 2) the apex velocity bounds
    [m/s] (equal where it is given); ``max_dv`` the bound on ``|v[k+1] - v[k]|`` [m/s] or None;
    ``step_length`` the step window [m]; ``warm_x`` (N,), ``warm_tp`` (N,) and ``warm_v`` (N+1,)
    the warm start's footholds, transitions [m] and apex velocities; ``objective_scale`` about
    1 / the magnitude of the total cost, so that Ipopt converges relative to it.
    """

    first: np.ndarray
    first_slope: float
    lines: np.ndarray
    x_bounds: np.ndarray
    v_bounds: np.ndarray
    max_dv: float | None
    step_length: tuple[float, float]
    warm_x: np.ndarray
    warm_tp: np.ndarray
    warm_v: np.ndarray
    objective_scale: float = 1.0

    @property
    def n_steps(self) -> int:
        return len(self.lines)


@dataclass(frozen=True)
class SequenceSolution:
    """One whole-sequence solve: the footholds after F0, transitions, velocities, Ipopt's report."""

    feet: np.ndarray          # (N, 2) [m]
    transitions: np.ndarray   # (N,) x [m]
    velocities: np.ndarray    # (N+1,) [m/s], F0's first
    step_costs: np.ndarray    # (N,) the NLP's own cost of each step
    status: str
    success: bool
    iterations: int
    seconds: float

    @property
    def cost(self) -> float:
        return float(np.sum(self.step_costs))


def tighten_bounds(setup_first_x: float, x_bounds: np.ndarray, step_length,
                   warm_x: np.ndarray) -> np.ndarray:
    """Foothold x-ranges (N, 2) [m] narrowed by what the step window implies between neighbours
    (forward from F0 and backward from the last foothold; the feasible set is unchanged), each
    kept around its warm start."""
    lo_step, hi_step = step_length
    b = np.array(x_bounds, float)
    n = len(b)
    prev_lo = prev_hi = float(setup_first_x)
    for k in range(n):
        b[k, 0] = max(b[k, 0], prev_lo + lo_step)
        b[k, 1] = min(b[k, 1], prev_hi + hi_step)
        prev_lo, prev_hi = b[k]
    for k in range(n - 1, 0, -1):
        b[k - 1, 0] = max(b[k - 1, 0], b[k, 0] - hi_step)
        b[k - 1, 1] = min(b[k - 1, 1], b[k, 1] - lo_step)
    b[:, 0] = np.minimum(b[:, 0], warm_x)
    b[:, 1] = np.maximum(b[:, 1], warm_x)
    return b


def sequence_windows(path: ComPath, sigma0: float, sigma_bounds: np.ndarray):
    """Each step's first path piece ``k0`` (N,) and window size (N,): step k's window holds the
    back foot's and the front foot's whole coordinate ranges (so the transition's too)."""
    n_seg = path.n_segments
    lo = np.concatenate([[sigma0], sigma_bounds[:-1, 0]])
    hi = sigma_bounds[:, 1]
    k0 = np.clip(np.floor(lo + 1e-12).astype(int), 0, n_seg - 1)
    pieces = np.maximum(1, np.ceil(hi - k0 - 1e-9).astype(int))
    k0 = np.minimum(k0, np.maximum(n_seg - pieces, 0))
    return k0, pieces


def setup_windows(path: ComPath, setup: SequenceSetup):
    """F0's path coordinate, the footholds' coordinate ranges (N, 2) (x-ranges narrowed by
    :func:`tighten_bounds`), each step's first piece (N,) and window size (N,)."""
    x0 = float(setup.first[0])
    xb = tighten_bounds(x0, setup.x_bounds, setup.step_length, setup.warm_x)
    idx, s = path.locate(np.concatenate([[x0], xb.ravel()]))
    sig = idx + s
    sb = sig[1:].reshape(-1, 2)
    k0, pieces = sequence_windows(path, float(sig[0]), sb)
    return float(sig[0]), sb, k0, pieces


def window_coefficients(path: ComPath, k0: int, pieces: int) -> np.ndarray:
    """The packed coefficients of ``pieces`` path pieces from ``k0`` (padded past the path's end
    with straight continuations, as the per-step NLP does)."""
    coeffs = np.array(path.coeffs[k0:k0 + pieces])
    while len(coeffs) < pieces:
        end, tangent = path.segments[-1].p1, path.segments[-1].m1
        pad = np.array([end, tangent, [0.0, 0.0], [0.0, 0.0]])
        coeffs = np.concatenate([coeffs, pad[None]])
    return PathWindow.pack(coeffs)


def _limit_symbols(limits: tuple[Limit, ...]):
    sizes = [len(lim.values()) for lim in limits]
    lim_par = ca.SX.sym("limits", sum(sizes))
    offsets = np.cumsum([0] + sizes)
    values = [[lim_par[k] for k in range(a, b)] for a, b in zip(offsets[:-1], offsets[1:])]
    return lim_par, values


#: The decision variables a step sees, in the order of its ``z`` input (the first three only
#: where the apex velocities are given: they are then the last two numbers of ``par``).
STEP_VARIABLES = ("u_back", "u_front", "u_tp", "v_back", "v_front")


@dataclass(frozen=True)
class StepFunctions:
    """One step of the sequence as CasADi Functions of ``z`` (:data:`STEP_VARIABLES`: the
    window coordinates of the back foot, the front foot and the transition, and the two apex
    velocities [m/s]) and ``par`` (the window's path coefficients (8 P), the two terrain lines
    (back slope, intercept, front slope, intercept) and the limits' numbers). With fixed
    velocities ``z`` holds the three coordinates and ``par`` ends with the two velocities: the
    derivatives then have three columns, not five (the same functions of the coordinates).

    ``rows`` are the step's constraint rows: the residual ``w_back - w_front`` at the
    transition, the step length [m], then the margins (>= 0 where the step is feasible: the
    order ``u_back <= u_tp <= u_front``, D and w at every node, every stance limit at every
    node, every step limit). ``value(z, par) -> (cost, rows)``, ``grad(z, par) -> (cost,
    dcost/dz)``, ``jac(z, par) -> (rows, drows/dz)``, ``hess(z, par, lam_f, lam_rows) ->
    triu(d2 L/dz2)`` with ``L = lam_f cost + lam_rows . rows``.
    """

    value: ca.Function
    grad: ca.Function
    jac: ca.Function
    hess: ca.Function

    @property
    def n_rows(self) -> int:
        return self.value.size1_out(1)

    @property
    def n_par(self) -> int:
        return self.value.size1_in(1)

    @property
    def n_z(self) -> int:
        return self.value.size1_in(0)


@per_thread_cache(maxsize=16)
def step_functions(pieces: int, nodes: int, cost: StepCost, limits: tuple[Limit, ...],
                   free_velocities: bool = True) -> StepFunctions:
    """The Functions of one step (built once per structure and thread); with
    ``free_velocities`` False the two velocities are parameters (the last of ``par``)."""
    z = ca.SX.sym("z", len(STEP_VARIABLES) if free_velocities else 3)
    speeds = z[3:5] if free_velocities else ca.SX.sym("v", 2)
    ub, uf, ut = (z[i] for i in range(3))
    vb, vf = speeds[0], speeds[1]
    coeffs = ca.SX.sym("coeffs", 8 * pieces)
    lines = ca.SX.sym("lines", 4)
    lim_par, lim_values = _limit_symbols(limits)
    win = PathWindow(pieces, coeffs)
    xb, _ = win.point(ub)
    xf, _ = win.point(uf)
    xt, _ = win.point(ut)
    pzb = lines[0] * xb + lines[1]
    pzf = lines[2] * xf + lines[3]
    back = win.curve((xb, pzb), vb, ub, ut, True, nodes)
    front = win.curve((xf, pzf), vf, uf, ut, False, nodes)
    value = cost.symbolic(back, front, xb, xf, nodes)
    if value is None:
        raise NoSymbolicForm(f"the cost {type(cost).__name__} has no symbolic form: the "
                             "whole-sequence NLP needs one")
    margins = [ut - ub, uf - ut]
    stance = [lim for lim in limits if lim.stance]
    for curve, (px, pz), slope in ((back, (xb, pzb), lines[0]), (front, (xf, pzf), lines[2])):
        for X, Z, dz, d2z, w, active in zip(curve.x, curve.z, curve.dz, curve.d2z, curve.w,
                                            curve.active):
            lever = contact_lever(X, Z, dz, px, pz)
            node = [lever - _LEVER_MIN, w - _W_MIN]
            if stance:
                xdd = sagittal_acceleration_w(X, w, d2z, px, lever)
                here = Stance(X, Z, px, pz, w, vertical_acceleration(w, xdd, dz, d2z), slope)
                node += [-lim.stance_excess(here, vals)
                         for lim, vals in zip(limits, lim_values) if lim.stance]
            # Panels the curve does not reach impose nothing.
            margins.extend(ca.if_else(active, m, 1.0) for m in node)
    for lim, vals in zip(limits, lim_values):
        if not lim.stance:
            margins.extend(-e for e in lim.step_excess(xb, xf, xt, vals))
    rows = ca.vertcat(back.w_end - front.w_end, xf - xb, *margins)
    par = ca.vertcat(coeffs, lines, lim_par, *([] if free_velocities else [speeds]))
    lam_f = ca.SX.sym("lam_f")
    lam = ca.SX.sym("lam_rows", rows.numel())
    hess = ca.triu(ca.hessian(lam_f * value + ca.dot(lam, rows), z)[0])
    return StepFunctions(
        ca.Function("step_value", [z, par], [value, rows]),
        ca.Function("step_grad", [z, par], [value, ca.gradient(value, z)]),
        ca.Function("step_jac", [z, par], [rows, ca.jacobian(rows, z)]),
        ca.Function("step_hess", [z, par, lam_f, lam], [hess]))


def _column_rows(sp: ca.Sparsity) -> list[list[int]]:
    """The rows of each column's structural nonzeros, in storage order."""
    row, colind = sp.row(), sp.colind()
    return [list(row[colind[c]:colind[c + 1]]) for c in range(sp.size2())]


def _nonzeros(expr):
    """The structural nonzeros of a sparse MX, as a dense column."""
    return ca.sparsity_cast(expr, ca.Sparsity.dense(expr.nnz(), 1))


def _assembled(n_rows: int, n_cols: int, entries, sources):
    """A sparse MX of ``(row, col, source)`` entries summed where they coincide: ``sources``
    is the dense column the entries' values are read from."""
    rows, cols, src = (list(v) for v in zip(*entries)) if entries else ([], [], [])
    sp, mapping = ca.Sparsity.triplet(n_rows, n_cols, rows, cols, True)
    gather = ca.DM.triplet(list(mapping), src, ca.DM.ones(len(src)), sp.nnz(), sources.numel())
    return ca.MX(sp, ca.mtimes(gather, sources))


class SequenceNLP:
    """Build once per structure, solve many times.

    Parameters
    ----------
    pieces
        The path pieces of each step's window (N,), see :func:`sequence_windows`.
    nodes
        Chebyshev-Lobatto nodes per panel.
    limits
        The limits imposed as constraints (``StepModel.nlp_limits``: stance and step limits);
        their numbers are parameters.
    cost
        The step cost; it must have a symbolic form.
    max_iter, ipopt_options
        Ipopt's iteration limit and further options over :data:`SEQUENCE_IPOPT`.
    free_velocities
        False where every apex velocity is given (equal bounds, within the |dv| bound): they
        are then parameters, not variables (the same NLP, Ipopt removes fixed variables
        anyway, with three-column step derivatives instead of five).

    Variables ``x``: the footholds' path coordinates (N), the transitions' (N), the apex
    velocities (N+1, F0's first; parameters after the windows' coefficients when not free).
    Constraints ``g``: every step's rows (see :class:`StepFunctions`) in step order, then
    ``v[k+1] - v[k]`` (N, with free velocities). The steps are grouped by window size, one
    mapped Function call per group, and Ipopt gets the exact derivatives assembled from the
    steps' own (each step's Hessian is 5x5, or 3x3).
    """

    def __init__(self, pieces: tuple[int, ...], nodes: int = 20,
                 limits: tuple[Limit, ...] = (), cost: StepCost | None = None,
                 max_iter: int = 200, ipopt_options: dict | None = None,
                 free_velocities: bool = True):
        self.pieces = tuple(int(p) for p in pieces)
        self.N = N = len(self.pieces)
        self.nodes = int(nodes)
        self.limits = tuple(limits)
        self.cost_model = StrainEnergy() if cost is None else cost
        self.free_velocities = free = bool(free_velocities)
        fns = {P: step_functions(P, self.nodes, self.cost_model, self.limits, free)
               for P in sorted(set(self.pieces))}
        self.n_lim = sum(len(lim.values()) for lim in self.limits)
        nz = len(STEP_VARIABLES) if free else 3
        n_x = 3 * N + 1 if free else 2 * N
        # rows of every step, in step order, then the velocity changes
        self.row_offset = np.cumsum([0] + [fns[P].n_rows for P in self.pieces])
        n_step_rows = int(self.row_offset[-1])
        n_g = n_step_rows + (N if free else 0)
        # parameters: sigma0, scale, k0 (N), lines (2 (N+1)), limits, then each step's window
        # (then the velocities, when given)
        self.coeff_offset = 2 + N + 2 * (N + 1) + self.n_lim + np.cumsum(
            [0] + [8 * P for P in self.pieces])
        x = ca.MX.sym("x", n_x)
        v_off = int(self.coeff_offset[-1])
        p = ca.MX.sym("p", v_off + (0 if free else N + 1))
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", n_g)
        sigma0, scale = p[0], p[1]
        k0 = p[2:2 + N]
        lines = ca.reshape(p[2 + N:2 + N + 2 * (N + 1)], 2, N + 1)
        lim = p[2 + N + 2 * (N + 1):2 + N + 2 * (N + 1) + self.n_lim]
        xe = ca.vertcat(sigma0, x)      # xe[j]: foothold j's sigma (F0 at 0); see _step_index

        cost_parts, grad_entries, jac_entries, hess_entries = [], [], [], []
        grad_src, jac_src, hess_src = [], [], []
        n_grad = n_jac = n_hess = 0
        self._cost_order = []
        row_blocks = [None] * N
        for P, fn in fns.items():
            steps = [k for k, q in enumerate(self.pieces) if q == P]
            n = len(steps)
            self._cost_order += steps
            index = np.array([self._step_index(k)[:nz] for k in steps])   # (n, nz) into xe
            z = ca.reshape(xe[index.ravel().tolist()], nz, n) - ca.vertcat(
                ca.repmat(k0[steps].T, 3, 1), ca.DM.zeros(nz - 3, n))
            speeds = [] if free else [p[[v_off + k for k in steps]].T,
                                      p[[v_off + k + 1 for k in steps]].T]
            par = ca.vertcat(
                ca.horzcat(*[p[int(self.coeff_offset[k]):int(self.coeff_offset[k + 1])]
                             for k in steps]),
                lines[:, steps], lines[:, [k + 1 for k in steps]], ca.repmat(lim, 1, n),
                *speeds)
            value, rows = fn.value.map(n)(z, par)
            cost_parts.append(value)
            for j, k in enumerate(steps):
                row_blocks[k] = rows[:, j]
            # the derivatives, mapped, and where their nonzeros go in x and g
            _, grad = fn.grad.map(n)(z, par)
            grad_src.append(ca.vec(grad))
            for j in range(n):
                for i in range(nz):
                    if index[j, i] > 0:
                        grad_entries.append((index[j, i] - 1, 0, n_grad + nz * j + i))
            n_grad += nz * n
            _, jac = fn.jac.map(n)(z, par)
            jac_src.append(_nonzeros(jac))
            sp = fn.jac.sparsity_out(1)
            col_rows = _column_rows(sp)
            for j, k in enumerate(steps):
                for c in range(nz):
                    for r in col_rows[c]:
                        if index[j, c] > 0:
                            jac_entries.append((int(self.row_offset[k]) + r, index[j, c] - 1,
                                                n_jac))
                        n_jac += 1
            lam_rows = ca.horzcat(*[lam_g[int(self.row_offset[k]):int(self.row_offset[k + 1])]
                                    for k in steps])
            hess = fn.hess.map(n)(z, par, lam_f * scale, lam_rows)
            hess_src.append(_nonzeros(hess))
            sp = fn.hess.sparsity_out(0)
            col_rows = _column_rows(sp)
            for j in range(n):
                for c in range(nz):
                    for r in col_rows[c]:
                        a, b = index[j, r] - 1, index[j, c] - 1
                        if a >= 0 and b >= 0:
                            hess_entries.append((min(a, b), max(a, b), n_hess))
                        n_hess += 1
        f = scale * sum(ca.sum2(c) for c in cost_parts)
        if free:
            v = x[2 * N:]
            g = ca.vertcat(*row_blocks, v[1:] - v[:-1])
            for k in range(N):     # d(v[k+1] - v[k]) / dv: constants
                jac_entries.append((n_step_rows + k, 2 * N + k + 1, n_jac))
                jac_entries.append((n_step_rows + k, 2 * N + k, n_jac + 1))
                n_jac += 2
            jac_src.append(ca.DM([1.0, -1.0] * N))
        else:
            g = ca.vertcat(*row_blocks)
        grad_f = scale * _assembled(n_x, 1, grad_entries, ca.vertcat(*grad_src))
        jac_g = _assembled(n_g, n_x, jac_entries, ca.vertcat(*jac_src))
        hess_l = _assembled(n_x, n_x, hess_entries, ca.vertcat(*hess_src))
        self.n_step_rows = n_step_rows
        nlp = {"x": x, "p": p, "f": f, "g": g}
        self.grad_f = ca.Function("grad_f", [x, p], [f, ca.densify(grad_f)])
        self.jac_g = ca.Function("jac_g", [x, p], [g, jac_g])
        self.hess_lag = ca.Function("hess_lag", [x, p, lam_f, lam_g], [hess_l])
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-10,
                "ipopt.acceptable_tol": 1e-8, "grad_f": self.grad_f, "jac_g": self.jac_g,
                "hess_lag": self.hess_lag}
        opts.update(IPOPT_DEFAULTS)
        opts.update(SEQUENCE_IPOPT)
        opts.update(ipopt_options or {})
        self.solver = ca.nlpsol("sequence", "ipopt", nlp, opts)
        self.evaluate = ca.Function("sequence_eval", [x, p],
                                    [ca.horzcat(*cost_parts).T, g])

    def _step_index(self, k: int) -> list[int]:
        """Where step k's (0-based) variables are in ``xe = [sigma0, x]``: the back and front
        feet, the transition, the two velocities."""
        N = self.N
        return [k, k + 1, 1 + N + k, 1 + 2 * N + k, 2 + 2 * N + k]

    def limit_values(self) -> list[float]:
        return [float(v) for lim in self.limits for v in lim.values()]

    def parameters(self, path: ComPath, setup: SequenceSetup, sigma0: float,
                   k0: np.ndarray) -> np.ndarray:
        """The parameter vector of one solve (the given velocities last, when not free)."""
        coeffs = [window_coefficients(path, int(k), P) for k, P in zip(k0, self.pieces)]
        first_line = (setup.first_slope, float(setup.first[1]) - setup.first_slope
                      * float(setup.first[0]))
        lines = np.concatenate([np.asarray(first_line, float), np.ravel(setup.lines)])
        speeds = [] if self.free_velocities else [np.asarray(setup.v_bounds, float)[:, 0]]
        return np.concatenate([[sigma0, setup.objective_scale], np.asarray(k0, float), lines,
                               self.limit_values(), *coeffs, *speeds])

    def step_costs(self, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The NLP's cost of every step (N,), in step order, at ``x``."""
        grouped = np.array(self.evaluate(x, p)[0]).ravel()
        out = np.empty(self.N)
        out[self._cost_order] = grouped
        return out

    def solve(self, path: ComPath, setup: SequenceSetup) -> SequenceSolution:
        """Solve from the warm start of ``setup`` (its windows must be this NLP's)."""
        started = time.perf_counter()
        N = self.N
        if setup.n_steps != N:
            raise ValueError(f"{setup.n_steps} steps given to an NLP built for {N}")
        sigma0, sb, k0, pieces = setup_windows(path, setup)
        if tuple(int(q) for q in pieces) != self.pieces:
            raise ValueError(f"the footholds' ranges need windows of {tuple(pieces)} path "
                             f"pieces; this NLP has {self.pieces}")
        idx, s = path.locate(np.concatenate([setup.warm_x, setup.warm_tp]))
        sig = idx + s
        warm_sigma = np.clip(sig[:N], sb[:, 0], sb[:, 1])
        p = self.parameters(path, setup, sigma0, k0)
        back_lo = np.concatenate([[sigma0], sb[:-1, 0]])
        tp_lo, tp_hi = back_lo, sb[:, 1]
        warm_tp = np.clip(sig[N:], tp_lo, tp_hi)
        vb = np.asarray(setup.v_bounds, float)
        free = self.free_velocities
        if not free and not fixed_within(setup):
            raise ValueError("the velocities are not all given within the |dv| bound: this "
                             "NLP needs them free")
        warm_v = np.clip(np.asarray(setup.warm_v, float), vb[:, 0], vb[:, 1])
        speeds = (lambda a: [a]) if free else (lambda a: [])
        lbx = np.concatenate([sb[:, 0], tp_lo, *speeds(vb[:, 0])])
        ubx = np.concatenate([sb[:, 1], tp_hi, *speeds(vb[:, 1])])
        l_min, l_max = (float(v) for v in setup.step_length)
        dv = np.inf if setup.max_dv is None else float(setup.max_dv)
        # The step window and |dv| are kept exactly (a chain of footholds on piece ends at the
        # longest step would make any tightened window infeasible): :func:`repair` then moves
        # the answer back inside by the rounding Ipopt leaves.
        n_g = self.n_step_rows + (N if free else 0)
        lbg, ubg = np.empty(n_g), np.empty(n_g)
        for a, b in zip(self.row_offset[:-1], self.row_offset[1:]):
            lbg[a:b], ubg[a:b] = CONSTRAINT_MARGIN, np.inf
            lbg[a], ubg[a] = 0.0, 0.0
            lbg[a + 1], ubg[a + 1] = l_min, l_max
        lbg[self.n_step_rows:], ubg[self.n_step_rows:] = -dv, dv
        sol = self.solver(x0=np.concatenate([warm_sigma, warm_tp, *speeds(warm_v)]), p=p,
                          lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = self.solver.stats()
        xopt = np.clip(np.array(sol["x"]).ravel(), lbx, ubx)
        cost = self.step_costs(xopt, p)
        feet_x, v = repair(setup, _path_x(path, xopt[:N]), xopt[2 * N:] if free else vb[:, 0])
        lines = np.asarray(setup.lines, float)
        feet = np.column_stack([feet_x, lines[:, 0] * feet_x + lines[:, 1]])
        return SequenceSolution(feet, _path_x(path, xopt[N:2 * N]), v, cost,
                                str(stats["return_status"]), bool(stats["success"]),
                                int(stats["iter_count"]), time.perf_counter() - started)


def fixed_within(setup: SequenceSetup) -> bool:
    """Whether every apex velocity of ``setup`` is given (equal bounds) and the |dv| bound
    holds between them: the NLP then takes them as parameters (``free_velocities`` False)."""
    vb = np.asarray(setup.v_bounds, float)
    if not np.array_equal(vb[:, 0], vb[:, 1]):
        return False
    return setup.max_dv is None or bool(np.all(np.abs(np.diff(vb[:, 0])) <= setup.max_dv))


def repair(setup: SequenceSetup, feet_x: np.ndarray, v: np.ndarray):
    """Footholds x (N,) and velocities (N+1,) moved, one after the other from F0, into the step
    window and the |dv| bound where Ipopt's answer leaves them by its tolerance (and kept in
    their pieces' ranges and velocity bounds); a larger violation is left for the exact
    evaluation to reject."""
    x = np.array(feet_x, float)
    lo_step, hi_step = setup.step_length
    bounds = np.asarray(setup.x_bounds, float)
    prev = float(setup.first[0])
    for k in range(len(x)):
        x[k] = min(max(x[k], prev + lo_step), prev + hi_step)
        x[k] = min(max(x[k], bounds[k, 0]), bounds[k, 1])
        prev = x[k]
    v = np.array(v, float)
    vb = np.asarray(setup.v_bounds, float)
    if setup.max_dv is not None:
        dv = float(setup.max_dv)
        for k in range(1, len(v)):
            v[k] = min(max(v[k], v[k - 1] - dv), v[k - 1] + dv)
    v = np.clip(v, vb[:, 0], vb[:, 1])
    return x, v


def _path_x(path: ComPath, sigma: np.ndarray) -> np.ndarray:
    """X at global path coordinates ``sigma`` (piece index + s)."""
    idx = np.clip(np.floor(sigma).astype(int), 0, path.n_segments - 1)
    return path.point(idx, np.asarray(sigma) - idx)[..., 0]


@per_thread_cache(maxsize=8)
def sequence_nlp(pieces: tuple[int, ...], nodes: int, limits: tuple[Limit, ...],
                 cost: StepCost, max_iter: int,
                 ipopt_options: tuple[tuple[str, object], ...] = (),
                 free_velocities: bool = True) -> SequenceNLP:
    """The whole-sequence NLP of a structure (each step's window size, nodes, limits, cost,
    whether the velocities are free), built once per thread (CasADi solvers are not
    thread-safe)."""
    return SequenceNLP(pieces, nodes, limits, cost, max_iter, dict(ipopt_options),
                       free_velocities)
