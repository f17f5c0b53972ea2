"""Arc lengths of path candidates by the quadrature the family and the NLP share."""

from __future__ import annotations

import numpy as np

from planner.compath.length import batch_length


def test_batch_length_matches_each_curves_arc_length(curve_groups):
    for group, coeffs in curve_groups:
        np.testing.assert_allclose(batch_length(coeffs), [c.arc_length() for c in group],
                                   rtol=1e-12)
