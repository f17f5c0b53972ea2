"""The summary figure of ``planner sweep``: the metric against each varied key, one line per
value of another key (:func:`planner.sweep.summary.summary_panels` prepares the data)."""

from __future__ import annotations

import math


from ..results.io import atomic_target
from .canvas import release, subplots

#: Axis labels of the row fields a sweep can plot.
METRIC_LABELS = {"total_cost": "total S (mean of ok runs)", "steps": "steps (mean of ok runs)",
                 "seconds": "seconds per run (mean of ok runs)",
                 "mean_speed": "mean speed [m/s] (mean of ok runs)",
                 "length": "CoM path length [m] (mean of ok runs)",
                 "completed": "survived (share of ok runs)",
                 "final_speed_error": "speed error left [m/s] (mean of ok runs)",
                 "com_error_max": "CoM error max [m] (mean of ok runs)",
                 "foothold_error_max": "foothold error max [m] (mean of ok runs)",
                 "replans": "replans (mean of ok runs)"}


def _label(value) -> str:
    """A value as a tick or legend label: cut to 18 characters, ``$`` escaped (texts from a
    sweep file are not math)."""
    text = str(value)
    text = text if len(text) <= 18 else text[:16] + ".."
    return text.replace("$", r"\$")


def plot_sweep_summary(panels: list[dict], metric: str, title: str = ""):
    """One axes per panel: the lines over the key's values (numbers on a numeric axis, other
    values as evenly spaced ticks)."""
    count = max(1, len(panels))
    cols = min(3, count)
    rows = math.ceil(count / cols)
    fig, axes = subplots(rows, cols, figsize=(4.6 * cols, 3.6 * rows), squeeze=False,
                             layout="constrained")
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax, panel in zip(axes.flat, panels):
        xs = panel["x"] if panel["numeric"] else list(range(len(panel["x"])))
        for label, ys in panel["lines"].items():
            points = [(x, y) for x, y in zip(xs, ys) if y is not None]
            if points:
                ax.plot(*zip(*points), marker="o", ms=4, label=_label(label))
        if not panel["numeric"]:
            many = len(xs) > 8
            ax.set_xticks(xs, [_label(v) for v in panel["x"]], rotation=60 if many else 30,
                          ha="right", fontsize=7 if many else None)
        ax.set_xlabel(_label(panel["key"]))
        ax.set_ylabel(METRIC_LABELS.get(metric, metric))
        ax.grid(alpha=0.3)
        if panel["line_key"] and ax.get_legend_handles_labels()[0]:
            ax.legend(title=_label(panel["line_key"]), fontsize=7, title_fontsize=7)
        if not ax.lines:
            ax.text(0.5, 0.5, "no ok runs", ha="center", va="center", transform=ax.transAxes)
    if title:
        fig.suptitle(title.replace("$", r"\$"))
    return fig


def save_sweep_summary(panels: list[dict], metric: str, target, title: str = ""):
    """Draw and write the summary figure to ``target`` (PNG); returns the path."""
    fig = plot_sweep_summary(panels, metric, title)
    try:
        with atomic_target(target) as tmp:     # a reader never sees half a file
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        release(fig)
    return target
