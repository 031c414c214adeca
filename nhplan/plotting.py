"""Figures (matplotlib, imported lazily and only here).

Functions draw on a given ``Axes`` and return it, so they compose:

>>> ax = plot_world(world)                              # doctest: +SKIP
>>> plot_vehicle(vehicle, start, ax=ax, color="C2")     # doctest: +SKIP
>>> save_figure(ax.figure, "map.png")                   # doctest: +SKIP
"""

from __future__ import annotations

import math
import os

import numpy as np

OBSTACLE = "#5b6770"
BOUNDS = "#222222"
START, GOAL = "#1a9850", "#d73027"


def _plt():
    import matplotlib
    if not os.environ.get("DISPLAY") and matplotlib.get_backend().lower() not in ("agg", "svg", "pdf"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def new_axes(world, title: str = "", width: float = 9.0):
    """A figure sized to the world's aspect ratio, axes in metres."""
    plt = _plt()
    w, h = world.size
    aspect = h / w if w else 1.0
    fig, ax = plt.subplots(figsize=(width, max(3.0, min(width * aspect + 1.0, 14.0))), dpi=110)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_world(world, ax=None, title: str | None = None):
    """Bounds, polygons, circles; grid maps are drawn from their cells."""
    from matplotlib.patches import Circle, Polygon as MplPolygon, Rectangle
    if ax is None:
        ax = new_axes(world, world.name if title is None else title)
    xmin, ymin, xmax, ymax = world.bounds
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=1.5, ec=BOUNDS, zorder=1))
    if world.grid is not None:
        g = world.grid
        x0, y0, x1, y1 = g.extent
        ax.imshow(np.where(g.occupied, 1.0, np.nan), origin="lower", extent=(x0, x1, y0, y1),
                  cmap="Greys", vmin=0, vmax=1.4, interpolation="nearest", zorder=0)
    else:
        for p in world.polygons:
            ax.add_patch(MplPolygon(np.asarray(p.exterior.coords), closed=True, fc=OBSTACLE, ec="none",
                                    alpha=0.9, zorder=2))
    for cx, cy, r in world.circles:
        ax.add_patch(Circle((cx, cy), r, fc=OBSTACLE, ec="none", alpha=0.9, zorder=2))
    pad = 0.02 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    add_scale_bar(ax, world)
    return ax


def add_scale_bar(ax, world):
    """A scale bar of a round length in the lower-right corner."""
    xmin, ymin, xmax, ymax = world.bounds
    span = xmax - xmin
    target = span / 6
    mag = 10 ** math.floor(math.log10(target))
    L = max(m * mag for m in (1, 2, 5) if m * mag <= target)
    x1 = xmax - 0.03 * span
    y = ymin - 0.012 * (ymax - ymin)
    ax.plot([x1 - L, x1], [y, y], color="k", lw=3, solid_capstyle="butt", zorder=6, clip_on=False)
    ax.text(x1 - L / 2, y, f"{L:g} m", ha="center", va="bottom", fontsize=8, zorder=6, clip_on=False)


def plot_vehicle(vehicle, state, ax, color="C0", alpha=0.35, lw=1.0, label=None, arrow=True, zorder=4):
    """Footprint of every body at ``state``, hitch bars and a heading arrow."""
    from matplotlib.patches import Polygon as MplPolygon, Circle
    s = np.asarray(state, dtype=float)
    poses = vehicle.body_poses(s)
    for k, (body, pose) in enumerate(zip(vehicle.bodies, poses)):
        if body.radius is not None:
            patch = Circle(pose[:2], body.radius, fc=color, ec=color, alpha=alpha, lw=lw, zorder=zorder)
        else:
            patch = MplPolygon(body.corners(pose), closed=True, fc=color, ec=color, alpha=alpha, lw=lw,
                               zorder=zorder)
        if k == 0 and label:
            patch.set_label(label)
        ax.add_patch(patch)
        if k:  # hitch bar from the previous axle to this one
            ax.plot([poses[k - 1, 0], pose[0]], [poses[k - 1, 1], pose[1]], color=color, lw=lw,
                    alpha=min(1, alpha * 2), zorder=zorder)
    if arrow:
        x, y, th = s[0], s[1], s[2]
        L = 0.5 * (vehicle.body.radius or vehicle.body.length * 0.5)
        ax.annotate("", xy=(x + L * math.cos(th), y + L * math.sin(th)), xytext=(x, y),
                    arrowprops=dict(arrowstyle="->", color=color, lw=1.2), zorder=zorder + 1)
    return ax


def save_figure(fig, path) -> str:
    """Save as PNG or SVG, chosen by the file's suffix."""
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if ext not in (".png", ".svg"):
        from nhplan.errors import NhplanError
        raise NhplanError(f"figure files must end in .png or .svg, got {ext or 'no suffix'!r}", file=p)
    d = os.path.dirname(p)
    if d:
        os.makedirs(d, exist_ok=True)
    fig.savefig(p, bbox_inches="tight")
    _plt().close(fig)
    return p


def plot_check(spec, vehicle, report):
    """The map with every query's start and goal footprints (``nhplan check``)."""
    ax = plot_world(spec.world, title=f"{spec.world.name}: {len(spec.queries)} queries, vehicle {vehicle.name}")
    for k, q in enumerate(report.queries):
        plot_vehicle(vehicle, q.start, ax, color=START, label="start" if k == 0 else None)
        plot_vehicle(vehicle, q.goal, ax, color=GOAL, label="goal" if k == 0 else None)
        ax.annotate(q.name, q.start[:2], fontsize=7, color=START, xytext=(3, 3), textcoords="offset points",
                    zorder=7)
        ax.annotate(q.name, q.goal[:2], fontsize=7, color=GOAL, xytext=(3, 3), textcoords="offset points",
                    zorder=7)
    if report.queries:
        ax.legend(loc="upper left", fontsize=8, framealpha=0.85)
    return ax


FORWARD, REVERSE = "#2166ac", "#b2182b"


def plot_local_path(p, vehicle, ax=None, every: float | None = None):
    """A steering curve coloured by gear, footprints along it, cusps marked."""
    S, gear, s = p.sample(0.02)
    if ax is None:
        plt = _plt()
        fig, ax = plt.subplots(figsize=(7, 6), dpi=110)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    _draw_gear_path(ax, S, gear)
    L = max(p.length, 1e-9)
    every = every or max(L / 8, 0.5)
    for sv in np.arange(0, L, every)[1:]:
        k = int(np.searchsorted(s, sv))
        plot_vehicle(vehicle, S[k], ax, color=FORWARD if gear[k] > 0 else REVERSE, alpha=0.08, arrow=False)
    plot_vehicle(vehicle, S[0], ax, color=START, alpha=0.3, label="start")
    plot_vehicle(vehicle, S[-1], ax, color=GOAL, alpha=0.3, label="goal")
    ax.set_title(f"{p.steer} r = {p.radius:g} m: {p.word}, length {p.length:.2f} m, {p.cusps} cusps", fontsize=10)
    ax.autoscale_view()
    ax.margins(0.15)
    ax.legend(loc="best", fontsize=8)
    return ax


def _draw_gear_path(ax, S, gear, lw=2.0):
    """The path as line pieces, blue forward, red reverse; cusps as black dots."""
    g = np.asarray(gear)
    change = np.flatnonzero(g[1:] != g[:-1]) + 1
    bounds = np.r_[0, change, len(S) - 1]
    done = set()
    for a, b in zip(bounds[:-1], bounds[1:]):
        fwd = g[a] > 0
        lab = ("forward" if fwd else "reverse") if (fwd not in done) else None
        done.add(fwd)
        ax.plot(S[a:b + 1, 0], S[a:b + 1, 1], color=FORWARD if fwd else REVERSE, lw=lw, label=lab, zorder=5)
    if len(change):
        ax.plot(S[change, 0], S[change, 1], "o", color="k", ms=4, label="cusp", zorder=6)


HOLONOMIC = "#7f7f7f"


def plot_plan(result, ax=None, footprints: int = 12, title: str | None = None):
    """A planning result: the map, the holonomic path (thin, dashed), the feasible path
    coloured by gear with footprints at regular intervals, start, goal, cusps, a
    legend, a scale bar and the key metrics in the title."""
    w = result.world
    if title is None:
        name = w.name + (f" / {result.query}" if result.query else "")
        if result.solved:
            m = result.metrics
            t = m.get("time_s", {})
            title = (f"{name} - {result.vehicle.name}: {m['length']:.1f} m, {m['cusps']} cusp"
                     f"{'s' if m['cusps'] != 1 else ''}, clearance {m['min_clearance']:.2f} m, "
                     f"{t.get('total', 0):.2f} s")
        else:
            title = f"{name} - {result.vehicle.name}: {result.status}"
    ax = plot_world(w, ax=ax, title=title)
    if result.holonomic is not None and len(result.holonomic):
        H = np.asarray(result.holonomic)
        ax.plot(H[:, 0], H[:, 1], ls=(0, (4, 3)), lw=0.9, color=HOLONOMIC, label="holonomic path", zorder=3)
    if result.solved and result.samples is not None:
        S, g, s = result.samples, result.gear, result.s
        L = float(s[-1]) if len(s) else 0.0
        if footprints and L > 0:
            for sv in np.linspace(0, L, footprints + 2)[1:-1]:
                k = min(int(np.searchsorted(s, sv)), len(S) - 1)
                plot_vehicle(result.vehicle, S[k], ax, color=FORWARD if g[k] > 0 else REVERSE, alpha=0.10,
                             lw=0.6, arrow=False, zorder=3)
        _draw_gear_path(ax, S, g)
    elif result.stats.get("stuck") is not None:
        st = result.stats["stuck"]
        ax.plot([st[0]], [st[1]], "x", color="k", ms=8, mew=2, label="stuck here", zorder=7)
    plot_vehicle(result.vehicle, result.start, ax, color=START, alpha=0.35, label="start", zorder=6)
    plot_vehicle(result.vehicle, result.goal, ax, color=GOAL, alpha=0.35, label="goal", zorder=6)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), fontsize=7, frameon=False, ncol=7)
    return ax


def plot_sinusoid(p, names, input_names, angle_idx=(), vehicle=None):
    """A sinusoidal steer drawn like the thesis' figures: the path, states and inputs against
    time, and the phase portrait of the inputs (the Lissajous figure of the harmonics)."""
    plt = _plt()
    t, Q, u, z = p.sample()
    fig, axs = plt.subplots(2, 2, figsize=(11, 8), dpi=110)
    ax = axs[0, 0]
    if getattr(p.chain, "planar", False):
        ax.set_aspect("equal")
        g = np.where(u[:, 0] >= 0, 1, -1)
        _draw_gear_path(ax, Q, g)
        hitch = getattr(p.chain, "hitch", None)
        if hitch is not None:      # trailers: draw each trailer's axle path and the hitch bars
            px, py = Q[:, 0].copy(), Q[:, 1].copy()
            pts = [(px.copy(), py.copy())]
            for i, d in enumerate(hitch):
                yaw = Q[:, p.chain.yaw_column + 1 + i]
                px, py = px - d * np.cos(yaw), py - d * np.sin(yaw)
                pts.append((px.copy(), py.copy()))
                ax.plot(px, py, lw=1, color=f"C{i + 2}", label=f"trailer {i + 1} axle")
            for k in np.linspace(0, len(Q) - 1, 9).astype(int):
                ax.plot([a[0][k] for a in pts], [a[1][k] for a in pts], "-o", color="0.4", ms=2, lw=0.8)
            vehicle = None
        if vehicle is not None:
            for k in np.linspace(0, len(Q) - 1, 7).astype(int):
                plot_vehicle(vehicle, Q[k, :3], ax, color=START if k == 0 else (GOAL if k == len(Q) - 1
                                                                                  else FORWARD),
                             alpha=0.15, arrow=False)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title("path")
        ax.legend(fontsize=7)
    else:
        ax.plot(z[:, 0], z[:, -1], color=FORWARD)
        ax.plot(z[0, 0], z[0, -1], "o", color=START, label="start")
        ax.plot(z[-1, 0], z[-1, -1], "o", color=GOAL, label="goal")
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[-1])
        ax.set_title(f"{names[-1]} against {names[0]}")
        ax.legend(fontsize=7)
    ax = axs[0, 1]
    for k, nm in enumerate(names):
        v = np.degrees(Q[:, k]) if k in angle_idx else Q[:, k]
        ax.plot(t, v, label=nm + (" [deg]" if k in angle_idx else ""))
    ax.set_xlabel("t")
    ax.set_title("states")
    ax.legend(fontsize=7)
    ax = axs[1, 0]
    for k, nm in enumerate(input_names):
        ax.plot(t, u[:, k], label=nm)
    start = 0.0
    for st in p.chained.stages[:-1]:
        start += st.T
        ax.axvline(start, color="0.8", lw=0.8)
    ax.set_xlabel("t")
    ax.set_title("inputs (stage boundaries grey)")
    ax.legend(fontsize=7)
    ax = axs[1, 1]
    t2, z2, v2 = p.chained.sample()
    ax.plot(v2[:, 0], v2[:, 1], color="k", lw=1)
    ax.set_xlabel("v1 (chained)")
    ax.set_ylabel("v2 (chained)")
    ax.set_title("phase portrait of the chained inputs")
    fig.suptitle(f"{p.steer}: duration {p.duration:.3g}, goal error {p.goal_error:.1e}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_open_loop(p, names, input_names, angle_idx=(), title=""):
    """States and inputs against time and the inputs' phase portrait, for an
    :class:`~nhplan.steering.examples.OpenLoopPath` (the thesis' figure layout)."""
    plt = _plt()
    t, Q, U = p.simulate()
    fig, axs = plt.subplots(1, 3, figsize=(13, 4), dpi=110)
    for k, nm in enumerate(names):
        v = np.degrees(Q[:, k]) if k in angle_idx else Q[:, k]
        axs[0].plot(t, v, label=nm + (" [deg]" if k in angle_idx else ""))
    axs[0].set_title("states (true system, integrated)")
    axs[0].set_xlabel("t")
    axs[0].legend(fontsize=7)
    for k, nm in enumerate(input_names):
        axs[1].plot(t, U[:, k], label=nm)
    start = 0.0
    for st in p.stages[:-1]:
        start += st.T
        axs[1].axvline(start, color="0.85", lw=0.8)
    axs[1].set_title("inputs")
    axs[1].set_xlabel("t")
    axs[1].legend(fontsize=7)
    axs[2].plot(U[:, 0], U[:, 1], color="k", lw=1)
    axs[2].set_xlabel(input_names[0])
    axs[2].set_ylabel(input_names[1])
    axs[2].set_title("phase portrait of the inputs")
    fig.suptitle(title or f"duration {p.duration:.3g}, goal error {p.goal_error:.1e}", fontsize=10)
    fig.tight_layout()
    return fig


CONTROLLER_COLORS = {"open-loop": "#d95f02", "lqr": "#1b9e77", "pure-pursuit": "#7570b3", "stanley": "#e7298a"}


def _reference_and_runs(ax, reference, runs, vehicle, footprints=True):
    R = reference.states()
    ax.plot(R[:, 0], R[:, 1], color="0.55", lw=5, alpha=0.45, solid_capstyle="round", label="reference (plan)",
            zorder=3)
    for r in runs:
        col = CONTROLLER_COLORS.get(r.controller, "C0")
        ax.plot(r.X[:, 0], r.X[:, 1], color=col, lw=1.3, label=f"{r.controller}: {r.status}", zorder=5)
        if footprints:
            plot_vehicle(vehicle, r.X[-1, :vehicle.n], ax, color=col, alpha=0.25, lw=0.8, arrow=False, zorder=5)
        if r.status in ("collision", "jack-knife"):
            ax.plot(r.X[-1, 0], r.X[-1, 1], "x", color="k", ms=9, mew=2, zorder=7)
    plot_vehicle(vehicle, reference.goal[:vehicle.n], ax, color=GOAL, alpha=0.12, lw=1.0, label="goal", zorder=4)


def plot_tracking(results, title=None, errors: bool = True):
    """Closed-loop runs (:class:`~nhplan.control.TrackResult`) of one reference: the map with
    the reference and the executed paths (final footprints; an x where a run hit something),
    and below, each run's cross-track and heading errors against time."""
    plt = _plt()
    first = results[0]
    vehicle, world, ref = first.vehicle, first.world, first.reference
    fig = plt.figure(figsize=(10, 8.5 if errors else 5.5), dpi=110)
    gs = fig.add_gridspec(3 if errors else 1, 1)
    ax = fig.add_subplot(gs[:2, 0] if errors else gs[0, 0])
    if world is not None:
        plot_world(world, ax=ax, title="")
    else:
        ax.set_aspect("equal")
    _reference_and_runs(ax, ref, results, vehicle)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), fontsize=7, frameon=False, ncol=4)
    ax.set_title(title or "; ".join(f"{r.controller}: {r.position_error:.3f} m / {math.degrees(r.heading_error):.1f}°"
                                    for r in results), fontsize=9)
    if errors:
        ax2 = fig.add_subplot(gs[2, 0])
        ax3 = ax2.twinx()
        for r in results:
            e = r.errors()
            col = CONTROLLER_COLORS.get(r.controller, "C0")
            ax2.plot(e["t"], e["cross"], color=col, lw=1.2, label=f"{r.controller} cross-track")
            ax3.plot(e["t"], np.degrees(e["heading"]), color=col, lw=0.8, ls="--")
        ax2.axhline(0, color="0.7", lw=0.6)
        ax2.set_xlabel("t [s]")
        ax2.set_ylabel("cross-track error [m] (solid)")
        ax3.set_ylabel("heading error [deg] (dashed)")
        ax2.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def plot_monte_carlo(mc, title=None):
    """Monte-Carlo trials (:class:`~nhplan.control.MonteCarlo`): every executed path per
    controller on the map, and the final position errors' distribution per controller."""
    plt = _plt()
    names = list(mc.runs)
    first = mc.runs[names[0]][0]
    world, ref = first.world, first.reference
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5), dpi=110, gridspec_kw={"width_ratios": [2.2, 1]})
    if world is not None:
        plot_world(world, ax=ax, title="")
    else:
        ax.set_aspect("equal")
    R = ref.states()
    ax.plot(R[:, 0], R[:, 1], color="0.55", lw=5, alpha=0.45, label="reference", zorder=3)
    for name in names:
        col = CONTROLLER_COLORS.get(name, "C0")
        for k, r in enumerate(mc.runs[name]):
            ax.plot(r.X[:, 0], r.X[:, 1], color=col, lw=0.5, alpha=0.35, label=name if k == 0 else None, zorder=4)
            if r.status in ("collision", "jack-knife"):
                ax.plot(r.X[-1, 0], r.X[-1, 1], "x", color=col, ms=5, zorder=6)
    ax.legend(fontsize=7, loc="best")
    summ = mc.summary()
    data = [np.maximum([r.position_error for r in mc.runs[n]], 1e-4) for n in names]
    ax2.boxplot(data, vert=True)
    ax2.set_xticks(range(1, len(names) + 1), [f"{n}\n{100 * summ[n]['success_rate']:.0f}% ok" for n in names],
                   fontsize=7)
    ax2.set_yscale("log")
    ax2.axhline(first.tolerance[0], color="0.5", lw=0.8, ls="--")
    ax2.set_ylabel("final position error [m] (log)")
    ax.set_title(title or f"{mc.trials} trials per controller", fontsize=9)
    fig.tight_layout()
    return fig


def plot_stabilization(result, title=None):
    """A point-stabilisation run (:class:`~nhplan.control.stabilize.StabilizeResult`): the
    states and the inputs against time, the distance to the origin on a log scale, and for
    planar systems the path in the plane."""
    plt = _plt()
    fig, axs = plt.subplots(1, 3, figsize=(14, 4), dpi=110)
    t, X, U = result.t, result.X, result.U
    for k, nm in enumerate(result.state_names):
        axs[0].plot(t, X[:, k], label=nm)
    axs[0].set_xlabel("t [s]")
    axs[0].set_title("states")
    axs[0].legend(fontsize=7)
    axs[1].semilogy(t, np.maximum(result.distance, 1e-16), color="k")
    axs[1].axhline(result.tolerance, color="0.6", ls="--", lw=0.8)
    axs[1].set_xlabel("t [s]")
    axs[1].set_title("distance to the origin")
    if result.planar is not None:
        P = result.planar
        axs[2].plot(P[:, 0], P[:, 1], color=FORWARD)
        axs[2].plot(P[0, 0], P[0, 1], "o", color=START, label="start")
        axs[2].plot(0, 0, "o", color=GOAL, label="goal")
        axs[2].set_aspect("equal")
        axs[2].set_title("path (x, y)")
        axs[2].legend(fontsize=7)
    else:
        for k, nm in enumerate(result.input_names):
            axs[2].plot(t, U[:, k], label=nm)
        axs[2].set_title("inputs")
        axs[2].legend(fontsize=7)
    fig.suptitle(title or result.headline(), fontsize=9)
    fig.tight_layout()
    return fig
