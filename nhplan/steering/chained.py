"""Chained forms of the vehicles, and sinusoidal steering through them.

``car-steer`` (rear-wheel drive, wheelbase l), state (x, y, theta, phi)::

    z = (x, tan(phi) / (l cos^3 theta), tan(theta), y)
    v1 = cos(theta) u1,   v2 = z2' (solved for the steering rate u2)

valid for |theta| < pi/2 and |phi| < pi/2. Steering works in a frame rotated
to the start, so the start is at theta = 0 and only a goal whose heading differs
from the start's by 90 degrees or more is outside the domain (an error says so).
The back map z -> state is defined for every z (theta = atan z3), so a steered
path never leaves the domain in between.

The front-wheel-drive car of the thesis (eq. 6.6: x' = cos(theta) cos(phi) u1,
y' = sin(theta) cos(phi) u1, theta' = sin(phi)/l u1, phi' = u2) has the same
chained coordinates with v1 = cos(theta) cos(phi) u1.

:class:`SinusoidSteering` steers in z with :func:`~nhplan.steering.sinusoid.steer_chained`,
then maps the samples and inputs back and re-integrates the true kinematics
(DOP853, tolerances 1e-12) with those inputs to check that they really drive
the vehicle along the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nhplan.errors import NhplanError
from nhplan.steering.sinusoid import ChainedPath, steer_chained


class CarSteerChain:
    """State <-> chained coordinates for the car with steering angle (rear or front drive)."""

    planar = True

    def __init__(self, wheelbase: float = 2.7, front: bool = False):
        self.l = float(wheelbase)
        self.front = bool(front)
        self.n = 4

    # state (x, y, theta, phi) <-> z, in the local frame
    def to_chained(self, q) -> np.ndarray:
        q = np.atleast_2d(np.asarray(q, dtype=float))
        x, y, th, phi = q.T
        if np.any(np.abs(th) >= math.pi / 2) or np.any(np.abs(phi) >= math.pi / 2):
            raise NhplanError("outside the chained form's domain: the heading must stay within 90 deg of "
                              "the start's and the steering angle within 90 deg", entry="--to")
        z = np.stack([x, np.tan(phi) / (self.l * np.cos(th) ** 3), np.tan(th), y], axis=-1)
        return z if np.ndim(q) > 1 and len(q) > 1 else z[0]

    def from_chained(self, z) -> np.ndarray:
        z = np.atleast_2d(np.asarray(z, dtype=float))
        th = np.arctan(z[:, 2])
        phi = np.arctan(z[:, 1] * self.l * np.cos(th) ** 3)
        return np.stack([z[:, 0], z[:, 3], th, phi], axis=-1)

    def inputs(self, q, z, v) -> np.ndarray:
        """Vehicle inputs (u1 = speed, u2 = steering rate) from chained inputs ``v`` at states ``q``."""
        q = np.atleast_2d(q)
        v = np.atleast_2d(v)
        th, phi = q[:, 2], q[:, 3]
        c = np.cos(th)
        u1 = v[:, 0] / (c * np.cos(phi)) if self.front else v[:, 0] / c
        dth = (np.sin(phi) if self.front else np.tan(phi)) / self.l * u1
        # z2 = tan(phi) / (l cos^3 th):  z2' = sec^2(phi) phi' / (l c^3) + 3 tan(phi) sin(th) th' / (l c^4)
        u2 = (v[:, 1] - 3 * np.tan(phi) * np.sin(th) * dth / (self.l * c ** 4)) * self.l * c ** 3 * np.cos(phi) ** 2
        return np.stack([u1, u2], axis=-1)

    def rhs(self, q, u) -> np.ndarray:
        """The true kinematics x' = g1 u1 + g2 u2."""
        x, y, th, phi = q
        if self.front:
            return np.array([math.cos(th) * math.cos(phi) * u[0], math.sin(th) * math.cos(phi) * u[0],
                             math.sin(phi) / self.l * u[0], u[1]])
        return np.array([math.cos(th) * u[0], math.sin(th) * u[0], math.tan(phi) / self.l * u[0], u[1]])


class IdentityChain:
    """The chained system itself (``chained:n``): z is the state, v the inputs."""

    planar = False

    def __init__(self, n: int):
        self.n = int(n)

    def to_chained(self, q):
        return np.asarray(q, dtype=float)

    def from_chained(self, z):
        return np.atleast_2d(np.asarray(z, dtype=float))

    def inputs(self, q, z, v):
        return np.atleast_2d(v)

    def rhs(self, q, u):
        out = np.empty(self.n)
        out[0], out[1] = u[0], u[1]
        out[2:] = q[1:-1] * u[0]
        return out


@dataclass
class SinusoidPath:
    """A steered trajectory of a chained vehicle, in the world frame.

    Attributes
    ----------
    q0, q1 : ndarray (n,)
        Start and goal states.
    chained : ChainedPath
        The inputs and states in chained coordinates (local frame).
    frame : ndarray (3,)
        The local frame (the start pose).
    """

    q0: np.ndarray
    q1: np.ndarray
    chained: ChainedPath
    chain: CarSteerChain
    frame: np.ndarray
    steer: str = "sinusoid"

    def _to_world(self, Ql):
        if not self.chain.planar:
            return Ql
        x0, y0, t0 = self.frame
        c, s = math.cos(t0), math.sin(t0)
        Q = Ql.copy()
        Q[:, 0] = x0 + c * Ql[:, 0] - s * Ql[:, 1]
        Q[:, 1] = y0 + s * Ql[:, 0] + c * Ql[:, 1]
        Q[:, 2] = Ql[:, 2] + t0
        return Q

    def sample(self, per_stage: int = 200):
        """Times ``(K,)``, states ``(K, n)`` (world frame), vehicle inputs ``(K, 2)``, chained states."""
        t, z, v = self.chained.sample(per_stage)
        Ql = self.chain.from_chained(z)
        u = self.chain.inputs(Ql, z, v)
        return t, self._to_world(Ql), u, z

    def end(self) -> np.ndarray:
        return self._to_world(self.chain.from_chained(self.chained.end()[None, :]))[0]

    @property
    def goal_error(self) -> float:
        e = self.end() - self.q1
        if self.chain.planar:
            e[2] = math.remainder(e[2], 2 * math.pi)
        return float(np.max(np.abs(e)))

    @property
    def duration(self) -> float:
        return self.chained.duration

    def reintegrate(self, rtol: float = 1e-10):
        """Integrate the true kinematics with this path's inputs (as functions of time).

        Returns times and states ``(K, n)`` at the sample times, world frame.
        """
        from numpy.polynomial import chebyshev as C
        from scipy.integrate import solve_ivp
        t, Q, u, z = self.sample()
        ql0 = self.chain.from_chained(self.chained.z0[None, :])[0]
        out = []
        q = ql0
        start = 0.0
        # stage by stage: the inputs are smooth inside a stage
        for st, coef in zip(self.chained.stages, self.chained._coefs()):
            w, T = st.omega, st.T

            def rhs(tt, qq, st=st, coef=coef, start=start, w=w, T=T):
                s = tt - start
                x = min(max(2 * s / T - 1, -1.0), 1.0)
                zz = C.chebval(x, coef)[None, :]
                v1 = st.a0 + st.a1 * math.sin(w * s)
                v2 = st.b0 + sum(bk * math.cos((k + 1) * w * s) for k, bk in enumerate(st.b))
                uu = self.chain.inputs(self.chain.from_chained(zz), zz, np.array([[v1, v2]]))[0]
                return self.chain.rhs(qq, uu)
            m = (t >= start - 1e-12) & (t <= start + T + 1e-12)
            sol = solve_ivp(rhs, (start, start + T), q, method="DOP853", rtol=rtol, atol=rtol, t_eval=t[m])
            ys = sol.y.T
            out.append(ys if not out else ys[1:])
            q = ys[-1]
            start += T
        return t, self._to_world(np.concatenate(out))


@dataclass
class IntegratedSinusoidPath:
    """A steered trajectory whose states come from integrating the true kinematics with the
    chained inputs mapped back (trailers). Same reading interface as :class:`SinusoidPath`."""

    q0: np.ndarray
    q1: np.ndarray
    chained: ChainedPath
    chain: object
    frame: np.ndarray
    steer: str = "sinusoid"

    def _world(self, Ql):
        c, s = math.cos(self.frame[2]), math.sin(self.frame[2])
        Q = Ql.copy()
        Q[:, 0] = self.frame[0] + c * Ql[:, 0] - s * Ql[:, 1]
        Q[:, 1] = self.frame[1] + s * Ql[:, 0] + c * Ql[:, 1]
        Q[:, 2:] = Ql[:, 2:] + self.frame[2]
        return Q

    def _run(self):
        """The exact chained solution mapped back to states (inverse map), and the inputs."""
        if not hasattr(self, "_res"):
            t, z, v = self.chained.sample()
            Ql = self.chain.from_chained_path(z)
            U = np.array([self.chain.inputs_from(q, vv) for q, vv in zip(Ql, v)])
            self._res = (t, self._world(Ql), U, z)
        return self._res

    def sample(self, per_stage: int = 200):
        return self._run()

    def end(self) -> np.ndarray:
        return self._world(self.chain.from_chained(self.chained.end())[None, :])[0]

    @property
    def goal_error(self) -> float:
        e = self.end() - self.q1
        e[2:] = np.remainder(e[2:] + np.pi, 2 * np.pi) - np.pi
        return float(np.max(np.abs(e)))

    @property
    def duration(self) -> float:
        return self.chained.duration

    def reintegrate(self, rtol: float = 1e-12):
        """The true kinematics integrated with the inputs (feasibility check), world frame."""
        c, s = math.cos(self.frame[2]), math.sin(self.frame[2])
        dx, dy = self.q0[0] - self.frame[0], self.q0[1] - self.frame[1]
        ql = np.r_[c * dx + s * dy, -s * dx + c * dy, self.q0[2:] - self.frame[2]]
        t, Ql, U = integrate_trailers(self.chain, self.chained, ql, rtol=rtol)
        return t, self._world(Ql)


class SinusoidSteering:
    """Sinusoidal steering of a chained-form vehicle (same spirit as the Reeds-Shepp interface).

    Parameters
    ----------
    chain : CarSteerChain
    method : {"sinusoid", "onestep"}
    """

    locally_controllable_methods = {"onestep": True, "sinusoid": False}

    def __init__(self, chain: CarSteerChain, method: str = "sinusoid"):
        if method not in ("sinusoid", "onestep"):
            raise NhplanError(f"unknown method {method!r}", entry="--method")
        self.chain = chain
        self.method = method
        self.name = "sinusoid" if method == "sinusoid" else "sinusoid-onestep"
        self.locally_controllable = self.locally_controllable_methods[method]

    def path(self, q0, q1) -> SinusoidPath:
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        if not self.chain.planar:
            cp = steer_chained(q0, q1, self.method)
            return SinusoidPath(q0, q1, cp, self.chain, np.zeros(3), self.name)
        frame = q0[:3].copy()
        c, s = math.cos(frame[2]), math.sin(frame[2])
        if getattr(self.chain, "integrated", False):
            def local_t(q):
                dx, dy = q[0] - frame[0], q[1] - frame[1]
                rel = np.remainder(np.asarray(q[2:]) - frame[2] + np.pi, 2 * np.pi) - np.pi
                return np.r_[c * dx + s * dy, -s * dx + c * dy, rel]
            cp = steer_chained(self.chain.to_chained(local_t(q0)), self.chain.to_chained(local_t(q1)), self.method)
            return IntegratedSinusoidPath(q0, q1, cp, self.chain, frame, self.name)

        def local(q):
            dx, dy = q[0] - frame[0], q[1] - frame[1]
            return np.array([c * dx + s * dy, -s * dx + c * dy, math.remainder(q[2] - frame[2], 2 * math.pi), q[3]])
        z0 = self.chain.to_chained(local(q0))
        z1 = self.chain.to_chained(local(q1))
        cp = steer_chained(z0, z1, self.method)
        return SinusoidPath(q0, q1, cp, self.chain, frame, self.name)


def chain_for(system_name: str):
    """The chained-form map for a system name: ``car-steer``, ``car-steer:front``, ``chained:n``."""
    base, _, arg = system_name.partition(":")
    if base == "car-steer":
        if arg not in ("", "rear", "front"):
            raise NhplanError(f"car-steer takes ':front' or ':rear', got {arg!r}", entry="--system")
        return CarSteerChain(2.7, front=(arg == "front"))
    from nhplan.analysis.systems import _int_arg
    if base == "trailers":
        N = _int_arg("trailers", arg or "1")
        if N < 1:
            raise NhplanError(f"needs at least one trailer, got {N}", entry="--system")
        return _trailer_chain(N)
    if base == "chained":
        n = _int_arg("chained", arg or "4")
        if n < 2:
            raise NhplanError(f"chained:n needs n >= 2, got {n}", entry="--system")
        return IdentityChain(n)
    raise NhplanError(f"sinusoidal steering of {system_name!r} is not available yet; systems with a chained "
                      f"form here: car-steer, car-steer:front, trailers:N, chained:n", entry="--system")


class TrailerChain:
    """Chained coordinates of a car towing ``N`` trailers (state x, y, yaw, trailer1_yaw ...,
    inputs v, turn rate), from the flat output: the last trailer's axle centre (x_N, y_N).

    ``z1 = x_N``, ``z_n = y_N`` and ``z_(k-1) = L_g1 z_k / L_g1 z1`` (DESIGN.md), computed with
    sympy and lambdified. The chained inputs map back by ``u1 = v1 / L_g1 z1`` and
    ``u2 = (v2 - L_g1 z2 u1) / L_g2 z2``; trajectories come from integrating the *true* kinematics
    with these inputs (so they are feasible by construction), and reaching z1 = goal means
    reaching the goal state, the map being a diffeomorphism on its domain (every hitch angle and
    the last trailer's heading in the local frame within 90 degrees).
    """

    planar = True
    integrated = True

    def __init__(self, N: int = 1, hitch=1.0):
        import sympy as sp
        from nhplan.analysis.systems import trailers
        self.N = int(N)
        d = list(hitch) if isinstance(hitch, (list, tuple)) else [float(hitch)] * self.N
        s = trailers(self.N, d=d)
        self.system = s
        X = sp.Matrix(s.x)
        g1, g2 = s.fields
        th = s.x[2:]
        xN = s.x[0] - sum(di * sp.cos(t) for di, t in zip(d, th[1:]))
        yN = s.x[1] - sum(di * sp.sin(t) for di, t in zip(d, th[1:]))
        n = self.n = s.n

        def L(f, g):
            return (sp.Matrix([f]).jacobian(X) * g)[0]
        z = [None] * n
        z[0], z[n - 1] = xN, yN
        Lz1 = L(xN, g1)
        for k in range(n - 1, 1, -1):
            z[k - 1] = L(z[k], g1) / Lz1
        self._Z = sp.lambdify([s.x], z, "numpy", cse=True)
        self._J = sp.lambdify([s.x], sp.Matrix(z).jacobian(X), "numpy", cse=True)
        self._aux = sp.lambdify([s.x], [Lz1, L(z[1], g1), L(z[1], g2)], "numpy", cse=True)
        self._g = sp.lambdify([s.x], [g1, g2], "numpy", cse=True)
        self.hitch = d

    def _check(self, q):
        q = np.asarray(q, dtype=float)
        rel = q[2:-1] - q[3:]
        if np.any(np.abs(np.remainder(rel + np.pi, 2 * np.pi) - np.pi) >= math.pi / 2) or abs(q[-1]) >= math.pi / 2:
            raise NhplanError("outside the chained form's domain: every hitch angle and the last trailer's "
                              "heading relative to the start must stay within 90 deg", entry="--to")

    def to_chained(self, q) -> np.ndarray:
        self._check(q)
        return np.array([float(v) for v in self._Z(np.asarray(q, dtype=float))])

    def from_chained(self, z, tol: float = 1e-13) -> np.ndarray:
        """The state with chained coordinates ``z`` (Newton's method from the flat output's
        tangent: every trailer along the last one's heading)."""
        z = np.asarray(z, dtype=float)
        thN = math.atan(z[-2])
        # continuation: from the straight configuration along the flat output's tangent (whose
        # coordinates are known) to z, with Newton's method at each step
        q = np.full(self.n, thN)
        q[0] = z[0] + sum(self.hitch) * math.cos(thN)
        q[1] = z[-1] + sum(self.hitch) * math.sin(thN)
        zs = np.array([float(v) for v in self._Z(q)])
        for lam in np.linspace(0.0, 1.0, 21)[1:]:
            target = zs + lam * (z - zs)
            for _ in range(30):
                r = np.array([float(v) for v in self._Z(q)]) - target
                if np.max(np.abs(r)) < (tol if lam == 1.0 else 1e-10):
                    break
                try:
                    q = q - np.linalg.solve(np.asarray(self._J(q), dtype=float), r)
                except np.linalg.LinAlgError:
                    break
        for i in range(self.n - 2, 1, -1):      # the branch in the domain
            q[i] = q[i + 1] + (q[i] - q[i + 1] + math.pi / 2) % math.pi - math.pi / 2
        if np.max(np.abs(np.array([float(v) for v in self._Z(q)]) - z)) < 1e-9:
            return q
        raise NhplanError("no state with these chained coordinates in the domain", entry="--to")

    def from_chained_path(self, Z) -> np.ndarray:
        """States along a path of chained coordinates ``(K, n)``: Newton from the previous sample."""
        Z = np.asarray(Z, dtype=float)
        out = np.empty_like(Z)
        q = self.from_chained(Z[0])
        out[0] = q
        for k in range(1, len(Z)):
            for _ in range(20):
                r = np.array([float(v) for v in self._Z(q)]) - Z[k]
                if np.max(np.abs(r)) < 1e-13:
                    break
                q = q - np.linalg.solve(np.asarray(self._J(q), dtype=float), r)
            if np.max(np.abs(np.array([float(v) for v in self._Z(q)]) - Z[k])) > 1e-9 or \
                    np.any(np.abs(q[2:-1] - q[3:]) >= math.pi / 2):
                try:
                    q = self.from_chained(Z[k])
                except NhplanError:
                    raise NhplanError("the sinusoidal path leaves the chained form's domain (a hitch angle "
                                      "reaches 90 deg on the way); try a nearer goal or the one-step method",
                                      entry="--to") from None
            out[k] = q
        return out

    def inputs_from(self, q, v) -> np.ndarray:
        a, b, c = (float(x) for x in self._aux(np.asarray(q, dtype=float)))
        u1 = v[0] / a
        return np.array([u1, (v[1] - b * u1) / c])

    def rhs(self, q, u) -> np.ndarray:
        g1, g2 = self._g(np.asarray(q, dtype=float))
        return np.asarray(g1, dtype=float).ravel() * u[0] + np.asarray(g2, dtype=float).ravel() * u[1]


def integrate_trailers(chain: TrailerChain, cp: ChainedPath, q0_local, rtol: float = 1e-13, per_stage: int = 200):
    """States and inputs along ``cp``, integrating the true kinematics (local frame)."""
    from scipy.integrate import solve_ivp
    ts, qs, us = [], [], []
    q = np.asarray(q0_local, dtype=float)
    start = 0.0
    for i, st in enumerate(cp.stages):
        tt = np.linspace(0.0, st.T, per_stage + 1)

        def f(t, qq, st=st):
            return chain.rhs(qq, chain.inputs_from(qq, st.inputs(np.array([t]))[0]))
        sol = solve_ivp(f, (0.0, st.T), q, method="DOP853", rtol=rtol, atol=rtol, t_eval=tt)
        Y = sol.y.T
        U = np.array([chain.inputs_from(y, st.inputs(np.array([t]))[0]) for t, y in zip(tt, Y)])
        if i:
            tt, Y, U = tt[1:], Y[1:], U[1:]
        ts.append(tt + start)
        qs.append(Y)
        us.append(U)
        q = sol.y[:, -1]
        start += st.T
    return np.concatenate(ts), np.concatenate(qs), np.concatenate(us)


_TRAILER_CHAINS: dict = {}


def _trailer_chain(N: int) -> TrailerChain:
    """Built once per process (sympy: ~0.4 s for one trailer, ~1.3 s for two, much more for three)."""
    if N not in _TRAILER_CHAINS:
        _TRAILER_CHAINS[N] = TrailerChain(N, 1.0)
    return _TRAILER_CHAINS[N]
