"""Figures of a plan: terrain, corridor, CoM path, footholds and transitions; phase portraits;
each step's cost landscape (every step, paged :data:`LANDSCAPES_PER_PAGE` panels a figure).
Every function takes results and returns the matplotlib figure (or figures).

Costs at rounding noise (``|S|`` below :data:`planner.results.report.NOISE`, e.g. the 1e-31 of
flat ground) are drawn as 0; landscape curves are broken over no-step zones and infeasible
candidates (no line is drawn across them)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Callable

import matplotlib as mpl
import numpy as np
from matplotlib.collections import LineCollection

from ..geometry.bridge import corridor_ground
from ..geometry.terrain import Terrain
from ..results.io import atomic_target
from ..results.report import NOISE, cost_symbol, cost_unit
from .canvas import release, subplots
from .marks import mark_failure
from .layout import DPI, GAP, PAD, grid_kw, lay_out_grid, renderer
from .processes import (MAX_QUEUED, Temporaries, can_fork, collect, cpus, exit_status, fork,
                        put_indices, read_indices, stop, take_index, undo_on_stop)
from .phase_portrait import plot_phase, stance_curves, step_colours  # noqa: F401 (re-exported)
from .timeline import plot_timeline

#: zlib level of the PNG files: 3 takes a third less time than PIL's default 6, for about 9 %
#: more bytes (the same pixels).
PNG_COMPRESSION = 3
#: The file formats the figures are written in (``--format``).
FIGURE_FORMATS = ("png", "pdf", "svg")
#: Landscape panels per figure; more steps go on further pages (landscapes_2.png, ...).
LANDSCAPES_PER_PAGE = 12
#: Planners whose footholds come from a whole-sequence search, not from each step's score.
SEQUENCE_PLANNERS = ("dp", "nlp")


def denoise(values) -> np.ndarray:
    """``values`` as floats with rounding noise (``|v| <`` :data:`NOISE`) set to 0."""
    v = np.array(values, float)
    v[np.abs(v) < NOISE] = 0.0
    return v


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
        zg = np.asarray(corridor_ground(terrain).height(xs), float)
        ax.fill_between(xs, zg + corridor[0], zg + corridor[1], color="tab:green", alpha=0.12,
                        label="CoM corridor")


def no_step_spans(terrain, xs: np.ndarray) -> list[tuple[float, float]]:
    """Where no foothold may go, over the sorted samples ``xs`` [m]: a polyline's no-step
    intervals exactly, another TerrainModel's from its ``allowed`` at the samples."""
    if isinstance(terrain, Terrain):
        return list(terrain.no_step)
    banned = ~np.asarray(terrain.allowed(xs), bool)
    edges = np.flatnonzero(np.diff(np.concatenate([[False], banned, [False]]).astype(int)))
    return [(float(xs[a]), float(xs[min(b, len(xs) - 1)])) for a, b in zip(edges[::2], edges[1::2])]


def label_footholds(ax, feet, fontsize: float = 8, pad_px: float = 2.0) -> list:
    """Label the footholds F0, F1, ... under their markers without any two labels overlapping:
    labels alternate between two rows below the feet (staggered), and a label that would still
    overlap an earlier one is left out (thinned; F0 and the last foothold are kept first).
    Returns the labels drawn (matplotlib Annotations)."""
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    order = list(range(len(feet)))
    if len(order) > 1:
        order = [0, len(feet) - 1] + order[1:-1]
    kept, boxes = [], []
    for i in order:
        for dy in (-14, -25):
            ann = ax.annotate(f"F{i}", feet[i], textcoords="offset points", xytext=(0, dy),
                              ha="center", va="center", fontsize=fontsize, gid="foothold-label")
            box = ann.get_window_extent(renderer).expanded(1.0, 1.0)
            box = box.from_extents(box.x0 - pad_px, box.y0 - pad_px, box.x1 + pad_px,
                                   box.y1 + pad_px)
            if not any(box.overlaps(b) for b in boxes):
                kept.append(ann)
                boxes.append(box)
                break
            ann.remove()
    return kept


def plot_plan(plan, ax=None, show_legs: bool = True):
    """Terrain, corridor, CoM path, footholds (numbered, labels thinned so none overlap) and
    step transitions; the legend sits beside the axes, off the data. A plan without a planned
    CoM path (its com_path report says planned: false) shows the straight chords through the
    waypoints, labelled so."""
    problem = plan.problem
    own = ax is None
    fig, ax = subplots(figsize=(11, 4.5), dpi=DPI) if own else (ax.figure, ax)
    pts = plan.path.sample(80)
    feet = plan.footholds
    x_range = (min(pts[0, 0], feet[:, 0].min()) - 0.05, max(pts[-1, 0], feet[:, 0].max()) + 0.05)
    if problem is not None:
        terrain_axes(ax, problem.terrain, problem.robot.com_offset, x_range)
    planned = plan.path_report.planned
    if planned:
        ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=2, label="CoM path", zorder=3)
    else:
        ax.plot(pts[:, 0], pts[:, 1], color="tab:red", lw=1.5, ls="--", zorder=3,
                label="straight chords (no CoM path planned)", gid="chords")
    joints = np.array([seg.p0 for seg in plan.path.segments] + [plan.path.segments[-1].p1])
    ax.plot(joints[:, 0], joints[:, 1], "|", color="tab:blue", ms=10, label="path joints")
    ax.plot(feet[:, 0], feet[:, 1], "v", color="tab:orange", ms=9, label="footholds", zorder=4)
    if plan.steps:
        tp = np.array([[s.transition.x, s.transition.z] for s in plan.steps])
        ax.plot(tp[:, 0], tp[:, 1], "o", mfc="white", color="tab:purple", label="transitions",
                zorder=5)
        if show_legs:               # one collection: a leg per foot and step
            legs = [[foot, (s.transition.x, s.transition.z)]
                    for s in plan.steps for foot in (s.back, s.front)]
            ax.add_collection(LineCollection(legs, colors="tab:purple", linewidths=0.8,
                                             alpha=0.6, zorder=2, gid="legs"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    what = "CoM path" if planned else "straight chords (CoM path not planned)"
    ax.set_title(f"{plan.name}: {what} and footholds ({plan.status})")
    if not plan.ok:
        mark_failure(ax, plan)
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    legend = ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left",
                       bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    if own:     # room for the legend: its width and its offset, 1 % of the axes' width
        room = legend.get_window_extent(renderer(fig)).width / fig.dpi
        lay_out_grid(fig, np.array([[ax]]), right=room + 0.01 * fig.get_figwidth())
    else:
        fig.tight_layout()
    ax.apply_aspect()
    label_footholds(ax, feet)
    return fig


def broken_at_gaps(x, y, terrain=None):
    """``(x, y)`` with a NaN between two neighbouring candidates that a no-step zone of
    ``terrain`` separates, or that lie further apart than 1.5 times the usual spacing (where
    candidates were left out): the curve is not drawn across them."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 2:
        return x, y
    gaps = np.diff(x)
    cut = gaps > 1.5 * np.median(gaps)
    if terrain is not None:
        for a, b in no_step_spans(terrain, x):   # the zone meets the open gap (x_i, x_i+1)
            cut |= (x[1:] > a) & (x[:-1] < b)
    at = np.flatnonzero(cut) + 1
    return np.insert(x, at, np.nan), np.insert(y, at, np.nan)


def landscape_steps(plan) -> list:
    """The steps of ``plan`` that carry a landscape (every one is drawn)."""
    return [s for s in plan.steps if s.landscape is not None]


#: The top fraction of a landscape panel kept free of data for the whole-sequence note.
SEQUENCE_NOTE_BAND = 0.22


def note_room(ylim: tuple[float, float], band: float) -> tuple[float, float]:
    """The y-limits that keep the data within ``ylim`` below the top ``band`` (a fraction) of
    the axes."""
    lo, hi = ylim
    return lo, lo + (hi - lo) / (1.0 - band)


def plot_landscapes(plan, steps=None):
    """The cost landscapes of ``steps`` (default: every step with one) on one figure.

    Each panel: S of every candidate front foot (0 at rounding noise; broken over no-step
    zones and infeasible candidates, which are crossed in red), and when the plan's
    ``gait.progress_weight`` w is set, the score ``S - w L`` (L the step length) that the
    per-step rule minimised; the chosen foothold, the grid's best and the NLP's optimum
    marked. A plan of a whole-sequence planner (dp, nlp) says in each panel that its foothold
    was chosen by the whole sequence, not by this score. Use :func:`landscape_figures` for all
    steps on pages of :data:`LANDSCAPES_PER_PAGE` panels.
    """
    symbol = cost_symbol(plan)
    unit = cost_unit(symbol)
    u = f" [{unit}]" if unit else ""
    steps = landscape_steps(plan) if steps is None else list(steps)
    problem = plan.problem
    weight = 0.0 if problem is None else float(problem.gait.progress_weight)
    terrain = None if problem is None else problem.terrain
    sequence = plan.planner in SEQUENCE_PLANNERS
    n = max(len(steps), 1)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    size = (4.4 * cols, 3.1 * rows + 0.9)
    fig, axes = subplots(rows, cols, figsize=size, squeeze=False, dpi=DPI,
                             gridspec_kw=grid_kw(size, rows, cols, left=0.65, right=0.25, top=0.27,
                                                 bottom=0.8, wspace=0.9, hspace=0.72))
    for k, (ax, s) in enumerate(zip(axes.flat, steps)):
        x = np.array(s.landscape.x, float)
        c = denoise(s.landscape.cost)
        ax.plot(*broken_at_gaps(x, c, terrain), ".-", ms=3, color="tab:blue",
                label=f"{symbol}{u}", gid=f"landscape-step{s.index}")
        chosen_y = float(denoise([s.cost])[0])
        if weight > 0:
            sc = denoise(c - weight * (x - s.back[0]))
            ax.plot(*broken_at_gaps(x, sc, terrain), ".-", ms=2, color="tab:green", lw=0.9,
                    label=f"score {symbol} - w L (w = {weight:g} 1/(m^2 s^2))",
                    gid=f"score-step{s.index}")
            ax.plot(s.front[0], chosen_y - weight * (s.front[0] - s.back[0]), "*",
                    color="tab:green", ms=9, mec="k", mew=0.5, ls="none",
                    label="chosen (its score)")
        bad = ~np.isfinite(c)
        if bad.any():
            ymin = np.nanmin(c) if np.isfinite(c).any() else 0.0
            ax.plot(x[bad], np.full(bad.sum(), ymin), "x", color="tab:red", ms=4,
                    label="infeasible")
        if s.grid is not None:
            ax.plot(s.grid.to[0], denoise([s.grid.cost])[0], "s", mfc="none", color="k",
                    label="grid best")
        if s.nlp is not None:
            ax.plot(s.nlp.to[0], denoise([s.nlp.cost])[0], "*", color="tab:orange", ms=10,
                    label="NLP")
        ax.plot(s.front[0], chosen_y, "v", color="tab:red", ms=7, ls="none",
                label="chosen foothold", gid=f"chosen-step{s.index}")
        if sequence:        # in a band above the data, made room for: it never covers a point
            ax.set_ylim(*note_room(ax.get_ylim(), SEQUENCE_NOTE_BAND))
            ax.text(0.02, 0.97, f"chosen by the whole sequence ({plan.planner}),\n"
                                f"not by this step's {symbol}", transform=ax.transAxes,
                    ha="left", va="top", fontsize=7, color="0.25", gid="sequence-note")
        ax.set_title(f"step {s.index} from x = {s.back[0]:.3f} m", fontsize=9)
        ax.locator_params(axis="y", nbins=5)
        # every panel has the same axes: labelled on the left of each row and under the
        # lowest panel of each column
        if k + cols >= len(steps):
            ax.set_xlabel("front foot x [m]")
        if k % cols == 0:
            ax.set_ylabel((f"{symbol}, {symbol} - w L" if weight > 0 else
                           ("strain energy S" if symbol == "S" else symbol)) + u)
    handles, labels = [], []
    for ax in axes.flat:   # one legend for the figure: every marker kind that appears
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    for ax in list(axes.flat)[len(steps):]:
        ax.axis("off")
    room = 0.0
    if handles:                     # under the panels, centred, in as many columns as fit
        for ncol in range(min(len(handles), 4), 0, -1):
            legend = fig.legend(handles, labels, fontsize=7, loc="lower center",
                                borderaxespad=0, bbox_to_anchor=(0.5, PAD / fig.get_figheight()),
                                ncol=ncol)
            box = legend.get_window_extent(renderer(fig))
            if box.width / fig.dpi <= fig.get_figwidth() - 2 * PAD or ncol == 1:
                break
            legend.remove()
        room = box.height / fig.dpi + GAP
    lay_out_grid(fig, axes, bottom=room)
    return fig


def landscape_figures(plan, per_page: int = LANDSCAPES_PER_PAGE) -> list:
    """Every step's landscape, :func:`plot_landscapes` pages of ``per_page`` panels (one
    figure for a plan without landscapes)."""
    steps = landscape_steps(plan)
    if not steps:
        return [plot_landscapes(plan, [])]
    return [plot_landscapes(plan, steps[k:k + per_page]) for k in range(0, len(steps), per_page)]


def plot_comparison(plan, rows):
    """Grid vs NLP cost per step (0 at rounding noise), and the spacing the grid needs to match
    the NLP."""
    fig, (a1, a2) = subplots(1, 2, figsize=(11, 4))
    idx = [r.step for r in rows]
    a1.plot(idx, denoise([r.grid_cost for r in rows]), "s-", label="grid")
    a1.plot(idx, denoise([r.nlp_cost for r in rows]), "*-", label="NLP")
    a1.set(xlabel="step [-]", ylabel="strain energy S [1/(m s^2)]", title="cost per step")
    a1.legend()
    sp = [r.matching_spacing for r in rows]
    if any(v is not None for v in sp):
        a2.semilogy(idx, [np.nan if v is None else v for v in sp], "o-")
        a2.axhline(plan.problem.solver.grid_step, color="0.5", ls="--", label="grid_step")
        a2.legend()
    a2.set(xlabel="step [-]", ylabel="grid spacing [m]", title="grid spacing needed to match NLP (1e-6)")
    fig.tight_layout()
    return fig


def figure_format(fmt: str | None, path=None) -> str:
    """The file format: ``fmt``, else the suffix of ``path``, else png; one of
    :data:`FIGURE_FORMATS`."""
    if fmt is None:
        suffix = Path(path).suffix.lstrip(".").lower() if path is not None else ""
        fmt = suffix or "png"
    fmt = fmt.lower()
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"unknown figure format {fmt!r}; use one of {FIGURE_FORMATS}")
    return fmt


def lay_out_once(fig, dpi: float) -> None:
    """Run the layout engine of ``fig`` (constrained layout) at ``dpi``, then switch it off.

    ``savefig`` of a figure with a layout engine draws it twice: once, without rendering, to lay
    it out (at the saved dpi), then once to render. Laid out here the same way, the figure is
    drawn once: the same pixels in PNG for a third less time. (Vector formats lay out with their
    own renderer, so they keep savefig's way.)
    """
    engine = fig.get_layout_engine()
    if engine is None or not fig.axes:
        return
    fig.set_dpi(dpi)
    engine.execute(fig)
    # None, not "none" (a placeholder engine, which savefig would lay out for again); None
    # means the rcParams' default engine unless these two are off.
    with mpl.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)


def render_figure(fig, target: str | os.PathLike, fmt: str, dpi: int = DPI) -> None:
    """Write ``fig`` to the file ``target`` as ``fmt`` (png, pdf or svg) and close the figure."""
    try:
        if fmt == "png":
            lay_out_once(fig, dpi)
        fig.savefig(target, dpi=dpi, format=fmt,
                    **({"pil_kwargs": {"compress_level": PNG_COMPRESSION}} if fmt == "png" else {}))
    finally:
        release(fig)
        collect()


def save_figure(fig, path: str | os.PathLike, dpi: int = DPI, fmt: str | None = None) -> Path:
    """Write ``fig`` to ``path`` whole or not at all (a temporary file beside it, then a
    rename), close the figure, and return the path. ``fmt`` (png, pdf or svg) defaults to the
    suffix of ``path``."""
    path = Path(path)
    try:
        fmt = figure_format(fmt, path)
    except ValueError:
        release(fig)
        raise
    with atomic_target(path) as tmp:
        render_figure(fig, tmp, fmt, dpi)
    return path


def landscape_names(pages: int, fmt: str = "png") -> list[str]:
    """landscapes.FMT, landscapes_2.FMT, ... for ``pages`` pages."""
    return [f"landscapes.{fmt}"] + [f"landscapes_{k}.{fmt}" for k in range(2, pages + 1)]


@dataclass(frozen=True)
class FigureJob:
    """One figure of a plan: ``draw(plan)`` makes it, to be written to ``path``.

    ``certified``: it shows what the certificate may change (the plan's status), so it is
    drawn from the certified plan; the others only show what was planned. ``cost``: a guess of
    its drawing time [s], so that the longest are started first."""

    draw: Callable
    path: Path
    certified: bool = False
    cost: float = 0.1


#: Guessed drawing times [s] of the plan figures (:attr:`FigureJob.cost`): plan and phase; a
#: landscape page per panel; the timeline, and its trajectory per step.
COSTS = {"plan": 0.16, "phase": 0.25, "panel": 0.045, "timeline": 0.3, "timeline_step": 0.004}


def plan_figure_jobs(plan, out_dir, fmt: str = "png") -> list[FigureJob]:
    """The figures of ``plan`` in ``out_dir``: plan.FMT, phase.FMT, landscapes.FMT (and
    landscapes_2.FMT, ... when the steps fill more than one page) and timeline.FMT; only
    plan.FMT for a plan without steps."""
    fmt = figure_format(fmt)
    out = Path(out_dir)
    jobs = [FigureJob(plot_plan, out / f"plan.{fmt}", certified=True, cost=COSTS["plan"])]
    if plan.steps:
        jobs.append(FigureJob(plot_phase, out / f"phase.{fmt}", cost=COSTS["phase"]))
        steps = landscape_steps(plan)
        pages = [steps[k:k + LANDSCAPES_PER_PAGE]
                 for k in range(0, len(steps), LANDSCAPES_PER_PAGE)]
        for name, page in zip(landscape_names(max(len(pages), 1), fmt), pages or [[]]):
            jobs.append(FigureJob(partial(plot_landscapes, steps=page), out / name,
                                  cost=COSTS["panel"] * max(len(page), 1)))
        jobs.append(FigureJob(plot_timeline, out / f"timeline.{fmt}",
                              cost=COSTS["timeline"] + COSTS["timeline_step"] * len(plan.steps)))
    return jobs


def save_plan_figures(plan, out_dir, fmt: str = "png") -> list[Path]:
    """Write plan.FMT, phase.FMT, landscapes.FMT (and landscapes_2.FMT, ... when the steps
    fill more than one page) and timeline.FMT into ``out_dir``; returns the paths.

    The files appear together once all are drawn, each whole (temporary files beside them,
    then renames). With more than one CPU they are drawn by several processes
    (:func:`save_figures`)."""
    jobs = plan_figure_jobs(plan, out_dir, fmt)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return save_figures([(partial(job.draw, plan), job.path) for job in longest_first(jobs)],
                        figure_format(fmt), order=[job.path for job in jobs])


def longest_first(jobs: list[FigureJob]) -> list[FigureJob]:
    """``jobs`` by their guessed drawing time, the longest first (so that the processes that
    take them in turn finish together)."""
    return sorted(jobs, key=lambda job: -job.cost)


#: Most processes that draw the figures of :func:`save_figures` (this one and forked children,
#: one per CPU free for this process, where :func:`can_fork`); 1 draws them all here.
FIGURE_PROCESSES = 4


def save_figures(jobs, fmt: str | None = None, order=None) -> list[Path]:
    """Draw and write the figures of ``jobs``, pairs (function making the figure, path), in
    their order; returns the paths (in ``order``, a list of the same paths, if given).

    Every file is drawn into a temporary file beside it, and all are renamed onto their paths
    once all are drawn (:func:`draw_figures`: by :func:`figure_processes` processes); when
    drawing fails or this process is stopped, none is written and no temporary file is left.
    """
    paths = [Path(path) for _, path in jobs]
    with Temporaries(paths) as temps:
        draw_figures([(make, tmp, figure_format(fmt, path))
                      for (make, path), tmp in zip(jobs, temps.files)])
        temps.publish()
    return paths if order is None else [Path(p) for p in order]


def draw_figures(jobs, then=None) -> None:
    """Draw ``jobs``, triples (function making the figure, file, format), into their files.

    With ``n`` processes (:func:`figure_processes`), this one and ``n - 1`` forked children
    take the jobs in order from one queue, each the next one when free; ``then()``, if given,
    runs here once the queue is empty. A figure that a child did not write (it failed, or was
    stopped) is drawn again here, so that an error is raised here as without children; when
    this process stops (an error, Ctrl-C, SIGTERM), the children are stopped and waited for
    first (their files are the caller's to remove).
    """
    n = figure_processes(len(jobs)) if len(jobs) <= MAX_QUEUED else 1
    if n == 1:
        for make, target, fmt in jobs:
            render_figure(make(), target, fmt)
        if then is not None:
            then()
        return
    queue, queued = os.pipe()
    done, report = os.pipe()
    children = []

    def stop_children():
        while children:
            stop(children.pop())

    try:
        put_indices(queued, range(len(jobs)))
        os.close(queued)
        queued = None

        def take_jobs():
            while (i := take_index(queue)) is not None:
                make, target, fmt = jobs[i]
                render_figure(make(), target, fmt)
                put_indices(report, [i])

        with undo_on_stop(stop_children):
            for _ in range(1, n):
                try:
                    children.append(fork(take_jobs))
                except OSError:           # no process to be had: their jobs are taken here
                    break
            mine = set()
            while (i := take_index(queue)) is not None:
                make, target, fmt = jobs[i]
                render_figure(make(), target, fmt)
                mine.add(i)
            if then is not None:
                then()
            while children:
                exit_status(children[-1])
                children.pop()
        written = mine.union(read_indices(done))
        for i in range(len(jobs)):
            if i not in written:      # a child failed or was stopped: drawn here
                make, target, fmt = jobs[i]
                render_figure(make(), target, fmt)
    finally:
        stop_children()
        for fd in (queue, queued, done, report):
            if fd is not None:
                os.close(fd)


def figure_processes(figures: int) -> int:
    """How many processes draw ``figures`` figures: :data:`FIGURE_PROCESSES` at most, one per
    CPU free for this process and per figure, and 1 unless :func:`can_fork`."""
    if figures < 2 or FIGURE_PROCESSES < 2 or not can_fork():
        return 1
    return max(1, min(FIGURE_PROCESSES, figures, cpus()))
