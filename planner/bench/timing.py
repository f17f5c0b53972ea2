"""Wall-clock timing of the benchmarks: :class:`Row` (median and minimum of repeated runs),
:func:`measure`, the machine a report was measured on and the seconds' display."""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import casadi
import numpy as np
import scipy

#: The folder holding the package (a child process imports ``planner`` from it).
ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Row:
    """One benchmark line: seconds are medians / minima over ``repeats`` runs."""

    name: str
    median: float
    minimum: float
    repeats: int
    target: float | None = None      # [s]
    baseline: str | None = None
    ratio: float | None = None       # baseline median / this median (> 1: faster)
    note: str = ""

    @property
    def verdict(self) -> str:
        if self.target is None:
            return ""
        return "pass" if self.median <= self.target else "miss"


def measure(fn: Callable[[], object], repeats: int, warmup: int = 1) -> np.ndarray:
    """Wall-clock seconds of ``repeats`` calls after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        started = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - started
    return out


def _row(name, times, **kw) -> Row:
    times = np.asarray(times, float)
    return Row(name, float(np.median(times)), float(times.min()), len(times), **kw)


def _stats(times) -> dict:
    t = np.asarray(times, float)
    return {"median": float(np.median(t)), "minimum": float(t.min()), "repeats": int(len(t))}


def machine() -> dict:
    """Platform, CPUs and the versions of the numerical libraries of this run."""
    return {"platform": platform.platform(), "processor": platform.processor(),
            "cpu_count": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "casadi": casadi.__version__}


def _ms(seconds: float | None) -> str:
    if seconds is None or not np.isfinite(seconds):
        return "-"
    return f"{seconds * 1e3:.1f} ms" if seconds < 10 else f"{seconds:.1f} s"
