"""The push-recovery map of ``planner sweep`` (push_map.png): one heat map per replanning mode,
push time across, push magnitude up; a cell's colour is the speed error the surviving runs were
left with, its text the share of runs that survived; a cell where no run survived is hatched
grey, one without a simulated run (an error, a run without a plan) says "-" (:func:`planner.sweep.push_map.push_map` prepares the data)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..results.io import atomic_target

__all__ = ["plot_push_map", "save_push_map"]

_TITLES = {"replan": "with replanning", "fixed": "without replanning (--no-replan)"}


def plot_push_map(data: dict, title: str = ""):
    """The figure of ``data`` (:func:`planner.sweep.push_map.push_map`)."""
    modes = list(data["modes"])
    times, mags = data["times"], data["magnitudes"]
    errors = [data["modes"][m]["speed_error"] for m in modes]
    finite = np.concatenate([e[np.isfinite(e)] for e in errors]) if errors else np.array([])
    vmax = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    fig, axes = plt.subplots(1, len(modes), figsize=(1.2 + 4.2 * len(modes), 3.8),
                             squeeze=False, layout="constrained")
    image = None
    for ax, mode in zip(axes.flat, modes):
        cell = data["modes"][mode]
        ax.set_facecolor("0.85")
        image = ax.imshow(np.ma.masked_invalid(cell["speed_error"]), origin="lower",
                          aspect="auto", cmap="viridis", vmin=0.0, vmax=vmax,
                          extent=(-0.5, len(times) - 0.5, -0.5, len(mags) - 0.5))
        for i in range(len(mags)):
            for j in range(len(times)):
                share = cell["survived"][i, j]
                if not np.isfinite(share):
                    text = "-"
                elif share == 0:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False,
                                               hatch="xx", edgecolor="0.4", lw=0))
                    text = "0%"
                else:
                    text = f"{100 * share:.0f}%"
                ax.text(j, i, text, ha="center", va="center", fontsize=9, fontweight="bold",
                        color="black" if not np.isfinite(cell["speed_error"][i, j]) else "white")
        ax.set_xticks(range(len(times)), [f"{t:g}" for t in times])
        ax.set_yticks(range(len(mags)), [f"{m:+g}" for m in mags])
        ax.set_xlabel("push time [s]")
        ax.set_ylabel("push dvx [m/s]")
        ax.set_title(_TITLES.get(mode, mode), fontsize=10)
    if image is not None:
        fig.colorbar(image, ax=axes.ravel().tolist(),
                     label="speed error left [m/s] (survivors' mean)")
    if title:
        fig.suptitle(title.replace("$", r"\$") + ": survived (text) and speed error (colour)")
    return fig


def save_push_map(data: dict, target, title: str = ""):
    """Draw and write the push-recovery map to ``target`` (PNG); returns the path."""
    fig = plot_push_map(data, title)
    try:
        with atomic_target(target) as tmp:     # a reader never sees half a file
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
    return target
