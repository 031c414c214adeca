"""Point stabilisation past Brockett's limit: time-varying feedback for chained systems.

Brockett's condition (:mod:`nhplan.analysis.brockett`, thesis Theorem 5.5) says that no
continuous *static* feedback ``u = k(x)`` makes a point of a driftless system with fewer inputs
than states asymptotically stable. Feedback that also depends on time can. Two laws, both on the
chained form ``z1' = v1, z2' = v2, z_k' = z_(k-1) v1`` (thesis eq. 6.9), used for the car
``(x, y, yaw)`` and the car with steering angle through their chained coordinates:

``homogeneous`` (three states)
    The time-periodic feedback of M'Closkey & Murray, "Exponential stabilization of driftless
    nonlinear control systems using homogeneous feedback", IEEE TAC 42(5), 1997, in the form
    they give for the three-state chained system, with the dilation ``(1, 1, 2)`` and its
    homogeneous norm ``rho = (z1^4 + z2^4 + z3^2)^(1/4)``::

        v1 = -k z1 + a (z3 / rho) cos(w t)
        v2 = -k z2 + b (z3^2 / rho^3) sin(w t)

    Both inputs are homogeneous of degree one, so the closed loop is homogeneous of degree zero
    and its asymptotic stability is exponential in ``rho`` (smooth time-varying feedback, such
    as Pomet's, converges only polynomially). The signs suit our convention ``z3' = z2 v1``:
    averaging over a period, ``z1`` and ``z2`` follow the oscillating terms with a lag of
    1/(k + i w), and ``z3' = z2 v1`` averages to ``-a b z3^3 / (4 rho^4)`` at ``k = w = 1``, a pull
    towards 0 whatever the sign of ``z3``. Defaults ``k = 1, a = b = 4, w = 1``.
``sampled`` (any number of states)
    A sampled, time-varying feedback in the spirit of Sørdalen & Egeland, "Exponential
    stabilization of nonholonomic chained systems", IEEE TAC 40(1), 1995 (nhplan's own
    construction, not their law): with ``v1`` held at a constant ``c`` the chained form is
    linear, ``w' = c S w + e1 v2`` for ``w = (z2, ..., zn)`` (``S`` the shift), and controllable
    when ``c != 0``. Every period ``T`` the state is measured; for ``T/2``, ``v1 = c`` with
    ``c = -sign(z1) (|z1| + r rho_w) / (T/2)`` (``rho_w = max_j |w_j|^(1/j)``, the homogeneous
    norm of ``w``; the reach ``r`` = 4 spreads the manoeuvre over a longer run of ``z1``, so that
    the car turns less sharply) and ``v2`` the least-energy input that takes ``w`` to 0 (controllability
    Gramian); then ``v2 = 0`` and ``v1`` takes ``z1`` to 0. On the exact model one period
    reaches the origin; measured again each period, the law corrects what the model missed.

Examples
--------
>>> r = stabilize("chained:3", [0.5, -0.3, 0.4], time=30.0)
>>> r.reached, r.brockett
(True, 'fails')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nhplan.errors import NhplanError

LAWS = ("homogeneous", "sampled")
#: systems :func:`stabilize` knows: chained forms and vehicles through their chained coordinates
SYSTEMS = ("chained:n", "car", "car-steer")
#: distance (max |state|, radians for angles) at which a run has reached the origin
TOLERANCE = 1e-3


@dataclass
class StabilizeResult:
    """A point-stabilisation run.

    Attributes
    ----------
    t : ndarray (K,)
    X : ndarray (K, n)
        States in the system's own coordinates (the car's x, y, yaw, ...).
    Z : ndarray (K, n)
        Chained coordinates.
    U : ndarray (K, 2)
        The system's inputs (the car's speed and yaw rate / steering rate; chained: v1, v2).
    distance : ndarray (K,)
        ``max |X|`` at each time.
    reached : bool
        Whether ``distance`` fell to ``tolerance``; ``time_to_tolerance`` when.
    rate : float
        Fitted exponential convergence rate (1/s): ``-d ln(distance)/dt`` over the decay from
        1e-2 to 1e-9 (``inf``: a finite-time law got there within a few samples; 0: not reached).
    brockett : str
        Brockett's verdict at the origin (``fails``: no continuous static feedback stabilises it).
    """

    system: str
    law: str
    state_names: tuple
    input_names: tuple
    t: np.ndarray
    X: np.ndarray
    Z: np.ndarray
    U: np.ndarray
    distance: np.ndarray
    tolerance: float
    reached: bool
    time_to_tolerance: float | None
    rate: float
    brockett: str
    brockett_reason: str = ""
    planar: np.ndarray | None = None
    parameters: dict = field(default_factory=dict)

    def headline(self) -> str:
        got = (f"reached {self.tolerance:g} at t = {self.time_to_tolerance:.2f} s" if self.reached
               else f"did not reach {self.tolerance:g} (distance {self.distance[-1]:.2e} at t = {self.t[-1]:.1f} s)")
        rate = "finite time" if math.isinf(self.rate) else f"rate {self.rate:.3f} 1/s"
        return (f"{self.system}, {self.law} time-varying feedback: {got}, {rate}; Brockett: {self.brockett} "
                f"(no continuous static feedback stabilises this point)" if self.brockett == "fails" else
                f"{self.system}, {self.law}: {got}, {rate}; Brockett: {self.brockett}")

    def to_json(self) -> dict:
        return {"format": "nhplan-stabilize/1", "system": self.system, "law": self.law,
                "parameters": self.parameters, "reached": self.reached,
                "time_to_tolerance": self.time_to_tolerance, "tolerance": self.tolerance,
                "rate": None if math.isinf(self.rate) else self.rate, "final_distance": float(self.distance[-1]),
                "brockett": {"verdict": self.brockett, "reason": self.brockett_reason},
                "state_names": list(self.state_names), "input_names": list(self.input_names), "angle_unit": "rad",
                "t": self.t.tolist(), "states": self.X.tolist(), "inputs": self.U.tolist()}

    def plot(self, title=None):
        from nhplan.plotting import plot_stabilization
        return plot_stabilization(self, title=title)


class ChainedCoordinates:
    """A system's map to chained coordinates and back to its own inputs."""

    def __init__(self, system: str, vehicle=None):
        from nhplan.vehicles import Vehicle
        self.system = system
        if system.startswith("chained:"):
            try:
                n = int(system.split(":", 1)[1])
            except ValueError:
                raise NhplanError(f"expected chained:N with an integer N >= 3, got {system!r}", entry="system") from None
            if not 3 <= n <= 8:
                raise NhplanError(f"chained:N needs 3 <= N <= 8, got {n}", entry="system")
            from nhplan.steering.chained import IdentityChain
            self.n, self.chain = n, IdentityChain(n)
            self.names = tuple(f"z{i + 1}" for i in range(n))
            self.inputs_names = ("v1", "v2")
            self.angles = ()
        elif system == "car":
            self.n, self.names, self.inputs_names, self.angles = 3, ("x", "y", "yaw"), ("v", "yaw_rate"), (2,)
        elif system == "car-steer":
            from nhplan.steering.chained import CarSteerChain
            veh = vehicle or Vehicle.preset("car-steer")
            self.chain = CarSteerChain(veh.wheelbase)
            self.n, self.names, self.inputs_names = 4, ("x", "y", "yaw", "steer"), ("v", "steer_rate")
            self.angles = (2, 3)
        else:
            raise NhplanError(f"unknown system {system!r}; systems: {', '.join(SYSTEMS)}", entry="system")

    def to_chained(self, q):
        if self.system == "car":
            if abs(q[2]) >= math.pi / 2:
                raise _Domain()
            return np.array([q[0], math.tan(q[2]), q[1]])
        if self.system == "car-steer":
            if abs(q[2]) >= math.pi / 2 or abs(q[3]) >= math.pi / 2:
                raise _Domain()
            return self.chain.to_chained(q)
        return np.asarray(q, dtype=float)

    def rhs_and_inputs(self, q, v):
        """The system's velocity and inputs when the chained inputs are ``v``."""
        if self.system == "car":
            c = math.cos(q[2])
            u = np.array([v[0] / c, v[1] * c * c])
            return np.array([u[0] * c, u[0] * math.sin(q[2]), u[1]]), u
        if self.system == "car-steer":
            z = self.chain.to_chained(q)
            u = self.chain.inputs(q, z, v)[0]
            return self.chain.rhs(q, u), u
        return self.chain.rhs(q, v), np.asarray(v, dtype=float)


class _Domain(Exception):
    """The state left the chained coordinates' domain (|yaw| or |steer| reached 90 deg)."""


def homogeneous_law(k: float = 1.0, a: float = 4.0, b: float = 4.0, w: float = 1.0):
    """M'Closkey & Murray's homogeneous time-periodic feedback for the three-state chained form
    (see the module docstring): ``v(t, z)``."""
    def law(t, z):
        z1, z2, z3 = z
        rho = (z1 ** 4 + z2 ** 4 + z3 ** 2) ** 0.25
        if rho == 0.0:
            return np.zeros(2)
        return np.array([-k * z1 + a * z3 / rho * math.cos(w * t),
                         -k * z2 + b * z3 * z3 / rho ** 3 * math.sin(w * t)])
    return law


def _gramian_steer(c: float, w0, tau: float):
    """Least-energy ``v2(s)`` taking ``w' = c S w + e1 v2`` from ``w0`` to 0 in ``tau``:
    ``v2(s) = -e1' exp(A'(tau - s)) W^-1 exp(A tau) w0`` with the Gramian ``W`` (A nilpotent:
    the exponentials are polynomials; W by Gauss-Legendre, exact for them)."""
    from scipy.linalg import expm
    m = len(w0)
    A = c * np.eye(m, k=-1)
    e1 = np.zeros(m)
    e1[0] = 1.0
    xs, ws = np.polynomial.legendre.leggauss(2 * m + 2)
    s = 0.5 * tau * (xs + 1)
    W = np.zeros((m, m))
    for si, wi in zip(s, ws):
        col = expm(A * si) @ e1
        W += 0.5 * tau * wi * np.outer(col, col)
    lam = np.linalg.solve(W, expm(A * tau) @ np.asarray(w0, dtype=float))

    def v2(si):
        return -float(e1 @ expm(A.T * (tau - si)) @ lam)
    return v2


def _homogeneous_norm(w) -> float:
    return max((abs(x) ** (1.0 / (j + 1)) for j, x in enumerate(w)), default=0.0)


def stabilize(system: str, start, *, law: str | None = None, time: float = 40.0, period: float = 4.0,
              samples_per_second: int = 50, tolerance: float = TOLERANCE, vehicle=None,
              parameters: dict | None = None) -> StabilizeResult:
    """Drive ``system`` from ``start`` to its origin with a time-varying feedback law.

    Parameters
    ----------
    system : str
        ``chained:N`` (3 <= N <= 8), ``car`` (x, y, yaw) or ``car-steer`` (x, y, yaw, steer).
    start : array_like (n,)
        Initial state (radians for angles).
    law : {"homogeneous", "sampled"}, optional
        Default: ``homogeneous`` for three states, else ``sampled``.
    time : float
        Simulated seconds.
    period : float
        The sampled law's period (s).
    parameters : dict, optional
        The homogeneous law's ``k, a, b, w``; the sampled law's ``reach``.

    Returns
    -------
    StabilizeResult
    """
    from scipy.integrate import solve_ivp
    co = ChainedCoordinates(system, vehicle)
    q0 = np.asarray(start, dtype=float).ravel()
    if q0.shape != (co.n,) or not np.isfinite(q0).all():
        raise NhplanError(f"expected {co.n} finite numbers ({', '.join(co.names)}), got {len(q0)}", entry="start")
    law = law or ("homogeneous" if co.n == 3 else "sampled")
    if law not in LAWS:
        raise NhplanError(f"unknown law {law!r}; laws: {', '.join(LAWS)}", entry="law")
    if law == "homogeneous" and co.n != 3:
        raise NhplanError(f"the homogeneous law is for three chained states; {system} has {co.n}: use --law sampled",
                          entry="law")
    if not (time > 0 and math.isfinite(time)):
        raise NhplanError("the time must be positive", entry="time")
    try:
        co.to_chained(q0)
    except _Domain:
        raise NhplanError("the start is outside the chained coordinates' domain (|yaw| and |steer| below 90 deg)",
                          entry="start") from None
    params = dict(parameters or {})
    ts = np.linspace(0.0, time, int(round(time * samples_per_second)) + 1)
    out_t, out_q = [], []
    left_domain = False

    def run(t0, t1, q, chained_input):
        nonlocal left_domain

        def f(t, y):
            try:
                z = co.to_chained(y)
            except _Domain:
                return np.zeros_like(y)
            return co.rhs_and_inputs(y, chained_input(t, z))[0]

        def out_of_domain(t, y):
            return min(math.pi / 2 - 1e-6 - abs(y[a]) for a in co.angles) if co.angles else 1.0
        out_of_domain.terminal = True
        grid = ts[(ts > t0 + 1e-12) & (ts <= t1 + 1e-12)]
        sol = solve_ivp(f, (t0, t1), q, t_eval=grid if len(grid) else None, rtol=1e-10, atol=1e-13,
                        events=out_of_domain if co.angles else None, max_step=0.05)
        out_t.extend(sol.t.tolist())
        out_q.extend(sol.y.T.tolist())
        if sol.status == 1:
            left_domain = True
        return sol.y[:, -1] if sol.y.shape[1] else q

    out_t.append(0.0)
    out_q.append(q0.tolist())
    if law == "homogeneous":
        params = {"k": 1.0, "a": 4.0, "b": 4.0, "w": 1.0, **params}
        fb = homogeneous_law(**params)
        run(0.0, time, q0, fb)
    else:
        params = {"period": period, "reach": 4.0, **params}
        reach = float(params["reach"])
        q, t0, tau = q0, 0.0, period / 2
        while t0 < time - 1e-9 and not left_domain:
            z = co.to_chained(q)
            w = z[1:]
            if np.abs(z).max() < 1e-12:       # at the origin (to rounding): stay
                c, v2 = 0.0, (lambda s: 0.0)  # noqa: E731
            else:
                c = -(1.0 if z[0] >= 0 else -1.0) * (abs(z[0]) + reach * _homogeneous_norm(w)) / tau
                v2 = _gramian_steer(c, w, tau)
            t_mid = min(t0 + tau, time)
            q = run(t0, t_mid, q, lambda t, zz, c=c, v2=v2, t0=t0: np.array([c, v2(t - t0)]))
            if left_domain or t_mid >= time:
                break
            z1 = co.to_chained(q)[0]
            t_end = min(t0 + period, time)
            q = run(t_mid, t_end, q, lambda t, zz, v1=-z1 / tau: np.array([v1, 0.0]))
            t0 = t_end
    T = np.array(out_t)
    Q = np.array(out_q)
    keep = np.r_[True, np.diff(T) > 1e-12]
    T, Q = T[keep], Q[keep]
    Z = np.array([co.to_chained(q) if not _outside(co, q) else np.full(co.n, np.nan) for q in Q])
    if law == "homogeneous":
        U = np.array([co.rhs_and_inputs(q, fb(t, z))[1] if np.isfinite(z).all() else np.full(2, np.nan)
                      for t, q, z in zip(T, Q, Z)])
    else:
        U = _sampled_inputs(T, Q, co)
    dist = np.abs(Q).max(axis=1)
    above = np.flatnonzero(dist > tolerance)
    reached = not left_domain and bool(dist[-1] <= tolerance)
    # from when on the state stays within the tolerance
    t_tol = (float(T[above[-1] + 1]) if len(above) else 0.0) if reached else None
    # the rate over the decay from 1e-2 to 1e-9 (after the last time the state was farther out):
    # a straight line in log distance for exponential convergence; within a sample or two for a
    # finite-time law (reported as inf)
    out = np.flatnonzero(dist > 1e-2)
    after = np.arange(len(T)) > (out[-1] if len(out) else -1)
    window = after & (dist > 1e-9)
    if law == "sampled" and reached:
        rate = math.inf          # a finite-time law: no exponential rate to fit
    elif window.sum() > 5 and reached:
        rate = -float(np.polyfit(T[window], np.log(dist[window]), 1)[0])
    elif reached:
        rate = math.inf
    else:
        rate = 0.0
    verdict, reason = _brockett(system, co.n)
    return StabilizeResult(system, law, co.names, co.inputs_names, T, Q, Z, U, dist, tolerance, reached, t_tol, rate,
                           verdict, reason, Q[:, :2] if system in ("car", "car-steer") else None, params)


def _outside(co, q) -> bool:
    try:
        co.to_chained(q)
        return False
    except _Domain:
        return True


def _sampled_inputs(T, Q, co):
    """The sampled law's inputs, recovered from the states by differences (for the figure)."""
    dQ = np.gradient(Q, T, axis=0) if len(T) > 2 else np.zeros_like(Q)
    if co.system == "car":
        c = np.cos(Q[:, 2])
        speed = dQ[:, 0] * c + dQ[:, 1] * np.sin(Q[:, 2])
        return np.stack([speed, dQ[:, 2]], axis=1)
    if co.system == "car-steer":
        speed = dQ[:, 0] * np.cos(Q[:, 2]) + dQ[:, 1] * np.sin(Q[:, 2])
        return np.stack([speed, dQ[:, 3]], axis=1)
    return dQ[:, :2]


def _brockett(system: str, n: int) -> tuple[str, str]:
    """Brockett's verdict at the origin of ``system`` (nhplan.analysis)."""
    from nhplan.analysis.brockett import brockett_condition
    from nhplan.analysis.systems import get_system
    name = system if system.startswith("chained:") else {"car": "car", "car-steer": "car-steer"}[system]
    s = get_system(name)
    b = brockett_condition(s, np.zeros(s.n))
    return b["verdict"], b["reason"]
