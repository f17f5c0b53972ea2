"""One figure of a plan with double support (docs/figures/double_support.png): the swing foot
over the terrain, the sagittal phase portrait and each leg's vertical force, against the CoM's
x, the double supports ``[x_td, x_lo]`` (the CoM's x) shaded in the lower two rows.

Rows: (1) the terrain, the footholds and the swing foot's path (:mod:`planner.model.swing`),
an up-triangle where it lifts off (at ``x_lo``, the CoM's x there) and a down-triangle where it
lands (``x_td``); (2) the sagittal phase ``(x, xd)``, double-support samples over a pale band;
(3) the vertical ground force per unit mass of each leg (legs alternate: the even footholds'
leg and the odd ones') and their sum, the load passing from one leg to the other over each
double support."""

from __future__ import annotations

import numpy as np

from .canvas import subplots
from .layout import DPI, grid_kw, lay_out_grid
from .phase_portrait import DOUBLE_COLOUR
from .plots import terrain_axes

#: Sampling step [s] of the figure's trajectory.
FIGURE_DT = 0.001
#: Samples of each swing's path.
SWING_SAMPLES = 200


def leg_forces(traj) -> tuple[np.ndarray, np.ndarray]:
    """The vertical force per unit mass [m/s^2] on the leg of the even footholds and on that of
    the odd ones, from the trajectory's per-leg columns (0 on a leg in the air)."""
    stance, stance2 = np.asarray(traj.stance), np.asarray(traj.stance2)
    fz1, fz2 = np.asarray(traj.fz1, float), np.asarray(traj.fz2, float)
    out = []
    for parity in (0, 1):
        first = np.where((stance >= 0) & (stance % 2 == parity), fz1, 0.0)
        second = np.where((stance2 >= 0) & (stance2 % 2 == parity), fz2, 0.0)
        out.append(first + second)
    return out[0], out[1]


def plot_double_support(plan, dt: float = FIGURE_DT, trajectory=None, name: str | None = None):
    """The figure of ``plan`` (module docstring); ``trajectory`` is sampled every ``dt`` [s]
    when not given; ``name`` titles it (default the plan's)."""
    traj = plan.trajectory(dt) if trajectory is None else trajectory
    fig, (ax_foot, ax_phase, ax_force) = subplots(
        3, 1, figsize=(11, 8), sharex=True, dpi=DPI,
        gridspec_kw={"height_ratios": [1.1, 1, 1],
                     **grid_kw((11, 8), 3, 1, left=0.8, right=0.3, top=0.35, bottom=0.45,
                               hspace=0.15)})
    x = np.asarray(traj.x, float)
    feet = np.asarray(plan.footholds, float)
    lo = float(min(x.min(), feet[:, 0].min())) - 0.05
    hi = float(max(x.max(), feet[:, 0].max())) + 0.05
    terrain_axes(ax_foot, plan.problem.terrain, None, (lo, hi))
    swings = plan.swings()
    for k, sw in enumerate(swings):
        fx, fz = sw.position(np.linspace(sw.t0, sw.t1, SWING_SAMPLES))
        ax_foot.plot(fx, fz, color="tab:green", lw=1.4, label="swing foot" if k == 0 else None)
    ax_foot.plot(feet[:, 0], feet[:, 1], "s", color="k", ms=4, label="footholds")
    if swings:
        starts = np.array([s.start for s in swings])
        ends = np.array([s.end for s in swings])
        ax_foot.plot(starts[:, 0], starts[:, 1], "^", color="tab:green", ms=7,
                     label="lift-off (CoM at x_lo)")
        ax_foot.plot(ends[:, 0], ends[:, 1], "v", color="tab:blue", ms=6,
                     label="touchdown (CoM at x_td)")
    zt = np.asarray(plan.problem.terrain.height(np.linspace(lo, hi, 200)), float)
    top = max([sw.top for sw in swings], default=float(zt.max()) + 0.1)
    ax_foot.set_ylim(zt.min() - 0.05, top + 0.05)
    ax_foot.set_ylabel("foot z [m]")
    ax_foot.legend(fontsize=7, loc="upper left", ncol=3)

    both = np.asarray(traj.stance2) >= 0
    ax_phase.plot(x, traj.xd, color="tab:blue", lw=1.2, label="xd (CoM)")
    ax_phase.plot(x, np.where(both, traj.xd, np.nan), color=DOUBLE_COLOUR, lw=5, alpha=0.4,
                  label="double support")
    ax_phase.set_ylabel("xd [m/s]")
    ax_phase.legend(fontsize=7, loc="upper left")

    even, odd = leg_forces(traj)
    ax_force.plot(x, traj.fz, color="0.3", lw=1.0, label="fz, both legs")
    ax_force.plot(x, even, color="tab:red", lw=1.2, label="fz, leg on F0, F2, ...")
    ax_force.plot(x, odd, color="tab:purple", lw=1.2, ls="--", label="fz, leg on F1, F3, ...")
    ax_force.axhline(0.0, color="0.7", lw=0.6)
    ax_force.set_ylabel("force / mass [m/s²]")
    ax_force.set_xlabel("x [m] (CoM)")
    ax_force.legend(fontsize=7, loc="upper left", ncol=3)

    for s in plan.steps:
        ds = getattr(s, "double_support", None)
        if ds is None:
            continue
        for ax in (ax_phase, ax_force):
            ax.axvspan(ds.x_td, ds.x_lo, color=DOUBLE_COLOUR, alpha=0.15, lw=0, zorder=0)
    for ax in (ax_foot, ax_phase, ax_force):
        ax.grid(alpha=0.25)
    ax_foot.set_xlim(lo, hi)
    duration = plan.problem.gait.double_support
    ax_foot.set_title(f"{name or plan.name}: {len(plan.steps)} steps, {duration:g} s of double support "
                      "each (shaded: both feet down, x_td to x_lo)", fontsize=10)
    lay_out_grid(fig, np.array([[ax_foot], [ax_phase], [ax_force]]), align_ylabels=True)
    return fig
