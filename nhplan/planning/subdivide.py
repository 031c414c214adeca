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

from nhplan.planning.holonomic import interpolate_polyline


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
    stuck : ndarray (3,) or None
        The holonomic state where it got stuck.
    """

    pieces: list = field(default_factory=list)
    ok: bool = False
    depth: int = 0
    steers: int = 0
    message: str = ""
    stuck: np.ndarray | None = None
    timeout: bool = False


def approximate(H: np.ndarray, steering, checker, *, reach: float, step: float = 0.05,
                max_depth: int = 18, max_steers: int = 20000, deadline: float = math.inf) -> Approximation:
    """Replace the holonomic polyline ``H`` ``(K, 3)`` by steered pieces.

    Pieces are checked with the fast conservative check at samples ``step`` m
    apart. The recursion is depth first, left to right, so pieces come out in
    order.
    """
    def at(u):
        return interpolate_polyline(H, [u], reach)[0]

    def local(a, b):
        p = steering.path(a, b)
        S = p.sample(step)[0] if p.length > 0 else a[None, :]
        return p if checker.valid(S, 0.0).all() else None
    return subdivide(at, local, np.asarray(H[0], dtype=float), np.asarray(H[-1], dtype=float),
                     max_depth=max_depth, max_steers=max_steers, deadline=deadline)


def subdivide(at, local, first, last, *, max_depth: int = 18, max_steers: int = 20000,
              deadline: float = math.inf, limits: str = "obstacles") -> Approximation:
    """The recursion itself, for any steering: ``at(u)`` is the holonomic path's state at the
    fraction ``u`` (``first`` at 0, ``last`` at 1), ``local(a, b)`` a free local path from ``a``
    to ``b`` or None. Midpoint splits, depth first, left to right; a failure says where."""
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
        p = local(q(u0), q(u1))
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
