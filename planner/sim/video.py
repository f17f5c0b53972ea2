"""sim.mp4: the simulated robot drawn frame by frame without a GL context.

Each frame is a :class:`matplotlib.figure.Figure` on matplotlib's Agg canvas, drawn from the
states the run loop kept at :data:`~planner.sim.reference.FRAME_RATE` frames per second (torso,
feet, the whole model's CoM and the reference): the terrain, the planned CoM path and
footholds, the robot's legs as lines from the hip to each foot, the body as a disc. The frames
go to an H.264 file through imageio-ffmpeg (its bundled ffmpeg binary), so the video is made
headless, in CI too.
"""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..results.io import atomic_target
from .figure import PLAN_COLOUR, SIM_COLOUR
from .reference import COLUMNS, FRAME_RATE

#: Frame size [pixels] (even, as H.264 wants) and the width of the view [m].
WIDTH, HEIGHT, VIEW = 960, 544, 2.4


def frames(result):
    """The RGB frames (``HEIGHT x WIDTH x 3`` uint8 arrays) of ``result``'s video, in order."""
    fig = Figure(figsize=(WIDTH / 100, HEIGHT / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.06, 0.08, 0.92, 0.86))
    tab = result.reference.table
    col = {name: i for i, name in enumerate(COLUMNS)}
    plan = result.plan
    pts = np.asarray(plan.problem.terrain.points, float)
    planned = np.array([f["planned"] for f in result.footholds], float)
    ax.fill_between(pts[:, 0], pts[:, 1], pts[:, 1].min() - 0.5, color="#d8cfc0", lw=0)
    ax.plot(pts[:, 0], pts[:, 1], color="#6b5b45", lw=1.0)
    ax.plot(tab[:, col["x"]], tab[:, col["z"]], color=PLAN_COLOUR, lw=1.0, alpha=0.6)
    ax.plot(planned[:, 0], planned[:, 1], "o", mfc="none", mec=PLAN_COLOUR, ms=7)
    legs = [ax.plot([], [], color="#2c3e50", lw=3.0, solid_capstyle="round")[0] for _ in (0, 1)]
    body, = ax.plot([], [], "o", color=SIM_COLOUR, ms=18)
    ref_dot, = ax.plot([], [], "+", color=PLAN_COLOUR, ms=14, mew=2)
    label = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=11)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    zmin = float(pts[:, 1].min()) - 0.1
    zmax = float(tab[:, col["z"]].max()) + 0.15
    span = max(VIEW * HEIGHT / WIDTH, zmax - zmin)
    for frame in result.frames:
        hx, hz = frame["torso"]
        for leg, (fx, fz) in zip(legs, frame["feet"]):
            leg.set_data([hx, fx], [hz, fz])
        body.set_data([frame["com"][0]], [frame["com"][1]])
        ref_dot.set_data([frame["ref"][0]], [frame["ref"][1]])
        label.set_text(f"{result.plan_info['problem']}  t = {frame['t']:.2f} s")
        ax.set_xlim(hx - 0.45 * VIEW, hx + 0.55 * VIEW)
        ax.set_ylim(zmin, zmin + span)
        canvas.draw()
        yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def save_video(result, path, fps: float | None = None) -> Path:
    """Write ``result``'s frames to the MP4 ``path`` (whole or not at all)."""
    path = Path(path)
    with atomic_target(path) as tmp:
        writer = imageio_ffmpeg.write_frames(str(tmp), (WIDTH, HEIGHT),
                                             fps=float(fps or FRAME_RATE), codec="libx264",
                                             pix_fmt_out="yuv420p", macro_block_size=8,
                                             output_params=["-f", "mp4"])
        writer.send(None)
        for image in frames(result):
            writer.send(np.ascontiguousarray(image))
        writer.close()
    return path
