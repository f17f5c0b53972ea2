"""An animation of a plan in time: the CoM moving along its path over the stance foot, with the
swing foot on its way to the next foothold.

    planner animate SPEC [--out DIR] [--fps N] [--speed F] [--format gif|mp4]

The time law is :meth:`planner.Plan.trajectory`'s (the phase curves' ``t(x) = integral dx /
xd``, docs/math.md section 3; every apex and transition time a sample). Frames sample that
motion uniformly in time, played back ``speed`` times real time (0.25: four times slower), and
every apex and every transition is a frame of its own besides, so that no step is skipped
however low the frame rate. Playback runs at ``fps`` unless the plan lasts longer than
``MAX_FRAMES / fps`` seconds of playback, in which case the frame rate is lowered to keep
``MAX_FRAMES`` uniform frames over the whole plan (the apex and transition frames come on top).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from matplotlib import animation

from ..results.io import atomic_target
from .canvas import release, subplots
from .plots import terrain_axes

#: Largest number of uniformly spaced frames written [-] (apex and transition frames add to it).
MAX_FRAMES = 300
FORMATS = ("gif", "mp4")
#: Sampling step [s] of the trajectory the frames are interpolated from.
ANIMATION_DT = 0.005


@dataclass(frozen=True)
class Timeline:
    """The CoM's motion in time over a whole plan (from :meth:`planner.Plan.trajectory`).

    Attributes
    ----------
    t
        Sample times [s] from the apex over F0, increasing.
    x, z
        CoM position [m] at those times.
    xd
        Sagittal velocity [m/s].
    stance
        Index of the stance foot in ``plan.footholds`` at each sample.
    swing_x, swing_z
        The swing foot [m], NaN where no foot swings.
    events
        The apex and transition times [s], in order.
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    xd: np.ndarray
    stance: np.ndarray
    swing_x: np.ndarray | None = None
    swing_z: np.ndarray | None = None
    events: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.t[-1]) if len(self.t) else 0.0

    def at(self, times) -> dict[str, np.ndarray]:
        """The state interpolated at ``times`` [s]: x, z, xd, the stance index and the swing
        foot (NaN where none swings)."""
        times = np.asarray(times, float)
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.t) - 1)
        out = {"x": np.interp(times, self.t, self.x), "z": np.interp(times, self.t, self.z),
               "xd": np.interp(times, self.t, self.xd), "stance": self.stance[k]}
        for name in ("swing_x", "swing_z"):
            v = getattr(self, name)
            if v is None:
                out[name] = np.full(len(times), np.nan)
                continue
            val = np.interp(times, self.t, np.nan_to_num(v, nan=0.0))
            missing = np.isnan(v)
            after = np.clip(k + 1, 0, len(v) - 1)
            between = times > self.t[k]       # interpolated towards the next sample
            val[missing[k] | (missing[after] & between)] = np.nan
            out[name] = val
        return out


def plan_timeline(plan, dt: float = ANIMATION_DT) -> Timeline:
    """The CoM's time law over ``plan``'s steps, from ``plan.trajectory(dt)``.

    Parameters
    ----------
    plan
        A :class:`~planner.Plan` with at least one step.
    dt
        Sampling step [s] (every apex and transition is a sample too).
    """
    if not plan.steps:
        raise ValueError("the plan has no steps to animate")
    tr = plan.trajectory(dt)
    events = sorted({0.0, *(c.touchdown for c in plan.contacts[1:]),
                     *(c.apex_time for c in plan.contacts)})
    return Timeline(np.asarray(tr.t, float), np.asarray(tr.x, float), np.asarray(tr.z, float),
                    np.asarray(tr.xd, float), np.asarray(tr.stance, int),
                    np.asarray(tr.swing_x, float), np.asarray(tr.swing_z, float),
                    np.asarray(events, float))


def frame_times(duration: float, fps: float, max_frames: int = MAX_FRAMES, speed: float = 1.0,
                events=()):
    """Frame times [s of motion] over ``[0, duration]`` and the playback rate [1/s].

    ``ceil(duration / speed * fps) + 1`` uniform frames at ``fps`` (``speed`` times real time),
    or ``max_frames`` frames at the rate that spreads them over ``duration / speed`` when that
    is more; never fewer than 2. The ``events`` times (apexes, transitions) are frames too.
    """
    if not speed > 0:
        raise ValueError(f"speed must be > 0, got {speed!r}")
    playback = duration / speed
    n = int(min(max_frames, max(2, np.ceil(playback * fps) + 1)))
    rate = fps if n < max_frames else max((n - 1) / max(playback, 1e-9), 1.0)
    times = np.linspace(0.0, duration, n)
    ev = np.asarray([e for e in events if 0.0 <= e <= duration], float)
    if len(ev):
        step = duration / max(n - 1, 1)
        near = np.abs(times[:, None] - ev[None, :]).min(axis=0) if len(times) else ev
        extra = ev[near > 1e-9 * max(step, 1e-12)]
        times = np.unique(np.concatenate([times, extra]))
    return times, rate


def can_write(fmt: str) -> bool:
    """Whether this machine can write animations of format ``fmt`` (mp4 needs ffmpeg)."""
    if fmt not in FORMATS:
        return False
    return fmt != "mp4" or animation.writers.is_available("ffmpeg")


def _writer(fmt: str, fps: float):
    if fmt == "mp4":
        if not can_write("mp4"):
            raise RuntimeError("mp4 needs ffmpeg, which is not installed; use --format gif")
        return animation.FFMpegWriter(fps=fps)
    return animation.PillowWriter(fps=fps)


def animate_plan(plan, path, fps: int = 25, fmt: str | None = None,
                 max_frames: int = MAX_FRAMES, speed: float = 1.0,
                 progress: Callable[[str], None] | None = None) -> Path:
    """Write an animation of ``plan`` to ``path`` (atomically) and return the path.

    Parameters
    ----------
    plan
        The plan (its problem gives terrain and corridor when present).
    path
        Output file, ``*.gif`` (PillowWriter) or ``*.mp4`` (FFMpegWriter, needs ffmpeg).
    fps
        Frames per second [1/s] of the playback.
    fmt
        ``"gif"`` or ``"mp4"``; the suffix of ``path`` by default, and it must match it.
    max_frames
        Cap [-] on the uniform frames; the frame rate drops to fit a long plan into it.
    speed
        Playback speed [-] relative to real time (0.25: slow motion, four times slower).
    progress
        Called with a line at every 10 % of the frames rendered (``None``: silent); one with a
        ``frame(done, total)`` method (a progress bar) is told every frame instead.
    """
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps!r}")
    out = Path(path)
    suffix = out.suffix.lstrip(".").lower()
    fmt = (fmt or suffix).lower()
    if fmt not in FORMATS:
        raise ValueError(f"unknown animation format {fmt!r}; use one of {FORMATS}")
    if suffix != fmt:             # the writers take the format from the file's suffix
        raise ValueError(f"the file {out.name!r} does not end in .{fmt}; name it *.{fmt}")
    line = plan_timeline(plan)
    times, rate = frame_times(line.duration, fps, max_frames, speed, line.events)
    n = len(times)
    state = line.at(times)
    feet = plan.footholds
    pts = plan.path.sample(60)

    fig, ax = subplots(figsize=(10, 4.2))
    x_range = (min(pts[0, 0], feet[:, 0].min()) - 0.05, max(pts[-1, 0], feet[:, 0].max()) + 0.05)
    if plan.problem is not None:
        terrain_axes(ax, plan.problem.terrain, plan.problem.robot.com_offset, x_range)
    ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=1, alpha=0.5, label="CoM path")
    ax.plot(feet[:, 0], feet[:, 1], "v", color="0.5", ms=6, label="footholds")
    trail, = ax.plot([], [], color="tab:blue", lw=2.2, label="CoM so far")
    leg, = ax.plot([], [], color="k", lw=2, label="stance leg")
    swing_leg, = ax.plot([], [], color="tab:green", lw=1.2, ls="--", label="swing leg")
    com, = ax.plot([], [], "o", color="tab:red", ms=10, label="CoM")
    foot, = ax.plot([], [], "v", color="tab:orange", ms=10, label="stance foot")
    swing, = ax.plot([], [], "o", color="tab:green", ms=6, label="swing foot", gid="swing")
    text = ax.text(0.99, 0.96, "", transform=ax.transAxes, ha="right", va="top", fontsize=9)
    slow = "" if speed == 1 else f" (x{speed:g} speed)"
    ax.set(xlabel="x [m]", ylabel="z [m]", title=f"{plan.name}: CoM in time{slow}")
    ax.set_aspect("equal", adjustable="datalim")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()

    def draw(i):
        x, z, k = state["x"][i], state["z"][i], int(state["stance"][i])
        f = feet[k]
        done = line.t <= times[i]
        trail.set_data(line.x[done], line.z[done])
        leg.set_data([f[0], x], [f[1], z])
        com.set_data([x], [z])
        foot.set_data([f[0]], [f[1]])
        sx, sz = state["swing_x"][i], state["swing_z"][i]
        if np.isfinite(sx) and np.isfinite(sz):
            swing.set_data([sx], [sz])
            swing_leg.set_data([sx, x], [sz, z])
        else:
            swing.set_data([], [])
            swing_leg.set_data([], [])
        text.set_text(f"t = {times[i]:.2f} s   xd = {state['xd'][i]:.2f} m/s   stance F{k}")
        return trail, leg, com, foot, swing, swing_leg, text

    reported = set()

    def report(i, total):
        if progress is None or total <= 0:
            return
        frame = getattr(progress, "frame", None)
        if frame is not None:           # a bar: told every frame
            frame(i + 1, total)
            return
        decile = int(10 * (i + 1) / total)
        if decile not in reported and (decile > 0 or i == 0):
            reported.add(decile)
            progress(f"  rendering {out.name}: frame {i + 1}/{total} ({10 * decile} %)")

    anim = animation.FuncAnimation(fig, draw, frames=n, blit=False)
    try:
        with atomic_target(out) as tmp:
            anim.save(tmp, writer=_writer(fmt, rate), progress_callback=report)
    finally:
        release(fig)
    return out
