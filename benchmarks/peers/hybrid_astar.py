"""Hybrid A* for a car towing N trailers: the benchmark's peer (issue 16).

Written for the benchmark from Dolgov, Thrun, Montemerlo & Diebel, "Practical search techniques
in path planning for autonomous driving" (2008), with the trailer kinematics and the analytic
Reeds-Shepp expansion to the goal as the public Python implementations add them (PythonRobotics'
``hybrid_a_star`` and its trailer variant). Not part of nhplan: a peer, tuned to be fair.

The search
    A* over continuous states ``(x, y, yaw, trailer1_yaw, ...)`` whose closed set is a grid:
    one state per cell of ``xy_res`` m, and ``yaw_res`` heading bins for the car *and each
    trailer* (a train at a different hitch angle is a different state). Each expansion drives
    every motion primitive: ``n_curv`` curvatures in [-1/r, 1/r] (r the vehicle's turning
    radius), forwards and backwards, ``step`` m each, integrated in ``ds`` sub-steps with the
    exact trailer equations (theta_i' = sin(theta_(i-1) - theta_i) v_(i-1) / d_i,
    v_i = cos(theta_(i-1) - theta_i) v_(i-1)).
Cost
    arc length (x ``back_cost`` in reverse) + ``switch_cost`` per change of gear +
    ``curv_cost`` x |curvature| r x length + ``curv_change_cost`` x |change of curvature| r.
Heuristic
    ``weight`` x max(the car's Reeds-Shepp distance to the goal, ignoring obstacles; the 2-D
    shortest path of the car's axle on an 8-connected ``xy_res`` grid around the obstacles,
    by Dijkstra from the goal, cells closer than half the car's width blocked): Dolgov's two
    heuristics.
Analytic expansion
    every ``expand_every`` expansions (and for every node within ``expand_radius`` of the goal):
    the shortest Reeds-Shepp curve from the car's pose to the goal's, the trailers propagated
    along it; accepted when every sample is free and inside the hitch limit and each trailer ends
    within ``goal_trailer_tol`` of the goal's heading (the car's pose is exact).
Collision check
    nhplan's fast check (the same clearance field and disk covers the other methods use) at
    every sub-step; the benchmark checks the returned path exactly afterwards.

The curvature may jump between primitives (no steering-angle state), as in the paper.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class Config:
    xy_res: float = 2.0
    yaw_res: float = math.radians(15.0)
    n_curv: int = 7
    step: float = 3.0
    ds: float = 0.1
    back_cost: float = 1.5
    switch_cost: float = 10.0
    curv_cost: float = 0.2
    curv_change_cost: float = 0.5
    weight: float = 2.0
    expand_every: int = 5
    expand_radius: float = 15.0
    goal_trailer_tol: float = math.radians(3.0)
    max_nodes: int = 400_000


@dataclass
class Result:
    status: str                  # "solved", "timeout", "no path"
    states: np.ndarray | None    # (M, 3 + N): x, y, yaw, trailer yaws
    gear: np.ndarray | None      # (M,) +1 / -1
    expansions: int
    time: float
    goal_error: float = math.nan  # the largest trailer heading error at the end (rad)

    @property
    def length(self) -> float:
        if self.states is None:
            return math.nan
        return float(np.hypot(*np.diff(self.states[:, :2], axis=0).T).sum())

    @property
    def cusps(self) -> int:
        if self.gear is None:
            return 0
        g = self.gear[:-1]
        return int(np.sum(g[1:] != g[:-1]))


@njit(cache=True)
def _rates(s, v, curv, hitches, out):
    """d/ds of (x, y, yaw, trailer yaws) for a car step v (signed) at curvature curv."""
    out[0] = v * math.cos(s[2])
    out[1] = v * math.sin(s[2])
    out[2] = v * curv
    prev = s[2]
    for i in range(len(hitches)):
        rel = prev - s[3 + i]
        out[3 + i] = math.sin(rel) * v / hitches[i]
        v = math.cos(rel) * v
        prev = s[3 + i]


@njit(cache=True)
def _drive(s0, curvs, gears, hitches, n, ds):
    """Every primitive from s0 (3 + N,): curvature curvs[c] in gear gears[c], n midpoint (RK2)
    sub-steps of ds; the sampled states (C, n, 3 + N), the start excluded."""
    C, m = len(curvs), len(s0)
    out = np.empty((C, n, m))
    k1, k2, mid = np.empty(m), np.empty(m), np.empty(m)
    for c in range(C):
        s = s0.copy()
        v = gears[c] * ds
        for k in range(n):
            _rates(s, v, curvs[c], hitches, k1)
            for j in range(m):
                mid[j] = s[j] + 0.5 * k1[j]
            _rates(mid, v, curvs[c], hitches, k2)
            for j in range(m):
                s[j] += k2[j]
            out[c, k] = s
    return out


@njit(cache=True)
def _trailers_along(car, steps, t0, hitches):
    """Trailer yaws (M, N) along a densely sampled car path ``car`` (M, 3), ``steps`` (M - 1,) the
    signed arc length of each step: midpoint rule with the car's heading at the step's middle."""
    M, N = car.shape[0], len(hitches)
    T = np.empty((M, N))
    T[0] = t0
    s, mid = np.empty(3 + N), np.empty(3 + N)
    k1, k2 = np.empty(3 + N), np.empty(3 + N)
    for k in range(1, M):
        s[2] = car[k - 1, 2]
        s[3:] = T[k - 1]
        _rates(s, steps[k - 1], 0.0, hitches, k1)
        mid[2] = 0.5 * (car[k - 1, 2] + car[k, 2])
        for i in range(N):
            mid[3 + i] = T[k - 1, i] + 0.5 * k1[3 + i]
        _rates(mid, steps[k - 1], 0.0, hitches, k2)
        for i in range(N):
            T[k, i] = T[k - 1, i] + k2[3 + i]
    return T


def _holonomic_heuristic(cc, goal_xy, res, half_width):
    """Dijkstra from the goal over an 8-connected grid; cells with clearance < half_width blocked.
    Returns (dist grid, x0, y0)."""
    xmin, ymin, xmax, ymax = cc.world.bounds
    nx, ny = int(math.ceil((xmax - xmin) / res)) + 1, int(math.ceil((ymax - ymin) / res)) + 1
    f = cc.field
    gx = xmin + res * np.arange(nx)
    gy = ymin + res * np.arange(ny)
    jj = np.clip(np.rint((gx - f.x0) / f.h).astype(int), 0, f.shape[1] - 1)
    ii = np.clip(np.rint((gy - f.y0) / f.h).astype(int), 0, f.shape[0] - 1)
    free = f.values[np.ix_(ii, jj)] >= half_width
    dist = np.full((ny, nx), np.inf)
    gi = int(round((goal_xy[1] - ymin) / res))
    gj = int(round((goal_xy[0] - xmin) / res))
    gi, gj = min(max(gi, 0), ny - 1), min(max(gj, 0), nx - 1)
    dist[gi, gj] = 0.0
    free[gi, gj] = True
    heap = [(0.0, gi, gj)]
    moves = [(di, dj, res * math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > dist[i, j]:
            continue
        for di, dj, c in moves:
            a, b = i + di, j + dj
            if 0 <= a < ny and 0 <= b < nx and free[a, b] and d + c < dist[a, b]:
                dist[a, b] = d + c
                heapq.heappush(heap, (d + c, a, b))
    return dist, xmin, ymin


def hybrid_astar(cc, vehicle, start, goal, time_limit=30.0, cfg: Config = Config()) -> Result:
    """Plan from ``start`` to ``goal`` (vehicle states (x, y, yaw, trailer yaws...), radians)."""
    from nhplan.steering import ReedsShepp
    t0 = time.perf_counter()
    hitches = np.array([t.hitch for t in vehicle.trailers], dtype=float)
    N = len(hitches)
    r = vehicle.min_turning_radius
    rs = ReedsShepp(r)
    start = np.asarray(start, dtype=float)[:3 + N]
    goal = np.asarray(goal, dtype=float)[:3 + N]
    curvs = np.linspace(-1.0 / r, 1.0 / r, cfg.n_curv)
    prims_curv = np.concatenate([curvs, curvs])
    prims_gear = np.concatenate([np.ones(cfg.n_curv), -np.ones(cfg.n_curv)])
    nsub = max(1, int(round(cfg.step / cfg.ds)))
    ds = cfg.step / nsub
    hgrid, hx0, hy0 = _holonomic_heuristic(cc, goal[:2], cfg.xy_res, 0.5 * vehicle.body.width)

    def h2d(x, y):
        j = int(round((x - hx0) / cfg.xy_res))
        i = int(round((y - hy0) / cfg.xy_res))
        if 0 <= i < hgrid.shape[0] and 0 <= j < hgrid.shape[1]:
            return hgrid[i, j]
        return math.inf

    def heuristic(s):
        return cfg.weight * max(rs.distance(s[:3], goal[:3]), h2d(s[0], s[1]))

    def key(s):
        k = [int(math.floor(s[0] / cfg.xy_res)), int(math.floor(s[1] / cfg.xy_res))]
        k += [int(math.floor(math.remainder(a, 2 * math.pi) / cfg.yaw_res)) for a in s[2:3 + N]]
        return tuple(k)

    # nodes: state, g, parent index, gear, curvature, samples from the parent (K, n) with gear
    states, gs, parents, gears, curvsN, segs = [start], [0.0], [-1], [0], [0.0], [None]
    closed = set()
    best_g = {key(start): 0.0}
    heap = [(heuristic(start), 0)]
    expansions = 0

    def analytic(idx):
        s = states[idx]
        p = rs.path(s[:3], goal[:3])
        xy, gear, _ = p.sample(ds)
        steps = np.hypot(*np.diff(xy[:, :2], axis=0).T) * np.where(gear[:-1] > 0, 1.0, -1.0)
        T = _trailers_along(xy, steps, s[3:].copy(), hitches)
        full = np.concatenate([xy, T], axis=1)
        if not cc.valid(full).all():
            return None
        err = np.abs(np.remainder(T[-1] - goal[3:] + np.pi, 2 * np.pi) - np.pi) if N else np.zeros(0)
        if N and err.max() > cfg.goal_trailer_tol:
            return None
        return full, gear, float(err.max()) if N else 0.0

    def trace(idx, tail=None):
        parts, gparts = [], []
        while idx >= 0:
            if segs[idx] is not None:
                parts.append(segs[idx][0])
                gparts.append(np.full(len(segs[idx][0]), segs[idx][1]))
            idx = parents[idx]
        parts.append(start[None, :])
        gparts.append(np.array([gparts[-1][0] if gparts else 1]))
        P = np.concatenate(parts[::-1])
        G = np.concatenate(gparts[::-1])
        # the gear of the motion leaving each sample: the next sample's segment gear
        G = np.append(G[1:], G[-1])
        if tail is not None:
            full, gear, _ = tail
            P = np.concatenate([P, full[1:]])
            G = np.concatenate([G[:-1], gear])
        return P, G

    while heap:
        if time.perf_counter() - t0 > time_limit:
            return Result("timeout", None, None, expansions, time.perf_counter() - t0)
        _, idx = heapq.heappop(heap)
        s = states[idx]
        k = key(s)
        if k in closed:
            continue
        closed.add(k)
        expansions += 1
        near = math.hypot(s[0] - goal[0], s[1] - goal[1]) < cfg.expand_radius
        if near or expansions % cfg.expand_every == 0:
            a = analytic(idx)
            if a is not None:
                P, G = trace(idx, a)
                return Result("solved", P, G, expansions, time.perf_counter() - t0, a[2])
        if len(states) > cfg.max_nodes:
            break
        C = len(prims_curv)
        S = _drive(s, prims_curv, prims_gear, hitches, nsub, ds)
        ok = cc.valid(S.reshape(-1, 3 + N)).reshape(C, nsub).all(axis=1)
        for c in np.flatnonzero(ok):
            e = S[c, -1]
            ke = key(e)
            if ke in closed:
                continue
            g = gs[idx] + cfg.step * (1.0 if prims_gear[c] > 0 else cfg.back_cost)
            if gears[idx] and prims_gear[c] != gears[idx]:
                g += cfg.switch_cost
            g += cfg.curv_cost * abs(prims_curv[c]) * r * cfg.step
            g += cfg.curv_change_cost * abs(prims_curv[c] - curvsN[idx]) * r
            if g >= best_g.get(ke, math.inf):
                continue
            best_g[ke] = g
            states.append(e)
            gs.append(g)
            parents.append(idx)
            gears.append(int(prims_gear[c]))
            curvsN.append(float(prims_curv[c]))
            segs.append((S[c], int(prims_gear[c])))
            heapq.heappush(heap, (g + heuristic(e), len(states) - 1))
    return Result("no path", None, None, expansions, time.perf_counter() - t0)
