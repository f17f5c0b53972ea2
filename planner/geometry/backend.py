"""Which maths backend a formula runs on: numpy for numbers and arrays, CasADi for symbols.

Most shared formulas are plain arithmetic and need no switch; the few that call a function
(``sin``, ``sqrt``) or must order their operations per backend ask :func:`xp`.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


#: The CasADi types a formula's values can have.
SYMBOLIC = (ca.SX, ca.MX, ca.DM)


def xp(*values):
    """The maths backend for ``values``: :mod:`casadi` if any is a CasADi ``SX``, ``MX`` or
    ``DM``, else :mod:`numpy` (a plain loop: the numpy phase curves ask on every batch)."""
    for v in values:
        if isinstance(v, SYMBOLIC):
            return ca
    return np
