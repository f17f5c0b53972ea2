"""The plan's phase portraits (phase.png): sagittal (x, xd) and vertical (z, zd), each step's
curves in its colour (the colour bar gives the step), the transitions marked.

With double support (``gait.double_support`` > 0) each step's back-foot curve runs to the
front foot's touchdown ``x_td`` and its front-foot curve from the back foot's lift-off ``x_lo``;
between them the double-support curve (from the plan's trajectory) is drawn over a wider pale
band, the interval ``[x_td, x_lo]`` is shaded in the sagittal portrait, a down-triangle marks
each touchdown and an up-triangle each lift-off (where the swing foot leaves the ground)."""

from __future__ import annotations

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm, ListedColormap

from ..phase.curves import phase_curve
from .canvas import colormap, subplots
from .layout import DPI, grid_kw, lay_out_grid, measure
from .marks import step_ticks

#: Width [in] of a colour bar, and its distance [in] from the axes it belongs to.
COLOURBAR_WIDTH, COLOURBAR_PAD = 0.16, 0.3
#: Sampling step [s] of the double-support curves drawn from the trajectory.
DOUBLE_DT = 0.002
#: Colour of the double-support shading and band.
DOUBLE_COLOUR = "tab:olive"


def stance_ends(step) -> tuple[float, float]:
    """Where the back foot's curve ends and the front foot's begins [m]: the transition, or
    with a double support its touchdown ``x_td`` and lift-off ``x_lo``."""
    ds = getattr(step, "double_support", None)
    if ds is None:
        return step.transition.x, step.transition.x
    return float(ds.x_td), float(ds.x_lo)


def stance_curves(plan, method: str = "exact"):
    """For each step: the back foot's forward curve to the transition (with double support to
    its touchdown ``x_td``) and the front foot's backward curve from it (from ``x_lo``), as
    PhaseCurves pairs."""
    out = []
    for s in plan.steps:
        x_back, x_front = stance_ends(s)
        c1 = phase_curve(plan.path, s.back, s.v_back, x_back, method=method)
        c2 = phase_curve(plan.path, s.front, s.v_front, x_front, method=method)
        out.append((c1, c2))
    return out


def double_support_curves(plan, dt: float = DOUBLE_DT) -> list[tuple[int, np.ndarray]]:
    """Per step with a double support: its index (0-based) and its samples ``(x, xd, z, zd)``
    from the plan's trajectory, (samples, 4) (empty list without double support)."""
    if not any(getattr(s, "double_support", None) is not None for s in plan.steps):
        return []
    traj = plan.trajectory(dt)
    both = np.asarray(traj.stance2) >= 0
    out = []
    for k in np.unique(np.asarray(traj.stance)[both]):
        rows = both & (np.asarray(traj.stance) == k)
        out.append((int(k), np.column_stack([traj.x[rows], traj.xd[rows], traj.z[rows],
                                             traj.zd[rows]])))
    return out


def step_colours(n: int):
    """The colours of steps 1..n (viridis) and a (colormap, norm) for their colourbar."""
    colors = colormap("viridis")(np.linspace(0, 0.9, max(n, 1)))
    cmap = ListedColormap(colors)
    norm = BoundaryNorm(np.arange(0.5, max(n, 1) + 1.0), cmap.N)
    return colors, cmap, norm


def _mark_double_support(plan, axes, colors) -> bool:
    """Shade ``[x_td, x_lo]``, draw the double-support curves and mark touchdowns and lift-offs
    (module docstring); False for a plan without double support."""
    doubles = [(k, s.double_support) for k, s in enumerate(plan.steps)
               if getattr(s, "double_support", None) is not None]
    if not doubles:
        return False
    for _k, ds in doubles:
        axes[0].axvspan(ds.x_td, ds.x_lo, color=DOUBLE_COLOUR, alpha=0.15, lw=0, zorder=0)
    pairs = double_support_curves(plan)
    steps, curves = [k for k, _c in pairs], [c for _k, c in pairs]
    for ax, (i, j) in ((axes[0], (0, 1)), (axes[1], (2, 3))):
        ax.add_collection(LineCollection([c[:, [i, j]] for c in curves], colors=DOUBLE_COLOUR,
                                         linewidths=5.0, alpha=0.35, zorder=1.5,
                                         gid="double-support"))
        ax.add_collection(LineCollection([c[:, [i, j]] for c in curves],
                                         colors=[colors[k] for k in steps], linewidths=1.5,
                                         zorder=2, gid="double-support-curves"))
        for c, key, marker, gid in ((0, "td", "v", "touchdowns"), (-1, "lo", "^", "liftoffs")):
            pts = np.array([cv[c, [i, j]] for cv in curves]).reshape(-1, 2)
            ax.scatter(pts[:, 0], pts[:, 1], s=30, marker=marker, color="k", zorder=3,
                       gid=gid, label=("front foot down (x_td)" if key == "td"
                                       else "back foot lifts: swing starts (x_lo)"))
    axes[0].legend(fontsize=7, loc="best")
    return True


def plot_phase(plan, axes=None):
    """Sagittal (x, xd) and vertical (z, zd) phase portraits of the whole plan, each step's
    curves in its colour (the colourbar gives the step); double supports marked (module
    docstring)."""
    own = axes is None
    if own:
        fig, axes = subplots(1, 2, figsize=(12, 4), dpi=DPI,
                                 gridspec_kw=grid_kw((12, 4), 1, 2, left=0.65, right=1.1,
                                                     top=0.35, bottom=0.5, wspace=0.9))
    else:
        fig = axes[0].figure
    colors, cmap, norm = step_colours(len(plan.steps))
    double = False
    if plan.steps:      # one collection per portrait: the curves, then the transitions
        curves = [c for pair in stance_curves(plan) for c in pair]
        twice = np.repeat(colors[:len(plan.steps)], 2, axis=0)
        for ax, (u, v), (a, b) in ((axes[0], ("x", "xd"), ("x", "xdot")),
                                   (axes[1], ("z", "zd"), ("z", "zdot"))):
            ax.add_collection(LineCollection(
                [np.column_stack([getattr(c, u)[0], getattr(c, v)[0]]) for c in curves],
                colors=twice, linewidths=1.5, gid="stance-curves"))
            ax.scatter([getattr(s.transition, a) for s in plan.steps],
                       [getattr(s.transition, b) for s in plan.steps], s=36, marker="o",
                       facecolors="white", edgecolors=colors[:len(plan.steps)], linewidths=1.0,
                       zorder=2.5, gid="transitions")
        double = _mark_double_support(plan, axes, colors)
        for ax in axes:
            ax.autoscale_view()
    axes[0].vlines(plan.footholds[:, 0], 0, 1, transform=axes[0].get_xaxis_transform(),
                   color="0.7", lw=0.6, ls=":")
    axes[0].set(xlabel="x [m]", ylabel="xd [m/s]",
                title="sagittal phase (o: transitions" + ("; shaded: double support)"
                                                          if double else ")"))
    axes[1].set(xlabel="z [m]", ylabel="zd [m/s]", title="vertical phase")
    cax = None
    if plan.steps:
        mappable = ScalarMappable(norm=norm, cmap=cmap)
        if own:                     # placed beside the axes by _lay_out_phase
            cax = fig.add_axes((0.9, 0.1, COLOURBAR_WIDTH / 12, 0.8))
            bar = fig.colorbar(mappable, cax=cax, label="step [-]")
        else:
            bar = fig.colorbar(mappable, ax=list(axes), label="step [-]")
        bar.set_ticks(step_ticks(len(plan.steps)))
        bar.ax.tick_params(labelsize=8 if len(plan.steps) <= 12 else 7)
    if own:
        _lay_out_phase(fig, axes, cax)
    elif fig.get_layout_engine() is None:
        fig.tight_layout()
    return fig


def _lay_out_phase(fig, axes, cax) -> None:
    """The two portraits side by side, the colour bar ``cax`` (None: none) right of them, as
    tall as they are, with its ticks and label past it."""
    room = 0.0
    if cax is not None:
        room = COLOURBAR_PAD + COLOURBAR_WIDTH + measure(cax).yblock
    lay_out_grid(fig, np.array([axes]), right=room)
    if cax is not None:
        box = axes[1].get_position()
        w = fig.get_figwidth()
        cax.set_position((box.x1 + COLOURBAR_PAD / w, box.y0, COLOURBAR_WIDTH / w, box.height))
