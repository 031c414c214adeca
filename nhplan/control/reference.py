"""The reference a controller tracks: a planned path cut at its cusps into segments.

At a cusp the reference speed is zero and the linearisation along the path loses its
controllability (thesis ch. 7), so every segment between cusps is tracked on its own, in its
gear, and the vehicle stops at its end before the next begins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nhplan.control.plant import plant_names
from nhplan.errors import NhplanError


@dataclass
class Segment:
    """One gear's stretch of the reference.

    Attributes
    ----------
    s : ndarray (M,)
        Arc length of the reference point from the segment's start (m), increasing.
    X : ndarray (M, m)
        Plant states (:func:`nhplan.control.plant.plant_names`): the pose, the trailers' yaws
        and the steering angle that drives the path (angles unwrapped).
    gear : int
        +1 forward, -1 reverse.
    """

    s: np.ndarray
    X: np.ndarray
    gear: int

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def at(self, s) -> np.ndarray:
        """Plant states at arc lengths ``s`` (clamped to the segment), linear between samples."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return np.stack([np.interp(s, self.s, self.X[:, j]) for j in range(self.X.shape[1])], axis=-1)


@dataclass
class Reference:
    """A planned path as segments between cusps, for :func:`nhplan.control.track`.

    Build it with :meth:`from_plan` (a :class:`~nhplan.result.PlanResult`) or :meth:`from_json`
    (an ``nhplan-path/1`` document).
    """

    vehicle: object
    segments: list
    start: np.ndarray
    goal: np.ndarray

    @property
    def length(self) -> float:
        return float(sum(g.length for g in self.segments))

    @property
    def max_steer(self) -> float:
        """The largest wheel angle (rad) the reference asks for."""
        return float(max(np.abs(g.X[:, -1]).max() for g in self.segments))

    @property
    def cusps(self) -> int:
        return max(0, len(self.segments) - 1)

    def states(self) -> np.ndarray:
        """All reference plant states, segment after segment ``(K, m)``."""
        return np.concatenate([g.X for g in self.segments])

    @classmethod
    def from_plan(cls, result) -> "Reference":
        if not result.solved:
            raise NhplanError(f"the plan is not solved ({result.status}): nothing to track", entry="plan")
        return cls.from_samples(result.vehicle, result.samples, result.gear, result.s, result.names)

    @classmethod
    def from_json(cls, doc: dict, vehicle, offset=(0.0, 0.0), file: str | None = None) -> "Reference":
        """From an ``nhplan-path/1`` document (``nhplan plan --json``), in a map's local frame
        (``offset`` subtracted from x, y)."""
        def bad(msg, entry=None):
            return NhplanError(msg, file=file, entry=entry)
        if not isinstance(doc, dict) or doc.get("format") != "nhplan-path/1":
            raise bad("not an nhplan path (expected format: nhplan-path/1, as `nhplan plan --json` writes)",
                      entry="format")
        if doc.get("status") != "solved":
            raise bad(f"the plan is not solved ({doc.get('status')!r}): nothing to track", entry="status")
        names = doc.get("state_names")
        want = tuple(vehicle.configuration_names)
        if not isinstance(names, list):
            raise bad("missing the list of state names", entry="state_names")
        if tuple(names) != want:
            raise bad(f"states {names} are not those of vehicle {vehicle.name!r} {list(want)}: the plan is for "
                      f"another vehicle (give --vehicle)", entry="state_names")
        try:
            S = np.array(doc["samples"], dtype=float)
            g = np.array(doc["direction"], dtype=float)
            s = np.array(doc["s"], dtype=float)
        except (KeyError, TypeError, ValueError) as e:
            raise bad(f"samples, direction and s must be lists of numbers ({e})", entry="samples") from None
        if S.ndim != 2 or S.shape[1] != len(names) or len(S) < 2 or g.shape != (len(S),) or s.shape != (len(S),):
            raise bad(f"expected samples of {len(names)} numbers each, with one direction and one s per sample "
                      f"(at least 2)", entry="samples")
        if not (np.isfinite(S).all() and np.isfinite(s).all() and np.isin(g, (-1, 1)).all()):
            raise bad("samples and s must be finite, directions +1 or -1", entry="samples")
        if np.any(np.diff(s) < 0):
            raise bad("arc length s must not decrease", entry="s")
        if doc.get("angle_unit", "rad") == "deg":
            for i, nm in enumerate(names):
                if nm not in ("x", "y"):
                    S[:, i] = np.radians(S[:, i])
        S[:, 0] -= offset[0]
        S[:, 1] -= offset[1]
        return cls.from_samples(vehicle, S, g.astype(int), s, tuple(names))

    @classmethod
    def from_samples(cls, vehicle, S, gear, s, names) -> "Reference":
        """From dense path samples ``(M, len(names))``, gears and arc lengths."""
        S = np.asarray(S, dtype=float)
        gear = np.asarray(gear, dtype=int)
        s = np.asarray(s, dtype=float)
        names = tuple(names)
        derived = "steer" not in names          # the car: its wheel angle comes from the path
        X = np.empty((len(S), len(plant_names(vehicle))))
        for j, nm in enumerate(plant_names(vehicle)):
            if nm in names:
                X[:, j] = S[:, names.index(nm)]
            elif nm == "steer":     # the car: the wheel angle that gives the path's curvature
                dyaw = np.diff(np.unwrap(S[:, 2]))
                ds = np.maximum(np.diff(s), 1e-12)
                kappa = gear[:-1] * dyaw / ds
                X[:-1, j] = np.arctan(vehicle.wheelbase * kappa)
                X[-1, j] = X[-2, j] if len(S) > 1 else 0.0
        for j, nm in enumerate(plant_names(vehicle)):
            if nm.endswith("yaw"):
                X[:, j] = np.unwrap(X[:, j])
        change = np.flatnonzero(gear[1:-1] != gear[:-2]) + 1 if len(gear) > 2 else np.zeros(0, int)
        bounds = np.r_[0, change, len(S) - 1]
        segments = []
        for a, b in zip(bounds[:-1], bounds[1:]):
            if s[b] - s[a] <= 1e-9:
                continue
            Xs = X[a:b + 1].copy()
            if derived:
                # the last sample's wheel angle: the one that ends the segment's last interval
                Xs[-1, -1] = Xs[-2, -1]
            ss = s[a:b + 1] - s[a]
            # samples at one arc length (the wheels turned at rest, at a cusp or an end): the last
            # of them, the angle the vehicle rolls on with (the tracker turns the wheels standing)
            keep = np.r_[ss[1:] > ss[:-1], True]
            segments.append(Segment(ss[keep], Xs[keep], int(gear[a])))
        if not segments:
            raise NhplanError("the plan has no motion to track (start = goal)", entry="plan")
        return cls(vehicle, segments, X[0].copy(), X[-1].copy())


#: wheel angle (rad) a plan made for tracking leaves to the feedback at the steering limit
STEER_RESERVE = math.radians(5.0)
#: room (m) a plan made for tracking keeps around the footprint, where the ends allow it
TRACKING_CLEARANCE = 0.10
#: share of the start's and goal's clearance the tracking room may take
CLEARANCE_SHARE = 0.8


def tracking_vehicle(vehicle, steer_reserve: float = STEER_RESERVE, clearance: float = 0.0):
    """The vehicle to plan a path for when it is to be tracked: its turning radius that of
    ``max_steer - steer_reserve`` (a path at the steering limit leaves a feedback no authority:
    with the wheels misaligned by ``b`` the car cannot turn tighter than ``max_steer - |b|``
    allows), and every body grown by ``clearance`` on each side (the certified path then keeps
    that room for the tracking error).

    Examples
    --------
    >>> from nhplan.vehicles import Vehicle
    >>> car = Vehicle.preset("car")
    >>> v = tracking_vehicle(car, math.radians(5), 0.1)
    >>> round(math.degrees(car.max_steer - v.max_steer), 6), v.body.width
    (5.0, 2.0)
    """
    from dataclasses import replace
    from nhplan.vehicles import Body
    limit = vehicle.max_steer - steer_reserve
    if limit <= math.radians(1.0):
        raise NhplanError(f"a steering reserve of {math.degrees(steer_reserve):g} deg leaves no steering "
                          f"(max steer {math.degrees(vehicle.max_steer):.1f} deg)", entry="steer_reserve")

    def grow(b):
        if b.radius is not None:
            return Body(radius=b.radius + clearance)
        return Body(b.length + 2 * clearance, b.width + 2 * clearance, b.rear_overhang + clearance)

    trailers = tuple(replace(t, body=grow(t.body)) for t in vehicle.trailers)
    return replace(vehicle, min_turning_radius=vehicle.wheelbase / math.tan(limit), body=grow(vehicle.body),
                   trailers=trailers)


def plan_for_tracking(world, vehicle, start, goal, *, steer_reserve: float = STEER_RESERVE,
                      clearance: float | None = None, **plan_options):
    """Plan a path meant to be tracked (:func:`tracking_vehicle`): ``clearance`` defaults to
    :data:`TRACKING_CLEARANCE`, or less where the start or goal has less room (80 % of it).
    Returns the :class:`~nhplan.result.PlanResult`, for ``vehicle`` (samples checked for the
    real footprint too), with ``stats["tracking"]`` saying what was reserved."""
    from nhplan.collision import CollisionChecker
    from nhplan.planning import plan
    if clearance is None:
        cc = CollisionChecker(world, vehicle)
        room = cc.clearance(np.array([vehicle.complete_state(start), vehicle.complete_state(goal)]))
        clearance = max(0.0, min(TRACKING_CLEARANCE, CLEARANCE_SHARE * float(np.min(room))))
    tv = tracking_vehicle(vehicle, steer_reserve, clearance)
    r = plan(world, tv, start, goal, **plan_options)
    r.vehicle = vehicle
    r.stats["tracking"] = {"steer_reserve_deg": math.degrees(steer_reserve), "clearance": clearance,
                           "planned_turning_radius": tv.min_turning_radius}
    return r


def wrap(a):
    """Angles into [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi
