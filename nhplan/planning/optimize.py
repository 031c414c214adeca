"""Step 3: shorten a feasible path by shortcuts with the same steering method.

Two configurations on the path are joined by the steering method; when the new
local path is collision-free and cheaper (length plus ``cusp_cost`` per cusp),
it replaces the stretch between them. This removes the useless manoeuvres the
subdivision leaves behind. Seeded numpy randomness, so a seed gives one result.

:func:`optimize` runs the stages a steering allows: for curves (pieces cut anywhere, a
distance) :func:`vertex_shortcut`, :func:`roadmap_shortcut` and :func:`shortcut`; for the
chained-form steering :func:`shortcut_ends` (joins between piece ends only).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nhplan.planning.chain import PathChain


#: the roadmap's sampler draws from its own stream (seed + a prime), apart from the random shortcuts'
ROADMAP_SEED_OFFSET = 7919


def optimize(chain: PathChain, steering, space, checker, *, seed: int = 0, step: float = 0.05,
             cusp_cost: float = 1.0, rounds: int = 1500, patience: int = 300, deadline: float = math.inf):
    """Every optimisation stage ``steering`` allows, in turn (see the module docstring).

    Returns the chain and a dict of what each stage did."""
    if not steering.splittable:
        return shortcut_ends(chain, steering, space, checker, step=step, cusp_cost=cusp_cost, seed=seed,
                             deadline=deadline)
    o, vinfo = vertex_shortcut(chain, steering, checker, step=step, cusp_cost=cusp_cost, deadline=deadline)
    o, rinfo = roadmap_shortcut(o, steering, checker, seed=seed, step=step, cusp_cost=cusp_cost, deadline=deadline)
    o, sst = shortcut(o, steering, checker, seed=seed, step=step, rounds=rounds, patience=patience,
                      cusp_cost=cusp_cost, deadline=deadline)
    return o, {"vertex": vinfo, "roadmap": rinfo,
               "random": {"attempts": sst.attempts, "accepted": sst.accepted, "stopped": sst.stopped}}


def shortcut_ends(chain: PathChain, steering, space, checker, *, step, cusp_cost, seed, rounds: int = 60,
                  patience: int = 20, deadline: float = math.inf):
    """Random shortcuts between the path's vertices (piece ends), each pair tried once, kept when
    one of the steering's candidates is valid and lowers length + cusp_cost x cusps.
    Deterministic for a seed (numpy's generator)."""
    rng = np.random.default_rng(seed)
    pieces = list(chain.pieces)
    fails = attempts = accepted = 0
    cur = PathChain(pieces).cost(cusp_cost)
    tried = set()
    while attempts < rounds and fails < patience and time.perf_counter() < deadline and len(pieces) > 1:
        attempts += 1
        pairs = [(i, j) for i in range(len(pieces)) for j in range(i + 2, len(pieces) + 1)
                 if (id(pieces[i]), id(pieces[j - 1])) not in tried]
        if not pairs:
            break
        i, j = pairs[int(rng.integers(len(pairs)))]
        tried.add((id(pieces[i]), id(pieces[j - 1])))
        best = None
        for p in steering.candidates(pieces[i].q0, pieces[j - 1].q1):
            trial = pieces[:i] + [p] + pieces[j:]
            c = PathChain(trial).cost(cusp_cost)
            if c < cur - 1e-9 and space.valid(checker, p.sample(step)[0]).all():
                best = (trial, c)
                break
        if best is None:
            fails += 1
            continue
        pieces, cur = best
        accepted += 1
        fails = 0
    return PathChain(pieces), {"attempts": attempts, "accepted": accepted}


@dataclass
class ShortcutStats:
    attempts: int = 0
    accepted: int = 0
    length_before: float = 0.0
    length_after: float = 0.0
    cusps_before: int = 0
    cusps_after: int = 0
    stopped: str = ""


def shortcut(chain: PathChain, steering, checker, *, seed: int = 0, step: float = 0.05,
             rounds: int = 1500, patience: int = 300, cusp_cost: float = 1.0,
             local_span: float | None = None, deadline: float = math.inf) -> tuple[PathChain, ShortcutStats]:
    """Random shortcuts until ``patience`` attempts in a row fail, ``rounds`` are spent or time is up.

    A third of the attempts join two cusps a few cusps apart (or a cusp and an
    end), a third two uniformly random points of the path, and the rest points
    at most ``local_span`` apart (default 6 turning radii), which succeed more
    often among obstacles.
    """
    rng = np.random.default_rng(seed)
    span = float(local_span or 6.0 * getattr(steering, "radius", 1.0))
    st = ShortcutStats(length_before=chain.length, cusps_before=chain.cusps)
    best = chain.cost(cusp_cost)
    fails = 0
    while True:
        if st.attempts >= rounds:
            st.stopped = f"{rounds} attempts"
            break
        if fails >= patience:
            st.stopped = f"{patience} attempts in a row without improvement"
            break
        if time.perf_counter() > deadline:
            st.stopped = "time budget"
            break
        st.attempts += 1
        L = chain.length
        if L <= 0 or len(chain) == 0:
            break
        u = rng.random()
        cusp_s = chain.cusp_positions() if u < 0.35 else ()
        if len(cusp_s):
            # join two cusps (or a cusp and an end) a few cusps apart: removes manoeuvres
            c = np.concatenate([[0.0], cusp_s, [L]])
            i = int(rng.integers(0, len(c) - 1))
            j = min(len(c) - 1, i + 1 + int(rng.integers(0, 3)))
            s0, s1 = c[i], c[j]
        elif u < 0.65:
            s0, s1 = np.sort(rng.uniform(0.0, L, 2))
        else:
            s0 = rng.uniform(0.0, L)
            s1 = min(L, s0 + rng.uniform(0.0, span))
        # snap near the ends so the start and goal themselves can be joined
        if s0 < 0.02 * L:
            s0 = 0.0
        if s1 > 0.98 * L:
            s1 = L
        if s1 - s0 < 1e-6:
            fails += 1
            continue
        a, b = chain.state(s0), chain.state(s1)
        p = steering.path(a, b)
        if p.length >= s1 - s0 - 1e-9 and p.cusps >= chain.cusps_between(s0, s1):
            fails += 1
            continue
        cand = chain.replace(s0, s1, p)
        c = cand.cost(cusp_cost)
        if c >= best - 1e-9:
            fails += 1
            continue
        S = p.sample(step)[0]
        if not checker.valid(S, 0.0).all():
            fails += 1
            continue
        chain, best = cand, c
        st.accepted += 1
        fails = 0
    st.length_after, st.cusps_after = chain.length, chain.cusps
    return chain, st


def vertex_shortcut(chain: PathChain, steering, checker, *, step: float = 0.05, vertices: int = 80,
                    cusp_cost: float = 1.0, rounds: int = 4, deadline: float = math.inf):
    """The cheapest path through configurations of the path, joined by the steering method.

    ``vertices`` configurations are taken on the path (cusps first, then evenly
    spaced); every pair ``i < j`` whose steering distance is below the length of
    the path between them is a candidate edge (the steering method's local path),
    checked for collisions in batches. The cheapest path over (vertex, gear) -
    gear, because a cusp at a vertex costs ``cusp_cost`` - is found by dynamic
    programming on this DAG. The stretches of the original path between
    consecutive vertices are always edges, so the result is never worse.
    Repeated for ``rounds`` on fresh vertices while it improves.

    Returns
    -------
    chain : PathChain
    info : dict
        ``rounds``, ``edges_checked``, ``edges_free``.
    """
    return _improve(chain, lambda ch, info: _vertex_round(ch, steering, checker, step, vertices, cusp_cost,
                                                            info, deadline), rounds, cusp_cost, deadline)


def _improve(chain, one_round, rounds, cusp_cost, deadline):
    """Repeat ``one_round(chain, info) -> chain`` while it lowers the cost (and time remains)."""
    info = {"rounds": 0, "edges_checked": 0, "edges_free": 0}
    c_old = chain.cost(cusp_cost)
    for _ in range(rounds):
        if time.perf_counter() > deadline or chain.length <= 0:
            break
        new = one_round(chain, info)
        info["rounds"] += 1
        c_new = new.cost(cusp_cost)
        if c_new < c_old - 1e-9:
            chain, c_old = new, c_new
        else:
            break
    return chain, info


def _vertex_round(chain, steering, checker, step, nv, cusp_cost, info, deadline):
    s, Q = _path_vertices(chain, nv)
    n = len(s)
    # the original path between consecutive vertices: cost, first and last gear
    subs, edges = [], {}
    for k in range(n - 1):
        sub = PathChain(chain.subchain(s[k], s[k + 1]))
        g = sub.gears()
        subs.append(sub)
        edges[(k, k + 1)] = (sub.length + cusp_cost * sub.cusps, g[0] if g else 1, g[-1] if g else 1, None)
    # candidate edges: the steering's length below the path's own length between the vertices
    I, J = np.triu_indices(n, 2)
    d = steering.distance(Q[I], Q[J])
    keep = d < (s[J] - s[I]) - 1e-6
    pairs = list(zip(I[keep].tolist(), J[keep].tolist()))
    batch, samples = [], []
    for idx, (i, j) in enumerate(pairs):
        p = steering.path(Q[i], Q[j])
        if len(p.lengths):
            batch.append((i, j, p))
            samples.append(p.sample(step)[0])
        if len(batch) >= 256 or (idx == len(pairs) - 1 and batch):
            ok = checker.valid(np.concatenate(samples), 0.0)
            ends = np.cumsum([len(x) for x in samples])
            starts = np.r_[0, ends[:-1]]
            info["edges_checked"] += len(batch)
            for (bi, bj, bp), a, b in zip(batch, starts, ends):
                if ok[a:b].all():
                    info["edges_free"] += 1
                    edges[(bi, bj)] = (bp.length + cusp_cost * bp.cusps, bp.first_gear, bp.last_gear, bp)
            batch, samples = [], []
            if time.perf_counter() > deadline:
                break
    seq = _dp(n, edges, cusp_cost)
    pieces = []
    for i, j in seq:
        p = edges[(i, j)][3]
        pieces += subs[i].pieces if p is None else [p]
    return PathChain(pieces)


def _dp(n, edges, cusp_cost):
    """Cheapest path 0 -> n-1 over (vertex, incoming gear) in the DAG of ``edges``."""
    INF = math.inf
    into = {}
    for (i, j), e in edges.items():
        into.setdefault(j, []).append((i, e[0], e[1], e[2]))
    best = [[INF, INF] for _ in range(n)]     # [arrived reversing, arrived forward]
    back = [[None, None] for _ in range(n)]
    for j in range(1, n):
        bj, kj = best[j], back[j]
        for i, c, g0, g1 in into.get(j, ()):
            go = 1 if g1 > 0 else 0
            if i == 0:
                cands = ((c, 0),)
            else:
                bi = best[i]
                cands = ((bi[0] + c + (cusp_cost if g0 > 0 else 0.0), 0),
                         (bi[1] + c + (cusp_cost if g0 < 0 else 0.0), 1))
            for v, gi in cands:
                if v < bj[go] - 1e-12:
                    bj[go] = v
                    kj[go] = (i, gi)
    j = n - 1
    g = 0 if best[j][0] < best[j][1] else 1
    seq = []
    while j > 0:
        i, gi = back[j][g]
        seq.append((i, j))
        j, g = i, gi
    return seq[::-1]


def roadmap_shortcut(chain: PathChain, steering, checker, *, seed: int = 0, step: float = 0.05,
                     vertices: int = 60, samples: int = 160, neighbours: int = 12, spread: float | None = None,
                     cusp_cost: float = 1.0, rounds: int = 3, deadline: float = math.inf):
    """Escape the path's local minimum with a small roadmap around it.

    Vertices are configurations of the path (cusps first, then evenly spaced) and
    ``samples`` collision-free configurations drawn near it (Gaussian offsets of
    ``spread`` m, default two turning radii, any heading); edges join every
    vertex to its ``neighbours`` nearest by the steering distance, are local
    paths of the steering method, and are checked for collisions in batches.
    Dijkstra over (vertex, gear) - a cusp at a vertex costs ``cusp_cost`` - finds
    the cheapest route; the path's own stretches between its vertices are edges
    too, so the result is never worse. Repeated around the new path for
    ``rounds`` while it improves. This is what finds a three-point turn where the
    holonomic path turned on the spot.
    """
    rng = np.random.default_rng(seed + ROADMAP_SEED_OFFSET)
    spread = float(spread or 2.0 * getattr(steering, "radius", 1.0))
    return _improve(chain, lambda ch, info: _roadmap_round(ch, steering, checker, rng, step, vertices, samples,
                                                             neighbours, spread, cusp_cost, info, deadline),
                    rounds, cusp_cost, deadline)


def _path_vertices(chain, nv):
    L = chain.length
    cusp_s = chain.cusp_positions()
    if len(cusp_s) > nv // 2:
        cusp_s = cusp_s[np.linspace(0, len(cusp_s) - 1, nv // 2).round().astype(int)]
    s = np.unique(np.round(np.concatenate([[0.0, L], cusp_s, np.linspace(0.0, L, max(2, nv - len(cusp_s)))]), 9))
    Q = np.array([chain.state(v) for v in s])
    Q[0], Q[-1] = chain.pieces[0].q0, chain.pieces[-1].q1
    return s, Q


def _roadmap_round(chain, steering, checker, rng, step, nv, ns, k, spread, cusp_cost, info, deadline):
    import heapq
    s, P = _path_vertices(chain, nv)
    n_path = len(s)
    # collision-free configurations near the path
    S_path = chain.sample(max(step, chain.length / 400))[0]
    extra = []
    for _ in range(8):
        if sum(len(e) for e in extra) >= ns:
            break
        base = S_path[rng.integers(0, len(S_path), 4 * ns)]
        # headings near the path's own (short detours), near its opposite (to drive a
        # reversing stretch forwards, or back), or anything
        u = rng.random(len(base))
        yaw = np.where(u < 0.4, base[:, 2] + rng.normal(0, 0.4, len(base)),
                       np.where(u < 0.7, base[:, 2] + math.pi + rng.normal(0, 0.4, len(base)),
                                rng.uniform(-math.pi, math.pi, len(base))))
        cand = np.column_stack([base[:, 0] + rng.normal(0, spread, len(base)),
                                base[:, 1] + rng.normal(0, spread, len(base)), yaw])
        extra.append(cand[checker.valid(cand, 0.0)])
    X = np.concatenate(extra)[:ns] if extra else np.zeros((0, 3))
    V = np.concatenate([P, X])
    n = len(V)
    # k nearest by the steering distance (both directions for non-reversible steering)
    I, J = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    I, J = I.ravel(), J.ravel()
    off = I != J
    I, J = I[off], J[off]
    D = np.full((n, n), np.inf)
    D[I, J] = steering.distance(V[I], V[J])
    sym = steering.reversible
    Dk = np.minimum(D, D.T) if sym else D
    edges = {}   # (i, j) -> (cost, first gear, last gear, path or None)
    for a in range(n_path - 1):
        sub = PathChain(chain.subchain(s[a], s[a + 1]))
        g = sub.gears()
        edges[(a, a + 1)] = (sub.length + cusp_cost * sub.cusps, g[0] if g else 1, g[-1] if g else 1,
                             sub.pieces)
    want = set()
    for i in range(n):
        for j in np.argsort(Dk[i])[:k].tolist():
            if i == j or not math.isfinite(Dk[i, j]):
                continue
            want.add((min(i, j), max(i, j)) if sym else (i, j))
    want = sorted(want)
    batch, smp = [], []
    for idx, (i, j) in enumerate(want):
        p = steering.path(V[i], V[j])
        if len(p.lengths):
            batch.append((i, j, p))
            smp.append(p.sample(step)[0])
        if batch and (len(batch) >= 256 or idx == len(want) - 1):
            ok = checker.valid(np.concatenate(smp), 0.0)
            ends = np.cumsum([len(x) for x in smp])
            info["edges_checked"] += len(batch)
            for (bi, bj, bp), a, b in zip(batch, np.r_[0, ends[:-1]], ends):
                if not ok[a:b].all():
                    continue
                info["edges_free"] += 1
                c = bp.length + cusp_cost * bp.cusps
                if (bi, bj) not in edges or edges[(bi, bj)][0] > c:
                    edges[(bi, bj)] = (c, bp.first_gear, bp.last_gear, [bp])
                if sym:
                    rp = bp.reversed()
                    if (bj, bi) not in edges or edges[(bj, bi)][0] > c:
                        edges[(bj, bi)] = (c, rp.first_gear, rp.last_gear, [rp])
            batch, smp = [], []
            if time.perf_counter() > deadline:
                return chain
    out = {}
    for (i, j), e in edges.items():
        out.setdefault(i, []).append((j, e))
    # Dijkstra over (vertex, gear of arrival); gear 0 = at the start, no motion yet
    goal = n_path - 1
    dist = {(0, 0): 0.0}
    prev = {}
    heap = [(0.0, 0, 0)]
    end = None
    while heap:
        d, v, g = heapq.heappop(heap)
        if d > dist.get((v, g), math.inf):
            continue
        if v == goal:
            end = (v, g)
            break
        for j, (c, g0, g1, _) in out.get(v, ()):
            nd = d + c + (cusp_cost if g and g != g0 else 0.0)
            key = (j, g1)
            if nd < dist.get(key, math.inf) - 1e-12:
                dist[key] = nd
                prev[key] = (v, g)
                heapq.heappush(heap, (nd, j, g1))
    if end is None:
        return chain
    seq, key = [], end
    while key in prev:
        pv = prev[key]
        seq.append((pv[0], key[0]))
        key = pv
    pieces = []
    for i, j in reversed(seq):
        pieces += edges[(i, j)][3]
    return PathChain(pieces)
