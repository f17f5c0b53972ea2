"""Arc lengths of path candidates by the quadrature the family and the NLP share."""

from __future__ import annotations

import numpy as np

from planner.compath.length import batch_length
from planner.geometry.ogh import hermite_curve


def test_batch_length_matches_each_curves_arc_length():
    curves = [hermite_curve((-0.8, 0.95), (0.6, z), h0, h1)
              for z in (0.9, 1.0, 1.06, 1.1) for h0, h1 in ((0.0, 0.0), (0.2, -0.1))]
    assert len({c.n_pieces for c in curves}) > 1
    for n in {c.n_pieces for c in curves}:
        group = [c for c in curves if c.n_pieces == n]
        coeffs = np.stack([np.stack([s.coefficients() for s in c.segments]) for c in group])
        np.testing.assert_allclose(batch_length(coeffs), [c.arc_length() for c in group],
                                   rtol=1e-12)
