"""The figure of ``planner compare``: every planner's footholds on the terrain and, below, the
cost of each of its steps, over the same x axis."""

from __future__ import annotations

import numpy as np

from ..results.report import cost_unit
from .canvas import subplots
from .plots import denoise, terrain_axes

#: (marker, size) per planner, in the rows' order: hollow markers of decreasing size, so that
#: footholds several planners share stay visible inside each other.
MARKERS = (("o", 13), ("s", 10), ("^", 8), ("D", 5.5), ("v", 4.5), ("P", 4))
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
#: Line width per planner of the step-cost plot, in the rows' order: each later (and thinner)
#: line drawn over the earlier ones, so that equal costs (dp and nlp) stay visible as a thin
#: line inside a wide one.
WIDTHS = (6.0, 4.4, 3.2, 2.4, 1.3, 0.8)
#: Line style per planner: solid and dashed in turn, the earlier line showing through the gaps.
STYLES = ("-", (0, (3, 1.5)))


def _style(i: int) -> tuple[str, float, str]:
    marker, size = MARKERS[i % len(MARKERS)]
    return marker, size, COLOURS[i % len(COLOURS)]


def plot_planner_comparison(problem, rows, path=None, symbol: str = "S"):
    """Terrain (with corridor and no-step zones), the shared CoM path ``path`` (if given) and
    each row's footholds with its own marker and colour; below, each row's step costs as a
    step plot over the x of its steps (from the back foot to the front foot). Legends sit
    beside the axes, off the data; planners that did not run are named in the title.

    ``rows`` are :class:`~planner.results.records.PlannerRow`; a partial plan (infeasible)
    is drawn too, marked so in its label.
    """
    drawn = [r for r in rows if r.footholds]
    fig, (top, bottom) = subplots(2, 1, figsize=(11, 7.5), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 2]},
                                      layout="constrained")
    xs = [x for r in drawn for x, _ in r.footholds]
    if path is not None:
        xs += list(path.x_range)
    if not xs:
        xs = list(problem.terrain.x_range)
    x_range = (min(xs) - 0.05, max(xs) + 0.05)
    terrain_axes(top, problem.terrain, problem.robot.com_offset, x_range)
    if path is not None:
        pts = path.sample(80)
        top.plot(pts[:, 0], pts[:, 1], color="0.35", lw=1.5, ls="--", label="CoM path (shared)",
                 zorder=3)
    for i, r in enumerate(rows):
        if not r.footholds:
            continue
        marker, size, colour = _style(i)
        feet = np.array(r.footholds, float)
        state = "" if r.ok else f", {r.status}"
        top.plot(feet[:, 0], feet[:, 1], marker, ms=size, mfc="none", mew=1.4, color=colour,
                 ls="none", label=f"{r.label} ({r.steps} steps{state})", zorder=4 + i)
        if r.step_costs:
            costs = denoise(r.step_costs)          # rounding noise drawn as 0
            bottom.stairs(costs, feet[:, 0], color=colour, lw=WIDTHS[i % len(WIDTHS)],
                          ls=STYLES[i % len(STYLES)], baseline=None, label=r.label,
                          zorder=2 + i)
            mid = 0.5 * (feet[1:, 0] + feet[:-1, 0])
            bottom.plot(mid, costs, marker, ms=max(size * 0.7, 3), mfc="none", mew=1.2,
                        color=colour, ls="none", zorder=10 + i)
    top.set_ylabel("z [m]")
    missing = [r.label for r in rows if not r.footholds]
    title = f"{problem.name}: footholds of each planner on one CoM path"
    if missing:
        title += f" (not run: {', '.join(missing)})"
    top.set_title(title, fontsize=10)
    handles, labels = top.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    top.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left",
               bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    unit = cost_unit(symbol)
    bottom.set_ylabel(f"step cost {symbol}" + (f" [{unit}]" if unit else ""))
    bottom.set_xlabel("x [m] (each step drawn from its back foot to its front foot)")
    bottom.set_xlim(*x_range)
    bottom.grid(alpha=0.3)
    if bottom.get_legend_handles_labels()[0]:
        bottom.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    return fig
