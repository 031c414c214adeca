"""The planner: one pipeline for every vehicle (docs/design.md, "The stages").

:func:`plan` is the library's entry point (``nhplan plan`` calls it)::

    validate -> holonomic path -> lift -> subdivide -> certify (the first path)
             -> optimize -> certify -> result

Each stage is a module that serves every vehicle through the configuration space
(:mod:`~nhplan.planning.space`) and the steering's local path interface
(:mod:`~nhplan.steering.base`): :mod:`~nhplan.planning.holonomic`, :mod:`~nhplan.planning.lift`
(the only vehicle-specific stage), :mod:`~nhplan.planning.subdivide`,
:mod:`~nhplan.planning.optimize`, :mod:`~nhplan.planning.certify`. Forward-only cars (Dubins),
whose steering is not locally controllable, replace the first three stages by planning in
OMPL's Dubins space (:mod:`~nhplan.planning.direct`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from dataclasses import dataclass, replace

from nhplan.collision import CollisionChecker
from nhplan.errors import NhplanError
from nhplan.geometry import wrap_angle
from nhplan.planning import _ompl
from nhplan.planning.certify import certify
from nhplan.planning.chain import PathChain
from nhplan.planning.holonomic import holonomic_path
from nhplan.planning.lift import lift, reeds_shepp_runs
from nhplan.planning.optimize import Work
from nhplan.planning.optimize import optimize as optimize_chain
from nhplan.planning.space import configuration_space
from nhplan.planning.subdivide import approximate
from nhplan.result import PlanResult, PlanStatus
from nhplan.steering import Dubins, ReedsShepp
from nhplan.world import MAX_COORDINATE

#: a certified path within this share of a proven lower bound on the cost is final (no
#: optimisation, no restarts)
LOWER_BOUND_TOLERANCE = 1e-3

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
        from nhplan.steering.vehicle import ChainedSteering
        return ChainedSteering(vehicle)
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
        cc = CollisionChecker(world, vehicle, cell=cc.field.h / 2)
        lb = float(cc.clearance_lb(np.array([start, goal])).min())
    if lb <= 0:
        st = PlanStatus.INVALID_START if cc.clearance_lb(start)[0] <= 0 else PlanStatus.INVALID_GOAL
        return cc, lb, (st, "the start or goal is closer than the collision check's tolerance "
                            f"({cc.field.h:g} m cells on this {max(world.size):g} m map) to an obstacle or the "
                            "bounds", None)
    return cc, lb, None


def plan(world, vehicle, start, goal, *, planner: str = "auto", time_limit: float = 5.0,
         seed: int = 0, resolution: float = 0.05, margin: float | None = None,
         optimize: bool = True, rounds: int = 1500, patience: int = 300, cusp_cost: float | None = None,
         optimize_time: float = 1.5, restarts: int = 2, max_depth: int | None = None,
         checker: CollisionChecker | None = None, query: str = "") -> PlanResult:
    """Plan a certified feasible path from ``start`` to ``goal``.

    Parameters
    ----------
    world : World
    vehicle : Vehicle
        ``car`` models use Reeds-Shepp steering, ``car-steer`` and ``trailers`` sinusoids on
        their chained form, both through the decomposition; ``dubins`` is planned directly in
        OMPL's Dubins space (no completeness guarantee).
    start, goal : array_like (3,) or (n,)
        Poses or states in radians (trailers aligned, steering straight where not given).
    planner : str
        OMPL planner for the holonomic path (``rrtconnect``, ``rrtstar``, ``bitstar``, ...);
        ``"auto"``: RRTConnect, RRT in the Dubins space.
    time_limit : float
        Budget (s) for the whole query; a hard cap on every stage.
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
    cusp_cost : float, optional
        Metres of length one cusp is worth to the shortcuts; default 1 m,
        :data:`CAR_STEER_CUSP_COST` for ``car-steer`` (each cusp is a stop to turn the wheels at
        rest) and :data:`TRAILER_CUSP_COST` for trailers (a driver with a trailer avoids a cusp
        more).
    restarts : int
        Further holonomic paths, each approximated and optimised; the cheapest
        certified result is kept (local optima differ from path to path).
    max_depth : int, optional
        Subdivision depth bound; default the vehicle's :class:`Budget` (18 for the car, 14 for
        articulated vehicles).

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
    if cusp_cost is None:
        cusp_cost = {"trailers": TRAILER_CUSP_COST, "car-steer": CAR_STEER_CUSP_COST}.get(vehicle.model,
                                                                                          DEFAULT_CUSP_COST)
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


#: metres of length a cusp costs by default, for car-steer and for trailers
DEFAULT_CUSP_COST, CAR_STEER_CUSP_COST, TRAILER_CUSP_COST = 1.0, 3.0, 10.0

#: a restart's trailer path is shortened by single shooting (planning/shooting.py) only when it is
#: at most this much longer than the best path so far (else its local optimum is seldom better:
#: on the open field the restarts' 70 m paths shoot to 60 m, the first's 44 m to 42 m)
SHOOT_WITHIN = 1.25
#: the clock cap of one optimisation, in multiples of ``optimize_time`` (a safety net: the stages
#: stop on counted work first)
OPTIMIZE_CAP = 4.0


@dataclass(frozen=True)
class Budget:
    """How :func:`plan` shares its time and work between attempts and stages.

    Attributes
    ----------
    max_depth : int
        Subdivision depth bound (thesis Lemma 5.7 makes the depth finite; the bound only stops a
        holonomic path that hugs the obstacles).
    max_steers : int
        Steering calls one subdivision may make.
    extra_attempts : int
        Holonomic paths tried beyond ``restarts`` while none has given a certified path.
    first_share : float
        While nothing has succeeded, the share of the time left that one attempt's subdivision
        may use, so that a stuck attempt leaves time for another holonomic path.
    min_subdivision : float
        Seconds a subdivision may always use of the time left, whatever its share (a subdivision
        cut short wastes the attempt); never past the time limit.
    min_attempt : float
        Seconds that must be left to start a further attempt.
    min_restart_steers : int
        Steering calls a restart's subdivision may always make (else :data:`RESTART_FACTOR` x the
        first path's).
    """

    max_depth: int
    max_steers: int
    extra_attempts: int
    first_share: float
    min_subdivision: float = 1.0
    min_attempt: float = 0.3
    min_restart_steers: int = 2000


#: the car's pipeline is quick and its subdivision rarely stuck: one attempt takes what it needs
CAR_BUDGET = Budget(max_depth=18, max_steers=20000, extra_attempts=0, first_share=1.0)
#: articulated vehicles: a sinusoid costs ~100 x a Reeds-Shepp curve, and a holonomic path whose
#: lift is poor is better replaced than subdivided deeply
ARTICULATED_BUDGET = Budget(max_depth=14, max_steers=6000, extra_attempts=4, first_share=0.35,
                            min_restart_steers=300)
#: holonomic paths a restart may draw to find one in a homotopy class not yet optimised, and the
#: seed stride between them
HOMOTOPY_TRIES, HOMOTOPY_SEED = 4, 1009
#: all of those together may take this many times the OMPL iterations of the first attempt's
#: holonomic path, each at least the minimum (about 0.05 s of RRTConnect on this VM)
HOMOTOPY_ITERATION_FACTOR, HOMOTOPY_MIN_ITERATIONS = 2, 3000
#: ... and where none is new, a restart optimises the best path again while it costs more than
#: (1 + ROOM) x the lower bound: the lower bound says there is room (a path with manoeuvres, where
#: the local optima of one class differ by whole manoeuvres)
ROOM = 0.5
#: a car's restart after the first runs only while the one before lowered the best cost by more
#: than this share. Measured on the bundled maps and TPCAP 1-10 (4 seeds, every restart run, 2026-12-17):
#: a second restart gained at most 0.35 % over the best of the attempts before it, while it took
#: 13 % of the suite's median plan() time; a first restart gained up to 20 % (cluttered), so the
#: first always runs. With this share 24 of 36 second restarts are skipped, losing at most 0.3 %
RESTART_GAIN = 1e-2
#: the curves the first optimisation may check when an end is tight and the first path has many
#: cusps, so that the escape search (see _Query.escape) follows it: counted, so the seed decides.
#: Measured on TPCAP case 7 (seeds 0-2, no limit): the vertex stage checks 710,000-850,000 curves
#: in 3.1-5.4 s (~4 us each on a slow day of this VM) and gets nowhere near the escape's 30.6 m;
#: TPCAP case 9's whole first optimisation checks 18,000-54,000, so this leaves it alone
ESCAPE_WORK = 200_000
#: the search's runs are driven paths: subdivision keeps their gear, without cusps, down to
#: this many levels above the depth bound (then any free piece)
STRICT_SLACK = 4
#: a restart's train search (nodes), holonomic path (OMPL iterations) and subdivision (steering
#: calls) each do at most this many times the work the first attempt's did, and at least the
#: minimum (counted, so the seed decides; ``Budget.min_restart_steers`` for the subdivision)
RESTART_FACTOR, RESTART_MIN_ITERATIONS, RESTART_MIN_NODES = 3, 20_000, 20_000
#: ... the restart's subdivision also stops, as a safety net, at RESTART_FACTOR x the first
#: subdivision's time (at least this, s; ``stats["time_capped"]`` says when it did)
RESTART_MIN_TIME = 0.5
#: a driven path whose certificate refuses only its end, by less than this (m or rad), is steered
#: again onto the goal aimed off by the miss (:meth:`_Query._aimed`). The longer the reversal, the
#: larger the integrators' difference grows: B1325's 34 m of three 2.8 m trailers ended 2.1e-4 off,
#: A1533's 40 m of three 2.6 m trailers (bench_trailer_fresh.py --angled) 4.2e-3, which the aim
#: put on the goal to 1.2e-10 by the certificate (1e-3 had refused it). The certificate decides
#: every aimed path again, so a larger bound only lets more refused paths be tried
AIM_MISS = 1e-2
#: the share of the time left that the train search may take before the holonomic path is tried
#: (0.6 left the truck backing into maps/trailers/yard-reverse.yaml, whose search needs ~3.5 s on a
#: slow day of this VM, to time out with 5 s: the fallback did not finish in what was left)
SEARCH_SHARE = 0.8
#: a car-steer's holonomic path is the Reeds-Shepp car's path with one of these x its turning
#: radius (attempt k takes the k-th, round): a little room for the ramps and the bend
CAR_STEER_SLACK = (1.1, 1.05, 1.2)
#: ... sampled this far apart (m) and made drivable with the steering ramped over one of these (m)
CAR_STEER_STEP, CAR_STEER_RAMPS = 0.2, (0.6, 0.3, 0.15)
#: ... and kept this far (m) from obstacles at those samples (the certificate shows the motion
#: between its dense samples free by their clearances)
CAR_STEER_CLEARANCE = 0.02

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
    if cusp_cost is not None:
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


def warm_up_for(vehicle) -> float:
    """Load (or compile, on a fresh install) the kernels a plan for ``vehicle`` needs before its
    first path, once per process: what :func:`plan` does first, outside its clock. Returns the
    seconds spent. A car loads the shortcut stages' kernels when it first optimises
    (``_Query.optimized``)."""
    from nhplan.collision import WARM_PARTS, warm_up
    if vehicle.model == "car":
        warm = warm_up(("core",) if vehicle.reversible else ("core", "dubins"))
    else:
        warm = warm_up(WARM_PARTS)
    if vehicle.model in ("trailers", "car-steer"):
        from nhplan.planning.search import warm_up as search_warm_up
        warm += search_warm_up(search=vehicle.model == "trailers")
    return warm


def _plan(world, vehicle, start, goal, *, planner: str = "auto", time_limit: float = 5.0,
          seed: int = 0, resolution: float = 0.05, margin: float | None = None,
          optimize: bool = True, rounds: int = 1500, patience: int = 300, cusp_cost: float = 1.0,
          optimize_time: float = 1.5, restarts: int = 2, max_depth: int | None = None,
          checker: CollisionChecker | None = None, query: str = "") -> PlanResult:
    """:func:`plan` after its arguments are checked: the method, stage by stage."""
    warm = warm_up_for(vehicle)
    q = _Query(world, vehicle, start, goal, planner=planner, time_limit=time_limit, seed=seed,
               resolution=resolution, cusp_cost=cusp_cost, max_depth=max_depth, query=query)
    q.stats["warm_up_s"] = warm
    refusal = q.validate(checker, margin)
    if refusal is not None:
        return q.finish(*refusal)
    for k in range(q.attempts(restarts, optimize)):
        if q.done(k, restarts, optimize):
            break
        chain = q.feasible_path(k)                 # holonomic path -> lift -> subdivide
        if chain is None:
            continue
        if q.first is None:
            q.certify_first(chain)
        if q.at_lower_bound():
            break                                  # nothing can be shorter: optimal already
        if optimize:
            chain = q.optimized(chain, k, rounds=rounds, patience=patience, optimize_time=optimize_time)
        q.keep_if_cheaper(chain)
        if optimize and k == 0:
            q.escape()                             # a tight end the shortcuts left shuffling
            q.slot()                               # a tight end entered in three curves
        q.note_class(chain)
        if q.at_lower_bound():
            break
    return q.result()


class _Query:
    """One query going through the stages: the context they share (space, steering, checker,
    budget, clock, statistics) and the best certified path so far."""

    def __init__(self, world, vehicle, start, goal, *, planner, time_limit, seed, resolution, cusp_cost,
                 max_depth, query):
        self.t_start = time.perf_counter()
        self.hard = self.t_start + time_limit
        self.world, self.vehicle = world, vehicle
        self.space = configuration_space(vehicle, world.bounds)
        self.steer = steering_for(vehicle)
        self.articulated = self.space.kind == "real"
        self.budget = ARTICULATED_BUDGET if self.articulated else CAR_BUDGET
        if max_depth is not None:
            self.budget = replace(self.budget, max_depth=max_depth)
        #: what the holonomic stage asks OMPL for ("auto": holonomic.PORTFOLIO in SE(2))
        self.holonomic_planner = planner
        if planner in (None, "auto"):
            # RRTConnect's second tree grows backwards, which a forward-only (asymmetric)
            # space makes slow; one tree with goal bias does much better there
            planner = "rrtconnect" if self.steer.locally_controllable else "rrt"
            self.holonomic_planner = "auto" if self.steer.locally_controllable else planner
        _ompl.check_planner(planner, self.space.kind if self.steer.locally_controllable else "dubins")
        self.planner, self.seed, self.resolution, self.cusp_cost = planner, seed, resolution, cusp_cost
        self.start, self.goal = _ends(self.space, start, goal)
        self.times = {"global": 0.0, "approximate": 0.0, "optimize": 0.0, "certify": 0.0, "total": 0.0}
        self.stats = {"planner": self.holonomic_planner, "seed": int(seed), "steering": self.steer.name,
                      "locally_controllable": self.steer.locally_controllable, "resolution": resolution,
                      "method": "decomposition" if self.steer.locally_controllable else "direct"}
        if self.articulated:
            self.stats["chained_form"] = type(self.space.chain).__name__ + \
                (f"(N={self.space.N}, steer)" if self.space.N else "")
        else:
            self.stats["radius"] = self.steer.radius
        self.query = query
        self.cc = self.margin = None
        self.best = self.first = self.failure = None      # best: (chain, certificate, holonomic path)
        self.holo = None
        self.costs = []
        self.k = self.n_attempts = 0
        # a car's restarts explore homotopy classes (signatures of the paths seen so far)
        self.classes = [] if vehicle.model == "car" else None
        self.obstacle_points = None
        self.exhausted = False
        self.first_iterations = 0                       # OMPL iterations of the first holonomic path
        self.made = 0                                   # attempts made
        self.no_new_class = False
        self.restarts = 0
        self._certified = None                          # (chain, certificate) of the last driven path
        self._tight = None                              # the ends an escape search is for (see escape)
        self._before = None                             # the best cost before the last attempt

    # -- the stages ----------------------------------------------------------------------
    def validate(self, checker, margin):
        """The ends free by the exact check and within the limits; the margin. A refusal
        ``(status, message)`` or None."""
        sp, start, goal = self.space, self.start, self.goal
        self.cc, self.margin, refusal = ends_and_margin(
            self.world, self.vehicle, _poses(sp, start), _poses(sp, goal), checker, margin, self.stats,
            limits=lambda which: sp.limit_problem(start if which == "start" else goal))
        if refusal is None and self.articulated:
            for which, q in (("start", start), ("goal", goal)):
                if not sp.in_bounds(q):
                    return (PlanStatus.INVALID_START if which == "start" else PlanStatus.INVALID_GOAL,
                            f"the {which}'s hitch or steering angle is beyond {sp.limit_fraction:.0%} of its "
                            f"limit, where the planner keeps its holonomic path")
        return refusal

    def attempts(self, restarts, optimize):
        """How many holonomic paths may be tried: ``restarts`` more when optimising (each is
        optimised; the cheapest certified result is kept), and the budget's extra ones while none
        has succeeded."""
        self.restarts = restarts
        first = restarts + 1 if (optimize and self.steer.locally_controllable) else 1
        self.n_attempts = first + self.budget.extra_attempts
        return self.n_attempts

    def done(self, k, restarts, optimize) -> bool:
        self.k = k
        if self.best is not None and (k > restarts or not optimize):
            self.stats.setdefault("stopped", f"{restarts} restarts done" if optimize else "not optimising")
            return True
        if self.exhausted:
            return True
        if self.classes is not None and self.best is not None and optimize:
            cost = self.best[0].cost(self.cusp_cost)
            if k >= 2 and self._before is not None and cost > self._before * (1.0 - RESTART_GAIN):
                self.stats["stopped"] = f"restarts: the last one gained no more than {RESTART_GAIN:.1%}"
                self.stats["restarts_skipped"] = max(0, restarts - k + 1)
                return True
            self._before = cost
        if k and self.hard - time.perf_counter() < self.budget.min_attempt:
            self.stats["restarts_skipped"] = max(0, restarts - k + 1)
            self.stats["time_capped"] = True
            return True
        return False

    def feasible_path(self, k):
        """Attempt ``k`` (see :meth:`_attempt`); None when it failed (the first failure is kept).

        A car's restart (an attempt after a certified path) starts from a holonomic path in a
        homotopy class no attempt has ended in or started from (:mod:`~nhplan.planning.homotopy`),
        drawing up to :data:`HOMOTOPY_TRIES` of them. When every one is in a class already
        optimised, the restart optimises the best path again (new samples, new random shortcuts)
        while its cost is more than (1 + :data:`ROOM`) x the lower bound, and the restarts end
        otherwise (``stats["stopped"]`` says so); later restarts do not look for a class again.
        A restart after the first runs only while the one before gained more than
        :data:`RESTART_GAIN` (:meth:`done`)."""
        hp = None
        if self.classes is not None and self.best is not None and k > 0:
            hp = self._path_in_new_class(k)
            if hp is None:
                self.exhausted = True
                return None
            if isinstance(hp, str):
                self.made += 1
                self.holo = self.best[2]
                return self.best[0]
        self.made += 1
        chain, self.holo, why = self._attempt(k, self.best is None, k == self.n_attempts - 1,
                                              self.stats if self.first is None else {}, hp=hp)
        if chain is None:
            self.failure = self.failure or why
        return chain

    def _path_in_new_class(self, k):
        """A holonomic path whose class is new (see :meth:`feasible_path`), ``"again"`` (optimise the
        best path again), or None (no more restarts)."""
        from nhplan.planning.homotopy import signature
        room = self._room()
        # the tries of one restart share HOMOTOPY_ITERATION_FACTOR x the OMPL iterations the first
        # attempt's holonomic path took, each at least HOMOTOPY_MIN_ITERATIONS: where a holonomic
        # path is hard to find, shorter tries. Counted, so the seed decides
        shared = HOMOTOPY_ITERATION_FACTOR * self.first_iterations
        for t in range(0 if self.no_new_class else HOMOTOPY_TRIES):
            left = self.hard - time.perf_counter()
            if left < self.budget.min_attempt:
                self.stats["stopped"] = "time budget"
                self.stats["time_capped"] = True
                return None
            t0 = time.perf_counter()
            hp = holonomic_path(self.cc, self.start, self.goal, margin=self.margin, space=self.space,
                                planner=self.holonomic_planner, time_limit=left,
                                iterations=max(HOMOTOPY_MIN_ITERATIONS, shared),
                                seed=self.seed + k + HOMOTOPY_SEED * t, direct=False)
            self.times["global"] += time.perf_counter() - t0
            shared -= int(hp.iterations)
            self.stats["homotopy_tries"] = self.stats.get("homotopy_tries", 0) + 1
            if hp.status == "timeout":
                self.stats["time_capped"] = True
            if hp.states is None:
                continue
            if self._new_class(signature(hp.states, self.obstacle_points)):
                return hp
        self.no_new_class = True          # the next restart does not look again
        if room > ROOM:
            return "again"        # no new class, but the lower bound leaves room: optimise the best again
        self.stats["stopped"] = (f"restarts: {HOMOTOPY_TRIES} holonomic paths all in homotopy classes already "
                                 f"optimised, and the best path is within {ROOM:.0%} of the lower bound")
        return None

    def _new_class(self, sig) -> bool:
        from nhplan.planning.homotopy import same_class
        return not any(same_class(sig, c) for c in self.classes)

    def note_class(self, chain):
        """Remember the classes of this attempt's holonomic path and of its optimised path."""
        if self.classes is None:
            return
        from nhplan.planning.homotopy import obstacle_points, signature
        if self.obstacle_points is None:
            self.obstacle_points = obstacle_points(self.world)
        for xy in ((self.holo,) if self.holo is not None else ()) + (chain.sample(0.25)[0],):
            sig = signature(xy, self.obstacle_points)
            if self._new_class(sig):
                self.classes.append(sig)
        self.stats["classes"] = len(self.classes)

    def _attempt(self, k, searching, last, stats, hp=None):
        """Attempt ``k``: holonomic path -> lift -> subdivide; or, for a steering that is not locally
        controllable, OMPL in its own space. ``searching``: no attempt has succeeded yet; ``last``:
        this is the last attempt. Returns ``(chain, holonomic states, None)`` or
        ``(None, None, (status, message, holonomic states))``; records the attempt's figures in
        ``stats``."""
        world, space, steer, cc = self.world, self.space, self.steer, self.cc
        start, goal, margin, planner = self.start, self.goal, self.margin, self.planner
        seed, resolution, budget, hard, times = self.seed, self.resolution, self.budget, self.hard, self.times
        t0 = time.perf_counter()
        if not steer.locally_controllable:
            from nhplan.planning.direct import direct_path
            dp = direct_path(cc, start, goal, steer, planner=planner, time_limit=hard - t0, seed=seed + k,
                             step=resolution)
            times["global"] += dp.time
            stats["ompl_iterations"] = dp.iterations
            if dp.chain is None:
                return None, None, (PlanStatus.TIMEOUT if dp.status == "timeout" else PlanStatus.NO_PATH,
                                    f"{dp.message}; {DUBINS_NOTE}", None)
            return dp.chain, None, None
        runs = None
        if space.vehicle.model == "car-steer":
            # the lift for car-steer: the Reeds-Shepp car's certified path (a long optimisation
            # budget, so that counted rounds, patience 100, end the car's shortcuts: the seed
            # decides), driven as it is; where it cannot be, the car with the next turning radius
            # of CAR_STEER_SLACK, then the first car's path subdivided
            fallback = None
            for j in range(len(CAR_STEER_SLACK)):
                slack = CAR_STEER_SLACK[(k + j) % len(CAR_STEER_SLACK)]
                car = replace(space.vehicle, model="car", min_turning_radius=slack * space.vehicle.min_turning_radius)
                t0 = time.perf_counter()
                r = plan(world, car, start[:3], goal[:3], time_limit=max(hard - t0, 0.1), seed=seed + k,
                         resolution=max(resolution, 0.1), restarts=0, optimize_time=10.0, patience=100,
                         cusp_cost=self.cusp_cost)
                times["global"] += time.perf_counter() - t0
                if not r.solved:
                    continue
                stats.setdefault("car_paths", []).append({"radius": car.min_turning_radius, "length": r.chain.length,
                                                          "cusps": r.chain.cusps})
                chain = self._driven_car_steer(r.chain, stats)
                if chain is not None:
                    return chain, r.samples, None
                fallback = fallback or (r, car.min_turning_radius)
                if hard - time.perf_counter() < self.budget.min_attempt:
                    break
            t0 = time.perf_counter()
            if fallback is not None:
                r, radius = fallback
                runs = reeds_shepp_runs(space, r.samples, r.gear, radius)
                raw, iterations = len(r.samples), 0
        searched = False
        if runs is None and hp is None and space.vehicle.model == "trailers":
            runs, raw, iterations, sr = self._search(k, stats)
            searched = runs is not None
            if searched:
                times["global"] += time.perf_counter() - t0
                chain = self._driven(sr.driven, stats)
                if chain is not None:
                    return chain, np.concatenate(runs), None
                t0 = time.perf_counter()
            elif not searching:
                # a restart looks for another local optimum of what the train can drive; the
                # holonomic path and the lift are the first path's fallback (on the 6 m L they took
                # ~1 s a restart for at most 2 %), so a restart whose search finds nothing ends here
                times["global"] += time.perf_counter() - t0
                self.stats.setdefault("restarts_unsearched", []).append(k)   # ended: the search found nothing
                return None, None, (PlanStatus.NO_PATH, "restart: the train search found no path", None)
        if runs is None:
            if hp is None:
                limit = max(hard - time.perf_counter(), 0.1)
                cap = None
                if not searching:      # a restart: a few times the first path's OMPL iterations, as below
                    cap = max(RESTART_MIN_ITERATIONS, RESTART_FACTOR * self.first_iterations)
                hp = holonomic_path(cc, start, goal, margin=margin, space=space, planner=self.holonomic_planner,
                                    time_limit=limit, iterations=cap, seed=seed + k, direct=k == 0)
                if searching:
                    self.first_iterations = int(hp.iterations)
            if hp.states is None:
                times["global"] += time.perf_counter() - t0
                return None, None, (PlanStatus.TIMEOUT if hp.status == "timeout" else PlanStatus.NO_PATH,
                                    f"no holonomic path: {hp.message}", None)
            runs = lift(space, hp.states, cc, start, goal, hp.motion, variant=k if searching else 0)
            raw, iterations = hp.raw_vertices, hp.iterations
        holo = np.concatenate(runs)
        times["global"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        # while nothing has succeeded, an attempt whose subdivision gets stuck leaves time for another
        share = budget.first_share if searching and not last else 1.0
        # (at least min_subdivision of it, but never past the time limit: --time is a cap; a
        # subdivision started late had its minimum second past the limit, and failing train
        # queries ran to 5.3-5.4 s of their 5, now 5.0)
        deadline = min(t0 + max(share * (hard - t0), budget.min_subdivision), max(hard, t0))
        max_steers = budget.max_steers
        if not searching:
            # a restart subdivides with a few times the steering calls the first path's subdivision
            # made (at least the minimum): a restart whose path the subdivision cannot follow would
            # otherwise hold the rest of the budget for nothing. Counted, so the seed decides
            max_steers = min(max_steers, max(budget.min_restart_steers,
                                             RESTART_FACTOR * int(self.stats.get("steering_calls") or 0)))
            # ... and, as a safety net (a chained-form steering call can take 40 ms where the
            # subdivision is stuck), a few times the first path's subdivision time
            ref = self.stats.get("approximate_first", self.times.get("first_path", 0.0))
            # (and never past the time limit: there is a certified path already)
            deadline = min(deadline, t0 + max(RESTART_MIN_TIME, RESTART_FACTOR * ref), hard)
        ap = approximate(runs, space, steer, cc, start, goal, step=resolution, max_depth=budget.max_depth,
                         max_steers=max_steers, deadline=deadline,
                         strict_depth=budget.max_depth - STRICT_SLACK if searched else 0, driven=searched)
        times["approximate"] += time.perf_counter() - t0
        if searching and ap.ok:
            self.stats["approximate_first"] = time.perf_counter() - t0
        stats.update(holonomic_vertices=[raw, len(holo)], ompl_iterations=iterations, depth=ap.depth,
                     steering_calls=ap.steers)
        if hp is not None and hp.planner:
            stats["holonomic_planner"] = hp.planner
            if hp.margin is not None and hp.margin < margin:
                stats["holonomic_margin"] = hp.margin       # the portfolio's later slices shrink it
        if not ap.ok:
            if ap.timeout:
                self.stats["time_capped"] = True
            stats.setdefault("stuck", None if ap.stuck is None else [float(v) for v in ap.stuck])
            return None, None, (PlanStatus.TIMEOUT if ap.timeout else PlanStatus.NO_PATH, ap.message, holo)
        return PathChain(ap.pieces), holo, None

    def _search(self, k, stats):
        """The train search (:mod:`~nhplan.planning.search`) as the holonomic stage of a
        ``trailers`` vehicle: ``(runs, states, expansions)``, or ``(None, 0, 0)`` when it finds
        nothing in its share of the time (for the first path the holonomic path and the lift are
        tried then; a restart ends). The first attempt searches two grids at once
        (:func:`~nhplan.planning.search.train_search_portfolio`); attempt ``k`` > 0 searches on a
        coarser grid (another local optimum)."""
        from nhplan.planning.search import SearchConfig, runs_from_search, train_search, train_search_portfolio
        sp = self.space
        m = 3 + sp.N
        cfg = SearchConfig()
        if k:
            # the start's analytic expansion is the same in every attempt: the first has it
            cfg = replace(cfg, xy_res=cfg.xy_res * (1 + 0.25 * k), ang_res=cfg.ang_res * (1 + 0.25 * k),
                          start_expansion=False)
        now = time.perf_counter()
        deadline = now + SEARCH_SHARE * max(self.hard - now, 0.0)
        first = (self.stats.get("search") or [{}])[0]
        if k and first.get("status") == "solved":
            # a restart's search may make a few times the nodes the first made, no more (counted)
            cfg = replace(cfg, max_nodes=min(cfg.max_nodes, max(RESTART_MIN_NODES, RESTART_FACTOR * first["nodes"])))
        if k:
            sr = train_search(self.cc, self.vehicle, self.start[:m], self.goal[:m], margin=self.margin,
                              deadline=deadline, cfg=cfg)
        else:                   # the first path: grids of two sizes at once (train_search_portfolio)
            sr = train_search_portfolio(self.cc, self.vehicle, self.start[:m], self.goal[:m], margin=self.margin,
                                        deadline=deadline)
        info = {"status": sr.status, "expansions": sr.expansions, "nodes": sr.nodes,
                "time_s": round(sr.time, 4), "cusps": sr.cusps, "analytic_expansion": sr.expanded_to_goal}
        if not k:
            info["grid"] = sr.grid
        if sr.lineup:
            info["lineup_m"] = round(sr.lineup, 3)     # the path backs straight in from a line-up
        self.stats.setdefault("search", []).append(info)
        if sr.status == "timeout":
            self.stats["time_capped"] = True
        if sr.status != "solved":
            return None, 0, 0, sr
        return runs_from_search(sp, sr, self.goal), len(sr.states), sr.expansions, sr

    def _driven(self, d, stats):
        """The driven runs of ``d`` (:class:`~nhplan.planning.search.Driven`) as the path itself
        (:func:`~nhplan.planning.driven.driven_chain`: no subdivision), if the certificate passes
        it (it is kept for :meth:`certify`); else None, and the runs are subdivided."""
        from nhplan.planning.driven import driven_chain
        t0 = time.perf_counter()
        chain = driven_chain(self.vehicle, self.steer, self.start, d.steps, d.steer_a, d.steer_b,
                             goal_steer=self.goal[self.space.steer_column])
        self.times["approximate"] += time.perf_counter() - t0
        c = self.certify(chain)
        if not c.ok:
            chain, c = self._aimed(d, chain, c, stats)
        stats["driven"] = {"certified": bool(c.ok), "pieces": len(chain), "problems": list(c.problems)[:3]}
        if not c.ok:
            return None
        self._certified = (chain, c)
        return chain

    def _aimed(self, d, chain, c, stats):
        """A driven path whose certificate refuses only its end (more than 1e-6 from the goal, less
        than :data:`AIM_MISS`): the motion steered again (:func:`~nhplan.planning.search.aim_onto`)
        onto the goal moved back by the miss, so that the certificate's integration, not the
        bend's, ends on the goal. A train backing straight in from a line-up amplifies any
        difference between the two integrations (both accurate to ~1e-11) by 10^6-10^7 over
        30 m: B1325's 34 m reversal of three 2.8 m trailers ended 2.1e-4 off by the certificate,
        its last trailer's heading, where the bend's model ended to 5e-13. That difference is
        the integrators', nearly the same for any motion this near, so aiming off by it puts the
        certificate's end on the goal (7.5e-11 there). Each stretch of
        :data:`~nhplan.planning.search.AIM_LENGTHS` is tried in turn
        (:func:`~nhplan.planning.search.aims`); the steering limit, the fast check and the
        certificate decide. Returns the ``(chain, certificate)`` to keep (the original when no
        aim passes); ``stats["aimed"]`` records the misses."""
        from nhplan.planning.driven import driven_chain
        from nhplan.planning.search import LIMIT_SHARE, _path_free, aims
        v, sp = self.vehicle, self.space
        m = len(d.P[0]) - 1
        if len(c.problems) != 1 or not (1e-6 < c.end_error < AIM_MISS) or c.samples is None \
                or sp.steer_column is None or len(v.hitches) == 0:
            return chain, c
        goal = np.asarray(self.goal, dtype=float)[:m]
        miss = np.asarray(c.samples[-1], dtype=float)[:m] - goal
        miss[2:] = wrap_angle(miss[2:])
        info = stats.setdefault("aimed", {"miss": float(c.end_error), "tries": []})
        t0 = time.perf_counter()
        for bent in aims(np.asarray(self.start, dtype=float)[:m], d.steps, d.steer_a, d.steer_b, v, goal - miss, goal,
                         lambda P: _path_free(self.cc, v, P, self.margin, LIMIT_SHARE * v.max_hitch_angle)):
            cand = driven_chain(v, self.steer, self.start, bent.steps, bent.steer_a, bent.steer_b,
                                goal_steer=self.goal[sp.steer_column])
            self.times["approximate"] += time.perf_counter() - t0
            c2 = self.certify(cand)
            info["tries"].append({"certified": bool(c2.ok), "end_error": float(c2.end_error)})
            if c2.ok:
                return cand, c2
            t0 = time.perf_counter()
        self.times["approximate"] += time.perf_counter() - t0
        return chain, c

    def _driven_car_steer(self, car_chain, stats):
        """car-steer: the Reeds-Shepp car's path made drivable (:func:`~nhplan.planning.search.drivable`:
        the steering ramped over ``ramp`` m within each run, the wheels turned at rest at cusps,
        the last metres bent onto the goal) and driven as it is (:meth:`_driven`); None when no
        ramp of :data:`CAR_STEER_RAMPS` gives a free path the certificate passes."""
        from nhplan.planning.search import drivable
        v = self.vehicle
        P, G, s = car_chain.sample(CAR_STEER_STEP)
        # no step much shorter than the others (the samples at the arcs' joints): a run's last
        # step keeps its own steering angle, and a short one would turn the wheels fast
        keep = [0]
        for i in range(1, len(s)):
            end = i == len(s) - 1 or G[i] != G[i - 1]
            if s[i] - s[keep[-1]] >= 0.5 * CAR_STEER_STEP:
                keep.append(i)
            elif end and s[i] - s[keep[-1]] > 1e-9:
                if len(keep) > 1 and G[keep[-1]] == G[keep[-1] - 1]:
                    keep.pop()                        # the run ends at its own end, not just before
                keep.append(i)
        P, G, s = P[keep], G[keep], s[keep]
        kappa = np.diff(np.unwrap(P[:, 2])) / np.diff(s) * G[:-1]
        S, C = P[:, :3], np.r_[kappa, kappa[-1]]
        kmax = math.tan(v.max_steer) / v.wheelbase

        def free(Q):            # the fast check, and the exact one where the fast one doubts
            ok = self.cc.valid(Q, CAR_STEER_CLEARANCE)
            return bool(ok.all() or (self.cc.clearance(Q[~ok]) >= CAR_STEER_CLEARANCE).all())
        for ramp in CAR_STEER_RAMPS:
            d = drivable(S, G, C, wheelbase=v.wheelbase, hitches=np.zeros(0), goal=self.goal[:3], ramp=ramp,
                         kmax=kmax, free=free)
            if d is not None:
                chain = self._driven(d, stats)
                if chain is not None:
                    stats["driven"]["ramp"] = ramp
                    return chain
        stats.setdefault("driven", {"certified": False, "problems": ["no ramp gave a free bend onto the goal"]})
        return None

    def certify(self, chain):
        if self._certified is not None and self._certified[0] is chain:
            return self._certified[1]             # certified already (a driven path)
        t0 = time.perf_counter()
        c = certify(chain, self.cc, self.start, self.goal, space=self.space,
                    radius=None if self.articulated else self.steer.radius, step=self.resolution,
                    forward_only=not self.steer.reversible)
        self.times["certify"] += time.perf_counter() - t0
        return c

    def certify_first(self, chain):
        self.stats.update(cusps_before=chain.cusps, length_before=chain.length, pieces_before=len(chain))
        self.first = self.certify(chain)
        self.times["first_path"] = time.perf_counter() - self.t_start
        if self.first.ok:
            self.best = (chain, self.first, self.holo)

    def escape(self):
        """Where the optimised path still has more than
        :data:`~nhplan.planning.approach.ESCAPE_CUSPS` cusps and an end is tighter than
        :data:`~nhplan.planning.approach.ESCAPE_CLEARANCE` (a slot with centimetres to spare, where
        the subdivision shuffles a cusp every few centimetres and no shortcut between its
        configurations removes them), the manoeuvre out of that end with the fewest gear changes
        (:func:`~nhplan.planning.approach.escape_manoeuvre`, searched from the end) and a plan from
        the other end to where it reaches open space; kept when it is certified and cheaper
        (``stats["escape"]`` says what was tried)."""
        from nhplan.planning.approach import escape_manoeuvre
        ends = self._tight_ends()
        if not ends:
            return
        t0 = time.perf_counter()
        for which, end in ends:
            if time.perf_counter() > self.hard:
                break
            info = self.stats.setdefault("escape", {})
            e = escape_manoeuvre(end, self.steer, self.cc, deadline=self.hard)
            if e is None:
                info[which] = {"found": False, "time_s": time.perf_counter() - t0}
                continue
            a, b = (self.start, e.end) if which == "goal" else (e.end, self.goal)
            r = plan(self.world, self.vehicle, a[:3], b[:3], time_limit=max(self.hard - time.perf_counter(), 0.1),
                     seed=self.seed, resolution=self.resolution, restarts=0, cusp_cost=self.cusp_cost)
            info[which] = {"found": True, "cusps": e.cusps, "length": sum(p.length for p in e.pieces),
                           "expanded": e.expanded, "rest_solved": r.solved, "time_s": time.perf_counter() - t0}
            if not r.solved:
                continue
            out = [p.reversed() for p in reversed(e.pieces)]
            pieces = list(r.chain.pieces) + out if which == "goal" else out + list(r.chain.pieces)
            cand = PathChain(pieces)
            before = self.best
            self.keep_if_cheaper(cand)
            info[which]["kept"] = self.best is not before
        self.times["approximate"] += time.perf_counter() - t0

    def slot(self):
        """Where the best path still has more than :data:`~nhplan.planning.approach.SLOT_CUSPS`
        cusps and an end is closer than :data:`~nhplan.planning.approach.TIGHT_CLEARANCE` to an
        obstacle, the cheapest way into that end by three Reeds-Shepp curves
        (:func:`~nhplan.planning.approach.slot_manoeuvre`); kept when it is certified and cheaper
        (``stats["slot"]`` says what was tried)."""
        from nhplan.planning._edges import batch_supported
        from nhplan.planning.approach import SLOT_CUSPS, TIGHT_CLEARANCE, slot_manoeuvre
        if (self.vehicle.model != "car" or self.steer.name != "reeds-shepp" or self.best is None
                or self.best[0].cusps <= SLOT_CUSPS or not batch_supported(self.steer, self.cc)):
            return
        t0 = time.perf_counter()
        info = self.stats.setdefault("slot", {})
        for which, end, other in (("goal", self.goal, self.start), ("start", self.start, self.goal)):
            if time.perf_counter() > self.hard or float(self.cc.clearance(end[:3])) >= TIGHT_CLEARANCE:
                continue
            pieces = slot_manoeuvre(end, other, self.steer, self.cc, cusp_cost=self.cusp_cost, step=self.resolution)
            if pieces is None:
                info[which] = {"found": False}
                continue
            if which == "start":                  # found from the goal: driven the other way
                pieces = [p.reversed() for p in reversed(pieces)]
            cand = PathChain(pieces)
            before = self.best
            self.keep_if_cheaper(cand)
            info[which] = {"found": True, "cost": round(cand.cost(self.cusp_cost), 3), "cusps": cand.cusps,
                           "kept": self.best is not before}
        info["time_s"] = time.perf_counter() - t0
        self.times["optimize"] += info["time_s"]

    def _tight_ends(self):
        """``[(which, configuration)]``: the ends an escape search is for (see :meth:`escape`),
        when the best path so far has more than ESCAPE_CUSPS cusps."""
        from nhplan.planning.approach import ESCAPE_CLEARANCE, ESCAPE_CUSPS
        if (self.vehicle.model != "car" or not self.steer.reversible or self.best is None
                or self.best[0].cusps <= ESCAPE_CUSPS):
            return []
        if self._tight is None:
            self._tight = [(w, e) for w, e in (("goal", self.goal), ("start", self.start))
                           if float(self.cc.clearance(e[:3])) < ESCAPE_CLEARANCE]
        return self._tight

    def optimized(self, chain, k, *, rounds, patience, optimize_time):
        """Each stage stops on counted work (rounds, attempts, patience), so the seed alone decides
        the result; the clock is only a safety net, and ``stats["time_capped"]`` says when it
        stopped one."""
        from nhplan.collision import warm_up
        warm = warm_up(("optimize",))          # outside the clock, as the plan's first warm-up
        if warm:
            self.t_start += warm
            self.hard += warm
            self.stats["warm_up_s"] = self.stats.get("warm_up_s", 0.0) + warm
        t0 = time.perf_counter()
        cap = min(self.hard, t0 + OPTIMIZE_CAP * optimize_time)
        # where the escape search will follow (see escape), the first optimisation is a counted
        # ESCAPE_WORK: that leaves the escape its time on any machine and keeps the seed deciding
        work = Work(ESCAPE_WORK) if k == 0 and self._tight_ends() else None
        chain, info = optimize_chain(chain, self.steer, self.space, self.cc, seed=self.seed + k,
                                     step=self.resolution, cusp_cost=self.cusp_cost, rounds=rounds,
                                     patience=patience, deadline=cap, work=work)
        if self.vehicle.model == "trailers" and time.perf_counter() < cap and \
                (self.best is None or chain.length < SHOOT_WITHIN * self.best[0].length):
            chain, info["shooting"] = self._shortened(chain, cap)
        if time.perf_counter() > cap:
            self.stats["time_capped"] = True
        self.times["optimize"] += time.perf_counter() - t0
        info["attempt"] = k
        info["time_s"] = time.perf_counter() - t0
        self.stats.setdefault("optimization", []).append(info)
        return chain

    def _shortened(self, chain, deadline):
        """``chain`` with its driven runs shortened by single shooting
        (:func:`~nhplan.planning.shooting.shorten_runs`) when the certificate passes the result
        (it is kept for :meth:`certify`), else ``chain``; and what was done."""
        from nhplan.planning.shooting import shorten_runs
        shot, info = shorten_runs(chain, self.steer, self.cc, margin=self.margin, deadline=deadline)
        if shot is chain:
            return chain, info
        c = self.certify(shot)
        info["certified"] = bool(c.ok)
        if not c.ok:
            info["problems"] = list(c.problems)[:3]
            return chain, info
        self._certified = (shot, c)
        return shot, info

    def at_lower_bound(self) -> bool:
        """Whether the best certified path costs no more than a proven lower bound on every
        path's cost (to :data:`LOWER_BOUND_TOLERANCE`): for a car, the Reeds-Shepp distance from
        start to goal, the length of the shortest path with no obstacles at all (cusps cost
        extra, never less). Then optimising or restarting cannot improve it; ``stats["stopped"]``
        says so."""
        if self.best is None or not self.steer.reversible or self.vehicle.model != "car":
            return False
        if self.best[0].cost(self.cusp_cost) <= self._lower_bound() * (1 + LOWER_BOUND_TOLERANCE) + 1e-9:
            self.stats["stopped"] = "lower bound: the Reeds-Shepp distance (no path is shorter)"
            return True
        return False

    def _room(self) -> float:
        """How far the best path's cost is above the lower bound, as a share of the bound."""
        return self.best[0].cost(self.cusp_cost) / max(self._lower_bound(), 1e-9) - 1.0

    def _lower_bound(self) -> float:
        """A proven lower bound on every path's length (recorded in ``stats["lower_bound"]``):
        for a car the Reeds-Shepp distance from start to goal; for a train also every trailer
        axle's displacement (:func:`~nhplan.planning.bounds.length_lower_bound`)."""
        if "lower_bound" not in self.stats:
            from nhplan.planning.bounds import length_lower_bound
            self.stats["lower_bound"] = length_lower_bound(self.vehicle, self.start, self.goal)
        return self.stats["lower_bound"]

    def keep_if_cheaper(self, chain):
        c = chain.cost(self.cusp_cost)
        self.costs.append(round(c, 3))
        if self.best is not None and c >= self.best[0].cost(self.cusp_cost) - 1e-9:
            return
        ck = self.certify(chain)
        if ck.ok:
            self.best = (chain, ck, self.holo)
        elif self.best is not None:       # keep the certified path; say why the optimised one was refused
            self.stats["optimized_rejected"] = list(ck.problems)
        else:
            self.stats.setdefault("first_rejected", list(ck.problems))

    # -- the result ----------------------------------------------------------------------
    def finish(self, status, message="", **kw) -> PlanResult:
        self.times["total"] = time.perf_counter() - self.t_start
        metrics = kw.pop("metrics", {})
        metrics["time_s"] = self.times
        return PlanResult(status, self.vehicle, self.world, self.start, self.goal, message=message,
                          query=self.query, metrics=metrics, stats=self.stats,
                          state_names=self.space.names if self.articulated else None, **kw)

    def result(self) -> PlanResult:
        self.stats["restart_costs"] = self.costs
        self.stats["attempts"] = self.made
        self.stats.setdefault("stopped", f"{self.restarts} restarts done")
        if self.best is None:
            if self.first is None and self.failure is not None:
                status, message, holo = self.failure
                return self.finish(status, message, holonomic=holo)
            why = self.stats.get("first_rejected", self.first.problems if self.first is not None else [])
            return self.finish(PlanStatus.NO_PATH, "the path failed certification: " + "; ".join(why))
        chain, cert, holo = self.best
        self.stats["certificate"] = cert.summary()
        self._lower_bound()             # in the stats for every vehicle: how far from it the path is
        from nhplan.export import path_metrics
        metrics = path_metrics(cert.samples, cert.gear, cert.s)
        metrics.update(min_clearance=cert.min_clearance, pieces=len(chain))
        extra = {}
        if self.articulated:
            metrics.update(duration=float(cert.t[-1]), max_hitch_deg=math.degrees(cert.max_hitch),
                           max_steer_deg=math.degrees(cert.max_steer))
            extra = dict(times=cert.t, inputs=cert.inputs)
        return self.finish(PlanStatus.SOLVED, "" if self.steer.locally_controllable else DUBINS_NOTE,
                           samples=cert.samples, gear=cert.gear, s=cert.s, chain=chain, holonomic=holo,
                           metrics=metrics, **extra)


def _ends(space, start, goal):
    """The start and goal as configurations; for articulated vehicles the start's heading in
    [-pi, pi) and every other heading continuous with it (the path's turn count is the goal's
    minus the start's)."""
    start, goal = space.configuration(start), space.configuration(goal)
    if space.kind == "real":
        start[2] = math.remainder(start[2], 2 * math.pi)
        goal[2] = start[2] + math.remainder(goal[2] - start[2], 2 * math.pi)
        for P in (start, goal):             # trailer yaws continuous with the car's
            for i in range(space.N):
                P[3 + i] = P[2 + i] + math.remainder(P[3 + i] - P[2 + i], 2 * math.pi)
    return start, goal


def _poses(space, q):
    return space.pose_states(q) if space.kind == "real" else q
