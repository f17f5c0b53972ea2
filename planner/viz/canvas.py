"""Figures on matplotlib's Agg canvas, without pyplot.

:func:`subplots` makes a :class:`matplotlib.figure.Figure` on a
:class:`~matplotlib.backends.backend_agg.FigureCanvasAgg` (what ``pyplot.subplots`` returns, but
with no pyplot state: no figure manager, no backend resolution, no global list of figures to
close), :func:`colormap` a registered colormap by name and :func:`release` forgets a figure
(closing it in pyplot only if pyplot is loaded already, e.g. by the caller).
"""

from __future__ import annotations

import sys

from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["Figure", "subplots", "new_figure", "colormap", "release"]


def new_figure(figsize=None, dpi=None, layout=None) -> Figure:
    """An empty figure on its own Agg canvas."""
    fig = Figure(figsize=figsize, dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=None, dpi=None, layout=None,
             sharex=False, sharey=False, squeeze: bool = True, gridspec_kw=None,
             subplot_kw=None):
    """``(fig, axes)`` as :func:`matplotlib.pyplot.subplots` returns them, on an Agg canvas."""
    fig = new_figure(figsize, dpi, layout)
    axes = fig.subplots(nrows, ncols, sharex=sharex, sharey=sharey, squeeze=squeeze,
                        gridspec_kw=gridspec_kw, subplot_kw=subplot_kw)
    return fig, axes


def colormap(name: str):
    """The registered colormap ``name`` (``colormap("viridis")(values)`` gives RGBA rows)."""
    return colormaps[name]


def release(fig) -> None:
    """Forget ``fig``: a figure of pyplot's (made by a caller that loaded pyplot) is closed
    there; a figure of :func:`subplots` holds no global state and needs nothing."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)
