"""Closed-loop execution of a planned path: the simulator loop, its disturbances, Monte Carlo.

:func:`track` drives the simulated vehicle (:class:`~nhplan.control.plant.Plant`) along a
:class:`~nhplan.control.reference.Reference` with one controller, segment by segment: the
controller sees measured states (with noise), commands a speed and a wheel angle every control
period, the plant integrates the true kinematics with the disturbances. The executed motion is
checked as the certificate checks a plan: every integration sub-step (``speed x period /
substeps`` apart, 5 mm at the defaults) by the exact collision check, every hitch angle against
the vehicle's limit (a jack-knife). The run stops at the first collision or jack-knife.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from nhplan.control.controllers import make_controller
from nhplan.control.plant import Plant, plant_names
from nhplan.control.reference import Reference, wrap
from nhplan.errors import NhplanError

#: final errors (m, rad) within which a run has reached its goal
TOLERANCE = (0.1, math.radians(2.0))
#: draws of a random initial error before a trial gives up looking for a collision-free start
MAX_REDRAWS = 100


@dataclass(frozen=True)
class Disturbances:
    """What the real world adds to the plan. Angles in radians; every random draw is seeded.

    Attributes
    ----------
    initial_error : (dx, dy, dyaw)
        Fixed error of the initial pose, in the vehicle's frame (dx ahead, dy to the left); the
        whole train is moved rigidly (hitch angles unchanged).
    initial_sigma : (position, yaw)
        Standard deviations of a random initial error added per trial (each of dx, dy: position).
        A draw that puts the vehicle in collision is drawn again (the vehicle could not stand
        there); :attr:`TrackResult.stats` counts the redraws.
    initial_steer : float
        Error of the initial steering angle (the thesis' Fig. 7.1 uses about 3 degrees).
    steer_bias : float
        Wheel angle minus the steering angle the controller commands and measures.
    steer_bias_range : float
        A per-trial bias drawn uniformly in +-range, added to ``steer_bias``.
    max_steer_rate : float
        Steering servo rate limit (rad/s).
    max_speed : float
        Speed limit (m/s).
    speed_slip, lateral_slip : float
        Standard deviations of wheel slip, drawn every control period: the speed scaled by
        ``1 + speed_slip * N(0,1)``, a sideways axle velocity of ``lateral_slip * N(0,1) * |v|``.
    noise : (position, yaw)
        Standard deviations of the measurement noise on x, y and on every yaw.
    period : float
        Control period (s).
    """

    initial_error: tuple = (0.0, 0.0, 0.0)
    initial_sigma: tuple = (0.0, 0.0)
    initial_steer: float = 0.0
    steer_bias: float = 0.0
    steer_bias_range: float = 0.0
    max_steer_rate: float = math.inf
    max_speed: float = math.inf
    speed_slip: float = 0.0
    lateral_slip: float = 0.0
    noise: tuple = (0.0, 0.0)
    period: float = 0.02

    def trial(self, rng) -> "Disturbances":
        """One trial's fixed values: the random initial error and bias drawn from ``rng``."""
        dx, dy, dyaw = self.initial_error
        sp, sy = self.initial_sigma
        e = rng.normal(size=3) * np.array([sp, sp, sy]) if (sp or sy) else np.zeros(3)
        bias = self.steer_bias + (rng.uniform(-1, 1) * self.steer_bias_range if self.steer_bias_range else 0.0)
        return replace(self, initial_error=(dx + e[0], dy + e[1], dyaw + e[2]), initial_sigma=(0.0, 0.0),
                       steer_bias=float(bias), steer_bias_range=0.0)

    def to_json(self) -> dict:
        deg = math.degrees
        return {"initial_error": [self.initial_error[0], self.initial_error[1], deg(self.initial_error[2])],
                "initial_sigma": [self.initial_sigma[0], deg(self.initial_sigma[1])],
                "initial_steer_deg": deg(self.initial_steer), "steer_bias_deg": deg(self.steer_bias),
                "steer_bias_range_deg": deg(self.steer_bias_range),
                "max_steer_rate_deg_s": deg(self.max_steer_rate) if math.isfinite(self.max_steer_rate) else None,
                "max_speed": self.max_speed if math.isfinite(self.max_speed) else None,
                "speed_slip": self.speed_slip, "lateral_slip": self.lateral_slip,
                "noise": [self.noise[0], deg(self.noise[1])], "period": self.period}


@dataclass
class TrackResult:
    """One closed-loop run.

    Attributes
    ----------
    status : {"reached", "missed", "collision", "jack-knife"}
        ``reached``: final errors within the tolerance, no collision, no jack-knife.
    t : ndarray (K,)
        Times of the control instants (s); the vehicle stops for one period at every cusp.
    X : ndarray (K, m)
        Executed plant states (:attr:`names`) at those instants.
    U : ndarray (K, 2)
        Commands (speed, wheel angle) from each instant.
    reference_X : ndarray (K, m)
        The reference state at each instant (time-indexed controllers; the nearest reference
        point for path followers).
    position_error, heading_error : float
        Final errors of the reference point against the goal (m, rad: the largest yaw error of
        any body).
    max_cross_track : float
        Largest distance (m) of the executed reference point from the reference path.
    event : str
        What stopped the run early (collision, jack-knife), with where.
    """

    controller: str
    status: str
    vehicle: object
    world: object
    reference: Reference
    disturbances: Disturbances
    t: np.ndarray
    X: np.ndarray
    U: np.ndarray
    reference_X: np.ndarray
    position_error: float
    heading_error: float
    max_cross_track: float
    event: str = ""
    names: tuple = ()
    tolerance: tuple = TOLERANCE
    stats: dict = field(default_factory=dict)

    @property
    def reached(self) -> bool:
        return self.status == "reached"

    def errors(self) -> dict:
        """Tracking error over time: along/cross-track position error and heading error."""
        d = self.X[:, :2] - self.reference_X[:, :2]
        th = self.reference_X[:, 2]
        along = d[:, 0] * np.cos(th) + d[:, 1] * np.sin(th)
        cross = -d[:, 0] * np.sin(th) + d[:, 1] * np.cos(th)
        return {"t": self.t, "along": along, "cross": cross, "heading": wrap(self.X[:, 2] - self.reference_X[:, 2])}

    def summary(self) -> str:
        return (f"{self.controller}: {self.status}" + (f" ({self.event})" if self.event else "")
                + f", final error {self.position_error:.3f} m / {math.degrees(self.heading_error):.2f} deg, "
                f"max cross-track {self.max_cross_track:.3f} m, {self.t[-1]:.1f} s")

    def to_json(self) -> dict:
        return {"controller": self.controller, "status": self.status, "event": self.event,
                "position_error": self.position_error, "heading_error_deg": math.degrees(self.heading_error),
                "max_cross_track": self.max_cross_track, "duration": float(self.t[-1]),
                "disturbances": self.disturbances.to_json(), "state_names": list(self.names),
                "angle_unit": "rad", "t": self.t.tolist(), "states": self.X.tolist(),
                "commands": self.U.tolist(), "reference": self.reference_X.tolist()}

    def plot(self, title=None):
        """The reference and the executed path on the map, and the tracking errors over time
        (a new figure)."""
        from nhplan.plotting import plot_tracking
        return plot_tracking([self], title=title)


def track(reference: Reference, controller="lqr", *, checker=None, disturbances: Disturbances | None = None,
          speed: float = 1.0, seed: int = 0, tolerance=TOLERANCE, substeps: int = 4,
          controller_options: dict | None = None, rejoin: bool | None = None) -> TrackResult:
    """Drive the simulated vehicle along ``reference`` with ``controller``.

    Parameters
    ----------
    reference : Reference
    controller : str or controller object
        ``open-loop``, ``lqr``, ``pure-pursuit`` or ``stanley`` (:mod:`nhplan.control.controllers`).
    checker : CollisionChecker, optional
        The exact check of the executed motion (None: no obstacles checked, limits still are).
    disturbances : Disturbances, optional
        With ``initial_sigma`` or ``steer_bias_range`` set, one trial is drawn from ``seed``.
    speed : float
        Nominal speed (m/s) along every segment.
    seed : int
        Seeds the trial's draws, the slip and the measurement noise.
    rejoin : bool, optional
        Before starting, drive back onto the plan when carrying the initial error along its first
        metres would hit something (:func:`rejoin_reference`). Default: the controller's choice
        (``lqr`` rejoins; open loop cannot know the error; the path followers run as their users
        run them).

    Returns
    -------
    TrackResult

    Examples
    --------
    >>> from nhplan.control.reference import Reference
    >>> from nhplan.vehicles import Vehicle
    >>> car = Vehicle.preset("car")
    >>> s = np.linspace(0, 5, 101)
    >>> ref = Reference.from_samples(car, np.c_[s, 0 * s, 0 * s], np.ones(101, int), s, ("x", "y", "yaw"))
    >>> r = track(ref, "lqr", disturbances=Disturbances(initial_error=(0, 0.2, 0)))
    >>> r.status, bool(r.position_error < 0.05)
    ('reached', True)
    """
    veh = reference.vehicle
    rng = np.random.default_rng(seed)
    base = disturbances or Disturbances()
    dist = base.trial(rng)
    redraws = 0
    random_start = any(base.initial_sigma)
    while checker is not None and random_start and redraws < MAX_REDRAWS and \
            not checker.exact_valid(_initial_state(reference, dist)[:veh.n])[0]:
        # a start the vehicle could not stand at: draw the trial's initial error again
        dist, redraws = base.trial(rng), redraws + 1
    dt = float(dist.period)
    if not (dt > 0 and math.isfinite(dt)) or not (speed > 0 and math.isfinite(speed)):
        raise NhplanError("the control period and the speed must be positive", entry="period")
    ctl = make_controller(controller, veh, **(controller_options or {})) if isinstance(controller, str) else controller
    plant = Plant(veh, max_steer_rate=dist.max_steer_rate, max_speed=dist.max_speed, steer_bias=dist.steer_bias,
                  substeps=substeps)
    X = _initial_state(reference, dist)
    names = plant_names(veh)
    rejoined = False
    if rejoin is None:
        rejoin = getattr(ctl, "rejoins", False)
    if rejoin and checker is not None:
        reference, rejoined = rejoin_reference(reference, _standing_estimate(X, dist, rng), checker)
    yaw_cols = [j for j, nm in enumerate(names) if nm.endswith("yaw")]
    ts, Xs, Us, Rs = [], [], [], []
    t = 0.0
    event = ""
    status = None
    for seg in reference.segments:
        ctl.begin(seg, plant, dt, speed, X_true=X)
        k = 0
        first = len(ts)               # this segment's first record (trace row 0 is its state)
        trace = [X[None].copy()]
        if math.isfinite(plant.max_steer_rate):
            # standing at the cusp while the servo turns the wheels to the segment's first angle
            target = min(max(ctl.initial_steer(), -veh.max_steer), veh.max_steer)
            while abs(X[-1] - target) > 1e-9 and len(ts) < 10 ** 6:
                ts.append(t)
                Xs.append(X.copy())
                Us.append((0.0, target))
                Rs.append(seg.X[0])
                X = plant.step(X, 0.0, target, dt, trace=trace)
                t += dt
        while True:
            Xhat = X.copy()
            if dist.noise[0]:
                Xhat[:2] += rng.normal(size=2) * dist.noise[0]
            if dist.noise[1]:
                Xhat[yaw_cols] += rng.normal(size=len(yaw_cols)) * dist.noise[1]
            if ctl.finished(k, Xhat):
                break
            v, steer = ctl.command(k, Xhat)
            ts.append(t)
            Xs.append(X.copy())
            Us.append((v, steer))
            Rs.append(ctl.Xr[k] if hasattr(ctl, "Xr") else ctl.segment.X[ctl.i])
            X = plant.step(X, v, steer, dt, speed_slip=dist.speed_slip * rng.normal() if dist.speed_slip else 0.0,
                           lateral_slip=dist.lateral_slip * rng.normal() if dist.lateral_slip else 0.0, trace=trace)
            t += dt
            k += 1
        trace = np.concatenate(trace)
        status, event, bad = _check_motion(veh, checker, trace)
        if status:
            # the run ends where the motion first failed: drop the control periods after it
            keep = first + (bad - 1) // plant.substeps + 1 if bad > 0 else first
            del ts[keep:], Xs[keep:], Us[keep:], Rs[keep:]
            t = ts[-1] + dt if ts else 0.0
            X = trace[bad]
            break
        # the vehicle stops at the segment's end (a cusp) for one period
        t += dt
    ts.append(t)
    Xs.append(X.copy())
    Us.append((0.0, X[-1]))
    Rs.append(reference.segments[-1].X[-1] if status is None else (Rs[-1] if Rs else reference.start))
    T, XX, UU, RR = np.array(ts), np.array(Xs), np.array(Us), np.array(Rs)
    goal = reference.goal
    pos_err = float(np.hypot(*(X[:2] - goal[:2])))
    yaw_err = float(np.abs(wrap(X[yaw_cols] - goal[yaw_cols])).max())
    if status is None:
        ok = pos_err <= tolerance[0] and yaw_err <= tolerance[1]
        status = "reached" if ok else "missed"
    return TrackResult(ctl.name, status, veh, checker.world if checker is not None else None, reference, dist,
                       T, XX, UU, RR, pos_err, yaw_err, _cross_track(reference, XX), event, names, tuple(tolerance),
                       {"bias_estimate": getattr(ctl, "bias", None), "start_redraws": redraws, "rejoined": rejoined})


#: how far along the plan (m) an initial error is carried when judging whether to rejoin first
REJOIN_LOOKAHEAD = 6.0
#: planning budget (s) when the vehicle has to plan again from where it stands
REPLAN_TIME = 5.0
#: standing still, the vehicle averages this many measurements before judging its start
STANDING_MEASUREMENTS = 25


def _standing_estimate(X, dist: Disturbances, rng) -> np.ndarray:
    """The start as the standing vehicle measures it: the mean of a few noisy measurements."""
    E = np.repeat(X[None], STANDING_MEASUREMENTS, axis=0)
    if dist.noise[0]:
        E[:, :2] += rng.normal(size=(len(E), 2)) * dist.noise[0]
    if dist.noise[1]:
        cols = list(range(2, len(X) - 1))           # the yaws (the steering sensor is exact)
        E[:, cols] += rng.normal(size=(len(E), len(cols))) * dist.noise[1]
    return E.mean(axis=0)


def _carried(reference: Reference, start) -> np.ndarray:
    """The plan's first metres moved rigidly by the start's error (what the vehicle would sweep
    if the feedback removed none of it)."""
    R = []
    left = REJOIN_LOOKAHEAD
    for g in reference.segments:
        R.append(g.X[g.s <= left])
        left -= g.length
        if left <= 0:
            break
    R = np.concatenate(R).copy()
    p0 = reference.start
    dyaw = float(wrap(start[2] - p0[2]))
    c, s = math.cos(dyaw), math.sin(dyaw)
    dx, dy = R[:, 0] - p0[0], R[:, 1] - p0[1]
    R[:, 0] = start[0] + c * dx - s * dy
    R[:, 1] = start[1] + s * dx + c * dy
    for j, nm in enumerate(plant_names(reference.vehicle)):
        if nm.endswith("yaw"):
            R[:, j] += dyaw
    return R


def rejoin_reference(reference: Reference, start, checker) -> tuple[Reference, bool]:
    """The reference to track from ``start`` (a plant state, as measured): the plan itself when
    its first :data:`REJOIN_LOOKAHEAD` metres, moved rigidly by the start's error, are
    collision-free (the feedback has room to remove the error); otherwise the steering
    method's local path from ``start`` to the plan's start (the first of its candidates whose
    samples pass the exact check and the limits) followed by the plan; and when there is none,
    a new plan for tracking from ``start`` to the goal (:data:`REPLAN_TIME` seconds). Returns the
    reference and whether it changed."""
    from nhplan.planning.chain import PathChain
    from nhplan.planning.pipeline import steering_for
    from nhplan.control.reference import STEER_RESERVE, tracking_vehicle
    veh = reference.vehicle
    if checker.exact_valid(_carried(reference, start)[:, :veh.n]).all():
        return reference, False
    names = veh.configuration_names
    cols = [plant_names(veh).index(c) for c in names]
    steering = steering_for(tracking_vehicle(veh, STEER_RESERVE, 0.0))
    a, b = np.asarray(start, dtype=float)[cols], reference.start[cols]
    for piece in steering.candidates(a, b):
        S, g, s = PathChain([piece]).sample(0.05)
        ok = checker.exact_valid(veh.pose_states(S)).all()
        if veh.steer_column is not None:
            ok = ok and bool(np.all(np.abs(S[:, veh.steer_column]) <= veh.max_steer))
        if ok and len(S) > 1 and s[-1] > 1e-6:
            head = Reference.from_samples(veh, S, g, s, names)
            return Reference(veh, head.segments + reference.segments, head.start, reference.goal), True
    # no local way back: plan again from where the vehicle is (what a driver would do)
    from nhplan.control.reference import plan_for_tracking
    r = plan_for_tracking(checker.world, veh, a, reference.goal[cols], time_limit=REPLAN_TIME, seed=0)
    if r.solved:
        return Reference.from_plan(r), True
    return reference, False


def _initial_state(reference: Reference, dist: Disturbances) -> np.ndarray:
    X = reference.start.copy()
    dx, dy, dyaw = dist.initial_error
    th = X[2]
    X[0] += dx * math.cos(th) - dy * math.sin(th)
    X[1] += dx * math.sin(th) + dy * math.cos(th)
    names = plant_names(reference.vehicle)
    for j, nm in enumerate(names):
        if nm.endswith("yaw"):
            X[j] += dyaw
    X[-1] += dist.initial_steer
    return X


def _check_motion(vehicle, checker, trace):
    """(status, event, index) of the first jack-knife or collision along the sub-steps
    ``trace`` (its row 0 is the segment's first state); (None, "", -1) when there is none."""
    first, status = len(trace), None
    if vehicle.trailers:
        bad = np.abs(vehicle.hitch_angles(trace[:, :vehicle.n])).max(axis=1) >= vehicle.max_hitch_angle
        if bad.any():
            first, status = int(np.argmax(bad)), "jack-knife"
    if checker is not None:
        ok = checker.exact_valid(trace[:first, :vehicle.n])
        if not ok.all():
            first, status = int(np.argmin(ok)), "collision"
    if status is None:
        return None, "", -1
    x, y, yaw = trace[first, :3]
    what = (f"hitch angle over {math.degrees(vehicle.max_hitch_angle):.0f} deg" if status == "jack-knife"
            else "hit an obstacle")
    return status, f"{what} at x={x:.2f}, y={y:.2f}, yaw={math.degrees(yaw):.1f} deg", first


def _cross_track(reference: Reference, X) -> float:
    """Largest distance of the executed reference point from the reference path (its samples
    joined by straight pieces): for each executed point, the exact distance to the two pieces
    beside its nearest sample (an upper bound on the distance to the path; equal to it when the
    samples are dense, as a plan's are)."""
    from scipy.spatial import cKDTree
    R = reference.states()[:, :2]
    P = X[:, :2]
    if len(R) < 2:
        return float(np.hypot(*(P - R[0]).T).max())
    i = cKDTree(R).query(P)[1]
    best = np.full(len(P), np.inf)
    for a_idx in (np.maximum(i - 1, 0), np.minimum(i, len(R) - 2)):
        a, b = R[a_idx], R[a_idx + 1]
        ab = b - a
        u = np.clip(((P - a) * ab).sum(axis=1) / np.maximum((ab ** 2).sum(axis=1), 1e-18), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(a + u[:, None] * ab - P).T))
    return float(best.max())


@dataclass
class MonteCarlo:
    """Trials of several controllers on the same disturbances (trial ``i`` of every controller
    draws from seed ``seed + i``)."""

    runs: dict            # controller -> list of TrackResult
    trials: int
    seed: int

    def summary(self) -> dict:
        out = {}
        for name, runs in self.runs.items():
            pe = np.array([r.position_error for r in runs])
            he = np.degrees([r.heading_error for r in runs])
            ct = np.array([r.max_cross_track for r in runs])
            out[name] = {"trials": len(runs), "success_rate": float(np.mean([r.reached for r in runs])),
                         "collisions": int(sum(r.status == "collision" for r in runs)),
                         "jack_knifes": int(sum(r.status == "jack-knife" for r in runs)),
                         "final_position_error": {"median": float(np.median(pe)), "p95": float(np.percentile(pe, 95)),
                                                  "max": float(pe.max())},
                         "final_heading_error_deg": {"median": float(np.median(he)),
                                                     "p95": float(np.percentile(he, 95)), "max": float(he.max())},
                         "max_cross_track": {"median": float(np.median(ct)), "max": float(ct.max())}}
        return out

    def table(self) -> str:
        rows = ["controller      success  collisions  jack-knifes  final error median / p95 (m)   heading p95 (deg)"]
        for name, s in self.summary().items():
            rows.append(f"{name:<15} {100 * s['success_rate']:6.1f}%  {s['collisions']:10d}  {s['jack_knifes']:11d}  "
                        f"{s['final_position_error']['median']:.3f} / {s['final_position_error']['p95']:.3f}"
                        f"{'':17}{s['final_heading_error_deg']['p95']:.2f}")
        return "\n".join(rows)


def monte_carlo(reference: Reference, controllers=("lqr",), *, trials: int = 100, seed: int = 0,
                progress=None, **options) -> MonteCarlo:
    """:func:`track` ``trials`` times per controller, trial ``i`` seeded ``seed + i`` for all of
    them (the same initial error, bias and noise for every controller). ``progress(i, n)`` is
    called after each trial."""
    runs = {c: [] for c in controllers}
    for i in range(trials):
        for c in controllers:
            runs[c].append(track(reference, c, seed=seed + i, **options))
        if progress is not None:
            progress(i + 1, trials)
    return MonteCarlo(runs, trials, seed)
