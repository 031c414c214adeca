"""Step 1: a holonomic path for the vehicle's footprint (rolling constraints ignored).

OMPL plans in the configuration space's coordinates (:mod:`nhplan.planning.space`: SE(2) for the
car, the scaled real vector space for articulated vehicles) with nhplan's fast conservative
collision check at a clearance ``margin`` > 0, so the path lies in the *open* free space (the
hypothesis of thesis Lemma 5.7 that makes subdivision terminate); when the straight motion from
the start to the goal is free, that is the path and OMPL is not called. Motions are straight lines in
those coordinates (the yaw along the shorter arc in SE(2)), checked by one vectorised call per
motion at spacing ``step`` of the farthest body point. The path is then shortened by
deterministic random shortcuts (seeded numpy, not OMPL's simplifier, whose generator cannot be
reseeded within a process).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from nhplan.planning import _ompl
from nhplan.planning.space import configuration_space

#: random shortcut attempts on OMPL's path, and failures in a row that end them early
SHORTCUT_ROUNDS, SHORTCUT_PATIENCE = 200, 40

#: planner ``"auto"`` in SE(2): RRTConnect and BKPIECE1 in turn (:func:`~nhplan.planning._ompl.solve_portfolio`:
#: each resumes its own search), ``(planner, more iterations)``, RRTConnect to the end of the time
#: last. Counted, so the seed decides. BKPIECE1's slices take about as long as RRTConnect's (an
#: iteration costs it ~3x more). Measured (2026-12-17): RRTConnect solves every bundled and TPCAP
#: query but two within 3,500 iterations (~20 ms), 3-5x faster there than BKPIECE1; in TPCAP
#: cases 8 and 9 (narrow passages) it takes 22,000-39,000 iterations median, up to 129,000.
#: Holonomic path time, median / max over 12 seeds (`python benchmarks/bench_holonomic.py`), RRTConnect
#: alone -> this: TPCAP 8 0.21 / 0.61 -> 0.05 / 0.48 s, TPCAP 9 0.37 / 0.82 -> 0.12 / 0.36 s,
#: clutter1 0.04 / 0.06 -> 0.01 / 0.07 s, clutter4 (a maze RRTConnect needs ~200,000 iterations
#: for) 2.10 / 3.31 -> 1.75 / 4.27 s, the garage 0.25 / 0.91 -> 0.37 / 0.52 s: the BKPIECE1 slices
#: are what a query BKPIECE1 cannot solve pays (these with OMPL's default RRTConnect range, before
#: RRTCONNECT_RANGE below)
PORTFOLIO = (("rrtconnect", 5000), ("bkpiece", 1500), ("rrtconnect", 10000), ("bkpiece", 3000),
             ("rrtconnect", 20000), ("bkpiece", 6000), ("rrtconnect", 40000), ("bkpiece", 10000),
             ("rrtconnect", None))

#: the clearance margin of each :data:`PORTFOLIO` slice, as a share of the query's: where the
#: first 45,500 iterations find nothing, the passage may be narrower than the margin, so it
#: shrinks (to 1/3, then 1/10: 0.05 and 0.015 m of the default 0.15 m). What the trees hold
#: stays valid, since free at a margin is free at any smaller one. Measured (held-out clutter6, a
#: random 40 m square of 50 boxes and discs): at 0.15 m neither planner found a path in 60 s,
#: and a 0.2 m / 5 deg grid of the fast check splits start and goal into different components;
#: at 0.05 m RRTConnect alone needed 82,000 iterations (1.5 s), at 0.02 m 149,000
PORTFOLIO_MARGINS = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1 / 3, 1 / 3, 0.1)

#: the portfolio's RRTConnect extends its trees by at most this share of the vehicle's length per
#: step (OMPL's default, a fifth of the space's extent, is 11 m on a 40 m map and grows with the
#: map). Measured (2026-12-22, the holonomic stage alone, 4 seeds, 44 car queries: the bundled,
#: TPCAP 1-10, the held-out and 20 fresh clutter scenes): the sum of the median times 5.98 s with
#: OMPL's default, 2.38 / 2.24 / 2.59 / 3.79 / 4.62 s at 1 / 1.5 / 2 / 3 / 5 m; at 1.5 m the 24
#: clutter scenes a median 3x fewer iterations (a fresh scene 16,392 -> 1,574, up to 20x; three easy
#: ones a few more), in the open a few more (TPCAP 10: 370 -> 462)
RRTCONNECT_RANGE: float | None = 1 / 3          # None: OMPL's default


@dataclass
class HolonomicPath:
    """Outcome of :func:`holonomic_path`.

    Attributes
    ----------
    states : ndarray (K, d) or None
        Vertices in the space's OMPL coordinates (SE(2): poses), first and last exactly the
        start and goal.
    status : str
        ``"solved"``, ``"timeout"`` or ``"no-path"``.
    time : float
    raw_vertices : int
        Vertices of OMPL's path before shortcutting.
    iterations : int
    message : str
    motion : callable or None
        The motion check ``f(a, b) -> bool`` the path was planned with (the lift reuses it).
    planner : str
        The OMPL planner whose path it is (``""``: the straight motion, no planner).
    margin : float
        The clearance margin the path was planned at (the portfolio shrinks it in its later
        slices: :data:`PORTFOLIO_MARGINS`); ``motion`` checks at it.
    """

    states: np.ndarray | None
    status: str
    time: float
    raw_vertices: int = 0
    iterations: int = 0
    message: str = ""
    motion: Callable | None = None
    planner: str = ""
    margin: float | None = None


def holonomic_path(checker, start, goal, *, margin: float, space=None, planner: str = "rrtconnect",
                   time_limit: float = 5.0, seed: int = 0, step: float | None = None,
                   iterations: int | None = None, shortcut_rounds: int = SHORTCUT_ROUNDS,
                   direct: bool = True) -> HolonomicPath:
    """Plan an obstacle-avoiding path for the vehicle's footprint in ``space``.

    Parameters
    ----------
    checker : CollisionChecker
    start, goal : array_like (n,)
        Configurations of ``space``.
    margin : float
        Clearance (m) the fast check demands along the path.
    space : SE2Space or ArticulatedSpace, optional
        Default: :func:`~nhplan.planning.space.configuration_space` of the checker's vehicle.
    planner : str
        A key of :data:`~nhplan.planning._ompl.PLANNERS`, or ``"auto"``: in SE(2) the
        :data:`PORTFOLIO` (RRTConnect and BKPIECE1 in turn, for growing numbers of iterations:
        BKPIECE1 finds narrow passages faster), else RRTConnect.
    step : float, optional
        Motion checking spacing of the farthest body point; default the field's cell.
    shortcut_rounds : int
        Random shortcut attempts on the result (0 keeps OMPL's path).
    direct : bool
        Take the straight motion from start to goal when it is free, without OMPL (restarts pass
        False: they are there for other paths).

    Returns
    -------
    HolonomicPath
    """
    space = space or configuration_space(checker.vehicle, checker.world.bounds)
    step = float(step or checker.field.h)
    is_valid, motion = space.validity(checker, margin, step)
    h0, h1 = space.to_h(start)[0], space.to_h(goal)[0]
    t0 = time.perf_counter()
    if direct and motion(h0, h1):       # the straight motion is free: no search needed (any map size)
        return HolonomicPath(np.array([h0, h1]), "solved", time.perf_counter() - t0, 2, 0, motion=motion,
                             margin=margin)
    rw = getattr(space, "rotation_weight", None)
    if planner == "auto" and space.kind == "se2":
        # the slices' margins (PORTFOLIO_MARGINS): the checks OMPL calls look up the current one
        checks = {1.0: (is_valid, motion, margin)}
        current = [checks[1.0]]                 # (is_valid, motion, margin) of the running slice

        def at_slice(n):
            f = PORTFOLIO_MARGINS[min(n, len(PORTFOLIO_MARGINS) - 1)]
            if f not in checks:
                checks[f] = (*space.validity(checker, f * margin, step), f * margin)
            current[0] = checks[f]
        out = _ompl.solve_portfolio(space.kind, space.bounds, h0, h1, lambda *q: current[0][0](*q),
                                    schedule=PORTFOLIO, motion_check=lambda a, b: current[0][1](a, b),
                                    time_limit=time_limit, seed=seed, resolution=step, rotation_weight=rw,
                                    iterations=iterations, before_slice=at_slice,
                                    ranges=None if RRTCONNECT_RANGE is None else
                                    {"rrtconnect": RRTCONNECT_RANGE * _length(checker.vehicle)})
        _, motion, margin = current[0]
        name = out.message
    else:
        name = "rrtconnect" if planner == "auto" else planner
        out = _ompl.solve(space.kind, space.bounds, h0, h1, is_valid, motion_check=motion, planner=name,
                          time_limit=time_limit, iterations=iterations, seed=seed, resolution=step,
                          rotation_weight=rw)
    if out.states is None:
        return HolonomicPath(None, out.status, out.time, 0, out.iterations, out.message, motion, margin=margin)
    H = out.states.copy()
    H[0], H[-1] = h0, h1
    raw = len(H)
    if shortcut_rounds:
        H = shortcut_polyline(H, motion, np.random.default_rng(seed), shortcut_rounds)
    return HolonomicPath(H, "solved", out.time, raw, out.iterations, motion=motion, planner=name, margin=margin)


def _length(vehicle) -> float:
    """The vehicle's longest body (m)."""
    return max(float(b.length or 2.0 * (b.radius or 0.0)) for b in vehicle.bodies)


def shortcut_polyline(S: np.ndarray, check, rng, rounds: int, patience: int = SHORTCUT_PATIENCE) -> np.ndarray:
    """Random shortcuts between vertices of a polyline (OMPL's reduceVertices idea): a pair
    ``i < j - 1`` drawn at random is joined straight when ``check`` passes."""
    S = [np.asarray(s, dtype=float) for s in S]
    fails = 0
    for _ in range(rounds):
        if len(S) < 3 or fails > patience:
            break
        i, j = sorted(rng.choice(len(S), 2, replace=False))
        if j - i < 2:
            fails += 1
            continue
        if check(S[i], S[j]):
            S = S[:i + 1] + S[j:]
            fails = 0
        else:
            fails += 1
    return np.array(S)
