"""Whole-array tests of boolean masks at the cost of the small arrays of a step.

numpy's ``mask.all()`` and ``mask.any()`` run a reduction (about 1 us on a landscape's few
hundred nodes, a landscape asking some twenty of them); counting the True entries gives the
same answers in about a third of that.
"""

from __future__ import annotations

import numpy as np


def every(mask: np.ndarray) -> bool:
    """``mask.all()`` of a boolean array (True when it is empty)."""
    return bool(np.count_nonzero(mask) == mask.size)


def some(mask: np.ndarray) -> bool:
    """``mask.any()`` of a boolean array (False when it is empty)."""
    return bool(np.count_nonzero(mask))
