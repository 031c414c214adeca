"""Reeds-Shepp curves: shortest paths of a car that drives forwards and backwards
with a bounded turning radius (Reeds & Shepp 1990). Exact, all 48 words.

Locally controllable: as b -> a the whole curve stays in a ball around a that
shrinks to zero (a sideways step of delta costs about sqrt(delta)), so it has the
topological property the subdivision planner needs (DESIGN.md).
"""

from __future__ import annotations

import numpy as np

from nhplan.steering._kernels import rs_distance, rs_length, rs_path
from nhplan.steering.base import Steering, _unpack


class ReedsShepp(Steering):
    """Reeds-Shepp steering with turning radius ``radius`` (m).

    Examples
    --------
    >>> rs = ReedsShepp(1.0)
    >>> p = rs.path([0, 0, 0], [0, 1, 0])         # a 1 m sideways step
    >>> p.cusps >= 1, round(p.length, 6) == round(rs.distance([0, 0, 0], [0, 1, 0]), 6)
    (True, True)
    """

    name = "reeds-shepp"
    locally_controllable = True
    reversible = True

    def distance(self, q0, q1):
        """Length (m) of the shortest path; ``(3,)`` -> float, ``(N, 3)`` -> ``(N,)`` (broadcasting)."""
        if len(q0) == len(q1) == 3 and np.ndim(q0[0]) == 0 and np.ndim(q1[0]) == 0:
            return rs_length(float(q0[0]), float(q0[1]), float(q0[2]),
                            float(q1[0]), float(q1[1]), float(q1[2]), self.radius)
        a = np.asarray(q0, dtype=float)
        b = np.asarray(q1, dtype=float)
        scalar = a.ndim == 1 and b.ndim == 1
        a2, b2 = np.broadcast_arrays(np.atleast_2d(a[..., :3]), np.atleast_2d(b[..., :3]))
        out = rs_distance(np.ascontiguousarray(a2), np.ascontiguousarray(b2), self.radius)
        return float(out[0]) if scalar else out

    def _solve(self, q0, q1):
        code, seg = rs_path(q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], self.radius)
        return _unpack(code, seg, self.radius)
