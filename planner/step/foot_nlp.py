"""The foothold NLP: Ipopt over the continuous front-foot position on one terrain piece.

Variables: the front foot's window coordinate ``u2`` (its x is X(u2) on the path's x-axis and
its z the terrain line ``m x + c``) and the transition coordinate ``u_tp``. Constraint: the two
sagittal phase curves meet at ``u_tp`` (w1 = w2); objective: the step cost's symbolic form (the
strain energy S by default, docs/math.md section 6). The contact geometry (D > 0) and forward
motion (w > 0) hold at every node, and so does every stance limit of
:mod:`planner.model.limits`; the candidate limits are kept by the bounds of the piece
searched (:func:`planner.step.refine.searched_pieces`). Built once per structure (window size,
nodes, cost, which limits), re-solved with parameters (the path window, the step, the limits'
numbers) for every step and terrain piece.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.dynamics import contact_lever, sagittal_acceleration_w, vertical_acceleration
from ..model.limits import Limit, Stance, StepLimit
from ..errors import InfeasibleError
from ..geometry.path import ComPath
from ..phase.symbolic import PathWindow
from ..phase.transition import step_transitions
from .costs import NoSymbolicForm, StepCost, StrainEnergy

#: The per-step parameters of the NLP, in the order of its parameter vector (after the window's
#: path coefficients and before the limits' own numbers).
STEP_PARAMETERS = ("u1", "px1", "pz1", "v1", "v2", "slope", "intercept", "back_slope",
                   "progress_weight", "objective_scale")

_LEVER_MIN = 1e-4   # [m] D must stay above this at every node
_W_MIN = 1e-6       # [m^2/s^2] xd^2 must stay above this

#: Ipopt settings measured on the per-step re-solves of the shipped plans (warm starts near
#: the optimum): the adaptive barrier update needs about 8 iterations instead of 13 with the
#: monotone one, converges as often, and where the plans differ it found the lower S; without
#: gradient-based scaling a solve skips one derivative evaluation. The exact Hessian stays:
#: limited-memory BFGS needs about 31 iterations here.
IPOPT_DEFAULTS = {"ipopt.mu_strategy": "adaptive", "ipopt.nlp_scaling_method": "none"}


def _nlp_limits(limits) -> tuple[Limit, ...]:
    """The limits the NLP imposes as constraints: stance limits (at every node) and step limits
    (once per step); candidate limits are kept by the bounds of what it searches."""
    return tuple(lim for lim in limits if lim.stance or isinstance(lim, StepLimit))


@dataclass(frozen=True)
class FootholdSolution:
    """One NLP solve: the foothold, its cost and Ipopt's report."""

    foot: np.ndarray        # (2,) [m]
    cost: float             # S
    x_transition: float     # [m]
    status: str             # Ipopt return status
    success: bool
    iterations: int
    seconds: float


def window_pieces(path: ComPath, step_max: float) -> int:
    """The most path pieces any step window [x, x + step_max] can overlap."""
    breaks = path.x_breaks
    most = 1
    for k in range(path.n_segments):
        reach = breaks[k] + step_max
        most = max(most, int(np.searchsorted(breaks, reach, side="left")) - k)
    return max(1, min(most + 1, path.n_segments))


class FootholdNLP:
    """Build once, solve many times.

    Parameters
    ----------
    n_pieces
        Path pieces in a window (see :func:`window_pieces`).
    nodes
        Chebyshev-Lobatto nodes per panel (as the exact phase method).
    limits
        The stance limits to impose at every node (:class:`~planner.model.limits.StanceLimit`;
        candidate limits are kept by the bounds of the terrain piece searched and are skipped
        here). Their numbers are NLP parameters, so one build serves any values of the same
        limits (see :meth:`solve`).
    cost
        The step cost (:class:`~planner.step.costs.StepCost`); it must have a symbolic form.
    max_iter
        Ipopt iteration limit.
    ipopt_options
        Further CasADi/Ipopt options (``"ipopt.<name>"``), applied over :data:`IPOPT_DEFAULTS`.
    """

    def __init__(self, n_pieces: int, nodes: int = 20, limits: tuple[Limit, ...] = (),
                 cost: StepCost | None = None, max_iter: int = 100,
                 ipopt_options: dict | None = None):
        self.P, self.nodes = n_pieces, nodes
        self.limits = _nlp_limits(limits)
        self.cost_model = StrainEnergy() if cost is None else cost
        coeffs = ca.SX.sym("coeffs", 8 * n_pieces)
        par = ca.SX.sym("par", len(STEP_PARAMETERS))
        u1, px1, pz1, v1, v2, m, c, back_slope, progress, scale = (par[i]
                                                                   for i in range(par.numel()))
        sizes = [len(lim.values()) for lim in self.limits]
        lim_par = ca.SX.sym("limits", sum(sizes))
        offsets = np.cumsum([0] + sizes)
        lim_values = [[lim_par[k] for k in range(a, b)] for a, b in zip(offsets[:-1], offsets[1:])]
        u2, utp = ca.SX.sym("u2"), ca.SX.sym("utp")
        win = PathWindow(n_pieces, coeffs)
        x2, _ = win.point(u2)
        pz2 = m * x2 + c
        back = win.curve((px1, pz1), v1, u1, utp, True, nodes)
        front = win.curve((x2, pz2), v2, u2, utp, False, nodes)
        cost = self.cost_model.symbolic(back, front, px1, x2, nodes)
        if cost is None:
            raise NoSymbolicForm(f"the cost {type(self.cost_model).__name__} has no symbolic form: "
                                 "the footholds are chosen on the grid alone")
        g = [back.w_end - front.w_end, x2, u2 - utp, utp - u1]
        self._n_fixed = len(g)
        node_g = []
        for curve, (px, pz), slope in ((back, (px1, pz1), back_slope), (front, (x2, pz2), m)):
            for X, Z, dz, d2z, w, active in zip(curve.x, curve.z, curve.dz, curve.d2z, curve.w,
                                                curve.active):
                margins = [contact_lever(X, Z, dz, px, pz) - _LEVER_MIN, w - _W_MIN]
                if any(lim.stance for lim in self.limits):
                    xdd = sagittal_acceleration_w(X, w, d2z, px, contact_lever(X, Z, dz, px, pz))
                    nodes_here = Stance(X, Z, px, pz, w, vertical_acceleration(w, xdd, dz, d2z),
                                        slope)
                    margins += [-lim.stance_excess(nodes_here, vals)
                                for lim, vals in zip(self.limits, lim_values) if lim.stance]
                # Panels the curve does not reach impose nothing.
                node_g.extend(ca.if_else(active, m, 1.0) for m in margins)
        x_tp, _ = win.point(utp)
        for lim, vals in zip(self.limits, lim_values):      # the step limits: once per step
            if not lim.stance:
                node_g.extend(-e for e in lim.step_excess(px1, x2, x_tp, vals))
        gall = ca.vertcat(*g, *node_g)
        self.n_node_g = gall.numel() - self._n_fixed
        params = ca.vertcat(coeffs, par, lim_par)
        # Ipopt's tolerances are absolute: the score is scaled to order 1 (objective_scale, the
        # inverse of the landscape's score magnitude), so that they are relative to S.
        objective = scale * (cost - progress * (x2 - px1))
        nlp = {"x": ca.vertcat(u2, utp), "p": params, "f": objective, "g": gall}
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter, "ipopt.tol": 1e-10, "ipopt.acceptable_tol": 1e-8}
        opts.update(IPOPT_DEFAULTS)
        opts.update(ipopt_options or {})
        self.solver = ca.nlpsol("foothold", "ipopt", nlp, opts)
        self.evaluate = ca.Function("foothold_eval", [nlp["x"], params], [cost, gall, x2])
        self.gradient = ca.Function("foothold_grad", [nlp["x"], params],
                                    [ca.jacobian(ca.vertcat(cost, g[0], x2), nlp["x"])])

    def limit_values(self, limits: tuple[Limit, ...] | None = None) -> list[float]:
        """The parameter block of the limits: those given (the same kinds, in the order the NLP
        was built with) or the build's own."""
        stance = self.limits if limits is None else _nlp_limits(limits)
        if [type(lim) for lim in stance] != [type(lim) for lim in self.limits]:
            raise ValueError(f"limits {[type(lim).__name__ for lim in stance]} differ from the "
                             f"NLP's {[type(lim).__name__ for lim in self.limits]}; build a new "
                             "FootholdNLP for them")
        return [float(v) for lim in stance for v in lim.values()]

    def parameters(self, path: ComPath, back, v1: float, v2: float, line,
                   back_slope: float = 0.0, progress_weight: float = 0.0, limits=None,
                   objective_scale: float = 1.0):
        """Parameter vector and the window's first piece for a back foot (2,) on ``path``."""
        idx, s = path.locate(float(back[0]))
        return self._parameters(path, back, float(idx + s), v1, v2, line, back_slope,
                                progress_weight, limits, objective_scale)

    def _parameters(self, path: ComPath, back, sigma_back: float, v1, v2, line, back_slope,
                    progress_weight, limits, objective_scale: float = 1.0):
        idx = min(int(np.floor(sigma_back)), path.n_segments - 1)
        k0 = int(min(idx, max(path.n_segments - self.P, 0)))
        coeffs = np.array(path.coeffs[k0:k0 + self.P])
        while len(coeffs) < self.P:   # a window wider than the path: pad harmlessly
            end = path.segments[-1].p1
            tangent = path.segments[-1].m1
            pad = np.array([end, tangent, [0.0, 0.0], [0.0, 0.0]])
            coeffs = np.concatenate([coeffs, pad[None]])
        u1 = sigma_back - k0
        par = [u1, float(back[0]), float(back[1]), v1, v2, float(line[0]), float(line[1]),
               float(back_slope), float(progress_weight), float(objective_scale)]
        return np.concatenate([PathWindow.pack(coeffs), par, self.limit_values(limits)]), k0

    def cost_gradient(self, path: ComPath, back, v1: float, v2: float, line,
                      x_front: float) -> tuple[float, float]:
        r"""S and its total derivative dS/dx_front for a front foot on ``z = line[0] x + line[1]``.

        The transition moves with the foot: it is found by :func:`step_transitions` (root, exact
        phase, this NLP's nodes), and the implicit function theorem on the residual
        ``r(u2, u_tp) = w1(u_tp) - w2(u_tp) = 0`` gives

        .. math:: \frac{dS}{dx_2} = \Big(S_{u_2} - S_{u_{tp}} \frac{r_{u_2}}{r_{u_{tp}}}\Big)
                  \Big/ \frac{dx_2}{du_2}

        with the partial derivatives from CasADi (``S_{u_tp}`` vanishes at a transition, where
        ``h = zd`` is continuous, so the correction is small). Returns ``(S, dS/dx_front)``
        [units of S, and of S per m].
        """
        back = np.asarray(back, dtype=float).reshape(2)
        foot = np.array([[x_front, line[0] * x_front + line[1]]])
        tr = step_transitions(path, back, foot, v1, v2, nodes=self.nodes)
        if not tr.feasible[0]:
            raise InfeasibleError(f"no feasible step to x = {x_front:.4g} m: {tr.reasons()[0]}")
        p, k0 = self.parameters(path, back, v1, v2, line)
        u2 = float(np.sum(path.locate(x_front))) - k0
        utp = float(tr.sigma[0]) - k0
        if not 0.0 <= u2 <= self.P:
            raise ValueError(f"front foot x = {x_front:.4g} m lies outside the NLP's window of "
                             f"{self.P} path pieces; build the NLP with more pieces")
        cost = float(self.evaluate([u2, utp], p)[0])
        jac = np.array(self.gradient([u2, utp], p))     # rows S, r, x2; columns u2, u_tp
        dutp_du2 = -jac[1, 0] / jac[1, 1]
        return cost, float((jac[0, 0] + jac[0, 1] * dutp_du2) / jac[2, 0])

    def solve(self, path: ComPath, back, v1: float, v2: float, line, x_bounds,
              warm_x: float, warm_tp: float, back_slope: float = 0.0,
              progress_weight: float = 0.0, limits=None,
              objective_scale: float = 1.0) -> FootholdSolution:
        """Solve for the front foot on the terrain line ``z = line[0] x + line[1]`` with
        ``x in x_bounds`` [m], warm-started at foot x ``warm_x`` and transition ``warm_tp``;
        ``limits`` give the values of the NLP's limits (default: those it was built with);
        the score is multiplied by ``objective_scale`` (about 1 / its magnitude) for Ipopt."""
        started = time.perf_counter()
        idx, s = path.locate(np.array([float(back[0]), warm_x, warm_tp,
                                       float(x_bounds[0]), float(x_bounds[1])]))   # one inversion
        sigma = idx + s
        p, k0 = self._parameters(path, back, float(sigma[0]), v1, v2, line, back_slope,
                                 progress_weight, limits, objective_scale)
        u1 = p[8 * self.P]
        ub = float(min(self.P, path.n_segments - k0))
        # The foot's x-range enters as simple bounds on its path coordinate (X is monotone), which
        # Ipopt keeps exactly (honor_original_bounds): the foot never leaves its terrain piece.
        u2_lo = float(np.clip(sigma[3] - k0, u1, ub))
        u2_hi = float(np.clip(sigma[4] - k0, u2_lo, ub))
        x0 = [float(np.clip(sigma[1] - k0, u2_lo, u2_hi)), float(np.clip(sigma[2] - k0, u1, ub))]
        n_extra = self.n_node_g
        lbg = np.concatenate([[0.0, -np.inf, 0.0, 0.0], np.zeros(n_extra)])
        ubg = np.concatenate([[0.0, np.inf, np.inf, np.inf], np.full(n_extra, np.inf)])
        sol = self.solver(x0=x0, p=p, lbx=[u2_lo, u1], ubx=[u2_hi, ub], lbg=lbg, ubg=ubg)
        stats = self.solver.stats()
        xopt = np.array(sol["x"]).ravel()
        cost, gval, x2 = (np.array(v).ravel() for v in self.evaluate(xopt, p))
        foot = np.array([float(x2[0]), float(line[0] * x2[0] + line[1])])
        idx = min(int(np.floor(xopt[1])), self.P - 1)
        tp = path.point(k0 + idx, xopt[1] - idx)[0]
        return FootholdSolution(foot, float(cost[0]), float(tp), str(stats["return_status"]),
                                bool(stats["success"]), int(stats["iter_count"]),
                                time.perf_counter() - started)
