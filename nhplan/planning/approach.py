"""Parking-grade manoeuvres at a tight start or goal: trees of maximal arcs
(:func:`manoeuvre_tree`), the fewest-gear-changes way out of a slot with centimetres to spare
(:func:`escape_manoeuvre`), and the way in by three curves (:func:`slot_manoeuvre`).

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


# ---------------------------------------------------------------------------------------------
# Out of a slot with the fewest gear changes

#: an end whose exact clearance is below this (m), and whose first path has more than
#: ESCAPE_CUSPS cusps, gets an escape search (:func:`escape_manoeuvre`)
ESCAPE_CLEARANCE = 0.3
ESCAPE_CUSPS = 8


def _advance_many(P, c, d, r):
    """:func:`~nhplan.steering._kernels.advance` for rows ``P`` (n, 3), one code and signed length."""
    x, y, th = P[:, 0], P[:, 1], P[:, 2]
    if c == 2:
        return np.column_stack([x + d * np.cos(th), y + d * np.sin(th), th])
    if c == 1:
        phi = d / r
        return np.column_stack([x + r * (np.sin(th + phi) - np.sin(th)), y - r * (np.cos(th + phi) - np.cos(th)),
                                th + phi])
    phi = -d / r
    return np.column_stack([x - r * (np.sin(th + phi) - np.sin(th)), y + r * (np.cos(th + phi) - np.cos(th)),
                            th + phi])


class Escape:
    """The manoeuvre :func:`escape_manoeuvre` found: ``pieces`` (local paths, one per run of one
    curvature and gear) from the root to ``end``, a configuration in open space; ``cusps`` gear
    changes; ``expanded`` states looked at."""

    def __init__(self, pieces, end, cusps, expanded):
        self.pieces, self.end, self.cusps, self.expanded = pieces, end, cusps, expanded


def escape_manoeuvre(root, steering, checker, *, open_clearance: float = ESCAPE_CLEARANCE, step: float = 0.03,
                     cell: float = 0.01, yaw_cell: float = math.radians(0.5), fine_cell: float = 0.005,
                     margin: float = 0.005, overshoot: float = 0.015, max_cusps: int = 40, max_states: int = 400_000,
                     reach: float = 6.0, deadline: float | None = None) -> Escape | None:
    """The manoeuvre out of a tight place with the fewest gear changes: from ``root``, breadth first
    by gear changes, every configuration one run of a gear reaches (a flood fill over short arcs of
    full lock left, straight and full lock right, ``step`` m each, one node per ``cell`` m x
    ``yaw_cell`` rad cell, a cell taken by the first run that reaches it), until a configuration
    whose clearance is at least ``open_clearance`` (open space, where the rest of a plan is easy).

    Where the planner's fast check cannot tell in a slot with centimetres to spare, the search
    uses its own, on a field of ``fine_cell`` m over ``reach`` m around the root (free by it means
    free by at least ``margin`` m: the check is conservative). Reversing the result gives the
    driver's way in: the parking manoeuvre a goal-side search finds (TPCAP's tight slots), not the
    subdivision's cusp every few centimetres. None when no such configuration is within
    ``max_cusps`` gear changes, ``max_states`` states or the ``deadline``.
    """
    import time as _time
    import shapely
    from nhplan.collision import CollisionChecker
    from nhplan.steering.base import CODE_KIND, LocalPath
    from nhplan.world import World
    r = float(steering.radius)
    root = np.asarray(root, dtype=float)[:3].copy()
    w = checker.world
    x0, y0, x1, y1 = w.bounds
    B = (max(x0, root[0] - reach), max(y0, root[1] - reach), min(x1, root[0] + reach), min(y1, root[1] + reach))
    box = shapely.box(*B)
    polys = [g for g in (p.intersection(box) for p in w.polygons if p.intersects(box)) if g.area > 0]
    circles = [c for c in w.circles if abs(c[0] - root[0]) < reach + c[2] and abs(c[1] - root[1]) < reach + c[2]]
    local = World(B, polys, circles)
    fine = CollisionChecker(local, checker.vehicle, cell=fine_cell, overshoot=overshoot)
    if not fine.valid(root[None], margin)[0]:
        return None
    # between two poses free by ``margin`` no point of the body strays further than half the
    # farthest point's motion, sqrt(1 + (rho / r)^2) x the arc (the certificate proves the rest)
    rho = max(float(np.hypot(*b.corners(np.zeros(3)).T).max()) if b.radius is None else b.radius
              for b in checker.vehicle.bodies)
    sub = max(1, int(math.ceil(math.hypot(1.0, rho / r) * step / (2.0 * max(margin, 1e-3)))))
    nyaw = int(round(2 * math.pi / yaw_cell))

    def free(Q):               # the planner's check first: what it passes is free; the rest, finely
        ok = checker.valid(Q, margin)
        if not ok.all():
            ok[~ok] = fine.valid(Q[~ok], margin)
        return ok

    def keys(Q):
        ix = np.floor(Q[:, 0] / cell).astype(np.int64)
        iy = np.floor(Q[:, 1] / cell).astype(np.int64)
        it = np.floor(np.remainder(Q[:, 2], 2 * math.pi) / yaw_cell).astype(np.int64) % nyaw
        return (ix * 1_000_003 + iy) * 4099 + it

    # every state: pose, parent, code, gear
    poses, parent, code, gear = root[None], [np.array([-1])], [np.array([0])], [np.array([0])]
    n = 1
    seen = {1: set(), -1: set()}
    k0 = int(keys(root[None])[0])
    seen[1].add(k0)
    seen[-1].add(k0)
    starts = {1: np.array([0]), -1: np.array([0])}      # the states a run of each gear starts from
    found = None
    expanded = 0
    for cusps in range(max_cusps + 1):
        ended = {}
        for g in (1, -1):
            idx = starts[g]
            reached = [idx]
            fr_idx = idx
            while len(fr_idx) and found is None:
                Pf = poses[fr_idx]
                vis = seen[g]
                new_P, new_par, new_code = [], [], []
                for c in (1, 2, 3):
                    Q = _advance_many(Pf, c, g * step, r)
                    # an arc ending in a cell this gear has taken adds nothing, free or not: most
                    # arcs do (a level re-expands every state of the last), so they are not checked
                    ok = np.array([k not in vis for k in keys(Q).tolist()], dtype=bool)
                    live = np.flatnonzero(ok)
                    for j in (sub, *range(1, sub)):           # the arc's end first: most misses
                        if not len(live):
                            break
                        live = live[free(_advance_many(Pf[live], c, g * step * j / sub, r))]
                    ok[:] = False
                    ok[live] = True
                    new_P.append(Q[ok])
                    new_par.append(fr_idx[ok])
                    new_code.append(np.full(int(ok.sum()), c))
                Q = np.concatenate(new_P)
                par = np.concatenate(new_par)
                cc_ = np.concatenate(new_code)
                kk = keys(Q)
                keep = []
                for i, key in enumerate(kk.tolist()):
                    if key not in vis:
                        vis.add(key)
                        keep.append(i)
                keep = np.array(keep, dtype=np.int64)
                Q, par, cc_ = Q[keep], par[keep], cc_[keep]
                expanded += len(Q)
                ids = np.arange(n, n + len(Q))
                poses = np.concatenate([poses, Q])
                parent.append(par)
                code.append(cc_)
                gear.append(np.full(len(Q), g))
                n += len(Q)
                if len(Q):
                    lb = checker.clearance_lb(Q)
                    hit = np.flatnonzero(lb >= open_clearance)
                    if len(hit):
                        found = int(ids[hit[0]])
                        break
                fr_idx = ids
                reached.append(ids)
                if n > max_states or (deadline is not None and _time.perf_counter() > deadline):
                    return None
            ended[g] = np.concatenate(reached)
            if found is not None:
                break
        if found is not None:
            break
        # a run of one gear ends where the next, of the other gear, starts
        starts = {1: ended[-1], -1: ended[1]}
    if found is None:
        return None
    par_all, code_all, gear_all = np.concatenate(parent), np.concatenate(code), np.concatenate(gear)
    chainv = []
    i = found
    while i > 0:
        chainv.append(i)
        i = int(par_all[i])
    chainv.reverse()
    # merge the steps into runs of one code and gear, driven exactly from the root
    pieces = []
    q = root.copy()
    j = 0
    while j < len(chainv):
        c, g = int(code_all[chainv[j]]), int(gear_all[chainv[j]])
        m = 1
        while j + m < len(chainv) and int(code_all[chainv[j + m]]) == c and int(gear_all[chainv[j + m]]) == g:
            m += 1
        L = g * m * step
        end = np.array(_advance_many(q[None], c, L, r)[0])
        pieces.append(LocalPath(q.copy(), end, r, (CODE_KIND[c],), np.array([L]), steering.name))
        q = end
        j += m
    gears = [p.first_gear for p in pieces]
    cusp_count = sum(a != b for a, b in zip(gears, gears[1:]))
    return Escape(pieces, q, cusp_count, expanded)


# ---------------------------------------------------------------------------------------------
# Into a slot in three curves

#: an end closer than TIGHT_CLEARANCE whose optimised path has more than this many cusps gets a
#: slot manoeuvre (:func:`slot_manoeuvre`)
SLOT_CUSPS = 2
#: the lattices of :func:`slot_manoeuvre`, in the tight end's frame and in turning radii r:
#: half-spans (along, across) and spacings (m) of the poses beside the end (M) and of the
#: poses where the manoeuvre begins (P); their headings (deg) relative to the end's
SLOT_NEAR, SLOT_NEAR_STEP, SLOT_NEAR_YAW = (0.5, 0.15), 0.1, (30.0, 3.0)
SLOT_FAR, SLOT_FAR_STEP, SLOT_FAR_YAW = (2.5, 1.25), 0.5, (45.0, 7.5)
#: the poses M kept (cheapest to the end first), and the poses P tried for each (nearest first)
SLOT_MAX_NEAR, SLOT_NEIGHBOURS = 200, 40


def _lattice(end, half, step, yaw):
    """Poses on a grid through ``end`` in its frame: ``half`` = (along, across) half-spans (m), ``step``
    (m), headings within +-``yaw[0]`` of the end's every ``yaw[1]`` (rad); (n, 3)."""
    def centred(h, d):                   # through 0: the end's own axis and heading are on it
        k = np.arange(1, int(h / d + 1e-9) + 1) * d
        return np.concatenate([-k[::-1], [0.0], k])
    a, b, t = centred(half[0], step), centred(half[1], step), centred(yaw[0], yaw[1])
    A, B, T = (g.ravel() for g in np.meshgrid(a, b, t, indexing="ij"))
    c, s = math.cos(end[2]), math.sin(end[2])
    return np.column_stack([end[0] + c * A - s * B, end[1] + s * A + c * B, end[2] + T])


def slot_manoeuvre(end, other, steering, checker, *, cusp_cost: float = 1.0, step: float = 0.05):
    """The cheapest way from ``other`` into ``end`` (a tight slot) by three shortest curves of
    ``steering`` (Reeds-Shepp), through a pose ``P`` where the manoeuvre begins and a pose ``M``
    beside the end: other -> P -> M -> end, or other -> M -> end.

    A parallel park is two curves and a short straight: forwards to beside the slot, an S-curve
    back into it, forwards to the end. The subdivision's path and the shortcuts between its
    points rarely find that shape, and a tree of maximal arcs (:func:`manoeuvre_tree`) cannot
    bend its S in the middle. Here ``M`` ranges over a fine lattice in the end's frame (every
    0.1 m within half a turning radius along it, 3 deg), ``P`` over a coarse one around it (every
    0.5 m within 2.5 radii, 7.5 deg, both ways round); the curves are solved, measured and
    checked in compiled batches (:class:`~nhplan.planning._edges.EdgeBatch`, the fast check): the
    ``SLOT_MAX_NEAR`` cheapest free ``M -> end``, the ``P`` free from ``other``, and each ``M``
    with its ``SLOT_NEIGHBOURS`` nearest ``P``. Cost: length + ``cusp_cost`` x cusps, including
    those at ``P`` and ``M``. Returns the local paths ``[other -> (P ->) M -> end]`` or None.

    Examples
    --------
    A slot 7.8 m long between two parked cars, the car driving past it:

    >>> import numpy as np, shapely
    >>> from nhplan.collision import CollisionChecker
    >>> from nhplan.steering import ReedsShepp
    >>> from nhplan.vehicles import Vehicle
    >>> from nhplan.world import World
    >>> car = Vehicle.preset("car")
    >>> cars = [shapely.box(x - 2.25, 1.2, x + 2.25, 3.0) for x in (4.0, 16.3)]
    >>> cc = CollisionChecker(World((0, 0, 30, 12), cars), car)
    >>> p = slot_manoeuvre(np.array([9.6, 2.1, 0.0]), np.array([2.0, 6.0, 0.0]), ReedsShepp(car.min_turning_radius), cc)
    >>> sum(q.cusps for q in p) + sum(a.last_gear != b.first_gear for a, b in zip(p, p[1:])) <= 2
    True
    """
    from nhplan.planning._edges import REEDS_SHEPP, EdgeBatch, nearest_among
    end = np.asarray(end, dtype=float)[:3]
    other = np.asarray(other, dtype=float)[:3]
    r = float(steering.radius)
    rad = math.radians
    # M: beside the end, with a free curve to it
    M = _lattice(end, (SLOT_NEAR[0] * r, SLOT_NEAR[1] * r), SLOT_NEAR_STEP, (rad(SLOT_NEAR_YAW[0]), rad(SLOT_NEAR_YAW[1])))
    M = M[checker.valid(M, 0.0)]
    if not len(M):
        return None
    V = np.concatenate([end[None], M])
    e = EdgeBatch(steering, checker, V, np.arange(1, len(V)), np.zeros(len(M), dtype=np.int64), step)
    cM = np.where(e.free, e.length + cusp_cost * e.cusps, np.inf)
    keep = np.argsort(cM, kind="stable")[:SLOT_MAX_NEAR]
    keep = keep[np.isfinite(cM[keep])]
    if not len(keep):
        return None
    M, cM, gM = M[keep], cM[keep], e.first_gear[keep]
    # P: around it, both ways round, with a free curve from the other end; and M itself
    P = _lattice(end, (SLOT_FAR[0] * r, SLOT_FAR[1] * r), SLOT_FAR_STEP, (rad(SLOT_FAR_YAW[0]), rad(SLOT_FAR_YAW[1])))
    P = np.concatenate([P, P + [0.0, 0.0, math.pi]])
    P = P[checker.valid(P, 0.0)]
    V = np.concatenate([other[None], P, M])
    nP = len(P)
    e = EdgeBatch(steering, checker, V, np.zeros(nP + len(M), dtype=np.int64), np.arange(1, len(V)), step)
    cO = np.where(e.free, e.length + cusp_cost * e.cusps, np.inf)
    gO = e.last_gear
    # other -> M -> end
    two = cO[nP:] + cM + cusp_cost * (gO[nP:] != gM)
    best, via = float(np.min(two)), (None, int(np.argmin(two)))
    ok = np.flatnonzero(np.isfinite(cO[:nP]))
    if len(ok):
        near = nearest_among(np.ascontiguousarray(M), np.ascontiguousarray(P[ok]), SLOT_NEIGHBOURS, REEDS_SHEPP, r, False)
        I = np.repeat(np.arange(len(M)), near.shape[1])
        J = near.ravel()
        I, J = I[J >= 0], ok[J[J >= 0]]
        e = EdgeBatch(steering, checker, np.concatenate([P, M]), J, nP + I, step)
        three = (cO[J] + e.length + cusp_cost * (e.cusps + (gO[J] != e.first_gear) + (e.last_gear != gM[I]))
                 + cM[I])
        three[~e.free] = np.inf
        if len(three) and float(np.min(three)) < best:
            k = int(np.argmin(three))
            best, via = float(three[k]), (int(J[k]), int(I[k]))
    if not math.isfinite(best):
        return None
    p, m = via
    poses = [other] + ([P[p]] if p is not None else []) + [M[m], end]
    pieces = [steering.path(a, b) for a, b in zip(poses, poses[1:])]
    return [p for p in pieces if p.length > 0] or None
