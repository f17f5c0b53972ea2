"""The path NLP: its objective is the arc length, its warm start feasible, its gradient right."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from planner.compath.chain import build_chain, curves_at
from planner.compath.nlp import build_path_nlp, structure_of, vertex_start


def test_nlp_objective_is_the_arc_length_at_the_warm_start(step_terrain, robot, step_spec,
                                                           samples):
    spec = step_spec()
    chain = build_chain(step_terrain, robot(0.88, 1.05), spec)
    z = [0.95, 0.99, 1.05, 1.10]
    curves = curves_at(chain, z)
    structure = structure_of(curves, step_terrain)
    nlp = build_path_nlp(chain, step_terrain, 0.88, 1.05, structure, samples)
    x0 = np.array([z[i] for i in chain.free] + vertex_start(structure, curves))
    assert float(nlp.objective(x0)) == pytest.approx(sum(c.arc_length() for c in curves),
                                                     rel=1e-10)
    g = np.array(nlp.constraints(x0)).ravel()
    assert np.all(g >= nlp.lbg - 1e-9) and np.all(g <= nlp.ubg + 1e-9)   # warm start feasible
    # the objective's gradient matches central finite differences
    xs = ca.SX.sym("x", x0.size)
    grad = ca.Function("df", [xs], [ca.gradient(nlp.objective(xs), xs)])
    h = 1e-6
    for k in range(len(chain.free)):
        e = np.zeros_like(x0)
        e[k] = h
        fd = (float(nlp.objective(x0 + e)) - float(nlp.objective(x0 - e))) / (2 * h)
        assert float(grad(x0)[k]) == pytest.approx(fd, rel=1e-6, abs=1e-9)
