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
from nhplan.steering import jets
from nhplan.steering.sinusoid import ChainedPath, steer_chained


class CarSteerChain:
    """State <-> chained coordinates for the car with steering angle (rear or front drive)."""

    planar = True
    yaw_column = 2
    angle_columns = [2]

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
                              "the start's and the steering angle within 90 deg", entry="goal")
        z = np.stack([x, np.tan(phi) / (self.l * np.cos(th) ** 3), np.tan(th), y], axis=-1)
        return z if np.ndim(q) > 1 and len(q) > 1 else z[0]

    def from_chained(self, z, check: bool = True) -> np.ndarray:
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
        """The true kinematics x' = g1 u1 + g2 u2 (``(n,)`` or batched ``(B, n)``)."""
        q, u = np.asarray(q, dtype=float), np.asarray(u, dtype=float)
        th, phi, u1 = q[..., 2], q[..., 3], u[..., 0]
        speed = u1 * np.cos(phi) if self.front else u1
        turn = np.sin(phi) if self.front else np.tan(phi)
        return np.stack([np.cos(th) * speed, np.sin(th) * speed, turn / self.l * u1, u[..., 1]], axis=-1)


class IdentityChain:
    """The chained system itself (``chained:n``): z is the state, v the inputs."""

    planar = False

    def __init__(self, n: int):
        self.n = int(n)

    def to_chained(self, q):
        return np.asarray(q, dtype=float)

    def from_chained(self, z, check: bool = True):
        return np.atleast_2d(np.asarray(z, dtype=float))

    def inputs(self, q, z, v):
        return np.atleast_2d(v)

    def rhs(self, q, u):
        q, u = np.asarray(q, dtype=float), np.asarray(u, dtype=float)
        out = np.empty(q.shape)
        out[..., 0], out[..., 1] = u[..., 0], u[..., 1]
        out[..., 2:] = q[..., 1:-1] * u[..., :1]
        return out


#: how close (max over the state) a steering must end to its goal to be called solved
TOL = 1e-6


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
        Q[:, self.chain.angle_columns] = Ql[:, self.chain.angle_columns] + t0
        return Q

    def sample(self, per_stage: int = 200):
        """Times ``(K,)``, states ``(K, n)`` (world frame), vehicle inputs ``(K, 2)``, chained states."""
        t, z, v = self.chained.sample(per_stage)
        Ql = self.chain.from_chained(z)
        u = self.chain.inputs(Ql, z, v)
        return t, self._to_world(Ql), u, z

    def simulate(self, per_stage: int = 200):
        """Times, states and vehicle inputs (the reading interface of the free-space examples)."""
        return self.sample(per_stage)[:3]

    def end(self) -> np.ndarray:
        return self._to_world(self.chain.from_chained(self.chained.end()[None, :]))[0]

    @property
    def goal_error(self) -> float:
        e = self.end() - self.q1
        if self.chain.planar:
            cols = self.chain.angle_columns
            e[cols] = np.remainder(e[cols] + np.pi, 2 * np.pi) - np.pi
        return float(np.max(np.abs(e)))

    @property
    def duration(self) -> float:
        return self.chained.duration

    def to_json(self, system, method: str = "sinusoid", per_stage: int = 200) -> dict:
        """The ``nhplan-path/1`` dictionary of this steering (status ``solved`` only when the goal
        error is at most ``TOL``; the caller may set a tighter status): states, arc length of the
        reference point (of the axle for planar vehicles, else of the state), gear from the sign of
        the speed, each stage's amplitudes, the times and the inputs."""
        from nhplan.export import path_json
        t, Q, u, _ = self.sample(per_stage)
        d = np.diff(Q[:, :2] if self.chain.planar else Q, axis=0)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(d, axis=1))])
        segs = [{"steer": method, "T": stg.T, "omega": stg.omega, "a0": stg.a0, "a1": stg.a1, "b0": stg.b0,
                 "b": [float(v) for v in stg.b]} for stg in self.chained.stages]
        err = self.goal_error
        return path_json(Q, np.where(u[:, 0] >= 0, 1, -1), s, segs, system.state_names,
                         status="solved" if err <= TOL else "not-converged",
                         metrics={"duration": self.duration, "goal_error": err},
                         extra={"system": system.name, "method": method, "t": t.tolist(), "inputs": u.tolist(),
                                "input_names": list(system.input_names), "angle_unit": "rad",
                                "goal_error": err})

    def input_pieces(self, tol: float = 1e-11, max_depth: int = 10):
        """The vehicle's inputs as piecewise Chebyshev interpolants: a list of
        ``(t_start, t_end, coef (M, 2))`` in absolute time. Each stage's inputs are exact at the
        nodes (the chained state is an entire function of time, evaluated exactly); a piece
        whose coefficients have not decayed to ``tol`` (the path passes near the domain's
        edge, where the inputs grow sharply) is split in two."""
        if not hasattr(self, "_upieces"):
            from numpy.polynomial import chebyshev as C
            from nhplan.steering.sinusoid import _ops
            s01, Vinv, _ = _ops()
            pieces = []
            start = 0.0
            for st, zc in zip(self.chained.stages, self.chained._coefs()):
                todo = [(0.0, st.T, 0)]
                while todo:
                    a, b, depth = todo.pop()
                    tl = a + (b - a) * s01
                    Z = C.chebval(2 * tl / st.T - 1, zc).T
                    U = self.chain.inputs(self.chain.from_chained(Z, check=False), Z, st.inputs(tl))
                    coef = Vinv @ U
                    scale = max(1.0, float(np.abs(coef).max()))
                    if depth < max_depth and np.abs(coef[-8:]).max() > tol * scale:
                        m = 0.5 * (a + b)
                        todo += [(m, b, depth + 1), (a, m, depth + 1)]
                        continue
                    pieces.append((start + a, start + b, coef))
                start += st.T
            self._upieces = pieces
        return self._upieces

    def inputs_at(self, t) -> np.ndarray:
        """The vehicle's inputs at absolute times ``t`` ``(K, 2)`` (from :meth:`input_pieces`)."""
        from nhplan.steering.sinusoid import chebyshev_at
        return chebyshev_at(self.input_pieces(), t, 2)

    def reintegrate(self, method: str = "spectral", rtol: float = 1e-13):
        """Integrate the true kinematics with this path's inputs as functions of time, piece by
        piece of :meth:`input_pieces`: the feasibility check (the result must reproduce
        :meth:`sample`).

        ``method="spectral"`` (default): Picard iteration of ``q = q0 + int rhs(q, u) dt`` on each
        piece's Chebyshev nodes, to a fixed point (unique, so independent of the starting
        iterate), pieces halved where it does not contract: exact to rounding for these smooth
        inputs and vectorised (milliseconds per path). ``"dop853"``: scipy's adaptive
        Runge-Kutta with tolerance ``rtol`` (slow; an independent cross-check).

        Returns times and states ``(K, n)`` at the sample times, world frame.
        """
        from numpy.polynomial import chebyshev as C
        t, Q, u, z = self.sample()
        q = self.chain.from_chained(self.chained.z0[None, :])[0]
        out = np.empty_like(Q)
        out[0] = q
        for a, b, coef in self.input_pieces():
            m = (t > a) & (t <= b)
            if method == "dop853":
                from scipy.integrate import solve_ivp

                def rhs(tt, qq, coef=coef, a=a, b=b):
                    x = min(max(2 * (tt - a) / (b - a) - 1, -1.0), 1.0)
                    return self.chain.rhs(qq, C.chebval(x, coef))
                te = np.r_[t[m], b] if not m.any() or t[m][-1] < b else t[m]
                sol = solve_ivp(rhs, (a, b), q, method="DOP853", rtol=rtol, atol=rtol, t_eval=te)
                out[m] = sol.y.T[:m.sum()]
                q = sol.y[:, -1]
            else:
                from nhplan.steering.sinusoid import chebyshev_at
                qc, q = _picard(self.chain.rhs, q, a, b, coef)
                out[m] = chebyshev_at(qc, t[m], len(q))
        return t, self._to_world(out)


def _picard(rhs, q0, a, b, coef, tol: float = 1e-14, iters: int = 40, depth: int = 0, nodes: int | None = None,
            guess=None):
    """Solve ``q' = rhs(q, u(t))``, ``q(a) = q0`` on ``[a, b]`` with ``u`` the Chebyshev series
    ``coef`` on ``[a, b]``; Picard iteration on Chebyshev-Lobatto nodes (``nodes`` of them: 160
    by default; fewer serve short pieces of constant inputs). ``guess(times)``, optional: the first
    iterate at the nodes (the fixed point is unique, so it changes only how many iterations it
    takes; a good one saves most of them). Returns the solution as
    ``[(start, end, state coefficients (M, n))]`` (negligible trailing terms trimmed) and the end
    state."""
    from numpy.polynomial import chebyshev as C
    from nhplan.steering.sinusoid import _M, _ops, trim
    s01, Vinv, Qint = _ops(nodes or _M)
    x = 2 * s01 - 1
    U = C.chebval(x, coef).T
    h = 0.5 * (b - a)
    Qn = np.broadcast_to(q0, (len(x), len(q0))).copy() if guess is None else \
        np.array(guess(a + (b - a) * s01), dtype=float)
    spec = _kernel_spec(rhs)
    if spec is not None:            # the same iteration, compiled (nhplan.steering._picard)
        from nhplan.steering._picard import picard_fixed_point
        Qn = np.ascontiguousarray(Qn, dtype=float)
        if picard_fixed_point(np.asarray(q0, dtype=float), np.ascontiguousarray(U, dtype=float), float(h), Qint, Qn,
                              *spec, tol, iters):
            c = Vinv @ Qn
            if depth >= 12 or tail_small(c[None], Qn[None])[0]:
                return [(a, b, trim(c))], Qn[-1]
    else:
        for _ in range(iters):
            new = q0 + h * (Qint @ rhs(Qn, U))
            change = np.abs(new - Qn).max()
            Qn = new
            if change < tol * max(1.0, np.abs(Qn).max()):
                c = Vinv @ Qn
                if depth >= 12 or tail_small(c[None], Qn[None])[0]:
                    return [(a, b, trim(c))], Qn[-1]
                break
    if depth >= 12:
        return [(a, b, trim(Vinv @ Qn))], Qn[-1]
    # does not contract on the whole piece: halve it (the inputs re-expanded on each half)
    mid = 0.5 * (a + b)
    out = []
    q = q0
    for lo, hi in ((a, mid), (mid, b)):
        xs = -1 + (hi - lo) / (b - a) * (x + 1) + 2 * (lo - a) / (b - a)
        sub = Vinv @ C.chebval(xs, coef).T
        part, q = _picard(rhs, q, lo, hi, sub, tol, iters, depth + 1, nodes, guess)
        out += part
    return out, q


def _picard_pieces(rhs, q0, pieces, nodes: int | None = None, guess=None, tol: float = 1e-14,
                   iters: int = 40):
    """:func:`_picard` over ``pieces`` ``[(a, b, coef)]`` in turn, each from the end of the one
    before: ``(solution, end state)`` with the solutions of all of them in one list. Runs of
    constant inputs (``coef`` of one row) go to the compiled kernel in one call
    (:func:`nhplan.steering._picard.picard_runs`: the same iteration from the same first iterate,
    so the same result without a Python call per piece); any other piece, and one that does not
    contract, to :func:`_picard`."""
    from nhplan.steering.sinusoid import _M, _ops, trimmed_lengths
    spec = _kernel_spec(rhs)
    q = np.asarray(q0, dtype=float)
    out = []
    i = 0
    while i < len(pieces):
        j = i
        while spec is not None and j < len(pieces) and pieces[j][2].shape[0] == 1:
            j += 1
        if j - i < 2:                     # not a run: one piece as before
            a, b, coef = pieces[i]
            sol, q = _picard(rhs, q, a, b, coef, tol, iters, nodes=nodes, guess=guess)
            out += sol
            i += 1
            continue
        from nhplan.steering._picard import picard_runs
        s01, Vinv, Qint = _ops(nodes or _M)
        run = pieces[i:j]
        a = np.array([p[0] for p in run])
        b = np.array([p[1] for p in run])
        U = np.ascontiguousarray(np.concatenate([p[2] for p in run]), dtype=float)
        M = len(s01)
        if guess is None:           # each piece's first iterate: its own start (set by the kernel)
            Q = np.empty((len(run), M, len(q)))
        else:
            times = (a[:, None] + (b - a)[:, None] * s01[None, :]).ravel()
            Q = np.ascontiguousarray(np.array(guess(times), dtype=float).reshape(len(run), M, len(q)))
        done = picard_runs(q, U, 0.5 * (b - a), Qint, Q, *spec, tol, iters, guess is None)
        if done:
            # every converged piece's coefficients at once, each trimmed as trim() does; a piece
            # whose series has not decayed goes to _picard (which halves it), as does every later one
            coef = np.matmul(Vinv, Q[:done])
            short = ~tail_small(coef, Q[:done])
            if short.any():
                done = int(np.argmax(short))
                coef = coef[:done]
        if done:
            keep = trimmed_lengths(coef)
            out += [(a[k], b[k], coef[k, :keep[k]]) for k in range(done)]
            q = Q[done - 1, -1].copy()
        i += done
        if done < len(run):               # does not contract: _picard halves it
            aa, bb, coef = run[done]
            sol, q = _picard(rhs, q, aa, bb, coef, tol, iters, nodes=nodes, guess=guess)
            out += sol
            i += 1
    return out, q


#: a solution's series is accepted when its last TAIL_TERMS coefficients are at most TAIL_TOL x
#: max(1, its largest state value): what it leaves out is then below that too (rounding is ~1e-16)
TAIL_TOL = 1e-13
TAIL_TERMS = 3


def tail_small(coefs, Q) -> np.ndarray:
    """Whether each Chebyshev series of a stack ``(K, M, n)`` has decayed (see ``TAIL_TOL``): the
    node count was enough for the piece, ``(K,)``; ``Q`` ``(K, M, n)`` are its values at the nodes."""
    tail = np.abs(coefs[:, -TAIL_TERMS:, :]).max(axis=(1, 2))
    return tail <= TAIL_TOL * np.maximum(1.0, np.abs(Q).max(axis=(1, 2)))


def _kernel_spec(rhs):
    """The compiled kernel's description of ``rhs`` (``(steering column, hitches, wheelbase,
    front)``, see :func:`nhplan.steering._picard.picard_fixed_point`) when it is the kinematics of
    a :class:`CarSteerChain` or of a :class:`TrailerChain` whose steering angle, if any, comes
    last (the planner's layout); else None (numpy)."""
    ch, fn = getattr(rhs, "__self__", None), getattr(rhs, "__func__", None)
    if isinstance(ch, CarSteerChain) and fn is CarSteerChain.rhs:
        return (3, np.zeros(0), float(ch.l), bool(ch.front))
    if isinstance(ch, TrailerChain) and fn is TrailerChain.rhs and ch.yaw_column == 2 and \
            (ch.steer_column is None or ch.steer_column == ch.n - 1):
        return (-1 if ch.steer_column is None else int(ch.steer_column), np.asarray(ch.hitch, dtype=float),
                float(ch.l), False)
    return None


class SinusoidSteering:
    """Sinusoidal steering of a chained-form vehicle (same spirit as the Reeds-Shepp interface).

    Parameters
    ----------
    chain : CarSteerChain
    method : {"sinusoid", "onestep"}
    """

    locally_controllable_methods = {"onestep": True, "sinusoid": False, "polynomial": False}

    def __init__(self, chain: CarSteerChain, method: str = "sinusoid", onestep_scale: float | None = None):
        if method not in ("sinusoid", "onestep", "polynomial"):
            raise NhplanError(f"unknown method {method!r}", entry="method")
        self.chain = chain
        self.method = method
        self.onestep_scale = onestep_scale
        self.name = {"sinusoid": "sinusoid", "onestep": "sinusoid-onestep", "polynomial": "sinusoid-polynomial"}[method]
        self.locally_controllable = self.locally_controllable_methods[method]

    def local_frame(self, q0):
        """The frame steering from ``q0`` works in (its position and the heading of the chain's
        frame column) and the map of a state into it."""
        ch = self.chain
        frame = np.r_[q0[:2], q0[getattr(ch, "frame_column", ch.yaw_column)]]
        c, s = math.cos(frame[2]), math.sin(frame[2])

        def local(q):
            dx, dy = q[0] - frame[0], q[1] - frame[1]
            out = q.copy()
            out[0], out[1] = c * dx + s * dy, -s * dx + c * dy
            out[ch.angle_columns] = np.remainder(q[ch.angle_columns] - frame[2] + np.pi, 2 * np.pi) - np.pi
            return out
        return frame, local

    def path(self, q0, q1) -> SinusoidPath:
        q0 = np.asarray(q0, dtype=float)
        q1 = np.asarray(q1, dtype=float)
        if not self.chain.planar:
            cp = steer_chained(q0, q1, self.method)
            return SinusoidPath(q0, q1, cp, self.chain, np.zeros(3), self.name)
        ch = self.chain
        frame, local = self.local_frame(q0)
        cp = steer_chained(ch.to_chained(local(q0)), ch.to_chained(local(q1)), self.method,
                           onestep_scale=self.onestep_scale)
        return SinusoidPath(q0, q1, cp, ch, frame, self.name)


def chain_for(system_name: str):
    """The chained-form map for a system name: ``car-steer``, ``car-steer:front``, ``chained:n``."""
    base, _, arg = system_name.partition(":")
    if base == "car-steer":
        if arg not in ("", "rear", "front"):
            raise NhplanError(f"car-steer takes ':front' or ':rear', got {arg!r}", entry="system")
        return CarSteerChain(2.7, front=(arg == "front"))
    from nhplan.analysis.systems import _int_arg
    if base in ("trailers", "trailers-steer"):
        N = _int_arg(base, arg or "1")
        if N < 1:
            raise NhplanError(f"needs at least one trailer, got {N}", entry="system")
        return trailer_chain(N, steer=base == "trailers-steer")
    if base == "chained":
        n = _int_arg("chained", arg or "4")
        if n < 2:
            raise NhplanError(f"chained:n needs n >= 2, got {n}", entry="system")
        return IdentityChain(n)
    raise NhplanError(f"sinusoidal steering of {system_name!r} is not available yet; systems with a chained "
                      f"form here: car-steer, car-steer:front, trailers:N, trailers-steer:N, chained:n", entry="system")


class TrailerChain:
    """Chained coordinates of a car towing ``N`` trailers, from the flat output: the last
    trailer's axle centre ``(x_N, y_N)`` (Sordalen 1993; Rouchon et al. 1993).

    ``steer=False``: state (x, y, yaw, trailer1_yaw ... trailerN_yaw), inputs (v, turn rate);
    ``steer=True`` (thesis eq. 5.10): state (x, y, steer, yaw, trailer yaws ...), inputs
    (v, steering rate), wheelbase ``l``; ``steer_last=True`` puts the steering angle last,
    (x, y, yaw, trailer yaws ..., steer), the layout of the planner's configurations
    (:attr:`~nhplan.vehicles.Vehicle.configuration_names`). Hitches at the axle centres, lengths
    ``hitch``.

    ``z1 = x_N``, ``z_n = y_N`` and ``z_(k-1) = L_g1 z_k / L_g1 z1`` (docs/design.md, "Mathematics"), which along
    the motion is ``z_(n-j) = d^j y_N / d x_N^j``: the chained coordinates are the jet of the
    last trailer's path as a graph over ``x_N``. nhplan computes both maps numerically with
    Taylor series (:mod:`nhplan.steering.jets`), for any ``N`` in microseconds, instead of
    symbolically (sympy's expressions grow to 10^5 operations at three trailers):

    * state -> z: the flow of g1 as a Taylor series in time, then ``d/dx_N = (d/dt) / x_N'``;
    * z -> state, in closed form: the jet of ``y_N(x_N)`` gives the last trailer's heading
      ``atan y_N'``; each hitch point ``P_(i-1) = P_i + d_i (cos th_i, sin th_i)`` moves, relative
      to trailer i, at ``(a, b)``, and ``th_(i-1) = th_i + atan(b / a)``; for ``steer`` the car's
      curvature gives ``tan(steer) = l dth_0/ds / |dP_0/ds|``. ``a > 0`` on the domain (every
      hitch angle below 90 degrees); reaching ``a = 0`` is leaving it.

    Velocities come from a complex step through the inverse map (exact), so the vehicle's
    inputs along a chained path are exact too.
    """

    planar = True

    def __init__(self, N: int = 1, hitch=1.0, steer: bool = False, wheelbase: float = 1.0,
                 steer_last: bool = False):
        self.N = int(N)
        if self.N < 1:
            raise NhplanError(f"needs at least one trailer, got {self.N}", entry="system")
        self.hitch = [float(v) for v in hitch] if isinstance(hitch, (list, tuple)) else [float(hitch)] * self.N
        self.steer = bool(steer)
        self.l = float(wheelbase)
        self.n = self.N + (4 if self.steer else 3)
        self.yaw_column = 3 if self.steer and not steer_last else 2
        self.yaws = slice(self.yaw_column, self.yaw_column + self.N + 1)
        #: the steering angle's column (None without one)
        self.steer_column = None if not self.steer else (self.n - 1 if steer_last else 2)
        self.angle_columns = list(range(self.yaw_column, self.yaw_column + self.N + 1))
        # the local frame is the last trailer's heading (the flat output's direction): the
        # chained form needs that heading within 90 deg of the frame's, whatever the hitch angles
        self.frame_column = self.yaw_column + self.N

    # -- helpers -------------------------------------------------------------------------
    def _yaws(self, q):
        return q[..., self.yaws]

    def _g1(self, Q, sincos, tan, mul):
        """g1 (the speed input's field) in any arithmetic: the trailers' yaw rates are
        :func:`~nhplan.vehicles.trailer_yaw_rates`."""
        from nhplan.vehicles import trailer_yaw_rates
        out = np.zeros_like(Q)
        yc = self.yaw_column
        th = [Q[..., yc + i] for i in range(self.N + 1)]
        out[..., 1], out[..., 0] = sincos(th[0])
        if self.steer:
            out[..., yc] = tan(Q[..., self.steer_column]) / self.l
        for i, rate in enumerate(trailer_yaw_rates(th, self.hitch, sincos, mul)):
            out[..., yc + 1 + i] = rate
        return out

    def g1(self, q):
        """The drift-free field of the speed input, batched ``(..., n)``."""
        return self._g1(np.asarray(q), lambda a: (np.sin(a), np.cos(a)), np.tan, None)

    def _g1_jet(self, Q):
        """g1 along a jet of states ``Q`` ``(K, ..., n)`` (time series)."""
        return self._g1(Q, jets.sincos, jets.tan, jets.mul)

    def check_domain(self, q):
        q = np.atleast_2d(np.asarray(q, dtype=float))
        th = self._yaws(q)
        rel = np.remainder(th[:, :-1] - th[:, 1:] + np.pi, 2 * np.pi) - np.pi
        bad = np.any(np.abs(rel) >= math.pi / 2, axis=1) | (np.abs(th[:, -1]) >= math.pi / 2)
        if self.steer:
            bad |= np.abs(q[:, self.steer_column]) >= math.pi / 2
        if np.any(bad):
            raise NhplanError("outside the chained form's domain: every hitch angle and the last trailer's "
                              "heading relative to the start must stay within 90 deg", entry="goal")

    # -- the maps --------------------------------------------------------------------------
    def to_chained(self, q) -> np.ndarray:
        """Chained coordinates of states ``q`` (``(n,)`` or ``(B, n)``, local frame)."""
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        self.check_domain(q)
        n, P = self.n, self.n - 2
        Q = np.zeros((P + 1,) + q.shape)
        Q[0] = q
        for k in range(P):                       # Taylor coefficients of the flow of g1
            Q[k + 1] = self._g1_jet(Q[:k + 1])[k] / (k + 1)
        th = self._yaws(Q)
        xN = Q[..., 0] - sum(d * jets.sincos(th[..., i + 1])[1] for i, d in enumerate(self.hitch))
        yN = Q[..., 1] - sum(d * jets.sincos(th[..., i + 1])[0] for i, d in enumerate(self.hitch))
        z = np.empty(q.shape)
        z[:, 0], z[:, -1] = xN[0], yN[0]
        dx = jets.deriv(xN)
        f = yN
        for j in range(1, n - 1):                # z_(n-j) = d^j y_N / d x_N^j
            f = jets.div(jets.deriv(f), dx)
            z[:, n - 1 - j] = f[0]
        return z[0] if single else z

    def from_chained(self, z, check: bool = True) -> np.ndarray:
        """States ``(B, n)`` with chained coordinates ``z`` ``(n,)`` or ``(B, n)`` (closed form)."""
        z = np.atleast_2d(np.asarray(z))
        n, P = self.n, self.n - 2
        B = len(z)
        Y = np.zeros((P + 1, B), dtype=z.dtype)
        X = np.zeros((P + 1, B), dtype=z.dtype)
        Y[0], X[0], X[1] = z[:, n - 1], z[:, 0], 1.0
        for j in range(1, P + 1):
            Y[j] = z[:, n - 1 - j] / math.factorial(j)
        th = [None] * (self.N + 1)
        th[self.N] = jets.atan(jets.deriv(Y))
        for i in range(self.N, 0, -1):
            s, c = jets.sincos(th[i])
            K = len(th[i])
            X, Y = X[:K] + self.hitch[i - 1] * c, Y[:K] + self.hitch[i - 1] * s
            DX, DY = jets.deriv(X), jets.deriv(Y)
            a = jets.mul(DX, c) + jets.mul(DY, s)
            b = jets.mul(DY, c) - jets.mul(DX, s)
            if check and np.any(a[0].real <= 0):
                raise NhplanError(f"outside the chained form's domain: hitch {i} reaches 90 deg", entry="goal")
            th[i - 1] = th[i][:-1] + jets.atan(jets.div(b, a))
        q = np.empty((B, n), dtype=z.dtype)
        q[:, 0], q[:, 1] = X[0], Y[0]
        for i in range(self.N + 1):
            q[:, self.yaw_column + i] = th[i][0]
        if self.steer:
            s0, c0 = jets.sincos(th[0])
            w = jets.mul(jets.deriv(X), c0) + jets.mul(jets.deriv(Y), s0)
            q[:, self.steer_column] = np.arctan(self.l * th[0][1] / w[0])
        return q

    def velocities(self, z, zdot) -> np.ndarray:
        """``d state / dt`` for chained velocities ``zdot`` at ``z`` (complex step, exact)."""
        h = 1e-30
        return self.from_chained(np.asarray(z) + 1j * h * np.asarray(zdot), check=False).imag / h

    def inputs(self, q, z, v) -> np.ndarray:
        """Vehicle inputs (speed, turn or steering rate) ``(B, 2)`` from chained inputs ``v``."""
        z = np.atleast_2d(z)
        v = np.atleast_2d(v)
        q = np.atleast_2d(q)
        zdot = np.empty_like(z)
        zdot[:, 0], zdot[:, 1] = v[:, 0], v[:, 1]
        zdot[:, 2:] = z[:, 1:-1] * v[:, :1]
        qd = self.velocities(z, zdot)
        th0 = q[:, self.yaw_column]
        return np.stack([qd[:, 0] * np.cos(th0) + qd[:, 1] * np.sin(th0),
                         qd[:, self.steer_column if self.steer else 2]], axis=-1)

    def rhs(self, q, u) -> np.ndarray:
        """The true kinematics ``g1 u1 + g2 u2``."""
        u = np.asarray(u, dtype=float)
        out = self.g1(np.asarray(q, dtype=float)) * u[..., :1]
        out[..., self.steer_column if self.steer else 2] += u[..., 1]
        return out


def trailer_chain(N: int, steer: bool = False, hitch=1.0, wheelbase: float = 1.0) -> TrailerChain:
    """The chained form of ``trailers:N`` (or ``trailers-steer:N``) with the analysis' dimensions."""
    return TrailerChain(N, hitch, steer=steer, wheelbase=wheelbase)
