"""Figures of a plan: terrain, corridor, CoM path, footholds and transitions; phase portraits;
each step's cost landscape. Every function takes results and returns the matplotlib figure."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..geometry.terrain import Terrain
from ..phase.curves import phase_curve
from ..results.io import atomic_target
from ..results.report import cost_symbol

#: Resolution [dots per inch] of the plan figures.
DPI = 110


def terrain_axes(ax, terrain, corridor, x_range):
    """Draw the terrain over ``x_range`` [m] on ``ax``: ground, no-step zones and, unless
    ``corridor`` is None, the CoM corridor (min, max) [m] above the ground."""
    x0, x1 = x_range
    xs = np.union1d(np.linspace(x0, x1, 400),
                    terrain.vertices_x[(terrain.vertices_x >= x0) & (terrain.vertices_x <= x1)])
    zt = np.asarray(terrain.height(xs), float)
    floor = zt.min() - 0.2
    ax.fill_between(xs, floor, zt, color="0.8", label="terrain", zorder=1)
    ax.plot(xs, zt, color="0.3", lw=1, zorder=2)
    for a, b in no_step_spans(terrain, xs):
        ax.axvspan(a, b, color="tab:red", alpha=0.12, label="no-step zone")
    if corridor is not None:
        ax.fill_between(xs, zt + corridor[0], zt + corridor[1], color="tab:green", alpha=0.12,
                        label="CoM corridor")


def no_step_spans(terrain, xs: np.ndarray) -> list[tuple[float, float]]:
    """Where no foothold may go, over the sorted samples ``xs`` [m]: a polyline's no-step
    intervals exactly, another TerrainModel's from its ``allowed`` at the samples."""
    if isinstance(terrain, Terrain):
        return list(terrain.no_step)
    banned = ~np.asarray(terrain.allowed(xs), bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[False], banned, [False]]).astype(int)))
    return [(float(xs[a]), float(xs[min(b, len(xs) - 1)])) for a, b in zip(edges[::2], edges[1::2])]


def plot_plan(plan, ax=None, show_legs: bool = True):
    """Terrain, corridor, CoM path, footholds (numbered) and step transitions."""
    problem = plan.problem
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(10, 4.5))
    pts = plan.path.sample(80)
    feet = plan.footholds
    x_range = (min(pts[0, 0], feet[:, 0].min()) - 0.05, max(pts[-1, 0], feet[:, 0].max()) + 0.05)
    if problem is not None:
        terrain_axes(ax, problem.terrain, problem.robot.com_offset, x_range)
    ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=2, label="CoM path", zorder=3)
    joints = np.array([seg.p0 for seg in plan.path.segments] + [plan.path.segments[-1].p1])
    ax.plot(joints[:, 0], joints[:, 1], "|", color="tab:blue", ms=10, label="path joints")
    ax.plot(feet[:, 0], feet[:, 1], "v", color="tab:orange", ms=9, label="footholds", zorder=4)
    for i, f in enumerate(feet):
        ax.annotate(f"F{i}", f, textcoords="offset points", xytext=(0, -14), ha="center",
                    fontsize=8)
    if plan.steps:
        tp = np.array([[s.transition.x, s.transition.z] for s in plan.steps])
        ax.plot(tp[:, 0], tp[:, 1], "o", mfc="white", color="tab:purple", label="transitions",
                zorder=5)
        if show_legs:
            for s in plan.steps:
                for foot in (s.back, s.front):
                    ax.plot([foot[0], s.transition.x], [foot[1], s.transition.z],
                            color="tab:purple", lw=0.8, alpha=0.6)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{plan.name}: CoM path and footholds ({plan.status})")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left", ncol=3)
    fig.tight_layout()
    return fig


def stance_curves(plan, method: str = "exact"):
    """For each step: the back foot's forward curve to the transition and the front foot's
    backward curve from it (the pieces of the combined phase), as PhaseCurves pairs."""
    out = []
    for s in plan.steps:
        c1 = phase_curve(plan.path, s.back, s.v_back, s.transition.x, method=method)
        c2 = phase_curve(plan.path, s.front, s.v_front, s.transition.x, method=method)
        out.append((c1, c2))
    return out


def plot_phase(plan, axes=None):
    """Sagittal (x, xd) and vertical (z, zd) phase portraits of the whole plan."""
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    else:
        fig = axes[0].figure
    colors = plt.cm.viridis(np.linspace(0, 0.9, max(len(plan.steps), 1)))
    for (c1, c2), s, col in zip(stance_curves(plan), plan.steps, colors):
        for c in (c1, c2):
            axes[0].plot(c.x[0], c.xd[0], color=col, lw=1.5)
            axes[1].plot(c.z[0], c.zd[0], color=col, lw=1.5)
        axes[0].plot(s.transition.x, s.transition.xdot, "o", mfc="white", color=col)
        axes[1].plot(s.transition.z, s.transition.zdot, "o", mfc="white", color=col)
    for f in plan.footholds:
        axes[0].axvline(f[0], color="0.7", lw=0.6, ls=":")
    axes[0].set(xlabel="x [m]", ylabel="xd [m/s]", title="sagittal phase (o: transitions)")
    axes[1].set(xlabel="z [m]", ylabel="zd [m/s]", title="vertical phase")
    fig.tight_layout()
    return fig


def plot_landscapes(plan, max_steps: int = 12):
    """Each step's cost landscape, with the grid and NLP choices marked."""
    symbol = cost_symbol(plan)
    steps = [s for s in plan.steps if s.landscape is not None][:max_steps]
    n = max(len(steps), 1)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax, s in zip(axes.flat, steps):
        x = np.array(s.landscape.x)
        c = np.array(s.landscape.cost, float)
        ax.plot(x, c, ".-", ms=3, color="tab:blue", label=f"{symbol} (grid)")
        bad = ~np.isfinite(c)
        if bad.any():
            ymin = np.nanmin(c) if np.isfinite(c).any() else 0.0
            ax.plot(x[bad], np.full(bad.sum(), ymin), "x", color="tab:red", ms=4,
                    label="infeasible")
        if s.grid is not None:
            ax.plot(s.grid.to[0], s.grid.cost, "s", mfc="none", color="k", label="grid best")
        if s.nlp is not None:
            ax.plot(s.nlp.to[0], s.nlp.cost, "*", color="tab:orange", ms=10, label="NLP")
        ax.set_title(f"step {s.index} from x={s.back[0]:.3f} m", fontsize=9)
        ax.set_xlabel("front foot x [m]")
        ax.set_ylabel("strain energy S" if symbol == "S" else symbol)
    handles, labels = [], []
    for ax in axes.flat:   # one legend for the figure: every marker kind that appears
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if handles:
        axes.flat[0].legend(handles, labels, fontsize=7)
    for ax in list(axes.flat)[len(steps):]:
        ax.axis("off")
    fig.tight_layout()
    return fig


def plot_comparison(plan, rows):
    """Grid vs NLP cost per step, and the spacing the grid needs to match the NLP."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    idx = [r.step for r in rows]
    a1.plot(idx, [r.grid_cost for r in rows], "s-", label="grid")
    a1.plot(idx, [r.nlp_cost for r in rows], "*-", label="NLP")
    a1.set(xlabel="step", ylabel="strain energy S", title="cost per step")
    a1.legend()
    sp = [r.matching_spacing for r in rows]
    if any(v is not None for v in sp):
        a2.semilogy(idx, [np.nan if v is None else v for v in sp], "o-")
        a2.axhline(plan.problem.solver.grid_step, color="0.5", ls="--", label="grid_step")
        a2.legend()
    a2.set(xlabel="step", ylabel="grid spacing [m]", title="grid spacing needed to match NLP (1e-6)")
    fig.tight_layout()
    return fig


def save_figure(fig, path: str | os.PathLike, dpi: int = DPI) -> Path:
    """Write ``fig`` to the PNG ``path`` whole or not at all (a temporary file beside it, then
    a rename), close the figure, and return the path."""
    path = Path(path)
    try:
        with atomic_target(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format="png")
    finally:
        plt.close(fig)
    return path


def save_plan_figures(plan, out_dir) -> list[Path]:
    """Write plan.png, phase.png and landscapes.png into ``out_dir``; returns the paths.

    Each file is written whole or not at all (a temporary file beside it, then a rename).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in (("plan.png", plot_plan), ("phase.png", plot_phase),
                       ("landscapes.png", plot_landscapes)):
        if name != "plan.png" and not plan.steps:
            continue
        written.append(save_figure(make(plan), out / name))
    return written
