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
    import time
    stack = [(0.0, 1.0, 0)]
    ends = {}

    def q(u):
        if u not in ends:
            ends[u] = interpolate_polyline(H, [u], reach)[0]
        return ends[u]
    ends[0.0] = np.asarray(H[0], dtype=float)
    ends[1.0] = np.asarray(H[-1], dtype=float)
    out = Approximation()
    while stack:
        u0, u1, depth = stack.pop()
        out.depth = max(out.depth, depth)
        a, b = q(u0), q(u1)
        p = steering.path(a, b)
        out.steers += 1
        S = p.sample(step)[0] if p.length > 0 else a[None, :]
        ok = checker.valid(S, 0.0)
        if ok.all():
            out.pieces.append(p)
            continue
        where = S[int(np.argmin(ok))]
        if depth >= max_depth or out.steers >= max_steers or time.perf_counter() > deadline:
            why = ("the recursion reached depth %d" % depth if depth >= max_depth else
                   "the time budget ran out" if time.perf_counter() > deadline else
                   f"{out.steers} steering calls were made")
            out.message = (f"subdivision stuck near x={where[0]:.2f}, y={where[1]:.2f}, "
                           f"yaw={math.degrees(where[2]):.0f} deg: {why}; the holonomic path passes "
                           f"too close to obstacles there for the steering to follow it")
            out.stuck = where
            out.pieces = []
            out.timeout = time.perf_counter() > deadline
            return out
        um = 0.5 * (u0 + u1)
        stack.append((um, u1, depth + 1))
        stack.append((u0, um, depth + 1))
    out.ok = True
    return out
