"""``planner solve --show``: the plan's figures in interactive windows (zoom, pan) where a
display exists; elsewhere (a server, CI, ssh without X) nothing opens and the caller gets a
one-line note saying why."""

from __future__ import annotations

import importlib.util
import os
import sys

__all__ = ["display_reason", "interactive_backend", "show_plan_figures"]

#: matplotlib's interactive backends, tried in turn, with the module each needs.
BACKENDS = (("QtAgg", ("PyQt6", "PySide6", "PyQt5", "PySide2")), ("TkAgg", ("tkinter",)),
            ("GTK4Agg", ("gi",)), ("GTK3Agg", ("gi",)), ("MacOSX", ()))


def display_reason(environ=None, platform: str | None = None) -> str | None:
    """None when a display exists, else why not (one short phrase)."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith(("darwin", "win")):
        return None
    if environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"):
        return None
    return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"


def interactive_backend(platform: str | None = None) -> str | None:
    """The first interactive matplotlib backend whose toolkit is installed, or None."""
    platform = sys.platform if platform is None else platform
    for name, modules in BACKENDS:
        if name == "MacOSX":
            if platform == "darwin":
                return name
            continue
        if any(importlib.util.find_spec(m) is not None for m in modules):
            return name
    return None


def show_plan_figures(plan, backend: str | None = None) -> str:
    """Open the plan's figures (those ``planner solve`` writes) in windows and wait until they
    are closed; returns what was done, or why nothing opened (no display, no GUI toolkit)."""
    if backend is None:
        why = display_reason()
        if why is not None:
            return f"--show: {why}: the figures are in the files only"
        backend = interactive_backend()
        if backend is None:
            return ("--show: no GUI toolkit for matplotlib (install PyQt6 or tkinter): the "
                    "figures are in the files only")
    import matplotlib.pyplot as plt         # noqa: PLC0415 (matplotlib: only to draw)
    from .plots import plan_figure_jobs     # noqa: PLC0415 (matplotlib too)
    try:
        plt.switch_backend(backend)
    except Exception as exc:  # noqa: BLE001 - a toolkit that fails to start: the files only
        return f"--show: the {backend} backend does not start ({exc}): the figures are in the " \
               "files only"
    figures = [job.draw(plan) for job in plan_figure_jobs(plan, ".")]
    for fig in figures:
        _managed(plt, fig)
    plt.show()
    return f"--show: {len(figures)} figure{'' if len(figures) == 1 else 's'} shown ({backend})"


def _managed(plt, fig) -> None:
    """Hand ``fig`` (drawn on an Agg canvas, unknown to pyplot: :mod:`planner.viz.canvas`) to
    pyplot's current backend, so that ``plt.show()`` opens a window for it."""
    if fig.canvas.manager is not None:
        return
    num = max(plt.get_fignums(), default=0) + 1
    manager = plt._get_backend_mod().new_figure_manager_given_figure(num, fig)
    plt._pylab_helpers.Gcf._set_new_active_manager(manager)     # pyplot's figure registry
