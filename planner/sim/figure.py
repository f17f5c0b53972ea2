"""sim.png: a simulation against its plan, four panels drawn on matplotlib's Agg canvas.

(a) the CoM path, planned and simulated, over the terrain, with the planned and the actual
footholds; (b) the ground reaction force over time, the plan's (its force per unit mass times
``robot.mass``) and the engine's contacts'; (c) the CoM's distance to the reference and the
largest slip so far, over time [mm]; (d) the phase portrait ``xd(x)``, planned and simulated,
with the measured apex velocities. No pyplot: the figure is a :class:`matplotlib.figure.Figure`
on a :class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`, so it draws headless.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..results.io import atomic_target
from .reference import COLUMNS

#: Colours of the plan and the simulation.
PLAN_COLOUR, SIM_COLOUR = "#1f4e9c", "#c0392b"


def sim_figure(result) -> Figure:
    """The four panels of sim.png (module docstring) for a :class:`~planner.sim.result.SimResult`."""
    fig = Figure(figsize=(11.0, 7.2), dpi=150, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2)
    ref = result.reference
    tab = ref.table
    col = {name: i for i, name in enumerate(COLUMNS)}
    t = result.column("t")
    plan = result.plan
    mass = float(plan.problem.robot.mass) if plan is not None and plan.problem else 0.0

    ax = axes[0, 0]
    if plan is not None and plan.problem is not None:
        terrain = plan.problem.terrain
        pts = np.asarray(terrain.points, float)
        lo = max(min(tab[:, col["x"]].min(), result.footholds[0]["planned"][0]) - 0.2,
                 pts[0, 0])
        hi = min(max(tab[:, col["x"]].max(), result.footholds[-1]["planned"][0]) + 0.2,
                 pts[-1, 0])
        xs = np.concatenate([[lo], pts[(pts[:, 0] > lo) & (pts[:, 0] < hi), 0], [hi]])
        zs = np.asarray(terrain.height(xs), float)
        ax.fill_between(xs, zs, zs.min() - 0.1, color="#d8cfc0", lw=0, label="terrain")
        ax.plot(xs, zs, color="#6b5b45", lw=1.0)
    ax.plot(tab[:, col["x"]], tab[:, col["z"]], color=PLAN_COLOUR, lw=2.0, label="CoM, plan")
    ax.plot(result.column("x"), result.column("z"), color=SIM_COLOUR, lw=1.0, ls="--",
            label="CoM, simulated")
    planned = np.array([f["planned"] for f in result.footholds], float)
    ax.plot(planned[:, 0], planned[:, 1], "o", mfc="none", mec=PLAN_COLOUR, ms=8,
            label="footholds, plan")
    actual = np.array([f["actual"] for f in result.footholds if f["actual"] is not None], float)
    if len(actual):
        ax.plot(actual[:, 0], actual[:, 1], "x", color=SIM_COLOUR, ms=6,
                label="footholds, first contact")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("(a) CoM path and footholds")
    ax.legend(loc="center right", fontsize=8, framealpha=0.9)

    ax = axes[0, 1]
    ax.plot(tab[:, 0], mass * (tab[:, col["fz1"]] + tab[:, col["fz2"]]), color=PLAN_COLOUR,
            lw=2.0, label="$F_z$, plan")
    ax.plot(t, result.column("fz"), color=SIM_COLOUR, lw=0.8, label="$F_z$, engine")
    ax.plot(tab[:, 0], mass * (tab[:, col["fx1"]] + tab[:, col["fx2"]]), color=PLAN_COLOUR,
            lw=1.4, ls=":", label="$F_x$, plan")
    ax.plot(t, result.column("fx"), color="#e67e22", lw=0.8, label="$F_x$, engine")
    fz = result.column("fz")
    if len(fz):
        top = max(float(np.percentile(fz, 99.5)), float(mass * 9.81)) * 1.4
        ax.set_ylim(min(-0.3 * top, float(np.percentile(result.column("fx"), 0.5)) * 1.2), top)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ground reaction force [N]")
    ax.set_title("(b) forces")
    ax.legend(loc="upper right", fontsize=8, ncol=2, framealpha=0.9)

    ax = axes[1, 0]
    ax.plot(t, 1e3 * result.com_errors, color=SIM_COLOUR, lw=1.0, label="CoM error")
    ax.plot(t, 1e3 * result.slip_trace, color="#7f8c8d", lw=1.0, label="slip (largest so far)")
    for f in result.footholds:
        if f["touchdown_time"] is not None:
            ax.axvline(f["touchdown_time"], color="#bbbbbb", lw=0.6, zorder=0)
    ax.set_xlabel("t [s]  (grey: touchdowns)")
    ax.set_ylabel("[mm]")
    ax.set_title(f"(c) CoM error (max {1e3 * result.com_error['max']:.2f} mm, "
                 f"rms {1e3 * result.com_error['rms']:.2f} mm) and slip")
    ax.legend(loc="upper left", fontsize=8)

    ax = axes[1, 1]
    ax.plot(tab[:, col["x"]], tab[:, col["xd"]], color=PLAN_COLOUR, lw=2.0, label="plan")
    ax.plot(result.column("x"), result.column("xd"), color=SIM_COLOUR, lw=0.9, ls="--",
            label="simulated")
    if result.apexes:
        ax.plot([a["x"] for a in result.apexes], [a["xd"] for a in result.apexes], "s",
                color=SIM_COLOUR, ms=4, label="measured apexes")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("$\\dot{x}$ [m/s]")
    ax.set_title("(d) phase portrait")
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    for a in axes.flat:
        a.grid(True, lw=0.4, alpha=0.5)
    verdict = "completed" if result.completed else f"not completed: {result.reason}"
    fig.suptitle(f"{result.plan_info['problem']}: {result.robot['name']} robot in MuJoCo "
                 f"{result.engine['version']}, {verdict}", fontsize=11)
    return fig


def save_figure(result, path) -> Path:
    """Draw :func:`sim_figure` into the PNG ``path`` (written whole or not at all)."""
    fig = sim_figure(result)
    path = Path(path)
    with atomic_target(path) as tmp:
        fig.savefig(tmp, format="png")
    return path
