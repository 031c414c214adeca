"""Everything that touches OMPL (the only module importing ``ompl``).

The rest of nhplan sees plain numpy arrays: :func:`solve` takes a state-space
kind, bounds, a scalar validity function and an optional vectorised motion
check, and returns the path's states as an ``(K, 3)`` array plus a status.

Pitfalls of OMPL 2.0's Python bindings handled here (each found and reproduced with the ``ompl``
wheel from PyPI):
the RNG seed must be set before any OMPL object exists (and only once per
process); validity callbacks must return a real ``bool``; solution paths are
references and are copied out as floats at once; AORRTC is never used on
Dubins (it crashes); anytime planners stop on an iteration count so that a
seed gives the same path, with the time budget as a hard cap; PRM and PRM*,
which grow their roadmap in a second thread, get C++ termination conditions
(a Python one deadlocks them) and so depend on timing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nhplan.errors import NhplanError

#: planner names accepted by ``--planner`` -> (OMPL class name, anytime?)
PLANNERS = {
    "rrtconnect": ("RRTConnect", False),
    "rrt": ("RRT", False),
    "rrtstar": ("RRTstar", True),
    "informedrrtstar": ("InformedRRTstar", True),
    "sorrtstar": ("SORRTstar", True),
    "bitstar": ("BITstar", True),
    "prmstar": ("PRMstar", True),
    "prm": ("PRM", True),
    "fmt": ("FMT", False),
    "kpiece": ("KPIECE1", False),
    "bkpiece": ("BKPIECE1", False),
    "lbkpiece": ("LBKPIECE1", False),
    "aorrtc": ("AORRTC", True),
}

#: planners that assume reversible edges or symmetric distances: unsafe on Dubins
_NOT_FOR_DUBINS = {"aorrtc", "prmstar", "prm", "bkpiece", "lbkpiece", "rrtstar", "informedrrtstar",
                   "sorrtstar"}

#: planners with an internal thread: C++ termination conditions only, time-dependent results
_THREADED = {"prm", "prmstar"}

_seed_used: list[int] = []


def seed_rng(seed: int) -> bool:
    """Seed OMPL's RNG; True when it took effect (only the first call in a process can)."""
    from ompl import util as ou
    if not _seed_used:
        ou.setLogLevel(ou.LOG_NONE)
        ou.RNG.setSeed(int(seed) % 2147483646 + 1)     # OMPL wants a positive seed; keep seeds distinct
        _seed_used.append(int(seed))
        return True
    return _seed_used[0] == int(seed)


def check_planner(name: str, space: str = "se2") -> str:
    key = name.lower().replace("-", "").replace("_", "").replace("*", "star")
    if key not in PLANNERS:
        raise NhplanError(f"unknown planner {name!r}; planners: {', '.join(PLANNERS)}", entry="planner")
    if space == "dubins" and key in _NOT_FOR_DUBINS:
        raise NhplanError(f"planner {name!r} assumes reversible motions or a symmetric distance and is not "
                          f"safe in OMPL's DubinsStateSpace; use rrtconnect, rrt, bitstar or kpiece",
                          entry="planner")
    return key


@dataclass
class OmplOutcome:
    """What came back from OMPL: the states (``(K, 3)``, or None) and why it stopped."""

    states: np.ndarray | None
    status: str            # "solved" | "timeout" | "no-path"
    time: float
    iterations: int
    message: str = ""


def solve(kind: str, bounds, start, goal, is_valid, *, radius: float = 1.0, motion_check=None,
          planner: str = "rrtconnect", time_limit: float = 5.0, iterations: int | None = None,
          seed: int = 0, resolution: float = 0.05, rotation_weight: float | None = None,
          simplify: bool = False, max_iterations: int | None = None) -> OmplOutcome:
    """Plan once with OMPL geometric planning.

    Parameters
    ----------
    kind : {"se2", "reeds-shepp", "dubins", "real"}
        The state space: SE(2) (ignores the rolling constraint), OMPL's Reeds-Shepp or Dubins
        space, or a ``RealVectorStateSpace`` (the articulated vehicles' holonomic coordinates).
    bounds : (xmin, ymin, xmax, ymax), or (low, high) per dimension for ``"real"``
    start, goal : array_like (3,) or (n,)
    is_valid : callable (*coordinates) -> bool
        E.g. ``f(x, y, yaw)``; must return something ``bool()`` takes.
    radius : float
        Turning radius for the Reeds-Shepp and Dubins spaces.
    motion_check : callable (tuple, tuple) -> bool, optional
        Vectorised motion validator; default: OMPL's discrete validator calling
        ``is_valid`` every ``resolution`` metres of the space's distance.
    planner : str
        A key of :data:`PLANNERS`.
    time_limit : float
        Hard cap in seconds.
    iterations : int, optional
        For anytime planners: stop after this many iterations (deterministic);
        default :data:`ANYTIME_ITERATIONS`.
    rotation_weight : float, optional
        SE(2) only: metres per radian in the distance (OMPL's default is 0.5).
    simplify : bool
        Run OMPL's simplifier on the result (the peer's usual post-processing).
    max_iterations : int, optional
        Any planner: give up after this many iterations (``"no-path"``: counted, so a seed decides
        where it stops).
    """
    key = check_planner(planner, kind)
    seed_rng(seed)
    ss, si, read = _setup(kind, bounds, start, goal, is_valid, motion_check, radius, resolution, rotation_weight)
    pl, ok, elapsed, count, timed_out = _run(ss, si, key, time_limit, iterations, max_iterations)
    if ok:
        if simplify:
            ss.simplifySolution(min(1.0, max(0.05, 0.1 * time_limit)))
        out = OmplOutcome(_path_states(ss, read), "solved", elapsed, count)
    else:
        out = _failure(key, elapsed, count, timed_out)
    del ss, si, pl
    return out


def solve_portfolio(kind, bounds, start, goal, is_valid, *, schedule, motion_check=None,
                    time_limit: float = 5.0, seed: int = 0, resolution: float = 0.05,
                    rotation_weight: float | None = None, iterations: float | None = None,
                    before_slice=None, ranges: dict | None = None) -> OmplOutcome:
    """Plan with several OMPL planners in turn, each resuming its own search.

    ``schedule`` is ``((planner, iterations), ...)``: each entry runs that planner (one
    :class:`SimpleSetup` per planner, made on first use and kept) for that many more iterations;
    the last entry's planner runs on until ``time_limit``. An OMPL planner keeps its trees between
    ``solve`` calls, so a slice adds to the search of the planner's earlier slices: nothing is
    lost but the time given to the others. Iterations are counted, so the seed decides (the time
    limit is a hard cap). Non-anytime planners only (their first exact path ends the search).
    Returns the :class:`OmplOutcome` of the planner that found a path (``message`` names it), or
    of the last one. ``iterations``: all the planners' iterations together stop there (counted,
    so the seed decides; status ``"no-path"``). ``before_slice(n)``, if given, is called before
    slice ``n`` runs (the caller may loosen the checks there: what the trees hold must stay valid).
    ``ranges`` ``{planner: range}``: those planners' longest motion in one extension (OMPL's
    ``setRange``, in the space's distance; OMPL's default is a fifth of the space's extent)."""
    from ompl import base as ob
    seed_rng(seed)
    total_cap = math.inf if iterations is None else float(iterations)
    setups = {}
    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)
    total = 0
    for n, (name, cap) in enumerate(schedule):
        key = check_planner(name, kind)
        if PLANNERS[key][1] or key in _THREADED:
            raise ValueError(f"solve_portfolio: {name} is anytime or threaded")
        if key not in setups:
            ss, si, read = _setup(kind, bounds, start, goal, is_valid, motion_check, 1.0, resolution,
                                  rotation_weight)
            pl = _attach_planner(ss, si, key)
            if ranges and key in ranges:
                pl.setRange(float(ranges[key]))
            setups[key] = (ss, si, pl, read)
        ss, si, pl, read = setups[key]
        last = n == len(schedule) - 1
        if total >= total_cap:
            out = OmplOutcome(None, "no-path", time.perf_counter() - t0, total,
                              f"{' / '.join(PLANNERS[k][0] for k in setups)} found no path ({total} iterations)")
            break
        budget = min(math.inf if last or cap is None else float(cap), total_cap - total)
        if before_slice is not None:
            before_slice(n)
        count = [0]

        def stop(count=count, budget=budget):
            count[0] += 1
            return count[0] > budget or time.perf_counter() > deadline

        ss.solve(ob.PlannerTerminationCondition(stop))
        total += count[0]
        if ss.haveExactSolutionPath():
            out = OmplOutcome(_path_states(ss, read), "solved", time.perf_counter() - t0, total, message=key)
            break
        if time.perf_counter() > deadline:
            out = OmplOutcome(None, "timeout", time.perf_counter() - t0, total,
                              f"{' / '.join(PLANNERS[k][0] for k in setups)} found no path in "
                              f"{time.perf_counter() - t0:.2f} s")
            break
    else:
        out = OmplOutcome(None, "no-path", time.perf_counter() - t0, total,
                          f"{' / '.join(PLANNERS[k][0] for k in setups)} found no path ({total} iterations)")
    for k in list(setups):
        ss, si, pl, read = setups.pop(k)
        del ss, si, pl
    return out


def _setup(kind, bounds, start, goal, is_valid, motion_check, radius, resolution, rotation_weight):
    """A :class:`SimpleSetup` in ``kind``'s space with the validity checker, the motion validator
    (when given) and the start and goal: ``(setup, space information, read)``."""
    from ompl import geometric as og
    space, read, write = _space(kind, bounds, radius, rotation_weight)
    ss = og.SimpleSetup(space)

    def valid(s):
        return bool(is_valid(*read(s)))

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(min(0.5, max(1e-5, resolution / space.getMaximumExtent())))
    if motion_check is not None:
        si.setMotionValidator(_MotionValidator(si, motion_check, read))
    a, g = space.allocState(), space.allocState()
    write(a, start)
    write(g, goal)
    ss.setStartAndGoalStates(a, g)
    return ss, si, read


def _space(kind, bounds, radius, rotation_weight):
    """OMPL's state space for ``kind``, and functions reading a state into a tuple of floats and
    writing an array into a state."""
    from ompl import base as ob
    if kind == "real":
        low, high = (np.asarray(v, dtype=float) for v in bounds)
        n = len(low)
        space = ob.RealVectorStateSpace(n)
        b = ob.RealVectorBounds(n)
        for i in range(n):
            b.setLow(i, float(low[i]))
            b.setHigh(i, float(high[i]))
        space.setBounds(b)
        idx = range(n)

        def read(s):
            return tuple(s[i] for i in idx)

        def write(s, q):
            for i in idx:
                s[i] = float(q[i])
        return space, read, write
    if kind == "se2":
        space = ob.SE2StateSpace()
        if rotation_weight is not None:
            space.setSubspaceWeight(1, float(rotation_weight))
    elif kind == "reeds-shepp":
        space = ob.ReedsSheppStateSpace(float(radius))
    elif kind == "dubins":
        space = ob.DubinsStateSpace(float(radius))
    else:  # pragma: no cover - programming error
        raise ValueError(kind)
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    b = ob.RealVectorBounds(2)
    b.setLow(0, xmin)
    b.setLow(1, ymin)
    b.setHigh(0, xmax)
    b.setHigh(1, ymax)
    space.setBounds(b)

    def read(s):
        return s.getX(), s.getY(), s.getYaw()

    def write(s, q):
        s.setXY(float(q[0]), float(q[1]))
        # SO(2) bounds are [-pi, pi): a yaw of exactly pi is "invalid bounds" to OMPL
        s.setYaw((float(q[2]) + math.pi) % (2 * math.pi) - math.pi)
    return space, read, write


#: anytime planners stop after this many iterations unless told otherwise (so that a seed decides)
ANYTIME_ITERATIONS = 4000


def _attach_planner(ss, si, key):
    """Planner ``key`` on ``ss``, minimising path length; returns it (keep it alive until ``ss`` goes)."""
    from ompl import base as ob, geometric as og
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    pl = getattr(og, PLANNERS[key][0])(si)
    if key == "aorrtc":
        pl.setup()   # destroying an AORRTC that was never set up segfaults
    ss.setPlanner(pl)
    return pl


def _path_states(ss, read) -> np.ndarray:
    """The solution path's states, copied out as floats (the path is a reference into ``ss``)."""
    from ompl import geometric as og
    return np.array([read(p) for p in og.PathGeometric(ss.getSolutionPath()).getStates()], dtype=float)


def _run(ss, si, key, time_limit, iterations, max_iterations=None):
    """Set up planner ``key`` on ``ss`` and solve: anytime planners stop after ``iterations``
    (default :data:`ANYTIME_ITERATIONS`), every planner at ``time_limit``. Returns the planner
    (keep it alive until ``ss`` goes), whether an exact path came back, the time, the iterations
    and whether the time ran out."""
    from ompl import base as ob
    pl = _attach_planner(ss, si, key)
    anytime = PLANNERS[key][1]
    cap = float(iterations if iterations is not None else ANYTIME_ITERATIONS) if anytime else math.inf
    if max_iterations is not None:
        cap = min(cap, float(max_iterations))
    count = [0]
    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)

    def stop():
        count[0] += 1
        return count[0] > cap or time.perf_counter() > deadline

    if key in _THREADED:
        # PRM grows its roadmap in a second C++ thread; a Python termination callback
        # would then deadlock (the bindings never release the GIL), so use C++ ones
        ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(float(time_limit)),
                                               ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition()))
        status = ss.solve(ptc)
    else:
        status = ss.solve(ob.PlannerTerminationCondition(stop))
    elapsed = time.perf_counter() - t0
    ok = bool(status) and ss.haveExactSolutionPath()
    return pl, ok, elapsed, count[0], time.perf_counter() > deadline


def _failure(key, elapsed, count, timed_out) -> OmplOutcome:
    return OmplOutcome(None, "timeout" if timed_out else "no-path", elapsed, count,
                       f"{PLANNERS[key][0]} found no path in {elapsed:.2f} s"
                       + ("" if timed_out else f" ({count} iterations)"))


_MV = None


def _MotionValidator(si, check, read):
    """An OMPL motion validator calling ``check(read(s1), read(s2))`` (the class is made once,
    on first use, so that importing this module does not import OMPL)."""
    global _MV
    if _MV is None:
        from ompl import base as ob

        class MV(ob.MotionValidator):
            def __init__(self, si, check, read):
                super().__init__(si)      # do not keep `si` on self (a reference cycle that keeps OMPL objects alive)
                self._check, self._read = check, read

            def checkMotion(self, s1, s2):
                return bool(self._check(self._read(s1), self._read(s2)))
        _MV = MV
    return _MV(si, check, read)
