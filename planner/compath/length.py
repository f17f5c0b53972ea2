"""Arc length of CoM path candidates by Gauss-Legendre quadrature (docs/math.md section 2).

One rule for the family's lengths (:func:`batch_length`) and the NLP's objective, so that the
two measure a curve alike.
"""

from __future__ import annotations

import numpy as np

from ..geometry import cubic

#: 16-point Gauss-Legendre nodes and weights on [0, 1] (per piece).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
GL_S, GL_W = 0.5 * (_GL_NODES + 1.0), 0.5 * _GL_WEIGHTS


def batch_length(coeffs: np.ndarray) -> np.ndarray:
    """Arc lengths [m] of candidates with power coefficients ``(n, pieces, 4, 2)``
    (16-point Gauss-Legendre per piece, as in the NLP's objective; exact to ~1e-12 for these
    quadratic pieces)."""
    c = np.ascontiguousarray(np.moveaxis(np.asarray(coeffs, dtype=float), (-2, -1), (0, 1)))
    s = GL_S[:, None, None]
    dx, dz = cubic.first(*c[:, 0], s), cubic.first(*c[:, 1], s)     # P' at the nodes
    speed = np.sqrt(dx * dx + dz * dz)                              # (nodes, n, pieces)
    return np.einsum("k,knp->n", GL_W, speed)
