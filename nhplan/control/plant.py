"""The vehicle as it really moves: the true kinematics with a steering servo, for simulation.

The simulated state is the vehicle's state with the actual steering angle last
(:func:`plant_names`): ``(x, y, yaw, steer)`` for the car, ``(x, y, yaw, steer)`` for
car-steer (its own state), ``(x, y, yaw, trailer1_yaw, ..., steer)`` for trailers (the
planner's configuration). A controller commands a speed ``v`` (m/s, signed) and a steering
angle; the servo turns the wheels towards the command at most ``max_steer_rate`` rad/s
(instantly when infinite) and no further than the mechanical limit ``max_steer``. The wheels
then point at ``steer + steer_bias`` (a misaligned steering). With wheel slip the rear axle
also moves sideways at ``lateral_slip`` m/s and its speed is scaled by ``1 + speed_slip``;
every trailer's axle rolls without slipping behind the axle towing it
(:func:`nhplan.vehicles.trailer_yaw_rates`, applied to the direction in which the car's axle
really moves).
"""

from __future__ import annotations

import math

import numpy as np

from nhplan.vehicles import Vehicle, trailer_yaw_rates


def plant_names(vehicle: Vehicle) -> tuple[str, ...]:
    """Names of the simulated state's columns (the vehicle's state, then ``steer``)."""
    return vehicle.state_names if vehicle.model == "car-steer" else vehicle.state_names + ("steer",)


def vehicle_rates(vehicle: Vehicle, X, v, steer, lateral=0.0) -> np.ndarray:
    """Time derivative of the vehicle's state part ``(..., n)`` of plant states ``X (..., n+)``
    moving at speed ``v`` with the wheels at ``steer`` (arrays broadcast) and a sideways slip
    ``lateral`` (m/s) of the car's axle."""
    X = np.asarray(X, dtype=float)
    th = X[..., 2]
    v = np.asarray(v, dtype=float)
    lateral = np.asarray(lateral, dtype=float)
    c, s = np.cos(th), np.sin(th)
    out = np.empty(np.broadcast_shapes(X.shape[:-1], v.shape, np.shape(steer)) + (vehicle.n,))
    out[..., 0] = v * c - lateral * s
    out[..., 1] = v * s + lateral * c
    out[..., 2] = v * np.tan(steer) / vehicle.wheelbase
    if vehicle.model == "car-steer":
        out[..., 3] = 0.0          # the servo moves the steering; see Plant.step
    if vehicle.trailers:
        # the car's axle moves along psi at speed |(v, lateral)|, signed like v
        psi = th + np.arctan2(lateral, np.where(v == 0, 1.0, np.abs(v))) * np.where(v < 0, -1.0, 1.0)
        speed = np.sign(v) * np.hypot(v, lateral)
        yaws = [psi] + [X[..., 3 + i] for i in range(len(vehicle.trailers))]
        rates = trailer_yaw_rates(yaws, vehicle.hitches)
        for i, r in enumerate(rates):
            out[..., 3 + i] = speed * r
    return out


class Plant:
    """The simulated vehicle: :func:`vehicle_rates` integrated by RK4 over a control period.

    Parameters
    ----------
    vehicle : Vehicle
    max_steer_rate : float
        Servo rate limit (rad/s); ``inf``: the wheels take the commanded angle at once.
    max_speed : float
        Speed limit (m/s) applied to every command.
    steer_bias : float
        Wheel angle minus steering angle (rad): a misaligned steering the controllers do not know.
    substeps : int
        RK4 steps per control period.

    Examples
    --------
    >>> p = Plant(Vehicle.preset("car"))
    >>> X = p.step(np.array([0.0, 0, 0, 0]), 1.0, 0.0, 0.5)
    >>> [round(float(a), 6) for a in X]
    [0.5, 0.0, 0.0, 0.0]
    """

    def __init__(self, vehicle: Vehicle, *, max_steer_rate: float = math.inf, max_speed: float = math.inf,
                 steer_bias: float = 0.0, substeps: int = 4):
        self.vehicle = vehicle
        self.names = plant_names(vehicle)
        self.steer_index = len(self.names) - 1
        self.max_steer_rate = float(max_steer_rate)
        self.max_speed = float(max_speed)
        self.steer_bias = float(steer_bias)
        self.substeps = int(substeps)
        self._hitches = np.array(vehicle.hitches + (1.0,), dtype=float)

    def servo(self, steer: float, command: float, dt: float) -> float:
        """The steering angle after ``dt`` seconds of the servo chasing ``command``."""
        lim = self.vehicle.max_steer
        target = min(max(command, -lim), lim)
        step = self.max_steer_rate * dt
        return target if not math.isfinite(step) else steer + min(max(target - steer, -step), step)

    def step(self, X, v: float, steer_command: float, dt: float, *, speed_slip: float = 0.0,
             lateral_slip: float = 0.0, trace: list | None = None) -> np.ndarray:
        """The plant state after one control period ``dt`` with the command held (zero-order
        hold), by ``substeps`` RK4 steps (compiled: :mod:`nhplan.control._kernels`). ``trace``:
        a list the sub-steps' states are appended to (an array ``(substeps, m)`` per call), for
        the collision check along the motion."""
        from nhplan.control._kernels import advance
        X = np.array(X, dtype=float)
        v = min(max(float(v), -self.max_speed), self.max_speed) * (1.0 + speed_slip)
        h = dt / self.substeps
        out = np.empty((self.substeps, len(X)))
        veh = self.vehicle
        advance(X, pose_count(veh), veh.wheelbase, self._hitches, v, lateral_slip * abs(v), float(steer_command),
                veh.max_steer, self.max_steer_rate * h, self.steer_bias, h, self.substeps, out)
        if trace is not None:
            trace.append(out)
        return X

    def step_reference(self, X, v: float, steer_command: float, dt: float, lateral: float = 0.0) -> np.ndarray:
        """:meth:`step` in numpy through :func:`vehicle_rates` (slow; the tests' check on the
        compiled kernel)."""
        X = np.array(X, dtype=float)
        v = min(max(float(v), -self.max_speed), self.max_speed)
        h = dt / self.substeps
        p = pose_count(self.vehicle)
        for _ in range(self.substeps):
            X[-1] = self.servo(X[-1], steer_command, h)
            wheel = X[-1] + self.steer_bias

            def f(Y):
                return vehicle_rates(self.vehicle, Y, v, wheel, lateral * abs(v))[:p]

            k1 = f(X)
            k2 = f(_add(X, 0.5 * h, k1, p))
            k3 = f(_add(X, 0.5 * h, k2, p))
            k4 = f(_add(X, h, k3, p))
            X[:p] += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return X


def _add(X, h, k, n):
    Y = X.copy()
    Y[:n] = X[:n] + h * k
    return Y


def pose_count(vehicle: Vehicle) -> int:
    """How many leading plant columns the steering does not set: x, y, yaw and the trailers'
    yaws (the state a tracking controller feeds back; the steering angle is its input)."""
    return 3 + len(vehicle.trailers)


def jacobians(vehicle: Vehicle, X, v, steer, eps: float = 1e-6):
    """Linearisation of :func:`vehicle_rates` about plant states ``X (N, n+)`` and inputs
    ``(v, steer) (N,)``: ``A (N, p, p)`` with respect to the pose part (:func:`pose_count`) and
    ``B (N, p, 2)`` with respect to (speed, steering angle), by central differences (to ~1e-9
    for these smooth fields)."""
    X = np.asarray(X, dtype=float)
    v = np.asarray(v, dtype=float)
    steer = np.asarray(steer, dtype=float)
    p = pose_count(vehicle)

    def f(Y, vv, ss):
        return vehicle_rates(vehicle, Y, vv, ss)[..., :p]

    A = np.zeros((len(X), p, p))
    for j in range(p):
        dX = np.zeros(X.shape[1])
        dX[j] = eps
        A[:, :, j] = (f(X + dX, v, steer) - f(X - dX, v, steer)) / (2 * eps)
    B = np.stack([(f(X, v + eps, steer) - f(X, v - eps, steer)) / (2 * eps),
                  (f(X, v, steer + eps) - f(X, v, steer - eps)) / (2 * eps)], axis=-1)
    return A, B
