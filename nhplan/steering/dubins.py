"""Dubins curves: shortest forward-only paths with a bounded turning radius.

**Not locally controllable**: a sideways step of any size needs a loop of about
2 pi r, so the subdivision planner loses its completeness guarantee with Dubins
steering; nhplan says so rather than pretend.

The distance is asymmetric (OMPL's ``DubinsStateSpace`` default): d(a, b) != d(b, a).
"""

from __future__ import annotations

import numpy as np

from nhplan.steering._kernels import DUBINS_TYPES, dubins_distance, dubins_length, dubins_solve, dubins_word
from nhplan.steering.base import Steering, _unpack

WORDS = ("LSL", "RSR", "RSL", "LSR", "RLR", "LRL")


class Dubins(Steering):
    """Dubins steering with turning radius ``radius`` (m).

    Examples
    --------
    >>> Dubins(1.0).path([0, 0, 0], [4, 0, 0]).word
    'S+'
    """

    name = "dubins"
    locally_controllable = False
    reversible = False

    _length_one = staticmethod(dubins_length)
    _length_many = staticmethod(dubins_distance)

    def _solve(self, q0, q1):
        seg = np.zeros(3)
        typ, L = dubins_solve(q0[0], q0[1], q0[2], q1[0], q1[1], q1[2], self.radius, seg)
        return _unpack(DUBINS_TYPES[typ], seg, self.radius)

    @staticmethod
    def word_lengths(word: str, d: float, alpha: float, beta: float):
        """(t, p, q) of one word in the normalised frame (start (0, 0, alpha), goal (d, 0, beta),
        unit radius), or None when the word is infeasible."""
        ok, t, p, q = dubins_word(WORDS.index(word), d, alpha, beta)
        return (t, p, q) if ok else None
