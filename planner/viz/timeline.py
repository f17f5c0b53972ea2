"""The plan in time (timeline.png): CoM position and velocity, the ground reaction force and
the contacts against time, from :meth:`planner.Plan.trajectory`.

Rows, sharing the time axis [s from the apex over F0]: x [m]; z [m] of the CoM with the stance
and swing feet; xd [m/s]; zd [m/s]; the ground reaction force per unit mass fx, fz [m/s^2]
(fz = zdd + g); and the contact schedule, one bar per foothold from its touchdown to its
liftoff (single contact: one foot down at a time), dots at the apexes, dashed lines at the
transitions.
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import PolyCollection

from .canvas import colormap, subplots
from .layout import DPI, grid_kw, lay_out_grid, renderer

#: Sampling step [s] of the figure's trajectory.
TIMELINE_DT = 0.005


def plot_timeline(plan, dt: float = TIMELINE_DT, trajectory=None):
    """The time-series figure of ``plan`` (module docstring); ``trajectory`` (a
    :class:`~planner.results.trajectory.Trajectory`) is sampled with ``dt`` when not given."""
    traj = plan.trajectory(dt) if trajectory is None else trajectory
    contacts = plan.contacts
    fig, axes = subplots(6, 1, figsize=(11, 11), sharex=True, dpi=DPI,
                             gridspec_kw={"height_ratios": [1, 1, 1, 1, 1.2, 1],
                                          **grid_kw((11, 11), 6, 1, left=0.8, right=1.4,
                                                    top=0.3, bottom=0.45, hspace=0.12)})
    ax_x, ax_z, ax_xd, ax_zd, ax_f, ax_c = axes
    t = traj.t
    ax_x.plot(t, traj.x, color="tab:blue", label="CoM x", gid="x")
    ax_x.plot(t, traj.foot_x, color="tab:orange", lw=1, ls="--", label="stance foot x")
    ax_x.plot(t, traj.swing_x, color="tab:green", lw=1, ls=":", label="swing foot x")
    ax_x.set_ylabel("x [m]")
    ax_z.plot(t, traj.z, color="tab:blue", label="CoM z", gid="z")
    ax_z.plot(t, traj.foot_z, color="tab:orange", lw=1, ls="--", label="stance foot z")
    ax_z.plot(t, traj.swing_z, color="tab:green", lw=1, ls=":", label="swing foot z")
    ax_z.set_ylabel("z [m]")
    ax_xd.plot(t, traj.xd, color="tab:blue", label="xd", gid="xd")
    ax_xd.set_ylabel("xd [m/s]")
    ax_zd.plot(t, traj.zd, color="tab:blue", label="zd", gid="zd")
    ax_zd.axhline(0.0, color="0.7", lw=0.6)
    ax_zd.set_ylabel("zd [m/s]")
    ax_f.plot(t, traj.fz, color="tab:red", label="fz (vertical)", gid="fz")
    ax_f.plot(t, traj.fx, color="tab:purple", lw=1, label="fx (horizontal)", gid="fx")
    ax_f.axhline(0.0, color="0.7", lw=0.6)
    ax_f.set_ylabel("force / mass [m/s²]")
    colours = colormap("tab10")(np.arange(len(contacts)) % 10)
    # one collection of bars, one line of apex dots
    bars = [[(c.touchdown, c.foothold - 0.4), (c.touchdown, c.foothold + 0.4),
             (max(c.liftoff, c.touchdown), c.foothold + 0.4),
             (max(c.liftoff, c.touchdown), c.foothold - 0.4)] for c in contacts]
    ax_c.add_collection(PolyCollection(bars, facecolors=colours, edgecolors=colours,
                                       gid="contacts"))
    ax_c.plot([c.apex_time for c in contacts], [c.foothold for c in contacts], "o", color="k",
              ms=3, ls="none", label="apex")
    ax_c.set_ylabel("stance foothold [-]")
    ax_c.set_xlabel("t [s] (from the apex over F0)")
    n = len(contacts)
    ax_c.set_yticks(np.unique(np.linspace(0, n - 1, min(n, 12)).round().astype(int)))
    ax_c.set_ylim(-0.7, n - 0.3)
    ax_c.invert_yaxis()
    touchdowns = [c.touchdown for c in contacts[1:]]
    for ax in axes:         # each transition: a foot touches down, the last lifts off
        ax.vlines(touchdowns, 0, 1, transform=ax.get_xaxis_transform(), color="0.8", lw=0.5,
                  ls="--", zorder=0)
    for ax in axes[:-1]:
        ax.grid(alpha=0.25)
    widest = 0.0
    for ax in axes:
        if ax.get_legend_handles_labels()[0]:
            legend = ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.005, 1.0),
                               borderaxespad=0)
            widest = max(widest, legend.get_window_extent(renderer(fig)).width / fig.dpi)
    axes[0].set_title(f"{plan.name}: the plan in time ({len(plan.steps)} steps, "
                      f"{plan.duration:.2f} s; dashed: transitions)", fontsize=10)
    # the legends beside the axes: their width and their offset, 0.5 % of the axes' width
    lay_out_grid(fig, axes, right=widest + 0.005 * fig.get_figwidth(), align_ylabels=True)
    return fig
