"""Fixed layouts of the plan figures: the axes placed on their grid with margins worked out once
from the texts around them, instead of a layout engine.

Constrained layout measures every artist of every axes (twice) to fit the margins, about 45 %
of drawing the plan figures. Here only what sets a margin is measured, once: the widest y tick
label, one x tick label's height, the axis labels and titles, and what the caller puts beside
the grid (a legend, a colour bar) as extra room in inches. Tick lengths and pads, label pads and
title pads come from the axes themselves. The axis labels are then placed at fixed offsets from
the axes (so drawing does not measure the tick labels again to place them): the x label under
the x tick labels, the y label left of the widest y tick label of its axes (or of its column,
``align_ylabels``), as matplotlib places them.

A layout is measured on the axes as they are, ticked for their current size; if placing them
changes their ticks, it is measured again (at most :data:`PASSES` times), so no tick label is
clipped by a margin measured for another one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.ticker import AutoLocator, Locator

#: Resolution [dots per inch] of the plan figures (PNG).
DPI = 110
#: Room [in] between the figure's edge and the outermost text.
PAD = 0.06
#: Room [in] between the texts of two neighbouring axes (a panel's x tick labels may also reach
#: past its right edge by half a label).
GAP = 0.12
#: Most measurements of one layout (the ticks of resized axes can change once).
PASSES = 3


class InView(Locator):
    """The ticks of the locator ``base`` that lie in the axis' view (their values unchanged).

    matplotlib makes, updates, formats and measures every tick its locator gives, and
    ``AutoLocator`` gives one or two past each end of the view that are never drawn: a third of
    the ticks of the plan figures, and about a fifth of their drawing time."""

    def __init__(self, base: Locator):
        self.base = base

    def set_axis(self, axis) -> None:
        super().set_axis(axis)
        self.base.set_axis(axis)

    def set_params(self, **kwargs) -> None:
        self.base.set_params(**kwargs)

    def __call__(self):
        lo, hi = sorted(self.axis.get_view_interval())
        return self.tick_values(lo, hi)

    def tick_values(self, vmin, vmax):
        lo, hi = sorted((vmin, vmax))
        values = np.asarray(self.base.tick_values(vmin, vmax))
        slack = 1e-9 * max(hi - lo, np.finfo(float).tiny)  # matplotlib draws those "at" an end
        return values[(values >= lo - slack) & (values <= hi + slack)]

    def view_limits(self, vmin, vmax):
        return self.base.view_limits(vmin, vmax)


def ticks_in_view(ax) -> None:
    """Give both axes of ``ax`` only their ticks in view (:class:`InView`), where they have
    matplotlib's default locator."""
    for axis in (ax.xaxis, ax.yaxis):
        locator = axis.get_major_locator()
        if type(locator) is AutoLocator:
            axis.set_major_locator(InView(locator))


def renderer(fig):
    """The renderer of ``fig`` (Agg), at the figure's dpi."""
    return fig.canvas.get_renderer()


@dataclass(frozen=True)
class AxesText:
    """What one axes needs around it [in]: ``yroom`` the y tick labels and their ticks (left),
    ``yblock`` those and the y label; ``xroom`` the x tick labels and their ticks (below),
    ``below`` those and the x label; ``above`` the title; ``overhang`` half the widest x tick
    label (how far the last one may reach past the right edge)."""

    yroom: float
    yblock: float
    xroom: float
    below: float
    above: float
    overhang: float


def _extent(artist, r, axis: int) -> float:
    """Width (``axis`` 0) or height (1) of ``artist`` [px], 0 for a text without text."""
    if not artist.get_visible() or (hasattr(artist, "get_text") and not artist.get_text()):
        return 0.0
    box = artist.get_window_extent(r)
    return float(box.width if axis == 0 else box.height)


def _labels(ticklabels) -> list:
    return [t for t in ticklabels if t.get_visible() and t.get_text()]


def measure(ax, r=None) -> AxesText:
    """The texts around ``ax`` [in] (:class:`AxesText`), measured with the renderer ``r``
    (the figure's by default)."""
    r = renderer(ax.figure) if r is None else r
    dpi = ax.figure.dpi
    yl = _labels(ax.get_yticklabels())
    yroom = (max(_extent(t, r, 0) for t in yl) / dpi + ax.yaxis.get_tick_padding() / 72.0
             if yl else 0.0)
    ylabel = _extent(ax.yaxis.label, r, 0) / dpi
    yblock = yroom + (ax.yaxis.labelpad / 72.0 + ylabel if ylabel else 0.0)
    xl = _labels(ax.get_xticklabels())
    xroom = (max(_extent(t, r, 1) for t in xl) / dpi + ax.xaxis.get_tick_padding() / 72.0
             if xl else 0.0)
    xlabel = _extent(ax.xaxis.label, r, 1) / dpi
    below = xroom + max(ax.xaxis.labelpad / 72.0 + xlabel if xlabel else 0.0,
                        _offset_room(ax.xaxis, r))
    title = _extent(ax.title, r, 1) / dpi
    above = (title + ax.titleOffsetTrans.get_matrix()[1, 2] / dpi if title else 0.0) \
        + _offset_room(ax.yaxis, r)     # a y offset text sits on the top edge, under the title
    overhang = max((_extent(t, r, 0) for t in xl), default=0.0) / dpi / 2.0
    return AxesText(yroom, yblock, xroom, below, above, overhang)


def grid_kw(figsize, rows: int, cols: int, *, left: float, right: float, top: float,
            bottom: float, wspace: float = 0.0, hspace: float = 0.0) -> dict:
    """``gridspec_kw`` of a rows x cols grid with margins and spacing in inches: a first place
    near the one :func:`lay_out_grid` will find, so that its axes keep their ticks and are
    measured once."""
    w, h = figsize
    axw = (w - left - right - (cols - 1) * wspace) / cols
    axh = (h - top - bottom - (rows - 1) * hspace) / rows
    return {"left": left / w, "right": 1 - right / w, "top": 1 - top / h, "bottom": bottom / h,
            "wspace": wspace / axw, "hspace": hspace / axh}


def _offset_room(axis, r) -> float:
    """The room [in] of the offset text of ``axis`` (``1e-5``, ``+1``: what its tick labels
    leave out, for the ticks just made), past its pad; 0 without one."""
    offset = axis.get_major_formatter().get_offset()
    if not offset:
        return 0.0
    axis.offsetText.set_text(offset)
    return axis.OFFSETTEXTPAD / 72.0 + _extent(axis.offsetText, r, 1) / axis.axes.figure.dpi


def _ticks(axes) -> list:
    return [(tuple(ax.get_xticks()), tuple(ax.get_yticks())) for ax in axes]


def _most(texts: dict, field: str, line) -> float:
    """The most room ``field`` [in] that the axes shown in ``line`` (a row or column) need."""
    return max((getattr(texts[ax], field) for ax in line if ax.axison), default=0.0)


def lay_out_grid(fig, axes, *, top: float = 0.0, bottom: float = 0.0, right: float = 0.0,
                 left: float = 0.0, align_ylabels: bool = False) -> None:
    """Place the subplots ``axes`` (a rows x cols array of one gridspec, or a column; axes
    switched off are skipped) with margins fitted to their texts, and ``top``, ``bottom``,
    ``right``, ``left`` [in] of extra room at the figure's edges; then fix their axis labels'
    places (:func:`place_axis_labels`; ``align_ylabels``: the y labels of a column at one x).

    The gridspec's spacing is one for all neighbours: between two rows, room for the most that
    any row's x tick labels and labels need below it plus the next row's titles; between two
    columns, likewise for the y tick labels and labels."""
    grid = np.asarray(axes, dtype=object)
    grid = grid.reshape(grid.shape if grid.ndim == 2 else (-1, 1))
    rows, cols = grid.shape
    shown = [ax for ax in grid.flat if ax.axison]
    if not shown:
        return
    gs = shown[0].get_subplotspec().get_gridspec()
    w, h = fig.get_size_inches()
    r = renderer(fig)
    for ax in shown:
        ticks_in_view(ax)
    for _ in range(PASSES):
        for ax in shown:                 # an equal aspect sets the limits, so the ticks
            ax.apply_aspect()
        measured = _ticks(shown)
        texts = {ax: measure(ax, r) for ax in shown}
        below = [_most(texts, "below", grid[i]) for i in range(rows)]
        above = [_most(texts, "above", grid[i]) for i in range(rows)]
        yblock = [_most(texts, "yblock", grid[:, j]) for j in range(cols)]
        over = [_most(texts, "overhang", grid[:, j]) for j in range(cols)]
        lm, rm = PAD + left + yblock[0], PAD + right + over[-1]
        tm, bm = PAD + top + above[0], PAD + bottom + below[-1]
        wspace = max((over[j] + yblock[j + 1] for j in range(cols - 1)), default=0.0) + GAP
        hspace = max((below[i] + above[i + 1] for i in range(rows - 1)), default=0.0) + GAP
        axw = (w - lm - rm - (cols - 1) * wspace) / cols
        axh = (h - tm - bm - (rows - 1) * hspace) / rows
        if axw <= 0 or axh <= 0:      # texts wider than the figure: left where they are
            return
        gs.update(left=lm / w, right=1 - rm / w, bottom=bm / h, top=1 - tm / h,
                  wspace=wspace / axw, hspace=hspace / axh)
        place_on_gridspec(fig, gs)
        for ax in shown:
            ax.apply_aspect()
        if _ticks(shown) == measured:     # the resized axes have the ticks measured
            break
    for j in range(cols):
        column = [ax for ax in grid[:, j] if ax.axison]
        widest = max((texts[ax].yroom for ax in column), default=0.0)
        for ax in column:
            place_axis_labels(ax, texts[ax].xroom, widest if align_ylabels else texts[ax].yroom)


def place_on_gridspec(fig, gs) -> None:
    """Move the axes of ``fig`` on ``gs`` to the gridspec's positions. (``GridSpec.update``
    moves only the axes of figures pyplot manages; the figures here are drawn on their own Agg
    canvas, :mod:`planner.viz.canvas`.)"""
    for ax in fig.axes:
        spec = ax.get_subplotspec()
        if spec is not None and spec.get_topmost_subplotspec().get_gridspec() is gs:
            ax.set_subplotspec(spec)       # re-reads the position from the gridspec


def place_axis_labels(ax, xroom: float, yroom: float) -> None:
    """Fix the axis labels of ``ax`` where matplotlib would put them, without measuring again:
    the x label under ``xroom`` [in] of x tick labels and ticks, the y label left of ``yroom``
    [in] of y tick labels and ticks (each past its label pad); and the title on the axes' top
    edge past its pad, where nothing else is above the axes."""
    box = ax.get_position()
    w, h = ax.figure.get_size_inches()
    top = (ax.xaxis.get_label_position() == "top"
           or any(t.label2.get_visible() for t in ax.xaxis.majorTicks[:1]))
    if not top and not ax.yaxis.get_major_formatter().get_offset():
        # nothing above the axes for the title to clear (no y offset text, no x tick labels
        # on top): the title where matplotlib would put it, without measuring again to check
        ax.title.set_y(1.0)
        ax._autotitlepos = False
    if ax.xaxis.label.get_text() and ax.xaxis.get_label_position() == "bottom":
        ax.xaxis.set_label_coords(0.5, -(xroom + ax.xaxis.labelpad / 72.0) / (box.height * h))
    if ax.yaxis.label.get_text() and ax.yaxis.get_label_position() == "left":
        ax.yaxis.set_label_coords(-(yroom + ax.yaxis.labelpad / 72.0) / (box.width * w), 0.5)
