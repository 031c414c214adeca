"""Configuration spaces: what the holonomic stage plans in and how the planner checks states.

Two implementations of one small interface, in the spirit of OMPL's state spaces:

* :class:`SE2Space` — the car (``car``, ``dubins``): poses (x, y, yaw); OMPL's
  ``SE2StateSpace``, whose distance weighs a radian as ``rotation_weight`` metres.
* :class:`ArticulatedSpace` — ``car-steer`` and ``trailers``: configurations
  (:attr:`~nhplan.vehicles.Vehicle.configuration_names`: position, heading, trailer yaws, the
  steering angle), planned in holonomic coordinates ``h`` = (x, y, rho yaw, rho hitch_1 ...,
  l steer) of a ``RealVectorStateSpace``: every angle scaled to metres (``rho``: half the
  vehicle's reach; ``l``: the wheelbase), so that distances approximate body motion; hitch and
  steering angles bounded by ``LIMIT_FRACTION`` of their limits (the open set subdivision needs).

Interface (what the stages use):

``kind``, ``bounds``
    OMPL's space (:func:`nhplan.planning._ompl.solve`) and its bounds.
``names``, ``n``, ``steer_column``
    The configuration's coordinates.
``configuration(q)``
    A configuration from a pose, a vehicle state or a configuration.
``to_h(P)``, ``from_h(H)``
    Configurations ``(K, n)`` <-> OMPL coordinates ``(K, d)`` (the identity for SE(2)).
``interpolator(P)``
    ``at(u)``: the configuration at fraction ``u`` of a polyline of configurations, by the
    space's distance (what subdivision splits).
``validity(checker, margin, step)``
    The scalar state check and the vectorised motion check OMPL calls, on OMPL coordinates.
``valid(checker, P, margin)``
    The fast conservative check of configurations ``(K, n)``: collision, hitch and steering limits.
``limit_problem(q)``
    Why a configuration breaks a limit the collision check does not see, or None.
"""

from __future__ import annotations

import math

import numpy as np

from nhplan.geometry import wrap_angle

#: hitch and steering angles of the holonomic path stay within this share of their limits: the
#: path must lie in the open set where the steering is defined and locally controllable
LIMIT_FRACTION = 0.8

#: yaw bounds of the articulated holonomic space, in turns either way (a path may wind)
YAW_TURNS = 1.5


def interpolate_polyline(P: np.ndarray, u, d: np.ndarray) -> np.ndarray:
    """States at fractions ``u`` of a polyline ``P`` ``(K, n)`` whose consecutive vertices are
    ``d`` ``(K - 1,)`` apart, linear in every coordinate between vertices."""
    c = np.concatenate([[0.0], np.cumsum(d)])
    L = c[-1] if c[-1] > 0 else 1.0
    t = np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * L
    return np.stack([np.interp(t, c, P[:, k]) for k in range(P.shape[1])], axis=-1)


def segment_states(a, b, reach: float, step: float) -> np.ndarray:
    """States along the SE(2) straight motion a -> b, no body point moving more than ``step``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    dth = float(wrap_angle(b[2] - a[2]))
    d = math.hypot(b[0] - a[0], b[1] - a[1]) + reach * abs(dth)
    n = max(2, int(math.ceil(d / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return a[None, :3] + t * np.array([b[0] - a[0], b[1] - a[1], dth])[None, :]


class SE2Space:
    """The car's poses (x, y, yaw) in OMPL's ``SE2StateSpace``; motions are straight in (x, y)
    with the yaw along the shorter arc."""

    kind = "se2"
    names = ("x", "y", "yaw")
    n = 3
    steer_column = None

    def __init__(self, vehicle, bounds):
        self.vehicle = vehicle
        self.bounds = tuple(float(v) for v in bounds)
        self.reach = vehicle.reach
        #: metres per radian in OMPL's distance: half the reach (OMPL's default, 0.5, at least)
        self.rotation_weight = max(0.5, 0.5 * self.reach)

    def configuration(self, q) -> np.ndarray:
        return np.asarray(q, dtype=float).ravel()[:3].copy()

    def to_h(self, P) -> np.ndarray:
        return np.atleast_2d(np.asarray(P, dtype=float))

    def from_h(self, H) -> np.ndarray:
        return np.atleast_2d(np.asarray(H, dtype=float))

    def interpolator(self, P):
        """``at(u)``: the configuration at fraction ``u`` of the polyline ``P`` ``(K, 3)`` by the
        distance |xy| + reach |dyaw| (the farthest body point's travel)."""
        P = np.asarray(P, dtype=float)
        d = np.hypot(np.diff(P[:, 0]), np.diff(P[:, 1])) + self.reach * np.abs(np.diff(P[:, 2]))
        return lambda u: interpolate_polyline(P, [u], d)[0]

    def validity(self, checker, margin: float, step: float):
        """``(is_valid(x, y, yaw), motion(a, b))`` at clearance ``margin``; motions checked with no
        body point moving more than ``step`` between checks (one numba call for one body)."""
        is_valid = checker.scalar_checker(margin)
        reach = self.reach
        if len(checker.vehicle.bodies) == 1:
            def motion(a, b):     # bisection order, early exit
                return checker.segment_free(a, b, reach, step, margin)
        else:
            def motion(a, b):
                return bool(checker.valid(segment_states(a, b, reach, step), margin).all())
        return is_valid, motion

    def valid(self, checker, P, margin: float = 0.0) -> np.ndarray:
        return checker.valid(np.atleast_2d(P), margin)

    def limit_problem(self, q) -> str | None:
        return None


class ArticulatedSpace:
    """Configurations of ``car-steer`` and ``trailers`` vehicles and their holonomic coordinates
    (see the module docstring)."""

    kind = "real"

    def __init__(self, vehicle, bounds, limit_fraction: float = LIMIT_FRACTION):
        self.vehicle = v = vehicle
        self.names = vehicle.configuration_names
        self.n = len(self.names)
        self.steer_column = vehicle.steer_column
        self.max_steer = vehicle.max_steer
        self.reach = vehicle.reach
        self.chain = vehicle.chained_form()
        self.N = len(vehicle.trailers)
        self.rho = max(0.5, 0.5 * self.reach)
        self.limit_fraction = limit_fraction
        xmin, ymin, xmax, ymax = bounds
        yaw = 2 * math.pi * YAW_TURNS * self.rho
        hm = limit_fraction * v.max_hitch_angle * self.rho
        sm = limit_fraction * self.max_steer * v.wheelbase       # the steering angle, last
        self.low = np.array([xmin, ymin, -yaw] + [-hm] * self.N + [-sm])
        self.high = np.array([xmax, ymax, yaw] + [hm] * self.N + [sm])
        self.bounds = (self.low, self.high)

    def configuration(self, q) -> np.ndarray:
        return self.vehicle.configuration(q)

    def pose_states(self, P) -> np.ndarray:
        return self.vehicle.pose_states(P)

    def to_h(self, P) -> np.ndarray:
        P = np.atleast_2d(np.asarray(P, dtype=float))
        H = np.empty((len(P), len(self.low)))
        H[:, :2] = P[:, :2]
        H[:, 2] = self.rho * P[:, 2]
        if self.N:
            yaws = P[:, 2:3 + self.N]
            H[:, 3:-1] = self.rho * wrap_angle(yaws[:, :-1] - yaws[:, 1:])
        H[:, -1] = self.vehicle.wheelbase * P[:, self.steer_column]
        return H

    def from_h(self, H) -> np.ndarray:
        H = np.atleast_2d(np.asarray(H, dtype=float))
        P = np.zeros((len(H), self.n))
        P[:, :2] = H[:, :2]
        P[:, 2] = H[:, 2] / self.rho
        if self.N:
            P[:, 3:3 + self.N] = P[:, 2:3] - np.cumsum(H[:, 3:-1] / self.rho, axis=1)
        P[:, self.steer_column] = H[:, -1] / self.vehicle.wheelbase
        return P

    def in_bounds(self, q) -> bool:
        """Whether the hitch and steering angles of ``q`` lie where the holonomic path is kept."""
        h = self.to_h(q)[0]
        return not (np.any(h[3:] < self.low[3:] - 1e-12) or np.any(h[3:] > self.high[3:] + 1e-12))

    def interpolator(self, P):
        """``at(u)``: the configuration at fraction ``u`` of the polyline ``P`` ``(K, n)``,
        linear and Euclidean in the holonomic coordinates."""
        H = self.to_h(P)
        d = np.linalg.norm(np.diff(H, axis=0), axis=1)
        return lambda u: self.from_h(interpolate_polyline(H, [u], d))[0]

    def segment(self, a, b, step: float) -> np.ndarray:
        """Configurations along the straight motion a -> b (h coordinates), no footprint point
        moving more than about ``step`` between two of them."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        d = b - a
        ang = np.abs(d[2:-1]).sum() / self.rho
        D = math.hypot(d[0], d[1]) + self.reach * ang
        k = max(2, int(math.ceil(D / step)) + 1)
        t = np.linspace(0.0, 1.0, k)[:, None]
        return self.from_h(a[None, :] + t * d[None, :])

    def validity(self, checker, margin: float, step: float):
        """``(is_valid(*h), motion(a, b))`` on holonomic coordinates at clearance ``margin``."""
        def motion(a, b):
            return bool(self.valid(checker, self.segment(a, b, step), margin).all())

        def is_valid(*h):
            return checker.is_valid(self.pose_states(self.from_h(np.asarray(h))[0]), margin)
        return is_valid, motion

    def within_steer(self, P, slack: float = 1e-9) -> np.ndarray:
        return np.abs(np.asarray(P)[..., self.steer_column]) <= self.max_steer + slack

    def valid(self, checker, P, margin: float = 0.0) -> np.ndarray:
        """Fast conservative validity (collision, hitch limits, steering limit) of ``(K, n)``."""
        P = np.atleast_2d(P)
        return checker.valid(self.pose_states(P), margin) & self.within_steer(P)

    def limit_problem(self, q) -> str | None:
        if not self.within_steer(q):
            return f"steering angle beyond +-{math.degrees(self.max_steer):.1f} deg"
        return None


def configuration_space(vehicle, bounds):
    """The configuration space the planner uses for ``vehicle`` in a world of ``bounds``."""
    return ArticulatedSpace(vehicle, bounds) if vehicle.steer_column is not None else SE2Space(vehicle, bounds)
