"""Which maths backend a formula runs on: numpy for numbers and arrays, CasADi for symbols.

Most shared formulas are plain arithmetic and need no switch; the few that call a function
(``sin``, ``sqrt``) or must order their operations per backend ask :func:`xp`.

CasADi is not imported here: a value can be a CasADi symbol only once something imported
CasADi, so until then every value is numeric (``planner verify`` and ``planner problems`` run
without it).
"""

from __future__ import annotations

import sys

import numpy as np


def xp(*values):
    """The maths backend for ``values``: :mod:`casadi` if any is a CasADi ``SX``, ``MX`` or
    ``DM``, else :mod:`numpy` (a plain loop: the numpy phase curves ask on every batch)."""
    ca = sys.modules.get("casadi")
    if ca is not None:
        symbolic = (ca.SX, ca.MX, ca.DM)
        for v in values:
            if isinstance(v, symbolic):
                return ca
    return np
