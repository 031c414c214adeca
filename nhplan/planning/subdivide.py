"""Step 2: approximate the holonomic path by recursive subdivision (thesis §5.4; Laumond et al. 1994).

Steer between the two ends of a piece of the holonomic path; if the steered
motion collides, split the piece at its midpoint and recurse. With a locally
controllable steering method and a holonomic path at clearance > 0 the
recursion ends at a finite depth (thesis Lemma 5.7, Theorem 5.8); the depth
bound here only stops a path that hugs the obstacles too closely, and the
failure says where.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Approximation:
    """Outcome of :func:`approximate`.

    Attributes
    ----------
    pieces : list of LocalPath
        The feasible path, in order (empty on failure).
    ok : bool
    depth : int
        Deepest recursion level used.
    steers : int
        Steering calls made.
    message : str
        On failure: where the recursion got stuck.
    stuck : ndarray (n,) or None
        The holonomic state where it got stuck.
    """

    pieces: list = field(default_factory=list)
    ok: bool = False
    depth: int = 0
    steers: int = 0
    message: str = ""
    stuck: np.ndarray | None = None
    timeout: bool = False


def approximate(runs, space, steering, checker, start, goal, *, step: float = 0.05, max_depth: int = 18,
                max_steers: int = 20000, deadline: float = math.inf, strict_depth: int = 0,
                driven: bool = False) -> Approximation:
    """Replace the lifted runs (configurations of ``space``, one gear each) by steered pieces, run
    by run so that no local path crosses a cusp.

    Pieces are checked with the fast conservative check (:meth:`space.valid`) at samples ``step``
    m apart; the first of the steering's :meth:`candidates` that passes is kept. Where a run does
    not start as the one before ended: if only the steering angle differs (at a cusp) the wheels
    turn in place, one exact piece; otherwise the first ``bridge`` metres of the run (1.5 x the
    hitches' length, or twice the wheelbase) are replaced
    by one local path from where the vehicle is to the run's state there, which corrects the
    angles while driving. The goal is reached the same way when the last run does not end on it
    exactly (for the car, whose runs are its holonomic path, neither happens).

    ``driven``: the runs are motions the vehicle can make (the train search's), sampled densely:
    a piece is split at the run's vertex nearest its middle, never between vertices (a state
    interpolated between two driven states is off every motion, and the steering between it
    and a driven one must correct that offset in the direction the vehicle moves in least).

    ``strict_depth``: above this recursion depth a piece must also keep its run's gear with no
    cusp (for runs that are driven paths already, such as the train search's: a free piece that
    wiggles is split rather than kept, since the path it replaces needs no manoeuvre).
    """
    def local(a, b, depth=0, gear=0):
        for p in steering.candidates(a, b):
            if depth < strict_depth and gear and not p.empty and (p.cusps or p.first_gear != gear):
                continue
            S = p.sample(step)[0] if not p.empty else a[None, :]
            if np.all(np.isfinite(S)) and space.valid(checker, S, 0.0).all():
                return p
        return None

    out = Approximation()
    for R in _bridged(runs, space, start, goal):
        if len(R) < 2 or np.abs(R[-1] - R[0]).max() < 1e-12:
            continue
        gear = _run_gear(R) if strict_depth else 0
        at = _vertex_at(R) if (driven and len(R) > 2) else space.interpolator(R)
        ap = subdivide(at, lambda a, b, d, g=gear: local(a, b, d, g), R[0], R[-1],
                       max_depth=max_depth,
                       max_steers=max_steers, deadline=deadline,
                       limits="obstacles" if space.steer_column is None else "obstacles or limits")
        out.depth = max(out.depth, ap.depth)
        out.steers += ap.steers
        if not ap.ok:
            ap.steers, ap.depth = out.steers, out.depth
            return ap
        out.pieces += ap.pieces
    out.ok = True
    return out


def _vertex_at(R):
    """``at(u)`` for a run of driven states: the vertex at the fraction ``u`` of its index."""
    last = len(R) - 1
    return lambda u: R[min(last, max(0, int(round(u * last))))]


def _run_gear(R) -> int:
    """The gear a run of configurations is driven in (+1 / -1), by the car's heading against its
    displacements; 0 when it hardly moves."""
    d = np.diff(R[:, :2], axis=0)
    along = float(np.sum(d[:, 0] * np.cos(R[:-1, 2]) + d[:, 1] * np.sin(R[:-1, 2])))
    return 0 if abs(along) < 1e-6 else (1 if along > 0 else -1)


def _bridged(runs, space, start, goal) -> list:
    """The runs to subdivide in turn, joined (see :func:`approximate`): each starts where the one
    before ended, the first at ``start``, the last at ``goal``."""
    v = space.vehicle
    sc = space.steer_column
    # the length of run a bridge replaces: about the trailers' length (the car's wheelbase twice)
    bridge = 1.5 * sum(v.hitches) if v.trailers else 2.0 * v.wheelbase
    g = np.asarray(goal, dtype=float).copy()
    cols = [2] + list(range(3, 3 + len(v.trailers)))
    g[cols] += 2 * np.pi * np.round((runs[-1][-1, 2] - g[2]) / (2 * np.pi))   # the path's turn count

    def cut(R, from_end=False):
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(R[:, :2], axis=0).T))]
        L = min(bridge, 0.5 * s[-1])
        return int(np.searchsorted(s, s[-1] - L)) if from_end else int(np.searchsorted(s, L))

    seq = []
    prev = np.asarray(start, dtype=float)
    for r, R in enumerate(runs):
        R = np.array(R, dtype=float)
        if sc is not None and abs(R[0, sc] - prev[sc]) > 1e-12:
            turned = prev.copy()
            turned[sc] = R[0, sc]
            seq.append(np.array([prev, turned]))
            prev = turned
        if np.abs(R[0] - prev).max() > 1e-9:
            k = max(1, cut(R))
            seq.append(np.array([prev, R[k]]))
            R = R[k:]
            prev = R[0]
        R[0] = prev
        if r == len(runs) - 1 and np.abs(R[-1] - g).max() > 1e-9:
            k = min(len(R) - 2, cut(R, from_end=True))
            if k > 0:
                seq.append(R[:k + 1])
            seq.append(np.array([R[k], g]))
        else:
            seq.append(R)
        prev = seq[-1][-1]
    return seq


def subdivide(at, local, first, last, *, max_depth: int = 18, max_steers: int = 20000,
              deadline: float = math.inf, limits: str = "obstacles") -> Approximation:
    """The recursion itself, for any steering: ``at(u)`` is the holonomic path's state at the
    fraction ``u`` (``first`` at 0, ``last`` at 1), ``local(a, b, depth)`` a free local path from
    ``a`` to ``b`` or None. Midpoint splits, depth first, left to right; a failure says where."""
    import time
    stack = [(0.0, 1.0, 0)]
    ends = {0.0: first, 1.0: last}

    def q(u):
        if u not in ends:
            ends[u] = at(u)
        return ends[u]
    out = Approximation()
    while stack:
        u0, u1, depth = stack.pop()
        out.depth = max(out.depth, depth)
        out.steers += 1
        p = local(q(u0), q(u1), depth)
        if p is not None:
            out.pieces.append(p)
            continue
        if depth >= max_depth or out.steers >= max_steers or time.perf_counter() > deadline:
            where = q(0.5 * (u0 + u1))
            why = ("the recursion reached depth %d" % depth if depth >= max_depth else
                   "the time budget ran out" if time.perf_counter() > deadline else
                   f"{out.steers} steering calls were made")
            out.message = (f"subdivision stuck near x={where[0]:.2f}, y={where[1]:.2f}, "
                           f"yaw={math.degrees(where[2]):.0f} deg: {why}; the holonomic path passes "
                           f"too close to {limits} there for the steering to follow it")
            out.stuck = where
            out.pieces = []
            out.timeout = time.perf_counter() > deadline
            return out
        um = 0.5 * (u0 + u1)
        stack.append((um, u1, depth + 1))
        stack.append((u0, um, depth + 1))
    out.ok = True
    return out
