"""Arc lengths of path candidates by the quadrature the family and the NLP share."""

from __future__ import annotations

import numpy as np

from planner.compath.length import batch_length


def test_batch_length_matches_each_curves_arc_length(curve_groups):
    for group, coeffs in curve_groups:
        np.testing.assert_allclose(batch_length(coeffs), [c.arc_length() for c in group],
                                   rtol=1e-12)


def test_batch_length_is_the_norm_of_the_derivative_at_the_nodes():
    """The per-component evaluation gives the quadrature of ``|P'|`` written directly (the
    norm of the derivative at every node), for candidates of 1, 2 and 3 pieces."""
    from planner.compath.length import GL_S, GL_W
    from planner.geometry import cubic

    rng = np.random.default_rng(5)
    for pieces in (1, 2, 3):
        coeffs = rng.normal(size=(50, pieces, 4, 2))
        d = cubic.first(*np.moveaxis(coeffs[None], -2, 0), GL_S[:, None, None, None])
        expected = np.einsum("k,knp->n", GL_W, np.linalg.norm(d, axis=-1))
        np.testing.assert_allclose(batch_length(coeffs), expected, rtol=1e-15, atol=0)
