"""The plan figures of ``planner solve``, drawn while the plan is planned, certified and written.

:func:`start` forks a drawing process before planning (Linux, more than one CPU: otherwise it
returns None and the figures are drawn afterwards by :func:`planner.viz.plots.save_plan_figures`).
That process loads matplotlib while this one plans. Once the plan is known
(:meth:`Drawing.planned`) it draws every figure that shows only what was planned, while this
process certifies the plan, with as many processes as ``save_plan_figures`` uses
(:func:`planner.viz.plots.draw_figures`); the figures that show what the certificate may change
(the plan's status: :attr:`planner.viz.plots.FigureJob.certified`) it draws last, from the
certified plan (:meth:`Drawing.certified`). Nothing here loads matplotlib.

It draws into temporary files beside the figures and hands them over; this process renames them
onto the figures in :meth:`Drawing.certified`, after plan.json is written: so, as without it,
the figures appear only once the plan is certified and plan.json written, and not at all when
the command fails or is stopped before (:meth:`Drawing.close` stops the drawing process, which
removes its temporary files). The figures are those ``save_plan_figures`` draws, byte for byte.
If the drawing process fails, or the plan cannot be sent to it (it does not pickle), the figures
are drawn here by ``save_plan_figures``, which raises the error as it would have.

The plans go to the drawing process pickled, through an unnamed temporary file (a pipe could
hold only 64 KiB unread: this process never waits for the drawing one).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import sys
from functools import partial
from pathlib import Path

from .processes import Channel, Temporaries, can_fork, cpus, freeze, receive


def start(out_dir, fmt: str = "png") -> "Drawing | None":
    """A :class:`Drawing` of the plan figures into ``out_dir`` as ``fmt``, started now; None
    where figures are not drawn by other processes (one CPU, not Linux, threads running)."""
    if not can_fork() or cpus() < 2:
        return None
    try:
        return Drawing(out_dir, fmt)
    except OSError:         # no temporary file, pipe or process to be had: drawn here, afterwards
        return None


#: rcParams of the command line's figures: text unhinted (FreeType's hinting of each glyph was a
#: quarter of drawing the plan figures with Agg; unhinted text looks the same at their dpi).
FIGURE_RC = {"text.hinting": "no_hinting"}


def use_agg() -> None:
    """matplotlib's Agg backend (files only, no window), unless pyplot is loaded already (its
    backend is then the caller's)."""
    if "matplotlib.pyplot" not in sys.modules:
        import matplotlib    # noqa: PLC0415
        matplotlib.use("Agg")


@contextlib.contextmanager
def command_line_style():
    """The command line's figures: the Agg backend (:func:`use_agg`) and :data:`FIGURE_RC`,
    in force inside the ``with`` block."""
    use_agg()
    import matplotlib    # noqa: PLC0415 (matplotlib: only now)
    with matplotlib.rc_context(FIGURE_RC):
        yield


def save_plan_figures(plan, out_dir, fmt: str = "png") -> list[Path]:
    """:func:`planner.viz.plots.save_plan_figures` as the command line draws them
    (:func:`command_line_style`)."""
    from . import plots  # noqa: PLC0415
    with command_line_style():
        return plots.save_plan_figures(plan, out_dir, fmt)


class Drawing(Channel):
    """The process drawing the plan figures into ``out_dir`` (module docstring)."""

    def __init__(self, out_dir, fmt: str = "png"):
        self.out, self.fmt = Path(out_dir), fmt
        super().__init__(_serve, self.out, fmt)

    def planned(self, plan) -> None:
        """The plan is known: the drawing process draws the figures of what was planned."""
        if self.pid is None:
            return
        try:
            self.send(plan)
        except Exception:   # noqa: BLE001 (a plan that does not pickle, a process gone): drawn here
            self.close()

    def certified(self, plan) -> list[Path]:
        """``plan`` (the one :meth:`planned` was given, certified) is final and plan.json
        written: the last figures are drawn from it, all are renamed onto their paths; returns
        the paths (as ``save_plan_figures``)."""
        handed = None
        if self.pid is not None:
            try:
                self.send(plan)
                data = self.answer()
                if data:
                    handed = pickle.loads(data)
            except Exception:   # noqa: BLE001 (the drawing process failed): drawn here
                handed = None
            finally:
                self.close()    # and stopped, if it still runs
        if handed is None:
            return save_plan_figures(plan, self.out, self.fmt)
        with Temporaries.adopt([Path(p) for p, _ in handed], [Path(t) for _, t in handed]) as temps:
            return temps.publish()


def _serve(out: Path, fmt: str, store: int, commands: int, report: int, parents) -> None:
    """The drawing process (module docstring); ``parents``: the other ends of its pipes,
    closed here, so that each end is held by one process."""
    for fd in parents:
        os.close(fd)
    use_agg()
    import matplotlib     # noqa: PLC0415 (loaded here while the parent plans)
    from . import plots   # noqa: PLC0415
    matplotlib.rcParams.update(FIGURE_RC)
    plan = receive(commands, store)
    freeze()                # matplotlib and the plan: kept to the end, never collected
    jobs = plots.plan_figure_jobs(plan, out, fmt)
    with Temporaries([job.path for job in jobs]) as temps:
        file_of = dict(zip(map(id, jobs), temps.files))
        fmt = plots.figure_format(fmt)

        def certified():
            final = receive(commands, store)
            for job in jobs:
                if job.certified:
                    plots.render_figure(job.draw(final), file_of[id(job)], fmt)

        plots.draw_figures([(partial(job.draw, plan), file_of[id(job)], fmt)
                            for job in plots.longest_first(jobs) if not job.certified],
                           then=certified)
        os.write(report, pickle.dumps([(str(p), str(t)) for p, t in zip(temps.paths, temps.files)]))
        temps.release()
