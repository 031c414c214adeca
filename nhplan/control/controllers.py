"""Controllers that drive a vehicle along a reference segment (between two cusps).

Each controller is a small object: :meth:`begin` prepares a segment, :meth:`command` turns a
measured plant state into a speed and a steering-angle command, :meth:`finished` says when the
segment is done. Two kinds:

- **time-indexed** (``open-loop``, ``lqr``): the reference is a trajectory ``x_r(t)`` at the
  nominal speed; the segment lasts its nominal duration;
- **path-indexed** (``pure-pursuit``, ``stanley``, the controllers Nav2 and PythonRobotics users
  pick): they follow the segment's geometry and stop where it ends.

Reversing: a car backing up is a car driving forwards whose steered wheels trail its reference
point; the path-followers are written for that "virtual forward" car (heading ``yaw + pi``,
wheel angle negated), the LQR linearises the true model in either gear.
"""

from __future__ import annotations

import math

import numpy as np

from nhplan.control.plant import jacobians, pose_count
from nhplan.control.reference import wrap
from nhplan.errors import NhplanError

CONTROLLERS = ("open-loop", "lqr", "pure-pursuit", "stanley")


class _TimeIndexed:
    """The segment as a trajectory at the nominal speed: ``N`` control periods of ``dt``."""

    def begin(self, segment, plant, dt: float, speed: float, X_true=None):
        self.segment, self.plant, self.dt = segment, plant, dt
        s = self._arc_lengths(segment, plant, dt, speed)
        self.N = len(s) - 1
        self.Xr = segment.at(s)
        self.vr = segment.gear * np.diff(s) / dt            # (N,) reference speeds
        self.steer_r = self.Xr[:, -1]

    def finished(self, k: int, Xhat) -> bool:
        return k >= self.N

    def initial_steer(self) -> float:
        """The steering command to turn the wheels to, standing, before the segment starts."""
        return float(self.steer_r[0])

    @staticmethod
    def _arc_lengths(segment, plant, dt, speed):
        """Arc length at every control instant: the nominal speed, slowed where the wheel angle
        changes faster along the path than the servo can turn it (``|dsteer/ds| v <= 0.8 x
        max_steer_rate``; car-steer plans may turn the wheels almost standing still)."""
        L = segment.length
        if not math.isfinite(plant.max_steer_rate):
            n = max(1, int(math.ceil(L / (speed * dt) - 1e-9)))
            s = np.minimum(np.arange(n + 1) * speed * dt, L)
            s[-1] = L
            return s
        rate = np.abs(np.gradient(segment.X[:, -1], segment.s)) if len(segment.s) > 2 else np.zeros(len(segment.s))
        cap = np.minimum(speed, 0.8 * plant.max_steer_rate / np.maximum(rate, 1e-9))
        out = [0.0]
        while out[-1] < L - 1e-12:
            v = max(float(np.interp(out[-1], segment.s, cap)), 0.02 * speed)
            out.append(min(out[-1] + v * dt, L))
        return np.array(out if len(out) > 1 else [0.0, L])


class OpenLoop(_TimeIndexed):
    """The plan's own inputs, without feedback (the thesis' Fig. 7.1).

    Vehicles whose steering angle is a state (car-steer, trailers) are driven by the plan's
    steering *rates*: the wheel angle is the actual initial angle plus their integral, so an
    initial steering error stays for the whole manoeuvre. The car's plan is its curvature: the
    wheels are commanded to the reference angle.
    """

    name = "open-loop"

    def __init__(self):
        self._offset = None

    def begin(self, segment, plant, dt, speed, X_true=None):
        super().begin(segment, plant, dt, speed)
        if self._offset is None:
            self._offset = 0.0
            if plant.vehicle.steer_column is not None and X_true is not None:   # steering is a state
                self._offset = float(X_true[-1] - segment.X[0, -1])

    def command(self, k, Xhat):
        return self.vr[k], self.steer_r[k] + self._offset

    def initial_steer(self) -> float:
        return float(self.steer_r[0] + self._offset)


class LQR(_TimeIndexed):
    """Time-varying LQR on the linearisation along the reference segment.

    The error ``e = x - x_r(t)`` of the pose part (x, y, yaw, trailers' yaws) obeys, to first
    order, ``e_(k+1) = A_k e_k + B_k (u_k - u_r(k))`` with ``A_k, B_k`` the kinematics'
    Jacobians at the reference, discretised over the control period (second order). The
    Riccati recursion runs backwards over the segment from ``P_N = terminal x Q``:

        K_k = (R + B_k' P_(k+1) B_k)^-1 B_k' P_(k+1) A_k,
        P_k = Q + A_k' P_(k+1) (A_k - B_k K_k),

    and the command is ``u_k = u_r(k) - K_k e_k`` (speed and wheel angle). With a servo rate
    limit the wheel angle joins the state and its rate becomes the input (the car-steer model), so
    the gains know the wheels cannot jump. Moving, the
    linearisation is controllable (thesis ch. 7); at a cusp it is not, which is why each
    segment has its own gains. A reversing trailer is unstable open loop; these gains hold it.

    The controller feeds back an estimate, not the raw measurement: an extended Kalman filter
    over the pose and a constant steering bias (wheels misaligned), predicting with the
    commands it sent and correcting with each measured pose; the bias estimate is subtracted
    from every wheel command and carried from segment to segment (the same bias in both gears;
    only the yaw it causes changes sign). ``estimate=False`` feeds back the measurement as it is.

    Parameters
    ----------
    position, heading : float
        Errors (m, rad) that cost as much as ``speed_effort`` m/s of speed correction or
        ``steer_effort`` rad of wheel angle (Bryson's rule). Defaults: for a car 0.1 m and 1 degree
        (heading weighs more, so a large initial offset is removed without swinging the body's
        corners out: on one dead-end plan's 100 Monte-Carlo trials, before the rejoin existed, 3
        collided where 5 cm / 2 degrees let 8 collide); with trailers 5 cm and 2 degrees (a
        reversing train's slow modes need the position weight).
    terminal : float
        Weight of the final error relative to the running cost.
    """

    name = "lqr"
    #: it knows its error, so it rejoins the plan first where carrying the error would collide
    rejoins = True

    def __init__(self, position: float | None = None, heading: float | None = None, speed_effort: float = 0.5,
                 steer_effort: float = math.radians(10.0), terminal: float = 20.0, estimate: bool = True,
                 measurement_noise=(0.02, math.radians(0.5)), bias_sigma: float = math.radians(3.0)):
        self.weights = (position, heading, speed_effort, steer_effort, terminal)
        self.estimate = estimate
        self.measurement_noise = measurement_noise
        self.bias_sigma = bias_sigma
        self.z = None           # the filter's estimate (pose, bias) and its covariance
        self._sent = None       # the last command, for the filter's prediction

    @property
    def bias(self) -> float:
        return float(self.z[-1]) if self.z is not None else 0.0

    def initial_steer(self) -> float:
        return float(self.steer_r[0] - self.bias)

    def begin(self, segment, plant, dt, speed, X_true=None):
        super().begin(segment, plant, dt, speed)
        veh = plant.vehicle
        p = pose_count(veh)
        position, heading, se, st, terminal = self.weights
        if position is None:
            position = 0.05 if veh.trailers else 0.1
        if heading is None:
            heading = math.radians(2.0 if veh.trailers else 1.0)
        Q = np.diag([position ** -2] * 2 + [heading ** -2] * (p - 2))
        R = np.diag([se ** -2, st ** -2])
        A, B = jacobians(veh, self.Xr[:-1], self.vr, self.steer_r[:-1])
        self.rate_mode = math.isfinite(plant.max_steer_rate)
        if self.rate_mode:
            # the servo's lag matters: the wheel angle becomes a state, its rate the input
            N = self.N
            Aa = np.zeros((N, p + 1, p + 1))
            Aa[:, :p, :p], Aa[:, :p, p] = A, B[:, :, 1]
            Ba = np.zeros((N, p + 1, 2))
            Ba[:, :p, 0], Ba[:, p, 1] = B[:, :, 0], 1.0
            A, B = Aa, Ba
            Q = np.diag(np.r_[np.diag(Q), st ** -2])
            R = np.diag([se ** -2, (0.5 * plant.max_steer_rate) ** -2])
            self.rate_r = np.diff(self.steer_r) / dt
        m = A.shape[1]
        I = np.eye(m)
        Ad = I + A * dt + A @ A * (dt * dt / 2)
        Bd = (I * dt + A * (dt * dt / 2)) @ B
        K = np.empty((self.N, 2, m))
        P = terminal * Q
        for k in range(self.N - 1, -1, -1):
            a, b = Ad[k], Bd[k]
            bp = b.T @ P
            K[k] = np.linalg.solve(R + bp @ b, bp @ a)
            P = Q + a.T @ P @ (a - b @ K[k])
            P = 0.5 * (P + P.T)
        self.K, self.p = K, p
        self._sent = None       # stopped at the cusp: the filter predicts no motion

    def command(self, k, Xhat):
        p = self.p
        x = self._filter(Xhat) if self.estimate else Xhat[:p]
        e = x - self.Xr[k, :p]
        e[2:] = wrap(e[2:])
        if self.rate_mode:
            wheel = Xhat[-1] + self.bias                     # the steering sensor, corrected
            du = self.K[k] @ np.r_[e, wheel - self.steer_r[k]]
            v = self.vr[k] - du[0]
            command = Xhat[-1] + (self.rate_r[k] - du[1]) * self.dt
        else:
            du = self.K[k] @ e
            v = self.vr[k] - du[0]
            command = self.steer_r[k] - du[1] - self.bias
        lim = self.plant.vehicle.max_steer
        self._sent = (min(max(v, -self.plant.max_speed), self.plant.max_speed), min(max(command, -lim), lim))
        return v, command

    def _filter(self, Xhat):
        from nhplan.control._kernels import ekf_step
        veh, p = self.plant.vehicle, self.p
        sp, sy = self.measurement_noise
        Rn = np.array([sp ** 2] * 2 + [sy ** 2] * (p - 2)) + 1e-12
        if self.z is None:
            self.z = np.r_[Xhat[:p], 0.0]
            self.P = np.diag(np.r_[Rn, self.bias_sigma ** 2])
            self._Rn = Rn
            # process noise per period: a few mm and a tenth of a degree of model error, a slowly
            # drifting bias
            self._Qn = np.r_[[(0.002) ** 2] * 2, [math.radians(0.05) ** 2] * (p - 2), [math.radians(0.01) ** 2]]
            self._hitches = np.array(veh.hitches + (1.0,), dtype=float)
            return self.z[:p].copy()
        v, c = self._sent if self._sent is not None else (0.0, 0.0)
        ekf_step(self.z, self.P, v, c, self.dt, np.asarray(Xhat[:p], dtype=float), self._Qn, self._Rn, p,
                 veh.wheelbase, self._hitches)
        return self.z[:p].copy()


class _PathFollower:
    """Shared geometry of the path-indexed controllers."""

    approach = 1.0         # m: slow down over the last metre of a segment
    min_speed = 0.1        # fraction of the nominal speed kept while approaching

    def begin(self, segment, plant, dt, speed, X_true=None):
        self.segment, self.plant, self.dt, self.speed = segment, plant, dt, speed
        # the path of the point the law steers: rear axle, or front axle (stanley, forward)
        self.ref = self._path(segment, plant.vehicle)
        d = np.diff(self.ref[:, :2], axis=0)
        self.cum = np.r_[0.0, np.cumsum(np.hypot(d[:, 0], d[:, 1]))]
        self.i = 0
        self.cap = int(math.ceil((3 * segment.length / speed + 5.0) / dt))

    def _path(self, segment, vehicle):
        return segment.X[:, :3]

    def initial_steer(self) -> float:
        return float(self.segment.X[0, -1])

    def _point(self, Xhat):
        return Xhat[:2]

    def _nearest(self, xy):
        """Index of the nearest reference point, searched ahead of the last one (no jumping
        back across a loop of the path)."""
        lo = self.i
        hi = min(len(self.ref), lo + 400)
        d = np.hypot(self.ref[lo:hi, 0] - xy[0], self.ref[lo:hi, 1] - xy[1])
        self.i = lo + int(np.argmin(d))
        return self.i

    def _travel_heading(self, yaw):
        return yaw + (math.pi if self.segment.gear < 0 else 0.0)

    def _speed(self, remaining):
        return self.segment.gear * self.speed * max(self.min_speed, min(1.0, remaining / self.approach))

    def finished(self, k, Xhat):
        if k >= self.cap:
            return True
        end = self.ref[-1]
        xy = self._point(Xhat)
        heading = self._travel_heading(end[2])
        past = (xy[0] - end[0]) * math.cos(heading) + (xy[1] - end[1]) * math.sin(heading)
        at_end = self.i >= len(self.ref) - 1 and past >= -0.005
        # passed the end line near the segment's end (within the last approach along it): a path
        # that crosses that line elsewhere, as a U-turn does halfway, has not overshot
        overshot = past > 0.0 and self.cum[-1] - self.cum[self.i] <= self.approach
        return at_end or overshot

    def _steer(self, curvature):
        """The wheel angle that gives the reference point this path curvature in its travel
        direction (a reversing car's curvature changes sign)."""
        L = self.plant.vehicle.wheelbase
        return math.atan(L * curvature) * self.segment.gear


class PurePursuit(_PathFollower):
    """Regulated pure pursuit (Nav2's ``RegulatedPurePursuitController``, in its essentials):
    steer the reference point on the circle through the lookahead point (Coulter 1992), with
    the lookahead growing with speed, the speed cut on tight curves and near the segment's end.

    Parameters
    ----------
    lookahead_time : float
        Lookahead distance per unit speed (s), within ``[min_lookahead, max_lookahead]`` metres.
    regulated_radius : float, optional
        Below this path radius (m) the speed is scaled by radius / regulated_radius; default
        twice the vehicle's turning radius.
    """

    name = "pure-pursuit"

    def __init__(self, lookahead_time: float = 1.5, min_lookahead: float = 1.5, max_lookahead: float = 4.0,
                 regulated_radius: float | None = None):
        self.lookahead_time, self.min_la, self.max_la = lookahead_time, min_lookahead, max_lookahead
        self.regulated_radius = regulated_radius

    def command(self, k, Xhat):
        i = self._nearest(Xhat[:2])
        la = min(max(self.lookahead_time * self.speed, self.min_la), self.max_la)
        target_s = self.cum[i] + la
        if target_s <= self.cum[-1]:
            j = int(np.searchsorted(self.cum, target_s))
            tx, ty = self.ref[j, 0], self.ref[j, 1]
        else:   # beyond the end: along the end's direction of travel
            e = self.ref[-1]
            h = self._travel_heading(e[2])
            extra = target_s - self.cum[-1]
            tx, ty = e[0] + extra * math.cos(h), e[1] + extra * math.sin(h)
        h = self._travel_heading(Xhat[2])
        dx, dy = tx - Xhat[0], ty - Xhat[1]
        ld2 = max(dx * dx + dy * dy, 1e-9)
        lateral = -math.sin(h) * dx + math.cos(h) * dy
        kappa = 2.0 * lateral / ld2                                        # Coulter's circle
        remaining = self.cum[-1] - self.cum[i]
        v = self._speed(remaining)
        reg = self.regulated_radius or 2.0 * self.plant.vehicle.min_turning_radius
        if abs(kappa) > 1e-9 and 1.0 / abs(kappa) < reg:
            v *= max(self.min_speed, 1.0 / abs(kappa) / reg)
        return v, self._steer(kappa)


class Stanley(_PathFollower):
    """The Stanley controller (Thrun et al. 2006, as in PythonRobotics): wheel angle = heading
    error + ``atan(gain x cross-track error / (softening + speed))``, the error measured at the
    front axle against the front axle's reference path. Reversing, the leading axle is the rear
    one: the same law, for the virtual forward car, on the rear axle's path.

    Parameters
    ----------
    gain : float
        Cross-track gain (1/s).
    softening : float
        Speed (m/s) added in the denominator so the law stays bounded at low speed.
    """

    name = "stanley"

    def __init__(self, gain: float = 1.0, softening: float = 0.5):
        self.gain, self.softening = gain, softening

    def _path(self, segment, vehicle):
        """The leading axle's path; its heading column is that path's own tangent (the front
        axle moves along yaw + steer, not yaw), kept as a yaw (travel heading minus pi reversing)."""
        P = segment.X[:, :3].copy()
        if segment.gear > 0:
            P[:, 0] += vehicle.wheelbase * np.cos(P[:, 2])
            P[:, 1] += vehicle.wheelbase * np.sin(P[:, 2])
            P[:, 2] = P[:, 2] + segment.X[:, -1]
        return P

    def _point(self, Xhat):
        if self.segment.gear > 0:
            L = self.plant.vehicle.wheelbase
            return np.array([Xhat[0] + L * math.cos(Xhat[2]), Xhat[1] + L * math.sin(Xhat[2])])
        return Xhat[:2]

    def command(self, k, Xhat):
        xy = self._point(Xhat)
        i = self._nearest(xy)
        r = self.ref[i]
        hr = self._travel_heading(r[2])
        # signed cross-track error: positive when the point is left of the path
        e = -math.sin(hr) * (xy[0] - r[0]) + math.cos(hr) * (xy[1] - r[1])
        heading_error = float(wrap(hr - self._travel_heading(Xhat[2])))
        delta = heading_error + math.atan2(-self.gain * e, self.softening + self.speed)
        remaining = self.cum[-1] - self.cum[i]
        if self.segment.gear > 0:
            return self._speed(remaining), delta
        # the virtual forward car's wheel angle is minus the real one; its steered wheels trail,
        # so the path's own wheel angle is fed forward (the leading axle's tangent is the yaw)
        return self._speed(remaining), self.segment.X[i, -1] - delta


def make_controller(name: str, vehicle, **options):
    """A controller by name (:data:`CONTROLLERS`), refused where it does not apply."""
    if name not in CONTROLLERS:
        raise NhplanError(f"unknown controller {name!r}; controllers: {', '.join(CONTROLLERS)}", entry="controller")
    if name in ("pure-pursuit", "stanley") and vehicle.model not in ("car", "dubins", "car-steer"):
        raise NhplanError(f"{name} steers one car along a path; it does not apply to {vehicle.name!r} "
                          f"(model {vehicle.model}, {len(vehicle.trailers)} trailer(s)): use lqr or open-loop",
                          entry="controller")
    cls = {"open-loop": OpenLoop, "lqr": LQR, "pure-pursuit": PurePursuit, "stanley": Stanley}[name]
    return cls(**options)
