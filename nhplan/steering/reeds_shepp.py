"""Reeds-Shepp curves: shortest paths of a car that drives forwards and backwards
with a bounded turning radius (Reeds & Shepp 1990). Exact, all 48 words.

Locally controllable: as b -> a the whole curve stays in a ball around a that
shrinks to zero (a sideways step of delta costs about sqrt(delta)), so it has the
topological property the subdivision planner needs (docs/design.md, "The method").
"""

from __future__ import annotations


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

    _length_one = staticmethod(rs_length)
    _length_many = staticmethod(rs_distance)

    def _solve(self, q0, q1):
        code, seg = rs_path(q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], self.radius)
        return _unpack(code, seg, self.radius)
