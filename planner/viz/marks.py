"""Marks the plan figures share: where and why a plan stopped, and the colour bar's step ticks."""

from __future__ import annotations

import re
import textwrap

import numpy as np

#: Characters per line of the failure's reason in a figure.
REASON_WIDTH = 95
#: Lines of the reason shown at most (the rest is in plan.json's message).
REASON_LINES = 3


def step_ticks(n: int, most: int = 20) -> np.ndarray:
    """The steps the colour bar names: every step up to ``most`` steps, else 1, n and the
    multiples of a round spacing (1, 2, 5, 10, 20, ...) between them, none missing."""
    if n <= most:
        return np.arange(1, n + 1)
    spacing = next(s for k in range(12) for s in (10 ** k, 2 * 10 ** k, 5 * 10 ** k)
                   if n / s <= most - 2)
    inner = np.arange(spacing, n, spacing)
    return np.unique(np.concatenate([[1], inner[n - inner >= spacing / 2], [n]]))


def failure_x(plan) -> tuple[float, str]:
    """Where the plan stopped [m] and what failed there: the last foothold reached, from which
    the next step has no foothold; for a CoM path that does not fit, the waypoint it names."""
    feet = np.asarray(plan.footholds, float).reshape(-1, 2)
    if plan.steps or plan.path_report.planned:
        return float(feet[-1, 0]), f"step {len(plan.steps) + 1} fails from here"
    found = re.search(r"\(x=([-+0-9.eE]+) m\)", plan.message or "")
    if found:
        return float(found.group(1)), "the CoM path fails here"
    return float(feet[-1, 0]), "the CoM path fails"


def mark_failure(ax, plan) -> None:
    """A red dashed line where ``plan`` stopped, labelled, and its reason (plan.json's
    ``message``, wrapped) in a box in the axes' lower left."""
    x, what = failure_x(plan)
    ax.axvline(x, color="tab:red", lw=1.4, ls="--", zorder=6, gid="failure",
               label=f"{plan.status}: {what}")
    lines = textwrap.wrap(f"{plan.status}: {plan.message}", REASON_WIDTH)
    if len(lines) > REASON_LINES:
        lines = lines[:REASON_LINES]
        lines[-1] = lines[-1][:REASON_WIDTH - 4] + " ..."
    ax.text(0.01, 0.02, "\n".join(lines), transform=ax.transAxes, fontsize=7.5,
            color="tab:red", va="bottom", ha="left", zorder=7, gid="failure-reason",
            bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="tab:red", alpha=0.9))
