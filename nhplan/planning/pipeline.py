"""The planner: holonomic path -> subdivision -> shortcuts -> certified path.

:func:`plan` is the library's entry point (``nhplan plan`` calls it).
"""

from __future__ import annotations

import math
import time

import numpy as np

from nhplan.collision import CollisionChecker
from nhplan.errors import NhplanError
from nhplan.planning import _ompl
from nhplan.planning.certify import certify
from nhplan.planning.chain import PathChain, cost
from nhplan.planning.holonomic import body_reach, holonomic_path
from nhplan.planning.optimize import roadmap_shortcut, shortcut, vertex_shortcut
from nhplan.planning.subdivide import approximate
from nhplan.result import PlanResult, PlanStatus
from nhplan.steering import Dubins, ReedsShepp
from nhplan.world import MAX_COORDINATE

#: models the planner handles: Reeds-Shepp or Dubins steering, or sinusoids on the chained form
PLANNABLE = ("car", "dubins", "car-steer", "trailers")

DUBINS_NOTE = ("forward only: Dubins steering is not locally controllable, so subdivision would lose "
               "its completeness guarantee; planned directly in OMPL's DubinsStateSpace instead "
               "(a failure does not prove that no path exists)")


def steering_for(vehicle):
    """The steering method the planner uses for a vehicle."""
    if vehicle.model == "car":
        return ReedsShepp(vehicle.min_turning_radius)
    if vehicle.model == "dubins":
        return Dubins(vehicle.min_turning_radius)
    if vehicle.model in ("car-steer", "trailers"):
        from nhplan.planning.sinusoidal import ChainedSteering, ChainedVehicle
        return ChainedSteering(ChainedVehicle(vehicle))
    raise NhplanError(f"no planner for model {vehicle.model!r}; plannable models: {', '.join(PLANNABLE)}",
                      entry="vehicle")


#: the holonomic path's clearance margin by default: this much (m), or less where the start or
#: goal is closer than MARGIN_SHARE x its clearance (as the fast check sees it) to an obstacle
DEFAULT_MARGIN, MARGIN_SHARE = 0.15, 0.8


def ends_and_margin(world, vehicle, start, goal, checker, margin, stats, limits=None):
    """:func:`check_ends`, then the margin rule: ``(checker, margin, None)``, or
    ``(checker, None, (status, message))`` when the start or goal is refused. Records
    ``invalid_reason``, ``margin`` and ``field_resolution`` in ``stats``."""
    cc, lb, refusal = check_ends(world, vehicle, start, goal, checker, limits)
    if refusal is not None:
        status, message, reason = refusal
        if reason:
            stats["invalid_reason"] = reason
        return cc, None, (status, message)
    m = float(margin) if margin is not None else min(DEFAULT_MARGIN, MARGIN_SHARE * lb)
    stats["margin"] = m
    stats["field_resolution"] = cc.field.h
    return cc, m, None


#: the most points a refined clearance field may have (float64 values + float32 safe copy)
MAX_FIELD_POINTS = 16_000_000


def check_ends(world, vehicle, start, goal, checker=None, limits=None):
    """The collision checker to plan with, the fast check's clearance bound at the ends, and why
    the start or goal is refused (``(status, message, reason)``) or None.

    ``start``, ``goal`` are vehicle states; ``limits(which)`` (``"start"`` or ``"goal"``) may name a
    further limit that end breaks.
    The fast check is conservative by up to ~2 cells, so its field is refined (twice at most)
    when it refuses an end the exact check accepts."""
    cc = checker or CollisionChecker(world, vehicle)
    for which, q, st in (("start", start, PlanStatus.INVALID_START), ("goal", goal, PlanStatus.INVALID_GOAL)):
        if not cc.exact_valid(q)[0]:
            reason = cc.describe_collision(q)
            return cc, 0.0, (st, f"the {which} is in collision: {reason}", reason)
        reason = limits(which) if limits is not None else None
        if reason:
            return cc, 0.0, (st, f"the {which} is invalid: {reason}", reason)
    lb = float(cc.clearance_lb(np.array([start, goal])).min())
    for _ in range(2):
        if lb > 0 or 4 * cc.field.values.size > MAX_FIELD_POINTS:   # a finer field would not fit
            break
        cc = CollisionChecker(world, vehicle, resolution=cc.field.h / 2)
        lb = float(cc.clearance_lb(np.array([start, goal])).min())
    if lb <= 0:
        st = PlanStatus.INVALID_START if cc.clearance_lb(start)[0] <= 0 else PlanStatus.INVALID_GOAL
        return cc, lb, (st, "the start or goal is closer than the collision check's tolerance "
                            f"({cc.field.h:g} m cells on this {max(world.size):g} m map) to an obstacle or the "
                            "bounds", None)
    return cc, lb, None


def plan(world, vehicle, start, goal, *, planner: str = "auto", time_limit: float = 5.0,
         seed: int = 0, resolution: float = 0.05, margin: float | None = None,
         optimize: bool = True, rounds: int = 1500, patience: int = 300, cusp_cost: float = 1.0,
         optimize_time: float = 1.5, restarts: int = 2, max_depth: int = 18, checker: CollisionChecker | None = None,
         query: str = "") -> PlanResult:
    """Plan a certified feasible path from ``start`` to ``goal``.

    Parameters
    ----------
    world : World
    vehicle : Vehicle
        ``car`` models use Reeds-Shepp steering and the decomposition; ``dubins``
        is planned directly in OMPL's Dubins space (no completeness guarantee).
    start, goal : array_like (3,)
        Poses in radians.
    planner : str
        OMPL planner for the global step (``rrtconnect``, ``rrtstar``, ``bitstar``, ...);
        ``"auto"``: RRTConnect in SE(2), RRT in the Dubins space.
    time_limit : float
        Budget (s) for the global step and for the subdivision (each a hard cap).
    seed : int
        Seeds OMPL (once per process: see :func:`nhplan.planning._ompl.seed_rng`) and the shortcuts.
    resolution : float
        Output sample spacing (m) and the spacing at which local paths are checked.
    margin : float, optional
        Clearance (m) of the holonomic path; default ``min(0.15, 0.8 * clearance of start and goal)``
        as seen by the fast check.
    optimize : bool
        Shortcut the path: over the path's vertices, over a small roadmap around it, then
        ``rounds`` random attempts at most, stopping after ``patience`` failures in a row. These
        stop on counted work, so the seed decides the path; ``time_limit`` and
        ``OPTIMIZE_CAP x optimize_time`` s per optimisation are safety caps
        (``stats["time_capped"]`` says when one stopped the work).
    cusp_cost : float
        Metres of length one cusp is worth to the shortcuts.
    restarts : int
        Further holonomic paths, each approximated and optimised; the cheapest
        certified result is kept (local optima differ from path to path).
    max_depth : int
        Subdivision depth bound.

    Returns
    -------
    PlanResult
        ``status`` is ``solved`` only for a path that passed :func:`~nhplan.planning.certify.certify`;
        a start equal to the goal is solved by the zero-length path. No exception escapes but
        :class:`~nhplan.errors.NhplanError` for bad arguments (naming the argument, e.g. ``goal[2]``):
        an internal error is the status ``error`` with the message (and the traceback in
        ``stats["traceback"]``).

    Examples
    --------
    >>> import nhplan
    >>> spec = nhplan.load_map("maps/parking.yaml")                     # doctest: +SKIP
    >>> q = spec.query("park")                                            # doctest: +SKIP
    >>> r = plan(spec.world, spec.default_vehicle(), q.start, q.goal)    # doctest: +SKIP
    >>> r.status, r.metrics["cusps"]                                      # doctest: +SKIP
    (<PlanStatus.SOLVED: 'solved'>, 2)
    """
    start, goal = check_arguments(vehicle, start, goal, time_limit=time_limit, seed=seed, resolution=resolution,
                                  margin=margin, cusp_cost=cusp_cost, restarts=restarts, planner=planner)
    t0 = time.perf_counter()
    try:
        if np.allclose(start, goal, rtol=0.0, atol=SAME_STATE_TOL):
            return _plan_in_place(world, vehicle, start, goal, checker, query, t0)
        return _plan(world, vehicle, start, goal, planner=planner, time_limit=time_limit, seed=seed,
                     resolution=resolution, margin=margin, optimize=optimize, rounds=rounds, patience=patience,
                     cusp_cost=cusp_cost, optimize_time=optimize_time, restarts=restarts, max_depth=max_depth,
                     checker=checker, query=query)
    except NhplanError:
        raise
    except Exception as e:  # noqa: BLE001 - a bug: reported as a status, never a traceback for the user
        import traceback
        text = " ".join(str(e).split())[:300]
        return PlanResult(PlanStatus.ERROR, vehicle, world, start, goal, query=query,
                          message=f"internal error: {type(e).__name__}" + (f": {text}" if text else ""),
                          metrics={"time_s": {"total": time.perf_counter() - t0}},
                          stats={"traceback": traceback.format_exc()})


#: the clock cap of one optimisation, in multiples of ``optimize_time`` (a safety net: the stages
#: stop on counted work first)
OPTIMIZE_CAP = 4.0

#: states closer than this (m or rad, in every coordinate) are the same state: the path is empty
SAME_STATE_TOL = 1e-9


def _in_range(value, name, lo, hi, lo_open=False, integer=False):
    """A finite number in [lo, hi] (or (lo, hi]); else an NhplanError naming the argument."""
    ok_type = isinstance(value, (int, np.integer)) if integer else isinstance(value, (int, float, np.number))
    if isinstance(value, bool) or not ok_type:
        raise NhplanError(f"expected {'an integer' if integer else 'a number'}, got {value!r}", entry=name)
    v = float(value)
    if not math.isfinite(v) or v > hi or v < lo or (lo_open and v == lo):
        raise NhplanError(f"must be {'>' if lo_open else '>='} {lo:g} and <= {hi:g}, got {value!r}", entry=name)
    return value


def check_arguments(vehicle, start, goal, *, time_limit, seed, resolution, margin, cusp_cost, restarts, planner):
    """Validate :func:`plan`'s arguments before any work; returns start and goal as full states
    (yaws wrapped). Errors name the argument (``time_limit``, ``goal[2]``)."""
    _in_range(time_limit, "time_limit", 0.0, 86400.0, lo_open=True)
    _in_range(seed, "seed", 0, 2 ** 31 - 1, integer=True)
    _in_range(resolution, "resolution", 1e-3, 1.0)
    if margin is not None:
        _in_range(margin, "margin", 0.0, 100.0)
    _in_range(cusp_cost, "cusp_cost", 0.0, 1e6)
    _in_range(restarts, "restarts", 0, 1000, integer=True)
    if planner not in (None, "auto") and not isinstance(planner, str):
        raise NhplanError(f"expected a planner name, got {planner!r}", entry="planner")
    out = []
    for which, q in (("start", start), ("goal", goal)):
        try:
            s = np.asarray(q, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise NhplanError(f"expected a state of numbers, got {q!r}", entry=which) from None
        if len(s) not in (3, vehicle.n):
            raise NhplanError(f"expected 3 or {vehicle.n} numbers ({', '.join(vehicle.state_names)}), got {len(s)}",
                              entry=which)
        for i, v in enumerate(s):
            if not math.isfinite(v) or (i < 2 and abs(v) > MAX_COORDINATE):      # world.MAX_COORDINATE
                raise NhplanError(f"expected a finite number{' within +-1e10 m' if i < 2 else ''}, got {v!r}",
                                  entry=f"{which}[{i}]")
        out.append(vehicle.input_state(s))
    return out[0], out[1]


def _plan_in_place(world, vehicle, start, goal, checker, query, t0):
    """Start = goal: the zero-length path, certified like any other (the state valid by the exact
    check and within the vehicle's limits)."""
    from nhplan.export import path_metrics
    times = {"global": 0.0, "approximate": 0.0, "optimize": 0.0, "certify": 0.0}
    stats = {"method": "in-place", "seed": None}
    cc, _, refusal = ends_and_margin(world, vehicle, start, goal, checker, 0.0, stats)
    if refusal is not None:
        status, message = refusal
        times["total"] = time.perf_counter() - t0
        return PlanResult(status, vehicle, world, start, goal, message=message, query=query,
                          metrics={"time_s": times}, stats=stats)
    names = vehicle.state_names
    samples = np.asarray(goal, dtype=float)[None, :len(names)]
    gear, s = np.ones(1, dtype=int), np.zeros(1)
    metrics = path_metrics(samples, gear, s)
    metrics.update(min_clearance=float(cc.clearance(samples[0])), pieces=0)
    stats["certificate"] = {"ok": True, "end_error": 0.0, "problems": []}
    times["first_path"] = times["total"] = time.perf_counter() - t0
    metrics["time_s"] = times
    return PlanResult(PlanStatus.SOLVED, vehicle, world, start, goal, message="the start is the goal",
                      query=query, samples=samples, gear=gear, s=s, metrics=metrics, stats=stats)


def _plan(world, vehicle, start, goal, *, planner: str = "auto", time_limit: float = 5.0,
          seed: int = 0, resolution: float = 0.05, margin: float | None = None,
          optimize: bool = True, rounds: int = 1500, patience: int = 300, cusp_cost: float = 1.0,
          optimize_time: float = 1.5, restarts: int = 2, max_depth: int = 18, checker: CollisionChecker | None = None,
          query: str = "") -> PlanResult:
    """:func:`plan` after its arguments are checked."""
    if vehicle.model in ("car-steer", "trailers"):
        from nhplan.planning.sinusoidal import plan_chained
        return plan_chained(world, vehicle, start, goal, planner=planner, time_limit=time_limit, seed=seed,
                            resolution=resolution, margin=margin, optimize=optimize, cusp_cost=cusp_cost,
                            optimize_time=optimize_time, restarts=restarts, checker=checker, query=query)
    from nhplan.collision import warm_up
    warm = warm_up()      # numba compiles on a fresh install: not part of any time budget
    t_start = time.perf_counter()
    steer = steering_for(vehicle)
    if planner in (None, "auto"):
        # RRTConnect's second tree grows backwards, which a forward-only (asymmetric)
        # space makes slow; one tree with goal bias does much better there
        planner = "rrt" if not steer.locally_controllable else "rrtconnect"
    _ompl.check_planner(planner, "dubins" if vehicle.model == "dubins" else "se2")
    start = np.asarray(start, dtype=float)[:3]
    goal = np.asarray(goal, dtype=float)[:3]
    times = {"global": 0.0, "approximate": 0.0, "optimize": 0.0, "certify": 0.0, "total": 0.0}
    stats = {"planner": planner, "seed": int(seed), "steering": steer.name, "radius": steer.radius,
             "locally_controllable": steer.locally_controllable, "resolution": resolution,
             "method": "decomposition" if steer.locally_controllable else "direct", "warm_up_s": warm}
    base = dict(vehicle=vehicle, world=world, start=start, goal=goal, query=query, stats=stats)

    def finish(status, message="", **kw):
        times["total"] = time.perf_counter() - t_start
        metrics = kw.pop("metrics", {})
        metrics["time_s"] = times
        return PlanResult(status, message=message, metrics=metrics, **base, **kw)

    cc, m, refusal = ends_and_margin(world, vehicle, start, goal, checker, margin, stats)
    if refusal is not None:
        return finish(*refusal)

    deadline = t_start + time_limit
    if steer.locally_controllable:
        hp = holonomic_path(cc, start, goal, margin=m, planner=planner, time_limit=time_limit, seed=seed)
        times["global"] = hp.time
        stats["ompl_iterations"] = hp.iterations
        if hp.states is None:
            return finish(PlanStatus.TIMEOUT if hp.status == "timeout" else PlanStatus.NO_PATH,
                          f"no holonomic path: {hp.message}")
        stats["holonomic_vertices"] = [hp.raw_vertices, len(hp.states)]
        t0 = time.perf_counter()
        ap = approximate(hp.states, steer, cc, reach=body_reach(vehicle), step=resolution,
                         max_depth=max_depth, deadline=max(deadline, t0 + 1.0))
        times["approximate"] = time.perf_counter() - t0
        stats["depth"] = ap.depth
        stats["steering_calls"] = ap.steers
        if not ap.ok:
            stats["stuck"] = None if ap.stuck is None else [float(v) for v in ap.stuck]
            return finish(PlanStatus.TIMEOUT if ap.timeout else PlanStatus.NO_PATH, ap.message,
                          holonomic=hp.states)
        chain = PathChain(ap.pieces)
        holo = hp.states
    else:
        from nhplan.planning.direct import direct_path
        dp = direct_path(cc, start, goal, steer, planner=planner, time_limit=time_limit, seed=seed,
                         step=resolution)
        times["global"] = dp.time
        stats["ompl_iterations"] = dp.iterations
        if dp.chain is None:
            return finish(PlanStatus.TIMEOUT if dp.status == "timeout" else PlanStatus.NO_PATH,
                          f"{dp.message}; {DUBINS_NOTE}")
        chain = dp.chain
        holo = None
    stats["cusps_before"] = chain.cusps
    stats["length_before"] = chain.length
    stats["pieces_before"] = len(chain)

    t0 = time.perf_counter()
    cert = certify(chain, cc, start, goal, radius=steer.radius, step=resolution,
                   forward_only=not steer.reversible)
    times["certify"] += time.perf_counter() - t0
    times["first_path"] = time.perf_counter() - t_start
    first_ok = cert.ok
    if optimize:
        # Each stage stops on counted work (rounds, attempts, patience), so the seed alone decides
        # the result; the clock is only a safety net (--time, and OPTIMIZE_CAP x optimize_time per
        # optimisation), and stats["time_capped"] says when it was the clock that stopped a stage.
        hard = t_start + time_limit

        def optimise(ch, sd):
            t1 = time.perf_counter()
            cap = min(hard, t1 + OPTIMIZE_CAP * optimize_time)
            o, vinfo = vertex_shortcut(ch, steer, cc, step=resolution, cusp_cost=cusp_cost, deadline=cap)
            o, rinfo = roadmap_shortcut(o, steer, cc, seed=sd, step=resolution, cusp_cost=cusp_cost, deadline=cap)
            o, sst = shortcut(o, steer, cc, seed=sd, step=resolution, rounds=rounds, patience=patience,
                              cusp_cost=cusp_cost, deadline=cap)
            if time.perf_counter() > cap:
                stats["time_capped"] = True
            return o, {"vertex": vinfo, "roadmap": rinfo,
                       "random": {"attempts": sst.attempts, "accepted": sst.accepted, "stopped": sst.stopped}}

        t0 = time.perf_counter()
        opt, info = optimise(chain, seed)
        stats["optimization"] = info
        best_cost = cost(opt.length, opt.cusps, cusp_cost)
        tries = [round(best_cost, 3)]
        # restarts: other holonomic paths lead to other local optima; keep the cheapest
        for k in range(1, restarts + 1 if steer.locally_controllable else 1):
            left = hard - time.perf_counter()
            if left <= 0:
                stats["restarts_skipped"] = restarts - k + 1
                stats["time_capped"] = True
                break
            hk = holonomic_path(cc, start, goal, margin=m, planner=planner, time_limit=left, seed=seed + k)
            if hk.states is None:
                continue
            ak = approximate(hk.states, steer, cc, reach=body_reach(vehicle), step=resolution,
                             max_depth=max_depth, deadline=hard)
            if not ak.ok:
                continue
            ok_, _ = optimise(PathChain(ak.pieces), seed + k)
            c = cost(ok_.length, ok_.cusps, cusp_cost)
            tries.append(round(c, 3))
            if c < best_cost - 1e-9:
                ck = certify(ok_, cc, start, goal, radius=steer.radius, step=resolution,
                             forward_only=not steer.reversible)
                if ck.ok:
                    opt, best_cost, holo = ok_, c, hk.states
        stats["restart_costs"] = tries
        times["optimize"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        cert2 = certify(opt, cc, start, goal, radius=steer.radius, step=resolution,
                        forward_only=not steer.reversible)
        times["certify"] += time.perf_counter() - t0
        if cert2.ok or not first_ok:
            chain, cert = opt, cert2
        else:   # keep the certified first path; say why the optimised one was refused
            stats["optimized_rejected"] = list(cert2.problems)
    stats["certificate"] = {"ok": cert.ok, "end_error": cert.end_error, "max_lateral": cert.max_lateral,
                            "continuous": cert.continuous, "problems": list(cert.problems)}
    if not cert.ok:
        return finish(PlanStatus.NO_PATH, "the path failed certification: " + "; ".join(cert.problems),
                      holonomic=holo)
    from nhplan.export import path_metrics
    metrics = path_metrics(cert.samples, cert.gear, cert.s)
    metrics["min_clearance"] = cert.min_clearance
    metrics["pieces"] = len(chain)
    return finish(PlanStatus.SOLVED, "" if steer.locally_controllable else DUBINS_NOTE,
                  samples=cert.samples, gear=cert.gear, s=cert.s, chain=chain, holonomic=holo, metrics=metrics)
