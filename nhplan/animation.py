"""Animations of a planned path: the vehicle (every body, hitch bars) driving it.

matplotlib only, imported lazily: GIF through Pillow (a matplotlib dependency), MP4 through
ffmpeg when it is installed (a clear error otherwise).
"""

from __future__ import annotations

import os
import shutil

import numpy as np

from nhplan.errors import NhplanError


def check_target(path) -> str:
    """The writer for ``path`` ("pillow" or "ffmpeg"); a clear error for other suffixes or a
    missing ffmpeg, before any planning."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext == ".gif":
        return "pillow"
    if ext == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise NhplanError("MP4 needs ffmpeg on the PATH (not found); write a .gif instead", entry="animation")
        return "ffmpeg"
    raise NhplanError(f"animation must be .gif or .mp4, got {ext or 'no suffix'!r}", entry="animation")


def frame_indices(result, frames: int) -> np.ndarray:
    """Sample indices for ``frames`` frames, evenly in time when the result has times (the
    vehicle then moves at its own pace, slowing into cusps), else evenly in arc length."""
    n = len(result.samples)
    if result.times is not None and len(result.times) == n and result.times[-1] > 0:
        t = np.asarray(result.times)
        return np.unique(np.searchsorted(t, np.linspace(0, t[-1], frames)).clip(0, n - 1))
    s = np.asarray(result.s)
    return np.unique(np.searchsorted(s, np.linspace(0, s[-1], frames)).clip(0, n - 1))


def animate_plan(result, path, *, frames: int = 100, fps: int = 20, dpi: int = 72) -> str:
    """Write an animation of ``result`` (a solved :class:`~nhplan.result.PlanResult`) to ``path``.

    Returns the path written.
    """
    if not result.solved or result.samples is None:
        raise NhplanError("only a solved path can be animated", entry="animation")
    writer = check_target(path)
    from matplotlib import animation
    from matplotlib.patches import Polygon as MplPolygon
    from nhplan.plotting import FORWARD, REVERSE, _draw_gear_path, plot_world
    S, g = result.samples, result.gear
    veh = result.vehicle
    ax = plot_world(result.world, title=f"{result.world.name}" + (f" / {result.query}" if result.query else "")
                    + f" - {veh.name}")
    fig = ax.figure
    _draw_gear_path(ax, S, g, lw=1.2)
    idx = frame_indices(result, frames)
    patches = []
    for body in veh.bodies:
        p = MplPolygon(np.zeros((4, 2)), closed=True, fc=FORWARD, ec="k", alpha=0.6, lw=0.8, zorder=6)
        ax.add_patch(p)
        patches.append(p)
    bars, = ax.plot([], [], color="k", lw=1.2, zorder=7)
    label = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", fontsize=8, zorder=8)

    def draw(k):
        i = idx[k]
        poses = veh.body_poses(S[i][:veh.n])
        col = FORWARD if g[i] > 0 else REVERSE
        for body, pose, patch in zip(veh.bodies, poses, patches):
            patch.set_xy(_outline(body, pose))
            patch.set_facecolor(col)
        bars.set_data(poses[:, 0], poses[:, 1])
        label.set_text(f"s = {result.s[i]:.1f} m" + (f", t = {result.times[i]:.1f}" if result.times is not None else ""))
        return patches + [bars, label]
    return _save(animation.FuncAnimation(fig, draw, frames=len(idx), interval=1000 / fps, blit=False), fig, path,
                 writer, fps, dpi)


def animate_tracking(results, path, *, frames: int = 120, fps: int = 20, dpi: int = 72) -> str:
    """Write an animation of closed-loop runs (:class:`~nhplan.control.TrackResult`s of one
    reference) to ``path``: the reference, and every controller's vehicle as it drove."""
    writer = check_target(path)
    from matplotlib import animation
    from matplotlib.patches import Polygon as MplPolygon
    from nhplan.plotting import CONTROLLER_COLORS, _plt, plot_world
    plt = _plt()
    first = results[0]
    veh = first.vehicle
    if first.world is not None:
        ax = plot_world(first.world, title="closed loop")
    else:
        ax = plt.subplots(figsize=(8, 6), dpi=110)[1]
        ax.set_aspect("equal")
    fig = ax.figure
    R = first.reference.states()
    ax.plot(R[:, 0], R[:, 1], color="0.55", lw=4, alpha=0.45, zorder=3, label="reference")
    T = max(float(r.t[-1]) for r in results)
    times = np.linspace(0.0, T, frames)
    drawn = []
    for r in results:
        col = CONTROLLER_COLORS.get(r.controller, "C0")
        line, = ax.plot([], [], color=col, lw=1.2, zorder=5, label=r.controller)
        patches = []
        for body in veh.bodies:
            p = MplPolygon(np.zeros((4, 2)), closed=True, fc=col, ec="k", alpha=0.5, lw=0.6, zorder=6)
            ax.add_patch(p)
            patches.append(p)
        drawn.append((r, line, patches))
    ax.legend(fontsize=7, loc="upper right")
    label = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", fontsize=8, zorder=8)

    def draw(k):
        out = [label]
        for r, line, patches in drawn:
            i = min(int(np.searchsorted(r.t, times[k])), len(r.t) - 1)
            line.set_data(r.X[:i + 1, 0], r.X[:i + 1, 1])
            for body, pose, patch in zip(veh.bodies, veh.body_poses(r.X[i, :veh.n]), patches):
                patch.set_xy(_outline(body, pose))
            out += [line] + patches
        label.set_text(f"t = {times[k]:.1f} s")
        return out
    return _save(animation.FuncAnimation(fig, draw, frames=frames, interval=1000 / fps, blit=False), fig, path,
                 writer, fps, dpi)



def _outline(body, pose) -> np.ndarray:
    """A body's outline at an axle pose: its corners, or 24 points round a disc."""
    if body.radius is None:
        return body.corners(pose)
    th = np.linspace(0, 2 * np.pi, 24)
    return np.c_[pose[0] + body.radius * np.cos(th), pose[1] + body.radius * np.sin(th)]


def _save(anim, fig, path, writer, fps, dpi) -> str:
    from matplotlib import animation
    from nhplan.plotting import _plt
    out = os.fspath(path)
    anim.save(out, writer=animation.PillowWriter(fps=fps) if writer == "pillow" else animation.FFMpegWriter(fps=fps),
              dpi=dpi)
    _plt().close(fig)
    return out
