"""Planning directly in OMPL's Reeds-Shepp or Dubins state space.

nhplan uses it for forward-only (Dubins) vehicles, whose steering is not
locally controllable, and the benchmarks use it as the peer a user would try
first. Each OMPL motion is checked by sampling nhplan's own local path (the
same curve as OMPL's, to 1e-9) every ``step`` metres with the fast check, so
the returned chain passes the exact certification.
"""

from __future__ import annotations

from dataclasses import dataclass

from nhplan.planning import _ompl
from nhplan.planning.chain import PathChain


@dataclass
class DirectPath:
    chain: PathChain | None
    status: str
    time: float
    iterations: int = 0
    message: str = ""
    vertices: int = 0


def local_motion_checker(checker, steering, step: float):
    """``f(a, b) -> bool``: the steered local path a -> b is free at samples ``step`` apart."""
    def check(a, b):
        p = steering.path(a, b)
        if p.length == 0:
            return bool(checker.valid([a], 0.0)[0])
        return bool(checker.valid(p.sample(step)[0], 0.0).all())
    return check


def direct_path(checker, start, goal, steering, *, planner: str = "rrtconnect", time_limit: float = 5.0,
                seed: int = 0, step: float = 0.05, iterations: int | None = None,
                ompl_validator: bool = False, simplify: bool = False) -> DirectPath:
    """Plan in OMPL's space for ``steering`` (``ReedsShepp`` or ``Dubins``).

    ``ompl_validator=True`` keeps OMPL's own discrete motion validator (C++,
    calling the scalar check every ``step`` m), as a user planning in OMPL would.
    """
    kind = "dubins" if steering.name == "dubins" else "reeds-shepp"
    mc = None if ompl_validator else local_motion_checker(checker, steering, step)
    out = _ompl.solve(kind, checker.world.bounds, start, goal, checker.scalar_checker(0.0),
                      radius=steering.radius, motion_check=mc, planner=planner, time_limit=time_limit,
                      iterations=iterations, seed=seed, resolution=step, simplify=simplify)
    if out.states is None:
        return DirectPath(None, out.status, out.time, out.iterations, out.message)
    S = out.states
    S[0], S[-1] = start[:3], goal[:3]
    chain = PathChain([steering.path(a, b) for a, b in zip(S[:-1], S[1:])])
    return DirectPath(chain, "solved", out.time, out.iterations, vertices=len(S))
