"""Parking-grade manoeuvres: trees of maximal arcs grown from a tight start or goal.

Out of a tight parallel slot a driver turns the wheels to full lock and drives until the car
nearly touches, then changes gear and lock and drives again: few manoeuvres, each as long as the
space allows. A path that enters the slot the way the subdivision does (a cusp every few
centimetres where the holonomic path hugs the kerb) has no such structure, and shortcuts between
its own points cannot find it. :func:`manoeuvre_tree` grows the driver's manoeuvres from a
configuration: each of the six motions of a Reeds-Shepp car (full lock left, straight, full lock
right; forwards or in reverse) driven as far as it stays free (up to a cap), breadth first (depth
= manoeuvres), one node per cell of an (x, y, yaw) grid as in Hybrid A* (Dolgov et al. 2008). The
roadmap shortcut (:func:`~nhplan.planning.optimize.roadmap_shortcut`) takes the trees of the
start and the goal as vertices and their arcs as edges, so its route search can leave the path
where the tree reaches open space; every arc is a local path of the steering (one segment), driven
either way.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from nhplan.planning._edges import _room
from nhplan.steering._kernels import advance

#: an end closer than this (m, exact clearance) to an obstacle gets a manoeuvre tree
TIGHT_CLEARANCE = 1.0
#: the six motions: (segment code L=1, S=2, R=3, gear)
MOTIONS = ((1, 1), (2, 1), (3, 1), (1, -1), (2, -1), (3, -1))


@njit(cache=True, nogil=True)
def motion_reach(Q, codes, gears, r, cap, step, S, nx, ny, x0, y0, inv, bdx, bdr, dx, dy, dr, m):
    """For each row: how far (m, up to ``cap``) the motion ``codes[k]`` (L/S/R) in gear
    ``gears[k]`` stays free from ``Q[k]``, sampled every ``step`` m by the fast check (samples the
    field proves free skipped, as in :func:`~nhplan.planning._edges.curve_edges`); the distance to
    the last free sample."""
    n = Q.shape[0]
    out = np.zeros(n)
    for k in range(n):
        ns = max(1, int(math.ceil(cap / step)))
        h = cap / ns
        skip = 0.0
        reach = 0.0
        for j in range(1, ns + 1):
            px, py, pt = advance(Q[k, 0], Q[k, 1], Q[k, 2], codes[k], gears[k] * h * j, r)
            skip -= h
            if skip <= 0.0:
                skip = _room(px, py, pt, S, nx, ny, x0, y0, inv, bdx, bdr, dx, dy, dr, m, r)
                if skip < 0.0:
                    break
            reach = h * j
        out[k] = reach
    return out


class ManoeuvreTree:
    """Configurations reached from a root by manoeuvres of maximal arcs.

    Attributes
    ----------
    V : ndarray (n, 3)
        ``V[0]`` is the root.
    parent : ndarray (n,) int
        ``-1`` for the root.
    arcs : list
        ``arcs[i]`` (``i >= 1``) is the local path from ``V[parent[i]]`` to ``V[i]``.
    """

    def __init__(self, V, parent, arcs):
        self.V, self.parent, self.arcs = V, parent, arcs

    def __len__(self):
        return len(self.V)


def manoeuvre_tree(root, steering, checker, *, step: float = 0.05, depth: int = 12, max_nodes: int = 160,
                   cell: float = 0.1, yaw_cell: float = math.radians(2.0), min_arc: float | None = None,
                   cap: float | None = None) -> ManoeuvreTree:
    """Grow a :class:`ManoeuvreTree` from ``root`` (a pose) for a Reeds-Shepp steering.

    Each node is expanded by the six motions, each driven as
    far as :func:`motion_reach` finds it free, less one sample (up to ``cap``, default a quarter
    turn, ``pi r / 2``); a motion shorter than ``min_arc`` (default ``4 step``) is dropped, and so
    is the one that would drive back along the arc that reached the node. Children that fall in a
    grid cell (``cell`` m, ``yaw_cell`` rad) already taken are dropped. Breadth first, so the
    tree's nodes are the configurations reachable with the fewest manoeuvres; at most
    ``max_nodes``, at most ``depth`` manoeuvres.
    """
    from nhplan.steering.base import CODE_KIND, LocalPath
    r = float(steering.radius)
    cap = float(cap or 0.5 * math.pi * r)
    min_arc = float(min_arc or 4 * step)
    args = checker.kernel_args(0.0)
    motions = MOTIONS
    root = np.asarray(root, dtype=float)[:3].copy()
    V, parent, arcs, via = [root], [-1], [None], [None]
    seen = {_cell(root, cell, yaw_cell)}
    frontier = [0]
    for _ in range(depth):
        if not frontier or len(V) >= max_nodes:
            break
        Q = np.repeat(np.array([V[i] for i in frontier]), len(motions), axis=0)
        codes = np.tile(np.array([c for c, _ in motions], dtype=np.int64), len(frontier))
        gears = np.tile(np.array([g for _, g in motions], dtype=np.int64), len(frontier))
        reach = motion_reach(Q, codes, gears, r, cap, float(step), *args)
        nxt = []
        for k, i in enumerate(np.repeat(frontier, len(motions)).tolist()):
            c, g = int(codes[k]), int(gears[k])
            if via[i] is not None and via[i] == (c, -g):
                continue                   # back along the arc that led here
            L = reach[k] if reach[k] >= cap - 1e-9 else reach[k] - step
            if L < min_arc:
                continue
            end = np.array(advance(V[i][0], V[i][1], V[i][2], c, g * L, r))
            key = _cell(end, cell, yaw_cell)
            if key in seen:
                continue
            seen.add(key)
            V.append(end)
            parent.append(i)
            arcs.append(LocalPath(V[i].copy(), end, r, (CODE_KIND[c],), np.array([g * L]), steering.name))
            via.append((c, g))
            nxt.append(len(V) - 1)
            if len(V) >= max_nodes:
                break
        frontier = nxt
    return ManoeuvreTree(np.array(V), np.array(parent, dtype=np.int64), arcs)


def _cell(q, h, hy):
    return (int(math.floor(q[0] / h)), int(math.floor(q[1] / h)),
            int(math.floor(math.remainder(q[2], 2 * math.pi) / hy)))


def warm_up():
    q = np.zeros((1, 3))
    z = np.ones(1, dtype=np.int64)
    e = np.zeros(1)
    motion_reach(q, z, z, 1.0, 1.0, 0.1, np.ones(4, dtype=np.float32), 2, 2, 0.0, 0.0, 1.0, 0.0, 0.1,
                 e, e, e + 0.1, 0.0)
