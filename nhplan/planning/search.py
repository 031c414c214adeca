"""The train search: the holonomic stage of a car towing trailers (issue 16; docs/design.md,
"Trailers: the train search").

Why not the holonomic path. A path in the full configuration space ignores the rolling
constraints; for a car it is cheap to repair (Reeds-Shepp curves follow anything), but a train's
trailers move only as the car drags them, and a path that swings a hitch angle where the train
cannot swing it has to be repaired by ever deeper subdivision (the L corridor of the issue: stuck
3 m from the start at depth 10; docks with 70-280 cusps). So for trailers the first stage is a
search over what the train can really do: a Hybrid-A* (Dolgov et al. 2008) over motion
primitives of the exact kinematics, compiled, whose states are all on driven arcs. Its path,
made drivable and bent onto the goal *exactly* (:func:`drivable`: the search need only come near
the goal, not onto it, which a search over primitives cannot), is the result's path itself
(:mod:`~nhplan.planning.driven`); the chained-form subdivision follows it only where the
certificate refuses that.

The search
    A* over train states ``(x, y, yaw, trailer yaws)``; the closed set is a grid over the car's
    position (``xy_res``), its heading and every hitch angle (``ang_res``). An expansion drives
    every primitive: ``n_curv`` curvatures up to the curvature of the search's steering limit
    (:data:`LIMIT_SHARE` of the vehicle's), forwards and backwards, ``step`` m, checked every
    ``ds`` m by the fast check at the planner's margin and for the hitch limit.
Cost
    length (reverse x ``back_cost``) + ``switch_cost`` per cusp + ``curv_change_cost`` x the
    change of curvature (x r): few cusps, smooth steering.
Heuristic
    ``weight`` x the largest of: the car's Reeds-Shepp distance to the goal's pose, and the
    obstacle-aware 2-D distances (Dijkstra on a grid) of the car's axle and of the last trailer's
    axle to theirs (a dock is entered trailer first).
Goal
    a node within ``tol_xy`` / ``tol_ang`` of the goal arriving straight, or one from which the
    analytic expansion reaches the goal's pose (a Dubins curve and a straight final approach in one
    gear, the trailers dragged along and ending within ``tol_ang`` of theirs; tried from every
    ``expand_every``-th node within ``expand_radius`` of the goal). Such a candidate's
    path is made drivable with a continuous steering angle and bent onto the goal exactly
    (:func:`drivable`); a candidate that cannot be is refused and the search goes on. For a
    goal the train backs into (a dock), the reversing tails of :mod:`~nhplan.planning.reversing`
    are candidates too (the trailer led in by a driver's steering law), from the start and from
    nodes reached driving forwards. The analytic expansion straight from the start is tried
    first and kept aside: the search's own path replaces it only when it is shorter and found
    within ``START_PATIENCE`` expansions (in
    an open field the search, drawn ahead by its heuristic, overshoots the one sweeping turn into
    a loop: 74.8 m where the start's expansion drives 44.0 m).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit
from numba import types
from numba.typed import Dict

from nhplan.collision import _kernel_all_free
from nhplan.geometry import wrap_angle
from nhplan.planning import reversing as _rev
from nhplan.planning.reversing import RATE, STEP as REV_STEP, detour_limit, ends_near, reverse_tail
from nhplan.steering._kernels import DUBINS_TYPES, dubins_solve, dubins_then_straight, near_state, rs_length
from nhplan.steering._kernels import sample_segments
from nhplan.steering._kernels import wrap_angle as _wrap
from nhplan.steering._kernels import train_rates as _rates

#: the fast check of a motion looks at every FREE_STRIDE-th state first (and the last), then at
#: the rest: a blocked motion is refused after a few (the same answer, sooner)
FREE_STRIDE = 4

#: the most cells of the heuristic's 2-D grid (a city-sized map gets coarser cells)
HEURISTIC_CELLS = 1_000_000

#: after this many candidates refused, the search's goal tolerance shrinks by TIGHTEN (to MIN_TOL)
TIGHTEN_EVERY, TIGHTEN, MIN_TOL = 10, 0.6, math.radians(0.5)

#: the analytic expansion's straight final approaches forwards after the longest (1 + N times
#: the train's length), in multiples of the train's length, tried longest first: the longer, the
#: straighter the trailers arrive, the shorter, the nearer the goal the expansion still fits
FORWARD_APPROACHES = (2.0, 1.0, 0.5)

#: a refused candidate counts as this many expansions of a chunk (:func:`train_search_portfolio`
#: interleaves counted work): the bend's solves on a refusal take about as long as 500 expansions
REFUSAL_WORK = 500

#: expansions the search may spend looking for a path shorter than the start's analytic expansion
START_PATIENCE = 20_000
#: ... and than a candidate whose analytic expansion circles round (:func:`_expand_to_goal`)
LOOP_PATIENCE = 2_000

#: the search keeps hitch and steering angles within this share of their limits (the steering
#: needs the open set; the subdivision keeps the holonomic path within LIMIT_FRACTION = 0.8)
LIMIT_SHARE = 0.9


@dataclass(frozen=True)
class SearchConfig:
    """The search's resolution and costs (see the module docstring)."""

    xy_res: float = 1.25
    ang_res: float = math.radians(15.0)
    n_curv: int = 7
    step: float = 1.5
    ds: float = 0.25
    back_cost: float = 1.3
    switch_cost: float = 8.0
    curv_change_cost: float = 1.0
    weight: float = 2.0
    expand_every: int = 2
    expand_radius: float = 20.0
    approach: float | None = None
    ramp: float = 1.0
    tol_xy: float = 0.6
    tol_ang: float = math.radians(6.0)
    #: try the analytic expansion straight from the start and keep it aside (see train_search)
    start_expansion: bool = True
    heuristic_res: float = 0.5
    max_nodes: int = 600_000
    chunk: int = 2000


#: the first attempt's searches (:func:`train_search_portfolio`): the standard grid and one of
#: 0.8 m cells (the start's analytic expansion made once, by the first), and the chunks each gets
#: in turn. On 24 generated corridors (benchmarks/bench_trailer_fresh.py: 1-3 trailers, 6.5-9 m,
#: not tuned on) the standard grid alone failed 3 in the 5 s budget and the portfolio 1; the finer
#: grid alone is slower on the suite's docks and yards (the three-trailer yard 0.13 -> 3.7 s),
#: which the shares keep
PORTFOLIO = (SearchConfig(), SearchConfig(xy_res=0.8, start_expansion=False))
PORTFOLIO_SHARES = (3, 1)

#: a goal a train of two trailers or more backs into (:func:`backed_into`):
#: the portfolio also searches for the train lined up straight in front of it, these multiples of
#: the hitches' length ahead on the goal's heading, from where it backs straight in
#: (:func:`lineup`), with these shares of the chunks each. The reversing tails that lead one
#: trailer in by a driver's steering law end near the goal from 52 of 64 straight states 10-30 m
#: ahead and up to 1 m and 0.1 rad off its line; for two or three trailers from none (every hitch
#: angle unstable, the cascade folds): only a train exactly in line backs in, so the search has to
#: find that line itself. A train arrives at its line-up forwards with its trailers straight
#: behind it, so the line-up has to leave room for that: on the five generated yards with a
#: three-trailer train to face west 12 m from the east wall (bench_trailer_fresh.py --yards,
#: which no side had solved) 2 x the hitches ahead answers (0.3-1.6 s alone); on the first 12 bays
#: that trains back into (--trains, seeds 1300-1311) line-ups of 2 and 3 x answered 3, of 2-5 x
#: 10, of 2-6 x 10 (the answers at 25-33 m: the bay's yard is 33-39 m deep); 2-6 x in half steps
#: 9-10, slower. Shares of 3 each against the grids' 3 and 1 (with the first two line-ups only,
#: 3 and 3 gave the five yards' first paths 6.6 s in all, 2 and 1 9.1 s; the grids' searches find
#: nothing there, but keep their shares for goals a train can come round to forwards: where the
#: start's expansion loops round to such a goal in an open field it still answers, unchanged)
LINEUPS = (2.0, 3.0, 4.0, 5.0, 6.0)
LINEUP_SHARES = (3, 3, 3, 3, 3)
#: ... and the farthest line-up whose reversal is free (:func:`farthest_lineup`, at most the last
#: of :data:`LINEUPS`), this far short of where the slide stops, with the last share, where it is
#: more than :data:`FARTHEST_GAP` x the hitches' length beyond the farthest of :data:`LINEUPS`
#: that is free. A three-trailer train that comes round onto the line drives as far along it as
#: the yard lets it before backing in, so its trailers straighten the most: on the generated bays
#: (--trains) the seven of 1300-1371 no version had solved had 3.3-4.0 x free, the fixed line-ups
#: stop at 3 x, their searches' candidates arrived with 9 m of straight and the last trailer 3-5.6
#: deg off the line, and every bend refused them; searched alone, the farthest line-up answered
#: all seven in 0.55-0.85 s
FARTHEST_SLACK = 0.5
FARTHEST_GAP = 0.05
#: a line-up's reversal that ends this near the goal is not bent (:func:`back_in`)
BACK_IN_TOL = 1e-10


@dataclass
class SearchResult:
    """What :func:`train_search` found.

    Attributes
    ----------
    status : str
        ``"solved"``, ``"timeout"`` or ``"no path"`` (the open set ran out, or the node cap).
    states : ndarray (M, 3 + N + 1) or None
        Configurations (train state and steering angle) along a path the train can drive with a
        continuous steering angle (at rest at cusps), ``ds`` apart, the last on the goal
        (:func:`drivable`).
    gear : ndarray (M,) or None
        The gear of the motion leaving each state (+1 / -1; the last repeats).
    curvature : ndarray (M,) or None
        The car's curvature of that motion.
    refused : int
        Candidates the search reached whose path could not be bent onto the goal.
    driven : Driven or None
        The motion itself (steps and steering), for
        :func:`~nhplan.planning.driven.driven_chain`.
    expansions, nodes : int
    time : float
    """

    status: str
    states: np.ndarray | None = None
    gear: np.ndarray | None = None
    curvature: np.ndarray | None = None
    expansions: int = 0
    nodes: int = 0
    time: float = 0.0
    expanded_to_goal: bool = False
    refused: int = 0
    driven: "Driven | None" = None
    #: which configuration of :func:`train_search_portfolio` answered (0: the standard grid)
    grid: int = 0
    #: the straight reversal (m) the path ends with from a line-up (:func:`lineup`), else 0
    lineup: float = 0.0

    @property
    def cusps(self) -> int:
        if self.gear is None or len(self.gear) < 2:
            return 0
        g = self.gear[:-1]
        return int(np.sum(g[1:] != g[:-1]))


# ------------------------------------------------------------------ kernels
@njit(cache=True)
def _drive(s0, curv, gear, hitches, n, ds, out):
    """n RK4 sub-steps of ds from s0 at ``curv`` in ``gear``; states into out (n, m)."""
    m = len(s0)
    s = s0.copy()
    k1, k2, k3, k4, t = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    v = gear * ds
    for k in range(n):
        _rates(s, v, curv, hitches, k1)
        for j in range(m):
            t[j] = s[j] + 0.5 * k1[j]
        _rates(t, v, curv, hitches, k2)
        for j in range(m):
            t[j] = s[j] + 0.5 * k2[j]
        _rates(t, v, curv, hitches, k3)
        for j in range(m):
            t[j] = s[j] + k3[j]
        _rates(t, v, curv, hitches, k4)
        for j in range(m):
            s[j] += (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) / 6.0
        out[k] = s


@njit(cache=True)
def _poses(states, hitches, out):
    """Body poses (M, 1 + N, 3) of train states (M, 3 + N)."""
    for k in range(states.shape[0]):
        out[k, 0, 0], out[k, 0, 1], out[k, 0, 2] = states[k, 0], states[k, 1], states[k, 2]
        for i in range(len(hitches)):
            th = states[k, 3 + i]
            out[k, i + 1, 0] = out[k, i, 0] - hitches[i] * math.cos(th)
            out[k, i + 1, 1] = out[k, i, 1] - hitches[i] * math.sin(th)
            out[k, i + 1, 2] = th


@njit(cache=True)
def _free(states, hitches, hitch_lim, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, margin, poses):
    """Whether every state is inside the hitch limit and free by the fast check (the collision
    kernel of :mod:`nhplan.collision`)."""
    M = states.shape[0]
    for k in range(M):
        for j in range(states.shape[1]):
            if not math.isfinite(states[k, j]):       # an integration that blew up is never free
                return False
        prev = states[k, 2]
        for i in range(len(hitches)):
            if abs(_wrap(prev - states[k, 3 + i])) >= hitch_lim:
                return False
            prev = states[k, 3 + i]
    _poses(states, hitches, poses)
    return _kernel_all_free(poses[:M], S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, margin, FREE_STRIDE)


@njit(cache=True)
def _heap_push(hk, hv, size, key, val):
    i = size
    hk[i], hv[i] = key, val
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= hk[i]:
            break
        hk[p], hk[i] = hk[i], hk[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    return size + 1


@njit(cache=True)
def _heap_pop(hk, hv, size):
    val = hv[0]
    size -= 1
    hk[0], hv[0] = hk[size], hv[size]
    i = 0
    while True:
        l, r = 2 * i + 1, 2 * i + 2
        m = i
        if l < size and hk[l] < hk[m]:
            m = l
        if r < size and hk[r] < hk[m]:
            m = r
        if m == i:
            break
        hk[m], hk[i] = hk[i], hk[m]
        hv[m], hv[i] = hv[i], hv[m]
        i = m
    return val, size


@njit(cache=True)
def grid_distance_to(free, gi, gj, res):
    """Dijkstra distances (8-connected, metres) from cell (gi, gj) over ``free`` cells."""
    ny, nx = free.shape
    dist = np.full((ny, nx), np.inf)
    cap = 4 * nx * ny + 8
    hk, hv = np.empty(cap), np.empty(cap, dtype=np.int64)
    dist[gi, gj] = 0.0
    size = _heap_push(hk, hv, 0, 0.0, gi * nx + gj)
    d2 = res * math.sqrt(2.0)
    while size > 0:
        d = hk[0]
        c, size = _heap_pop(hk, hv, size)
        i, j = c // nx, c % nx
        if d > dist[i, j]:
            continue
        for di in range(-1, 2):
            for dj in range(-1, 2):
                if di == 0 and dj == 0:
                    continue
                a, b = i + di, j + dj
                if a < 0 or b < 0 or a >= ny or b >= nx or not free[a, b]:
                    continue
                nd = d + (d2 if di != 0 and dj != 0 else res)
                if nd < dist[a, b] and size < cap:
                    dist[a, b] = nd
                    size = _heap_push(hk, hv, size, nd, a * nx + b)
    return dist


@njit(cache=True, inline="always")
def _grid_at(G, x0, y0, res, x, y):
    j = int(round((x - x0) / res))
    i = int(round((y - y0) / res))
    if i < 0 or j < 0 or i >= G.shape[0] or j >= G.shape[1]:
        return np.inf
    return G[i, j]


@njit(cache=True)
def _heuristic(s, goal, hitches, r_h, Gc, Gt, gx0, gy0, gres, weight):
    h = rs_length(s[0], s[1], s[2], goal[0], goal[1], goal[2], r_h)
    hc = _grid_at(Gc, gx0, gy0, gres, s[0], s[1])
    if hc > h:
        h = hc
    N = len(hitches)
    if N > 0:
        x, y = s[0], s[1]
        for i in range(N):
            x -= hitches[i] * math.cos(s[3 + i])
            y -= hitches[i] * math.sin(s[3 + i])
        ht = _grid_at(Gt, gx0, gy0, gres, x, y)
        if ht > h:
            h = ht
    return weight * h


@njit(cache=True)
def _key(s, x0, y0, xy_res, ang_res, nyc, nang):
    ix = int(math.floor((s[0] - x0) / xy_res))
    iy = int(math.floor((s[1] - y0) / xy_res))
    k = ix * nyc + iy
    k = k * nang + int(math.floor((_wrap(s[2]) + math.pi) / ang_res))
    prev = s[2]
    for i in range(3, len(s)):
        k = k * nang + int(math.floor((_wrap(prev - s[i]) + math.pi) / ang_res))
        prev = s[i]
    return k


@njit(cache=True)
def _tail(s, c2, l2, goal, hitches, r_h, ds, tol_ang, hitch_lim, S, nx, ny, x0, y0, inv, bd, starts, dx, dy,
          rr, margin):
    """The car driven along segments (codes c2, signed lengths l2) from s with the trailers
    dragged along: (ok, states (M, m), gear (M,), curvature (M,)); ok when every trailer ends
    within tol_ang of the goal's heading and the motion is free and within the hitch limit."""
    m = len(s)
    N = m - 3
    empty = np.empty((0, m))
    car, gear, sarc = sample_segments(s[0], s[1], s[2], c2, l2, r_h, ds)
    M = car.shape[0]
    # the car's own motion first: it is known without dragging the trailers, and a tail that cuts
    # a corner fails here (the train's check below checks the car again: the same outcome)
    cp = np.empty((M, 1, 3))                     # the car alone: body 0 of the kernel's bodies
    cp[:, 0, :] = car
    if not _kernel_all_free(cp, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, rr, margin, FREE_STRIDE):
        return False, empty, np.empty(0), np.empty(0)
    out = np.empty((M, m))
    curv = np.empty(M)
    i = 0
    for k in range(len(l2)):
        n = max(1, int(math.ceil(abs(l2[k]) / ds - 1e-9)))
        cv = 1.0 / r_h if c2[k] == 1 else (0.0 if c2[k] == 2 else -1.0 / r_h)
        for _ in range(n):
            curv[i] = cv
            i += 1
    curv[M - 1] = curv[M - 2]
    out[:, :3] = car
    t = np.empty(m)
    k1, k2 = np.empty(m), np.empty(m)
    for i in range(N):
        out[0, 3 + i] = s[3 + i]
    for k in range(1, M):
        v = math.hypot(car[k, 0] - car[k - 1, 0], car[k, 1] - car[k - 1, 1]) * gear[k - 1]
        for j in range(m):
            t[j] = out[k - 1, j]
        _rates(t, v, 0.0, hitches, k1)
        t[2] = 0.5 * (car[k - 1, 2] + car[k, 2])
        for i in range(N):
            t[3 + i] = out[k - 1, 3 + i] + 0.5 * k1[3 + i]
        _rates(t, v, 0.0, hitches, k2)
        for i in range(N):
            out[k, 3 + i] = out[k - 1, 3 + i] + k2[3 + i]
    for i in range(N):
        if abs(_wrap(out[M - 1, 3 + i] - goal[3 + i])) > tol_ang:
            return False, empty, np.empty(0), np.empty(0)
    poses = np.empty((M, N + 1, 3))
    if not _free(out, hitches, hitch_lim, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, rr, margin, poses):
        return False, empty, np.empty(0), np.empty(0)
    return True, out, gear, curv


@njit(cache=True)
def _expand_to_goal(s, goal, hitches, r_h, ds, approach, tol_ang, hitch_lim, S, nx, ny, x0, y0, inv, bd,
                    starts, dx, dy, rr, margin):
    """Dolgov's analytic expansion for a train, in one gear: the car's shortest Dubins curve from
    s to a pose on the goal's heading line, then straight onto the goal (forwards from behind it,
    or backwards from ahead of it, the Dubins curve driven backwards: the wheels end straight, as
    the goal's are), the trailers dragged along. A Dubins curve, not a Reeds-Shepp one: a tail
    with a manoeuvre of its own is the search's to find. Forwards, the approach is (1 + N) times
    the train's length, else the longest of :data:`FORWARD_APPROACHES` that passes: a train
    already in the goal's corridor less than twice its length from the goal has no room for a
    longer one (a Dubins curve to a point behind it turns round; on the 8 m L with three
    trailers the search expanded 1,296 nodes to the goal where it now expands 30). The shorter
    of the forward and the backward tail that passes :func:`_tail`: (ok, states, gear,
    curvature). A forward tail whose curve loops (turns more than half a turn beyond the heading
    it has to change) leaves the shorter approaches their turn, and the shortest that passes is
    kept: from a node beside the goal's line the longest approach's point is behind the train,
    and the curve to it circles round (a generated field's first path came in by a loop, 68 m
    where the car's Dubins curve is 25 m; a shorter approach drives in: 27 m). The last value
    says whether the tail kept circles (:func:`_search_steps` keeps such a candidate aside)."""
    m = len(s)
    best_len = np.inf
    res = (False, np.empty((0, m)), np.empty(0), np.empty(0))
    c, sn = math.cos(goal[2]), math.sin(goal[2])
    seg = np.zeros(3)
    N = m - 3
    n_fw = 1 + len(FORWARD_APPROACHES)
    loops = False
    for t in range(n_fw + 1):
        # forwards the trailers line up behind the car as it drives straight (the longer the
        # approach, the closer: a train of N trailers aligns its last like (s/d)^(N-1) e^(-s/d)),
        # backwards they fan out: a shorter straight. The forward approaches are tried longest
        # first and the first that passes is kept (the trailers end straightest); the last try
        # is backwards
        gr = -1.0 if t == n_fw else 1.0
        D = approach * ((1.0 + N) if t == 0 else (1.0 if t == n_fw else FORWARD_APPROACHES[t - 1]))
        if 0 < t < n_fw and res[0] and not loops:
            continue
        px, py = goal[0] - gr * D * c, goal[1] - gr * D * sn
        flip = 0.0 if gr > 0 else math.pi      # backwards: a forward curve of the reversed car
        typ, L = dubins_solve(s[0], s[1], s[2] + flip, px, py, goal[2] + flip, r_h, seg)
        if typ < 0 or L * r_h + D >= best_len:
            continue
        c2, l2 = dubins_then_straight(typ, seg, r_h, D, gr)
        ok, out, gear, curv = _tail(s, c2, l2, goal, hitches, r_h, ds, tol_ang, hitch_lim, S, nx, ny, x0, y0,
                                    inv, bd, starts, dx, dy, rr, margin)
        if ok:
            best_len = L * r_h + D
            res = (ok, out, gear, curv)
            loops = False
            if gr > 0:
                turn = 0.0
                for k in range(3):
                    if DUBINS_TYPES[typ, k] != 2:
                        turn += seg[k]
                loops = turn > abs(_wrap(goal[2] - s[2])) + math.pi
    return res[0], res[1], res[2], res[3], res[0] and loops


@njit(cache=True)
def _reverse_fits(s, goal, hitches, wheelbase, steer_lim, hitch_lim, tries, r_h, S, nx, ny, x0, y0, inv, bd,
                  starts, dx, dy, rr, margin):
    """Whether a reversing tail (:func:`~nhplan.planning.reversing.reverse_tail`, the rows of
    ``tries``: radius factor, tracking factor, gain, straight factor) backs the train from ``s`` to
    near the goal free by the fast check (the candidate's path is bent onto the goal later). A
    filter, on 2 RK4 sub-steps a step (the candidate's tail is driven again exactly from its
    drivable path's end: :func:`~nhplan.planning.reversing.reverse_extension`)."""
    max_len = detour_limit(s, goal, hitches)
    D = 0.0
    for i in range(len(hitches)):
        D += hitches[i]
    for t in range(tries.shape[0]):
        T, _ = reverse_tail(s, goal, hitches, wheelbase, steer_lim, hitch_lim, tries[t, 0] * r_h, tries[t, 3] * D,
                            tries[t, 1] * hitches[len(hitches) - 1], tries[t, 2], RATE, REV_STEP, 2, max_len)
        M = T.shape[0]
        if M < 2 or not ends_near(T, goal):
            continue
        poses = np.empty((M, len(hitches) + 1, 3))
        if _free(T, hitches, hitch_lim, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, rr, margin, poses):
            return True
    return False


@njit(cache=True)
def _search_chunk(st, goal, hitches, curvs, n_sub, ds, back_cost, switch_cost, curv_change_cost, r_h,
                  xy_res, ang_res, kx0, ky0, nyc, nang, Gc, Gt, gx0, gy0, gres, weight, expand_every,
                  expand_radius, approach, rev_tries, wheelbase, steer_lim, tol_xy, tol_ang, hitch_lim, S, nx, ny, x0,
                  y0, inv, bd, starts, dx, dy, rr, margin, X, parent, gear, cidx, g, hk, hv, counters, best, closed,
                  chunk):
    """Up to ``chunk`` expansions of the search whose state is in the arrays (X, parent, gear,
    cidx, g: the nodes; hk, hv: the open heap; counters = [nodes, heap size, expansions];
    best, closed: per grid key). Returns (status, node): 1 found (node near the goal), 2 found
    with the analytic expansion (its path is computed again by the caller), 3 found with a
    reversing tail (driven again by the caller from the drivable path's end), -1 the open set is
    empty, -2 the node cap, 0 not yet."""
    m = X.shape[1]
    K = len(curvs)
    buf = np.empty((n_sub, m))
    poses = np.empty((n_sub, len(hitches) + 1, 3))
    for _ in range(chunk):
        if counters[1] == 0:
            return -1, -1
        idx, counters[1] = _heap_pop(hk, hv, counters[1])
        s = X[idx]
        key = _key(s, kx0, ky0, xy_res, ang_res, nyc, nang)
        if key in closed:
            continue
        closed[key] = 1
        counters[2] += 1
        if cidx[idx] == K // 2 and near_state(s, goal, tol_xy, tol_ang):
            return 1, idx                  # near the goal, arriving straight (as the goal's wheels are)
        near = _grid_at(Gc, gx0, gy0, gres, s[0], s[1]) < expand_radius
        if near and counters[2] % expand_every == 0:
            ok, _, _, _, _ = _expand_to_goal(s, goal, hitches, r_h, ds, approach, tol_ang, hitch_lim, S, nx, ny,
                                             x0, y0, inv, bd, starts, dx, dy, rr, margin)
            if ok:
                return 2, idx
        # a goal backed into: from a node reached driving forwards (a cusp here, the wheels turned
        # at rest), the trailer led in by the reversing steering law. The node is expanded all
        # the same (its candidate is returned after its successors are pushed): a candidate the
        # caller refuses must not cut off the branches below it
        rev = near and counters[2] % expand_every == 0 and rev_tries.shape[0] > 0 and gear[idx] > 0 and \
            _reverse_fits(s, goal, hitches, wheelbase, steer_lim, hitch_lim, rev_tries, r_h, S, nx, ny, x0, y0, inv,
                          bd, starts, dx, dy, rr, margin)
        for c in range(2 * K):
            if counters[0] >= X.shape[0]:
                return -2, -1
            gr = 1 if c < K else -1
            ci = c % K
            _drive(s, curvs[ci], gr, hitches, n_sub, ds, buf)
            e = buf[n_sub - 1]
            ke = _key(e, kx0, ky0, xy_res, ang_res, nyc, nang)
            if ke in closed:
                continue
            cost = g[idx] + n_sub * ds * (1.0 if gr > 0 else back_cost)
            if gear[idx] != 0 and gr != gear[idx]:
                cost += switch_cost
            if gear[idx] != 0:
                cost += curv_change_cost * abs(curvs[ci] - curvs[cidx[idx]]) * r_h
            if ke in best and cost >= best[ke]:
                continue
            if not _free(buf, hitches, hitch_lim, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, rr, margin, poses):
                continue
            best[ke] = cost
            n = counters[0]
            X[n] = e
            parent[n] = idx
            gear[n] = gr
            cidx[n] = ci
            g[n] = cost
            counters[0] = n + 1
            h = _heuristic(e, goal, hitches, r_h, Gc, Gt, gx0, gy0, gres, weight)
            if counters[1] < len(hk):
                counters[1] = _heap_push(hk, hv, counters[1], cost + h, n)
        if rev:
            return 3, idx
    return 0, -1


# ------------------------------------------------------------------ the search
def _axle_grid(cc, res, clearance):
    """Free cells (the field's clearance >= ``clearance``) of a ``res`` grid over the world."""
    xmin, ymin, xmax, ymax = cc.world.bounds
    nx = int(math.ceil((xmax - xmin) / res)) + 1
    ny = int(math.ceil((ymax - ymin) / res)) + 1
    f = cc.field
    jj = np.clip(np.rint((xmin + res * np.arange(nx) - f.x0) / f.h).astype(int), 0, f.shape[1] - 1)
    ii = np.clip(np.rint((ymin + res * np.arange(ny) - f.y0) / f.h).astype(int), 0, f.shape[0] - 1)
    return np.ascontiguousarray(f.values[np.ix_(ii, jj)] >= clearance), xmin, ymin


def _distance_grid(free, x0, y0, res, x, y):
    i = min(max(int(round((y - y0) / res)), 0), free.shape[0] - 1)
    j = min(max(int(round((x - x0) / res)), 0), free.shape[1] - 1)
    free = free.copy()
    free[i, j] = True
    return grid_distance_to(free, i, j, res)


def train_search(cc, vehicle, start, goal, *, margin: float = 0.0, deadline: float = math.inf,
                 cfg: SearchConfig = SearchConfig()) -> SearchResult:
    """Search a drivable path of the train from ``start`` towards ``goal``.

    Parameters
    ----------
    cc : CollisionChecker
    vehicle : Vehicle
        A ``trailers`` vehicle (N >= 0 trailers).
    start, goal : array_like (3 + N,)
        Train states (x, y, yaw, trailer yaws), radians.
    margin : float
        Clearance (m) the fast check demands of the path.
    deadline : float
        ``time.perf_counter()`` at which the search gives up (``"timeout"``).

    Returns
    -------
    SearchResult
        On ``"solved"``, a path the train can drive that ends exactly on the goal: the search
        reaches within ``cfg.tol_xy`` / ``cfg.tol_ang`` of it (or the goal's pose with the trailers
        within ``cfg.tol_ang``), and :func:`drivable` bends the path onto it.

    Examples
    --------
    >>> import nhplan
    >>> from nhplan.collision import CollisionChecker
    >>> v = nhplan.Vehicle.preset("truck-trailer")
    >>> w = nhplan.World((0, 0, 60, 40))
    >>> r = train_search(CollisionChecker(w, v), v, [15, 20, 0, 0], [40, 20, 0, 0])
    >>> r.status, r.cusps
    ('solved', 0)
    """
    steps = _search_steps(cc, vehicle, start, goal, margin=margin, deadline=deadline, cfg=cfg)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


def train_search_portfolio(cc, vehicle, start, goal, *, margin: float = 0.0, deadline: float = math.inf,
                           cfgs=None, shares=None, lineups=None) -> SearchResult:
    """:func:`train_search` with several configurations at once (by default the standard grid and
    a finer one, :data:`PORTFOLIO`), interleaved chunk by chunk (``shares[i]`` chunks of
    ``cfgs[i]`` in turn): the first to find a path answers; one that runs out leaves the others
    the time. A grid's closed cells can shut the only way through a tight corridor, which a grid
    of another size leaves open (on 24 generated corridors the standard grid alone failed 3 in
    5 s, the portfolio 1; docs/design.md, "Trailers"), and the standard grid answers the
    others as fast as before while the finer one has a quarter of the chunks. Counted, so the
    seed decides. The result's ``grid`` is the index of the configuration that answered.

    A goal that a train of two trailers or more backs into (:func:`backed_into`) adds a search
    (the standard grid) for each line-up of ``lineups`` (multiples of the hitches' length; default
    :data:`LINEUPS`, with :data:`LINEUP_SHARES` of the chunks, and the farthest free line-up
    where it lies beyond them, :func:`farthest_lineup`) whose straight reversal is free
    (:func:`lineup`); its path, with the reversal appended, is bent onto the goal
    (:func:`back_in`). Such a result
    has ``lineup`` the reversal's length and ``grid`` >= ``len(cfgs)`` (the searches are numbered
    in turn, the line-ups whose reversal is free after the grids)."""
    cfgs = list(PORTFOLIO) if cfgs is None else list(cfgs)
    shares = list(PORTFOLIO_SHARES) if shares is None else list(shares)
    t0 = time.perf_counter()
    shared = {}                 # the start's analytic expansion, made once and shared
    runs = [_search_steps(cc, vehicle, start, goal, margin=margin, deadline=deadline, cfg=c, shared=shared)
            for c in cfgs]
    backs = [0.0] * len(runs)   # the straight reversal after each run's path (0: none)
    N = len(vehicle.hitches)
    m = 3 + N
    gl = np.asarray(goal, dtype=float)[:m]
    hitch_lim = LIMIT_SHARE * vehicle.max_hitch_angle
    if N >= 2 and backed_into(cc, vehicle, start, gl, margin=margin, hitch_lim=hitch_lim):
        fixed = LINEUPS if lineups is None else lineups
        D = float(np.sum(vehicle.hitches))
        subs = [(f * D, lineup(cc, vehicle, gl, f * D, margin=margin, hitch_lim=hitch_lim)) for f in fixed]
        if lineups is None and fixed:
            # the farthest free line-up, where it goes beyond the fixed ones that are free
            far = farthest_lineup(cc, vehicle, gl, max(fixed) * D, margin=margin, hitch_lim=hitch_lim)
            if far > max((d for d, sub in subs if sub is not None), default=0.0) + FARTHEST_GAP * D:
                subs.append((far, lineup(cc, vehicle, gl, far, margin=margin, hitch_lim=hitch_lim)))
        for j, (d, sub) in enumerate(subs):
            share = LINEUP_SHARES[min(j, len(LINEUP_SHARES) - 1)]
            if sub is not None:
                runs.append(_search_steps(cc, vehicle, start, sub, margin=margin, deadline=deadline, cfg=PORTFOLIO[0],
                                          shared={}))
                shares.append(share)
                backs.append(d)
    live = list(range(len(runs)))
    last = None
    expansions = nodes = refused = 0
    while live:
        for i in list(live):
            for _ in range(shares[i]):
                try:
                    next(runs[i])
                except StopIteration as done:
                    r = done.value
                    expansions, nodes, refused = expansions + r.expansions, nodes + r.nodes, refused + r.refused
                    live.remove(i)
                    if r.status == "solved" and backs[i]:
                        r = back_in(cc, vehicle, start, gl, r, backs[i], margin=margin)
                        refused += r.status != "solved"        # (a bend onto the goal refused)
                    if r.status == "solved":
                        for j in live:
                            runs[j].close()
                        r.grid, r.time = i, time.perf_counter() - t0
                        return r
                    last = r if last is None or r.status == "timeout" else last
                    break
    return SearchResult(last.status if last is not None else "no path", expansions=expansions, nodes=nodes,
                        time=time.perf_counter() - t0, refused=refused)


def _in_line(goal) -> bool:
    """Whether every trailer of ``goal`` (m,) is in line with the car (1e-9 rad): else no straight
    reversal reaches it."""
    return not np.any(np.abs(wrap_angle(goal[3:] - goal[2])) > 1e-9)


def _lined_up(goal, d, ds):
    """The train's states from ``d`` m ahead of ``goal`` (m,) on its heading back onto it (behind
    it where ``d`` < 0), in line and straight, at most ``ds`` apart: (K + 1, m)."""
    n = max(1, int(math.ceil(abs(d) / ds - 1e-9)))
    back = np.linspace(d, 0.0, n + 1)
    S = np.repeat(np.asarray(goal, dtype=float)[None, :], n + 1, axis=0)
    S[:, 0] += back * math.cos(goal[2])
    S[:, 1] += back * math.sin(goal[2])
    return S


def backed_into(cc, vehicle, start, goal, *, margin=0.0, hitch_lim=math.inf) -> bool:
    """Whether a train is to back into ``goal`` (m,) from ``start``: the goal faces away from the
    start (:func:`~nhplan.planning.reversing.arrives_reversing`), or the goal is a pocket, its
    train in line and the line behind it blocked within the hitches' length (the train sliding back
    that far fails the fast check at ``margin``: a bay, whatever way it faces). A train that
    arrives forwards with its trailers in line has come along that line; where it is blocked, the
    line-ups ahead are the way in (:func:`train_search_portfolio`). The bearing alone missed bays
    cut into a wall at an angle: goals facing out of bays leaning 17-38 deg west of the wall's
    normal faced only 96-114 deg away from a start at the yard's west end, and all nine such bays
    among the first 24 of bench_trailer_fresh.py --angled went unsolved."""
    if _rev.arrives_reversing(start, goal):
        return True
    return lineup(cc, vehicle, goal, 0.0, margin=margin, hitch_lim=hitch_lim) is not None and \
        lineup(cc, vehicle, goal, -float(np.sum(vehicle.hitches)), margin=margin, hitch_lim=hitch_lim) is None


def lineup(cc, vehicle, goal, d, *, margin=0.0, hitch_lim=math.inf):
    """The line-up ``d`` m ahead of ``goal`` (m,): the train in line and straight on the goal's
    heading, from where it backs straight onto the goal, the wheels straight (a train in line
    reversing straight stays in line: every hitch angle's rate is zero there). The line-up state
    (m,), or None when the train sliding back along that line does not pass the fast check at
    ``margin`` (every :data:`~nhplan.planning.reversing.STEP` m) or its trailers are not in line
    at the goal (then no straight reversal reaches it)."""
    g = np.asarray(goal, dtype=float)
    if not _in_line(g):
        return None
    S = _lined_up(g, d, REV_STEP)
    P = np.c_[S, np.zeros(len(S))]
    if not _path_free(cc, vehicle, P, margin, hitch_lim):
        return None
    return S[0].copy()


def farthest_lineup(cc, vehicle, goal, d_max, *, margin=0.0, hitch_lim=math.inf) -> float:
    """How far ahead of ``goal`` (m,), up to ``d_max`` m, the train can line up and back straight
    in (:func:`lineup`), less :data:`FARTHEST_SLACK`: the distance (m), or 0.0 where no line-up
    beyond the slack is free. The slide along the line is sampled every
    :data:`~nhplan.planning.reversing.STEP` m from the goal outwards; the first pose that fails the
    fast check at ``margin`` ends it."""
    g = np.asarray(goal, dtype=float)
    if d_max <= FARTHEST_SLACK or not _in_line(g):
        return 0.0
    S = _lined_up(g, d_max, REV_STEP)[::-1]                    # from the goal outwards
    back = np.linspace(0.0, d_max, len(S))
    ok = cc.valid(S, margin)                                   # (in line: no hitch angle)
    k = int(np.argmin(ok)) if not ok.all() else len(S)         # the first pose that fails
    if k == 0:
        return 0.0
    d = float(back[k - 1]) - FARTHEST_SLACK
    while d > 0.0 and lineup(cc, vehicle, g, d, margin=margin, hitch_lim=hitch_lim) is None:
        d -= REV_STEP                                           # (the slide resampled at d's own steps)
    return max(d, 0.0)


def back_in(cc, vehicle, start, goal, result: SearchResult, d, *, margin=0.0) -> SearchResult:
    """A line-up's search result (``result``, a path onto :func:`lineup`'s state ``d`` m ahead of
    ``goal``) with the straight reversal onto the goal appended (steps of
    :data:`~nhplan.planning.reversing.STEP`, the wheels straight), free by the fast check. The
    line-up was reached to :func:`shoot_onto`'s 1e-11 and a train in line reversing straight stays
    in line, so the reversal ends on the goal to about as much (on the generated yards 1e-13); only
    if it does not (by more than :data:`BACK_IN_TOL`) is the whole bent onto the goal
    (:func:`bend_onto`; a bend that need not move converges slowly here: its coarse model differs
    from the fine one by RK4's error, which the reversal amplifies). A ``"solved"``
    :class:`SearchResult` with ``lineup`` = ``d``, or ``"no path"`` (the reversal or the bend
    refused)."""
    from nhplan.planning.driven import follow_steering
    D = result.driven
    n = max(1, int(math.ceil(d / REV_STEP - 1e-9)))
    steps = np.r_[D.steps, np.full(n, -d / n)]
    pa, pb = np.r_[D.steer_a, np.zeros(n)], np.r_[D.steer_b, np.zeros(n)]
    hitches = np.array(vehicle.hitches, dtype=float)
    hitch_lim = LIMIT_SHARE * vehicle.max_hitch_angle
    x0 = np.asarray(start, dtype=float)[:len(goal)]
    target = np.asarray(goal, dtype=float).copy()

    def free(P):
        return _path_free(cc, vehicle, P, margin, hitch_lim)
    X = follow_steering(x0, steps, pa, pb, vehicle.wheelbase, hitches)
    target[2:] += 2 * np.pi * np.round((X[-1, 2] - target[2]) / (2 * np.pi))
    if np.abs(X[-1] - target).max() < BACK_IN_TOL:
        bent = _driven(pa, pb, X, steps, vehicle.wheelbase, target)
        bent = bent if free(bent.P) else None
    else:
        # the reversal amplified what the line-up was missed by (1e-11 -> 1e-4 over 30 m of three
        # trailers): Newton on the fine integration first (aim_onto), the bend after
        bent = next(aims(x0, steps, pa, pb, vehicle, target, target, free), None)
        if bent is None:
            bent = bend_onto(x0, steps, pa, pb, wheelbase=vehicle.wheelbase, hitches=hitches, goal=goal,
                             kmax=math.tan(vehicle.max_steer) / vehicle.wheelbase, free=free, last=d)
    if bent is None:
        return SearchResult("no path", expansions=result.expansions, nodes=result.nodes, time=result.time,
                            refused=result.refused + 1)
    return SearchResult("solved", bent.P, bent.G, bent.C, driven=bent, expansions=result.expansions,
                        nodes=result.nodes, time=result.time, expanded_to_goal=result.expanded_to_goal,
                        refused=result.refused, lineup=float(d))


def _search_steps(cc, vehicle, start, goal, *, margin, deadline, cfg, shared=None):
    """:func:`train_search` as a generator: it yields after every chunk of ``cfg.chunk``
    expansions that has not decided, and returns the :class:`SearchResult`. ``shared`` (a dict),
    for a portfolio: the start's analytic expansion, made by the first search that makes one
    (``cfg.start_expansion``) and kept aside by every search alike."""
    shared = {} if shared is None else shared
    t0 = time.perf_counter()
    hitches = np.array(vehicle.hitches, dtype=float)
    N = len(hitches)
    m = 3 + N
    s0 = np.asarray(start, dtype=float)[:m].copy()
    gl = np.asarray(goal, dtype=float)[:m].copy()
    steer_lim = LIMIT_SHARE * vehicle.max_steer
    kmax = math.tan(steer_lim) / vehicle.wheelbase
    r_h = 1.0 / kmax
    hitch_lim = LIMIT_SHARE * vehicle.max_hitch_angle
    curvs = np.linspace(-kmax, kmax, cfg.n_curv)
    n_sub = max(1, int(round(cfg.step / cfg.ds)))
    ds = cfg.step / n_sub
    # heuristic grids: the car's axle and the last trailer's axle, cells where the axle has room
    bodies = vehicle.bodies
    room_c = max(0.0, min(0.5 * bodies[0].width, bodies[0].rear_overhang) - cfg.heuristic_res)
    room_t = max(0.0, min(0.5 * bodies[-1].width, bodies[-1].rear_overhang) - cfg.heuristic_res)
    # the heuristic's grid: at most HEURISTIC_CELLS cells on a large map
    xmin, ymin, xmax, ymax = cc.world.bounds
    hres = max(cfg.heuristic_res, math.sqrt((xmax - xmin) * (ymax - ymin) / HEURISTIC_CELLS))
    free_c, gx0, gy0 = _axle_grid(cc, hres, room_c)
    Gc = _distance_grid(free_c, gx0, gy0, hres, gl[0], gl[1])
    if N:
        free_t, _, _ = _axle_grid(cc, hres, room_t)
        tx, ty = gl[0], gl[1]
        for i in range(N):
            tx -= hitches[i] * math.cos(gl[3 + i])
            ty -= hitches[i] * math.sin(gl[3 + i])
        Gt = _distance_grid(free_t, gx0, gy0, hres, tx, ty)
    else:
        Gt = Gc
    # the straight final approach of the analytic expansion: the train's length
    approach = cfg.approach if cfg.approach is not None else max(1.0, float(hitches.sum()))
    nyc = int(math.ceil((ymax - ymin) / cfg.xy_res)) + 2
    nang = int(math.ceil(2 * math.pi / cfg.ang_res)) + 1
    # a goal the train backs into (a dock): reversing tails from the start and from nodes
    # reached forwards (:mod:`~nhplan.planning.reversing`)
    reversing_goal = N > 0 and _rev.arrives_reversing(s0, gl)
    # (the search's filter tries the first SEARCH_TRIES: at every node it is tried from, the other
    # two cost time on the suite's docks and yards and found nothing there the first three miss)
    # (one trailer only: a train of two or more backs in from in line only, which the portfolio's
    # line-ups find, :data:`LINEUPS`; the start, already in line, still tries every tail below)
    rev_tries = np.array(_rev.TRIES[:_rev.SEARCH_TRIES], dtype=float) if reversing_goal and N == 1 \
        else np.empty((0, 4))
    starts, dx, dy, rr, bd = cc._pack()
    f = cc.field
    fargs = (f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h, bd, starts, dx, dy, rr, float(margin))
    cap = cfg.max_nodes
    # the node arrays uninitialised (the kernel writes each node as it makes it; filling 600,000
    # entries costs more than a short search), the root's entries set
    X = np.empty((cap, m))
    parent = np.empty(cap, dtype=np.int64)
    gear = np.empty(cap, dtype=np.int64)
    cidx = np.empty(cap, dtype=np.int64)
    g = np.empty(cap)
    hk, hv = np.empty(cap), np.empty(cap, dtype=np.int64)
    parent[0], gear[0], cidx[0], g[0] = -1, 0, 0, 0.0
    X[0] = s0
    counters = np.array([1, 0, 0], dtype=np.int64)
    counters[1] = _heap_push(hk, hv, 0, 0.0, 0)
    best = Dict.empty(key_type=types.int64, value_type=types.float64)
    closed = Dict.empty(key_type=types.int64, value_type=types.int64)
    args = (gl, hitches, curvs, n_sub, ds, cfg.back_cost, cfg.switch_cost, cfg.curv_change_cost, r_h,
            cfg.xy_res, cfg.ang_res, xmin, ymin, nyc, nang, Gc, Gt, gx0, gy0, hres, cfg.weight,
            cfg.expand_every, cfg.expand_radius, approach, rev_tries, float(vehicle.wheelbase), steer_lim,
            cfg.tol_xy, cfg.tol_ang, hitch_lim) + fargs
    smoothing = dict(wheelbase=vehicle.wheelbase, hitches=hitches, goal=gl, ramp=cfg.ramp,
                     kmax=math.tan(vehicle.max_steer) / vehicle.wheelbase)
    refused, tightening, tol_ang = 0, 0, cfg.tol_ang
    # the analytic expansion straight from the start, made drivable: kept aside, and returned
    # unless the search finds a shorter path within START_PATIENCE expansions (an open field's
    # one sweeping turn, which the search, drawn ahead by its heuristic, overshoots into a loop)
    def free(P):
        return _path_free(cc, vehicle, P, margin, hitch_lim)

    def extend(end):                          # a reversing tail from a candidate's drivable end
        return _rev.reverse_extension(vehicle, end, gl, steer_lim=steer_lim, hitch_lim=hitch_lim,
                                      free=lambda S: free(np.c_[S, np.zeros(len(S))]))
    if cfg.start_expansion and "fallback" not in shared:
        shared["fallback"] = None
        states, G, C, _ = _path_to(0, 2, X, parent, gear, cidx, curvs, hitches, n_sub, ds, s0, gl, r_h,
                                   approach, tol_ang, hitch_lim, fargs)
        if len(states) > 1:                   # the expansion passed
            shared["fallback"] = drivable(states, G, C, **smoothing, free=free)
        if reversing_goal:
            # a goal the train backs into (a dock): the trailer led along a curve by a driver's
            # steering law, in one gear from the start (:mod:`~nhplan.planning.reversing`)
            rev = _rev.reverse_expansion(vehicle, s0, gl, steer_lim=steer_lim, hitch_lim=hitch_lim,
                                    bend=lambda x0, st, pa, pb: bend_onto(
                                        x0, st, pa, pb, wheelbase=vehicle.wheelbase, hitches=hitches, goal=gl,
                                        kmax=smoothing["kmax"], free=free, last=float(np.abs(st).sum())))
            if rev is not None and (shared["fallback"] is None or _length(rev) < _length(shared["fallback"])):
                shared["fallback"] = rev
    fallback = shared.get("fallback")

    def result(smooth, status2):
        if fallback is not None and (smooth is None or _length(fallback) <= _length(smooth)):
            smooth, status2 = fallback, True
        return SearchResult("solved", smooth.P, smooth.G, smooth.C, driven=smooth,
                            expansions=int(counters[2]), nodes=int(counters[0]),
                            time=time.perf_counter() - t0, expanded_to_goal=status2, refused=refused)
    budget = cfg.chunk          # the work left in this chunk: expansions, and REFUSAL_WORK a refusal
    patience = START_PATIENCE
    while True:
        done_before = counters[2]
        status, node = _search_chunk(X[0], *args, X, parent, gear, cidx, g, hk, hv, counters, best, closed,
                                     max(1, budget))
        budget -= counters[2] - done_before
        fallback = shared.get("fallback")
        if fallback is not None and (status < 0 or counters[2] > patience
                                     or time.perf_counter() > deadline):
            return result(None, True)
        if status > 0:
            # a candidate: its path, drivable with a continuous steering angle and bent onto the
            # goal exactly, and free; else the search goes on (the node is closed already)
            states, G, C, loops = _path_to(node, status, X, parent, gear, cidx, curvs, hitches, n_sub, ds, s0, gl,
                                           r_h, approach, tol_ang, hitch_lim, fargs)
            if fallback is not None and status != 3 and \
                    np.hypot(*np.diff(states[:, :2], axis=0).T).sum() > _length(fallback) + 1e-9:
                # the bend keeps a path's steps (its length): one longer than the start's
                # expansion would not replace it, so it need not be bent; while what is kept aside
                # is itself a circling candidate (below), a longer one that circles is passed over
                if loops and shared.get("circling"):
                    continue
                return result(None, True)
            smooth = drivable(states, G, C, **smoothing, free=free, extend=extend if status == 3 else None)
            if smooth is not None and loops and counters[2] < patience:
                # an analytic expansion that circles round (the goal's line is behind the node): kept
                # aside like the start's expansion while the search looks LOOP_PATIENCE expansions
                # longer for a shorter way in, skipping longer loops; the first candidate that does
                # not circle ends it, the shorter of the two the answer (on 24 generated yards the
                # first paths of 9 came out shorter, 142 -> 68 m on one, none longer)
                if fallback is None or _length(smooth) < _length(fallback):
                    shared["fallback"] = fallback = smooth
                    shared["circling"] = True
                patience = min(patience, counters[2] + LOOP_PATIENCE)
                continue
            if smooth is not None:
                return result(smooth, status >= 2)
            refused += 1
            tightening += status != 3          # (a reversing tail refused says nothing of it)
            if status != 3 and tightening % TIGHTEN_EVERY == 0 and tol_ang > MIN_TOL:
                # candidates the bend cannot reach: ask the search to come closer
                tol_ang = max(MIN_TOL, TIGHTEN * tol_ang)
                args = args[:-len(fargs) - 2] + (tol_ang, hitch_lim) + fargs
            if time.perf_counter() > deadline:
                return SearchResult("timeout", expansions=int(counters[2]), nodes=int(counters[0]),
                                    time=time.perf_counter() - t0, refused=refused)
            # a refusal is work too (the bend's solves): a search whose candidates keep being
            # refused yields its turn like one that expands, so a portfolio's other grids get theirs
            budget -= REFUSAL_WORK
            if budget <= 0:
                budget = cfg.chunk
                yield
            continue
        if status < 0:
            return SearchResult("no path", expansions=int(counters[2]), nodes=int(counters[0]),
                                time=time.perf_counter() - t0, refused=refused)
        if time.perf_counter() > deadline:
            return SearchResult("timeout", expansions=int(counters[2]), nodes=int(counters[0]),
                                time=time.perf_counter() - t0, refused=refused)
        budget = cfg.chunk
        yield


def _path_to(node, status, X, parent, gear, cidx, curvs, hitches, n_sub, ds, s0, gl, r_h, approach, tol_ang,
             hitch_lim, fargs):
    """The search's path to a candidate node (the primitives driven again from the start: the same
    kernel, the same states), with the analytic expansion's tail when ``status`` is 2:
    states (M, m), the gear and the curvature of the motion leaving each (M,)."""
    m = len(s0)
    chain = []
    while node >= 0:
        chain.append(node)
        node = parent[node]
    chain = chain[::-1]
    parts, gears, cv = [s0[None, :]], [], []
    buf = np.empty((n_sub, m))
    for a in chain[1:]:
        _drive(X[parent[a]], curvs[cidx[a]], gear[a], hitches, n_sub, ds, buf)
        parts.append(buf.copy())
        gears.append(np.full(n_sub, gear[a]))
        cv.append(np.full(n_sub, curvs[cidx[a]]))
    states = np.concatenate(parts)
    G = np.concatenate(gears) if gears else np.zeros(0, dtype=np.int64)
    C = np.concatenate(cv) if cv else np.zeros(0)
    loops = False
    if status == 2:
        ok, T, tg, tc, loops = _expand_to_goal(states[-1], gl, hitches, r_h, ds, approach, tol_ang, hitch_lim,
                                               *fargs)
        states = np.concatenate([states, T[1:]])
        G = np.concatenate([G, tg[:-1]])
        C = np.concatenate([C, tc[:-1]])
    if len(G) == 0:
        G, C = np.ones(1, dtype=np.int64), np.zeros(1)
    return states, np.append(G, G[-1]).astype(np.int64), np.append(C, C[-1]), bool(loops)


def _length(d) -> float:
    return float(np.abs(d.steps).sum())


def _path_free(cc, vehicle, P, margin, hitch_lim) -> bool:
    """The fast check at ``margin`` and the hitch limit along configurations P (M, m + 1)."""
    states = P[:, :-1]
    if len(vehicle.trailers):
        yaws = states[:, 2:]
        if np.any(np.abs(np.remainder(yaws[:, :-1] - yaws[:, 1:] + np.pi, 2 * np.pi) - np.pi) >= hitch_lim):
            return False
    return bool(cc.valid(states, margin).all())


def _run_curvatures(ar, vals, ramp):
    """The moving average over ``ramp`` m of a step profile ``vals`` (K,) on arc positions ``ar``
    (K + 1,), at each step's middle; the window shrinks at the ends, so the first and last steps
    keep their values."""
    F = np.r_[0.0, np.cumsum(vals * np.diff(ar))]
    mid = 0.5 * (ar[:-1] + ar[1:])
    hm = np.minimum(0.5 * ramp, np.minimum(mid - ar[0], ar[-1] - mid))
    out = vals.copy()
    ok = hm > 1e-9
    out[ok] = (np.interp(mid[ok] + hm[ok], ar, F) - np.interp(mid[ok] - hm[ok], ar, F)) / (2 * hm[ok])
    return out


#: the last this many metres of the path are bent onto the goal by the shooting correction
SHOOT_LENGTH = 40.0
#: ... and at most this long, however long the last run: a train's last degrees need a few train
#: lengths of driving, and a bend over the whole of a 150 m run (a yard's) is more nonlinear (its
#: Levenberg-Marquardt ran out of iterations on most) and dearer (its hats, one a metre, and the
#: integration grow with it: 0.1-0.6 s a candidate where 40 m took 3 ms)
BEND_LONGEST = 2 * SHOOT_LENGTH
#: the bend is linear between knots this far apart (m)
BEND_KNOT = 1.0
#: the bend's Levenberg-Marquardt stops within this of the goal on the coarse integration (the
#: fine one's Newton steps go on to ``tol``)
COARSE_TOL = 1e-8
#: ... its RK4 sub-steps at most this long (m)
COARSE_STEP = 0.25
#: ... and it gives up when STALL_STEPS accepted steps in a row have not brought the goal miss
#: below STALL_RATIO of what it was before them (a bend that crawls: on 72 generated yards,
#: corridors and docks every converged bend did better than 0.75 over any 4 steps, and the rule
#: saves a fifth of all the accepted steps there, on bends that never converge)
STALL_STEPS = 4
STALL_RATIO = 0.8


def shoot_onto(x0, steps, steer_a, steer_b, wheelbase, hitches, goal, length=SHOOT_LENGTH, iterations=20,
               tol=1e-11, max_steer=None, weighted=True, modes="sine", accept=None):
    """Steering angles ``steer_a + d``, ``steer_b + d`` (K,) at the steps' starts and ends whose
    vehicle, driven from x0 by ``steps`` with the steering linear along each
    (:func:`~nhplan.planning.driven.follow_steering`), ends on ``goal`` ``(3 + N,)`` exactly (to
    ``tol``): Levenberg-Marquardt on the coefficients of ``d(s) = sum_k c_k f_k(s) w(s)`` over the
    last ``length`` m of the motion (zero elsewhere and at both ends, so the steering keeps its
    values there, and continuous, so it stays continuous), linear between knots about
    ``BEND_KNOT`` m apart; ``w`` the room left to the steering limit ``max_steer`` (so that the
    bend goes where the steering has room: the straights; ``weighted=False``: the same modes
    everywhere, which converges where the room is small but even). ``modes="sine"``: f_k =
    sin(k pi u), k = 1 .. m + 8, u along the stretch (the linearisation of a train along a motion is
    controllable, so a few modes do where the gap is small); ``"hat"``: one hat per interior knot,
    more modes than residuals, so each step is one of least norm (the last trailer's heading is
    set by the last metres, the position by all of them: where the sines crawl, as on a
    three-trailer train's last 3 degrees, the hats converge).
    ``accept``: a test ``accept(steer_a, steer_b, states)`` of the bend converged on the coarse
    integration, before the fine one's Newton steps (which move the states by RK4's error only):
    a bend it refuses is given up without them (the caller tests the final bend again).
    Returns ``(steer_a, steer_b, states (K + 1, 3 + N))``, or None when it does not converge,
    would pass ``max_steer`` or ``accept`` refuses it."""
    from nhplan.planning.driven import follow_steering, follow_steering_tangent, substeps
    m = len(x0)
    steps = np.asarray(steps, dtype=float)
    # Levenberg-Marquardt on RK4 with one sub-step per step (the bend's model), then Newton steps
    # with that Jacobian on the fine integration (sub-steps of SUB_STEP: the certificate's model
    # to 1e-10), which the two differ from by RK4's error only
    sub = substeps(steps)
    coarse = max(1, int(math.ceil(float(np.abs(steps).max()) / COARSE_STEP - 1e-9)))
    arc = np.r_[0.0, np.cumsum(np.abs(steps))]
    L = arc[-1]
    lo, span = max(0.0, L - length), min(L, length)

    # the modes on knots BEND_KNOT m apart, linear between them (the steering stays piecewise
    # linear with few pieces: the certificate integrates each piece of constant inputs at once)
    knots = np.linspace(lo, L, max(2 if modes == "sine" else m + 5, int(math.ceil(span / BEND_KNOT)) + 1))
    phi = np.interp(knots, np.r_[arc[:-1], L], np.r_[steer_a, steer_b[-1]])
    w = np.ones(len(knots)) if max_steer is None or not weighted else \
        np.clip(1.0 - np.abs(phi) / max_steer, 0.0, 1.0)
    if modes == "hat":                       # a hat of height w at each interior knot
        shapes = []
        for k in range(1, len(knots) - 1):
            f = np.zeros(len(knots))
            f[k] = w[k]
            shapes.append(f)
    else:                                    # m + 8 sines over the stretch
        u = (knots - lo) / span
        shapes = [np.sin((k + 1) * np.pi * u) * w for k in range(m + 8)]
        for f in shapes:
            f[[0, -1]] = 0.0                 # exactly: the ends keep their steering
    nb = len(shapes)

    Ba, Bb = _modes_on_steps(arc, knots, shapes)
    c = np.zeros(nb)
    # the steps before the first one a mode reaches keep their steering: they are driven once per
    # sub-step count, and each residual drives on from there (the same RK4 steps: the same states)
    reached = np.flatnonzero(np.any(Ba != 0.0, axis=1) | np.any(Bb != 0.0, axis=1))
    k0 = int(reached[0]) if len(reached) else len(steps)
    before = {}

    def residual(c, sub=coarse):
        if sub not in before:
            before[sub] = follow_steering(x0, steps[:k0], steer_a[:k0], steer_b[:k0], wheelbase, hitches, sub)
        head = before[sub]
        tail = follow_steering(head[-1], steps[k0:], (steer_a + Ba @ c)[k0:], (steer_b + Bb @ c)[k0:], wheelbase,
                               hitches, sub)
        X = np.vstack([head[:-1], tail])
        return X[-1] - goal, X

    def jacobian(c):
        # d(end)/dc of the coarse model, exactly: the RK4 map's forward sensitivity in one pass
        # (forward differences took nb + 1 integrations for an approximation of it)
        return follow_steering_tangent(before[coarse][-1], steps[k0:], (steer_a + Ba @ c)[k0:],
                                       (steer_b + Bb @ c)[k0:], Ba[k0:], Bb[k0:], wheelbase, hitches, coarse)[1]
    r, X = residual(c)
    lam = None
    J = None
    misses = [float(np.abs(r).max())]        # after each accepted step
    for _ in range(iterations):              # Levenberg-Marquardt
        if misses[-1] < COARSE_TOL or (len(misses) > STALL_STEPS and
                                       misses[-1] > STALL_RATIO * misses[-1 - STALL_STEPS]):
            break
        J = jacobian(c)
        # (J'J + lam I) dc = -J'r, solved as dc = -J' (J J' + lam I)^-1 r where the modes outnumber
        # the residuals (the same step: an m x m system instead of nb x nb, 150 hats on a long run)
        JJ = J @ J.T if nb > m else None
        if lam is None:
            lam = 1e-9 * max(float((J * J).sum(axis=0).max()), 1e-12)     # diag(J'J)'s largest
        for _ in range(10):
            if JJ is not None:
                dc = -J.T @ np.linalg.solve(JJ + lam * np.eye(m), r)
            else:
                dc = np.linalg.solve(J.T @ J + lam * np.eye(nb), -(J.T @ r))
            r2, X2 = residual(c + dc)
            miss = float(np.abs(r2).max()) if np.all(np.isfinite(r2)) else math.inf
            if miss < misses[-1]:
                c, r, X = c + dc, r2, X2
                misses.append(miss)
                lam /= 3.0
                break
            lam *= 8.0
        else:
            break
    def past_limit(pa, pb):
        return max_steer is not None and max(np.abs(pa).max(), np.abs(pb).max()) >= max_steer
    if np.abs(r).max() < COARSE_TOL and past_limit(steer_a + Ba @ c, steer_b + Bb @ c):
        # converged, but past the steering limit: pulled back within it, the end kept on the goal
        pulled = _pull_within(c, r, residual, jacobian, steer_a, steer_b, Ba, Bb, max_steer)
        if pulled is None:
            return None
        c, r, X = pulled
        J = None
    if np.abs(r).max() < COARSE_TOL:
        if accept is not None:
            pa, pb = steer_a + Ba @ c, steer_b + Bb @ c
            if past_limit(pa, pb) or not accept(pa, pb, X):
                return None
        if J is None:
            J = jacobian(c)
        r, X = residual(c, sub)
        for _ in range(4):
            if np.abs(r).max() < tol:
                break
            c = c - np.linalg.lstsq(J, r, rcond=None)[0]
            r, X = residual(c, sub)
    pa, pb = steer_a + Ba @ c, steer_b + Bb @ c
    if np.abs(r).max() >= tol or past_limit(pa, pb):
        return None
    return pa, pb, X


def _modes_on_steps(arc, knots, shapes):
    """The modes ``shapes`` (values at ``knots``, linear between them, zero before the first) at
    the steps' starts and ends, arc positions ``arc`` (K + 1,): ``(Ba, Bb)``, each (K, modes)."""
    def at(pos):
        return np.stack([np.interp(pos, knots, f, left=0.0) for f in shapes], axis=1)
    return at(arc[:-1]), at(arc[1:])


#: a bend that converges past the steering limit is pulled back to this share of it
#: (:func:`_pull_within`; the fine integration's Newton steps move it by RK4's error only) ...
PULL_SHARE = 0.99
#: ... in at most this many accepted Levenberg-Marquardt steps
PULL_ITERATIONS = 12
#: ... and gives up when three steps have not made its residual this many times smaller
PULL_STALL = 10.0


def _pull_within(c, r, residual, jacobian, steer_a, steer_b, Ba, Bb, max_steer):
    """:func:`shoot_onto`'s bend of coefficients ``c`` (its end miss ``r`` within ``COARSE_TOL``)
    steers past ``max_steer`` somewhere: Levenberg-Marquardt on the end miss and the excess of
    the steering over ``PULL_SHARE`` x the limit (a penalty on the entries over it, whose
    residual is zero exactly where the bend ends on the goal within the limit: the penalty moves
    no solution that is feasible). The least-norm bend puts its correction where the motion is
    most sensitive, which is often a turn already near the limit (a three-trailer train's last
    1-2 degrees after a turn round a box); another bend of the same modes leaves the turn at the
    limit and corrects elsewhere. A pull converges fast where it can (the penalised sum of
    squares falls 50-10^20 times in three steps on the generated yards) and stalls at a positive
    residual where it cannot: it gives up when three steps have not made it PULL_STALL times
    smaller, or after PULL_ITERATIONS. Returns ``(c, r, X)`` on the coarse model, or None (no
    such bend found, or an entry the modes do not reach is past the limit already)."""
    lim = PULL_SHARE * max_steer
    base = np.r_[steer_a, steer_b]
    B = np.vstack([Ba, Bb])
    reach = np.any(B != 0.0, axis=1)
    if np.abs(base[~reach]).max(initial=0.0) >= lim:
        return None

    def augmented(c, r):
        v = base + B @ c
        over = np.abs(v) > lim
        return np.r_[r, np.abs(v[over]) - lim], over, np.sign(v[over])
    ra, over, sg = augmented(c, r)
    X = None
    lam = None
    merits = []
    for _ in range(PULL_ITERATIONS):
        # (entries the penalty holds at the limit sit on it to rounding: 1e-9 rad is within; the
        # first pass is past the limit, so X is an accepted step's by the time this returns)
        if np.abs(r).max() < COARSE_TOL and np.abs(ra[len(r):]).max(initial=0.0) < 1e-9:
            return c, r, X
        merits.append(float(ra @ ra))
        if len(merits) > 3 and merits[-1] > merits[-4] / PULL_STALL:
            return None
        Ja = np.vstack([jacobian(c), sg[:, None] * B[over]])
        A = Ja.T @ Ja
        if lam is None:
            lam = 1e-9 * max(float(np.diag(A).max()), 1e-12)
        for _ in range(10):
            dc = np.linalg.solve(A + lam * np.eye(len(c)), -(Ja.T @ ra))
            r2, X2 = residual(c + dc)
            if np.all(np.isfinite(r2)):
                ra2, over2, sg2 = augmented(c + dc, r2)
                if float(ra2 @ ra2) < merits[-1]:
                    c, r, X, ra, over, sg = c + dc, r2, X2, ra2, over2, sg2
                    lam /= 3.0
                    break
            lam *= 8.0
        else:
            return None
    return None


#: the stretches (m) :func:`aim_onto` tries, in turn
AIM_LENGTHS = (20.0, 60.0)


def aim_onto(x0, steps, steer_a, steer_b, wheelbase, hitches, target, length, iterations=3, tol=1e-9):
    """Steering angles ``steer_a + d``, ``steer_b + d`` (K,) whose train, driven from ``x0`` by
    ``steps`` (:func:`~nhplan.planning.driven.follow_steering`, its fine sub-steps), ends on
    ``target`` (to ``tol``), where it ends within a small miss already: Newton's least-norm
    steps on one hat per metre over the last ``length`` m, on the fine integration itself (no
    coarse model: over a long reversal the coarse one's RK4 error, amplified ~10^6 times, is
    larger than the miss). For a path that misses by the difference between two accurate
    integrations (:meth:`~nhplan.planning.pipeline._Query._aimed`). Returns
    ``(steer_a, steer_b, states (K + 1, 3 + N))`` or None (no step below ``tol``: the end's
    along-track position, which the steering barely moves, or a stretch too short). The steps
    leave out the directions the stretch barely moves the end in (singular values below 1e-10
    of the largest: over 20 m of a straight reversal the end's along-track position, 10^-13 of
    the rest), which the least-norm step would chase with radians of steering."""
    from nhplan.planning.driven import follow_steering, follow_steering_tangent, substeps
    steps = np.asarray(steps, dtype=float)
    sub = substeps(steps)
    arc = np.r_[0.0, np.cumsum(np.abs(steps))]
    lo = max(0.0, arc[-1] - length)
    knots = np.linspace(lo, arc[-1], max(3, int(math.ceil((arc[-1] - lo) / BEND_KNOT)) + 1))
    Ba, Bb = _modes_on_steps(arc, knots, np.eye(len(knots))[1:-1])     # a hat at each interior knot
    c = np.zeros(Ba.shape[1])
    best = None
    for _ in range(iterations):
        pa, pb = steer_a + Ba @ c, steer_b + Bb @ c
        end, J = follow_steering_tangent(x0, steps, pa, pb, Ba, Bb, wheelbase, hitches, sub)
        r = end - target
        r[2:] = wrap_angle(r[2:])
        miss = float(np.abs(r).max())
        if best is not None and miss >= best[0]:
            break                                         # no longer converging
        best = (miss, pa, pb)
        if miss < tol:
            break
        c = c - np.linalg.lstsq(J, r, rcond=1e-10)[0]
    if best is None or best[0] >= tol:
        return None
    _, pa, pb = best
    return pa, pb, follow_steering(x0, steps, pa, pb, wheelbase, hitches)


def aims(x0, steps, pa, pb, vehicle, target, goal, free):
    """The motion of ``steps`` from ``x0``, the steering from ``pa`` to ``pb``, aimed at ``target``
    by :func:`aim_onto` over each stretch of :data:`AIM_LENGTHS` in turn: a generator of the
    :class:`Driven` (its last state ``goal``) of each aim within the vehicle's steering limit that
    ``free`` (a test of configurations (K + 1, m + 1)) passes."""
    for length in AIM_LENGTHS:
        shot = aim_onto(x0, steps, pa, pb, vehicle.wheelbase, np.array(vehicle.hitches, dtype=float), target, length)
        if shot is None or max(np.abs(shot[0]).max(), np.abs(shot[1]).max()) >= vehicle.max_steer:
            continue
        d = _driven(shot[0], shot[1], shot[2].copy(), np.asarray(steps, dtype=float), vehicle.wheelbase, goal)
        if free(d.P):
            yield d


@dataclass
class Driven:
    """A drivable path (:func:`drivable`): configurations ``P`` (K + 1, m + 1) at the steps' ends
    (the state and the steering angle; at a cusp the angle the run ends on), the gear ``G`` and the
    curvature ``C`` of the motion leaving each (K + 1,), and the motion itself: signed ``steps``
    (K,) with the steering linear from ``steer_a`` to ``steer_b`` along each
    (:func:`~nhplan.planning.driven.driven_chain` makes it a path)."""

    P: np.ndarray
    G: np.ndarray
    C: np.ndarray
    steps: np.ndarray
    steer_a: np.ndarray
    steer_b: np.ndarray


def _ramped_runs(S, G, C, wheelbase, ramp):
    """:func:`drivable`'s motion before the bend, run by run: lists of the signed steps between
    the states S (M, m), and the steering angle at each step's start and end, the arctangent of
    the curvature C (M,) averaged over ``ramp`` m (:func:`_run_curvatures`)."""
    s_arc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(S[:, :2], axis=0).T))]
    cut = np.flatnonzero(G[1:-1] != G[:-2]) + 1          # the states where the gear changes
    bounds = [0] + cut.tolist() + [len(S) - 1]
    pas, pbs, steps = [], [], []
    for a, b in zip(bounds[:-1], bounds[1:]):
        if b <= a:
            continue
        ar = s_arc[a:b + 1] - s_arc[a]
        if ar[-1] <= 0:
            continue
        sm = _run_curvatures(ar, C[a:b], ramp)
        knots = np.arctan(wheelbase * np.r_[sm[0], 0.5 * (sm[:-1] + sm[1:]), sm[-1]])
        keep = np.diff(ar) > 0
        pas.append(knots[:-1][keep])
        pbs.append(knots[1:][keep])
        steps.append(np.diff(ar)[keep] * G[a])
    return steps, pas, pbs


def drivable(S, G, C, *, wheelbase, hitches, goal, ramp=1.0, kmax=None, free=None, extend=None) -> Driven | None:
    """A path of states S (M, m), the gear G and curvature C of the motion leaving each (a search's
    primitives, or a Reeds-Shepp car's arcs) made drivable with a continuous steering angle and
    bent onto ``goal`` exactly: a :class:`Driven`, or None.

    The primitives' curvature jumps where they meet, and a steering angle that jumps cannot be
    followed while driving. So within each run (between cusps) the curvature is the moving
    average of the primitives' over ``ramp`` m (:func:`_run_curvatures`: a run starts and ends on
    its primitives' curvature; the wheels turn at rest at a cusp and before driving off), the
    steering angle its arctangent at the states and linear between them, and the vehicle is
    driven again with it from the start: every state is on a motion the vehicle can make, with
    its steering angle. (The average of the curvature, not of the steering angle: through each
    change of curvature it turns the heading as the primitives do, where the average angle,
    ``tan`` being convex, turned it less at every change; on 24 generated corridors the path so
    driven had drifted 0.1-0.8 m from the search's by the end, now 0.02-0.06 m.) Then
    :func:`shoot_onto` bends the last metres onto the goal (the path ends within a tolerance of
    it, and a degree of a trailer's heading is far from small for the steering: it lies in the
    direction the train moves in least); None when that fails, or when ``free`` (a test of
    configurations (K + 1, m + 1)) refuses every bend. ``extend``: a function of the drivable
    path's last state returning the motion ``(steps, pa, pb)`` that follows it (a reversing tail,
    driven closed loop from where the path really ends:
    :func:`~nhplan.planning.reversing.reverse_extension`) or None (then None); the bend spans it."""
    steps, pas, pbs = _ramped_runs(S, G, C, wheelbase, ramp)
    steps_all, pa, pb = np.concatenate(steps), np.concatenate(pas), np.concatenate(pbs)
    last = float(np.abs(steps[-1]).sum())
    if extend is not None:
        from nhplan.planning.driven import follow_steering
        tail = extend(follow_steering(np.asarray(S[0], dtype=float), steps_all, pa, pb, wheelbase, hitches)[-1])
        if tail is None:
            return None
        steps_all, pa, pb = np.r_[steps_all, tail[0]], np.r_[pa, tail[1]], np.r_[pb, tail[2]]
        last = float(np.abs(tail[0]).sum())
    return bend_onto(S[0], steps_all, pa, pb, wheelbase=wheelbase, hitches=hitches, goal=goal, kmax=kmax, free=free,
                     last=last)


def bend_onto(x0, steps, pa, pb, *, wheelbase, hitches, goal, kmax=None, free=None, last=0.0) -> Driven | None:
    """The motion of signed ``steps`` (K,) from ``x0`` (m,), the steering linear from ``pa`` to
    ``pb`` on each, bent onto ``goal`` exactly (:func:`shoot_onto`): a :class:`Driven`, or None
    when no bend converges within the steering limit (``kmax``: the curvature) or ``free`` (a
    test of configurations (K + 1, m + 1)) refuses every one. ``last``: the length of the last
    run (m), which the first bend spans at least."""
    m = len(x0)
    steps_all = np.asarray(steps, dtype=float)
    x0 = np.asarray(x0, dtype=float)[:m].copy()
    target = np.asarray(goal, dtype=float)[:m].copy()
    max_steer = None if kmax is None else math.atan(kmax * wheelbase)
    from nhplan.planning.driven import follow_steering
    X = follow_steering(x0, steps_all, pa, pb, wheelbase, hitches)
    target[2:] += 2 * np.pi * np.round((X[-1, 2] - target[2]) / (2 * np.pi))
    # the bend spans the last run at least (a train aligns its trailers only while it drives), up
    # to BEND_LONGEST m, else shorter stretches: the first whose path ``free`` accepts is kept
    # global modes first (few: quick where they converge), then the local ones over the longest
    # stretch (they converge where the global ones crawl: a long train's last degrees)
    longest = min(max(SHOOT_LENGTH, last), BEND_LONGEST)
    # (the same modes unweighted over the shortest stretch never bent a candidate the weighted
    # ones had not, on 72 generated yards, corridors and docks: not tried)
    tries = [(length, weighted, "sine") for length in sorted({longest, SHOOT_LENGTH, 0.5 * SHOOT_LENGTH}, reverse=True)
             for weighted in ((True, False) if max_steer is not None and length >= SHOOT_LENGTH else (True,))]
    tries += [(longest, True, "hat")] + ([(longest, False, "hat")] if max_steer is not None else [])
    # a bend changes the steering over its stretch only (the last ``length`` m): the states before
    # it are the motion's own, so where those already fail ``free``, every bend over that stretch
    # fails there too, and none is tried (on the generated corridors a motion that strays into a
    # wall 30-50 m before the goal cost 4-8 refused shots a candidate)
    arc = np.r_[0.0, np.cumsum(np.abs(steps_all))]
    P0 = None if free is None else _driven(pa, pb, X.copy(), steps_all, wheelbase, target).P
    blocked = {}
    # a converged bend the fast check refuses on the coarse integration is given up before the
    # fine one's Newton steps (a quarter of the bend's time on the generated corridors, where
    # most converged bends of long trains meet a wall): the fine states differ by RK4's error
    coarse_free = None if free is None else \
        (lambda qa, qb, Xc: bool(free(_driven(qa, qb, Xc.copy(), steps_all, wheelbase, target).P)))

    def fails_before(length):
        if P0 is None:
            return False
        k = int(np.searchsorted(arc, arc[-1] - length, side="right"))     # the states it leaves as they are
        if k not in blocked:
            blocked[k] = k > 1 and not free(P0[:k])
        return blocked[k]
    for length, weighted, modes in tries:
        if fails_before(length):
            continue
        shot = shoot_onto(x0, steps_all, pa, pb, wheelbase, hitches, target, max_steer=max_steer, length=length,
                          weighted=weighted, modes=modes, accept=coarse_free)
        if shot is None:
            continue
        d = _driven(*shot, steps_all, wheelbase, target)
        if free is None or free(d.P):
            return d
    return None


def _driven(pa, pb, X, steps_all, wheelbase, target) -> Driven:
    """The :class:`Driven` of a bent motion."""
    X[-1] = target
    gear = np.r_[np.sign(steps_all), np.sign(steps_all[-1])].astype(np.int64)
    st = np.r_[pa, pb[-1]]
    cusps = np.flatnonzero(gear[1:-1] != gear[:-2]) + 1
    st[cusps] = pb[cusps - 1]                 # a run ends on its own angle
    P = np.concatenate([X, st[:, None]], axis=1)
    return Driven(P, gear, np.tan(np.r_[pa, pb[-1]]) / wheelbase, steps_all, pa, pb)


def runs_from_search(space, result: SearchResult, goal, spacing: float = 0.5) -> list:
    """The search's drivable path as the lift's output: runs of configurations, one gear each
    (split at cusps, where the wheels may turn at rest), about ``spacing`` m apart (every run
    keeps its ends), the last ending on ``goal``."""
    P, G = result.states, result.gear
    cut = np.flatnonzero(G[1:-1] != G[:-2]) + 1
    bounds = [0] + cut.tolist() + [len(P) - 1]
    runs = []
    for j, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        if b <= a:
            continue
        R = P[a:b + 1].copy()
        if a > 0:                                   # a run starts on its own angle
            R[0, -1] = math.atan(result.curvature[a] * space.vehicle.wheelbase)
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(R[:, :2], axis=0).T))]
        keep = np.unique(np.r_[0, np.searchsorted(s, np.arange(spacing, s[-1], spacing)), len(R) - 1])
        runs.append(R[keep])
    runs[-1][-1] = np.asarray(goal, dtype=float)
    return runs


_warm = set()


def warm_up(search: bool = True) -> float:
    """Compile (or load from numba's cache) the kernels a train or car-steer plan needs, once per
    process: the driven runs' integration, the certificate's Chebyshev operators and its Picard
    iteration, and with
    ``search`` one small train search (0.45 s from the cache; a car's plan never needs them).
    Returns the seconds spent."""
    t = time.perf_counter()
    if "driven" not in _warm:
        _warm.add("driven")
        from nhplan.planning.driven import DrivenPiece, follow_steering
        from nhplan.steering.sinusoid import _ops, chebyshev_at
        _ops()
        _ops(DrivenPiece.picard_nodes)
        chebyshev_at([(0.0, 1.0, np.ones((2, 1)))], np.array([0.5]), 1)
        follow_steering(np.zeros(3), np.full(2, 0.25), np.zeros(2), np.zeros(2), 2.7, np.zeros(0))
        from nhplan.steering._picard import warm_up as picard_warm_up
        picard_warm_up()                  # the certificate's integration of the kinematics
    if search and "search" not in _warm:
        _warm.add("search")
        from nhplan.collision import CollisionChecker
        from nhplan.vehicles import Vehicle
        from nhplan.world import World
        v = Vehicle.preset("truck-trailer")
        train_search(CollisionChecker(World((0.0, 0.0, 40.0, 20.0)), v, cell=0.25), v, [12.0, 10.0, 0.0, 0.0],
                     [26.0, 10.0, 0.0, 0.0])
        from nhplan.planning.reversing import STEP, detour_limit, ends_near, reverse_tail
        a, b, h = np.array([12.0, 10.0, 0.0, 0.0]), np.array([26.0, 14.0, math.pi, math.pi]), np.array([5.0])
        reverse_tail(a, b, h, 3.5, 0.5, 1.2, 8.0, 5.0, 5.0, 1.0, 0.8, STEP, 10, 100.0)
        detour_limit(a, b, h)
        ends_near(np.stack([a, b]), b)
        import scipy.optimize  # noqa: F401 - the shooting stage's SLSQP (0.3 s of imports)
    return time.perf_counter() - t
