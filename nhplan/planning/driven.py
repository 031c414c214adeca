"""Driven runs: local paths whose inputs are known, so that they need no steering.

A path the vehicle can really drive (the train search's, or the Reeds-Shepp car's path made
drivable for ``car-steer``) is a list of runs of one gear, each a sequence of steps of signed arc
length with the steering angle *linear in arc length* within each step and continuous along the
run (the wheels turn only while the vehicle rolls, except at a cusp, where it stands still and
turns them in place). Such a run is its own local path: its inputs are the speed (+1 or -1) and
the steering rate (the slope of the steering angle per metre), piecewise constant in time, and
the certificate integrates the true kinematics with them exactly (Picard iteration,
:func:`~nhplan.planning.certify.certify`). Nothing has to be subdivided or steered between its
states: a chained-form steering between two states on a motion reproduces that motion only
where it has room to correct its own rounding, which a parking slot with 0.2 m to spare does not
give (docs/design.md, "Driven runs").

:func:`follow_steering` drives the vehicle (the car, or the car with its trailers: the train
kinematics of :mod:`~nhplan.planning.search`) by such steps, RK4 on sub-steps of at most
:data:`SUB_STEP` m (the error is below 1e-10 m on a path of 100 m; the certificate's integration is
the independent, exact one). :class:`DrivenPiece` is one run with the local path interface;
:func:`driven_chain` turns runs into a :class:`~nhplan.planning.chain.PathChain`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from nhplan.steering._kernels import train_rates as _rates
from nhplan.steering._kernels import train_rates_tangent
from nhplan.steering.base import Gears

#: the RK4 sub-step of :func:`follow_steering` (m)
SUB_STEP = 0.025
#: the longest stretch of constant inputs the certificate integrates as one piece (m)
PIECE_MAX = 4.0


@njit(cache=True)
def _follow_steering(s0, steps, pa, pb, wheelbase, hitches, sub):
    """States (K sub + 1, 3 + N) of the train driven from ``s0`` by signed steps ``steps`` (K,),
    the steering angle linear from ``pa[k]`` to ``pb[k]`` along step k; ``sub`` RK4 sub-steps each
    (the curvature tan(steer) / wheelbase at each stage's own arc position)."""
    K, m = len(steps), len(s0)
    out = np.empty((K * sub + 1, m))
    out[0] = s0
    s = s0.copy()
    k1, k2, k3, k4, t = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for k in range(K):
        v = (1.0 if steps[k] >= 0 else -1.0) * abs(steps[k]) / sub
        d = (pb[k] - pa[k]) / sub
        for j in range(sub):
            ca = math.tan(pa[k] + j * d) / wheelbase
            cm = math.tan(pa[k] + (j + 0.5) * d) / wheelbase
            cb = math.tan(pa[k] + (j + 1) * d) / wheelbase
            _rates(s, v, ca, hitches, k1)
            for i in range(m):
                t[i] = s[i] + 0.5 * k1[i]
            _rates(t, v, cm, hitches, k2)
            for i in range(m):
                t[i] = s[i] + 0.5 * k2[i]
            _rates(t, v, cm, hitches, k3)
            for i in range(m):
                t[i] = s[i] + k3[i]
            _rates(t, v, cb, hitches, k4)
            for i in range(m):
                s[i] += (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
            out[k * sub + j + 1] = s
    return out


def substeps(steps) -> int:
    """RK4 sub-steps per step so that none is longer than :data:`SUB_STEP`."""
    top = float(np.abs(steps).max()) if len(steps) else 0.0
    return max(1, int(math.ceil(top / SUB_STEP - 1e-9)))


def follow_steering(s0, steps, pa, pb, wheelbase, hitches, sub: int | None = None):
    """The states ``(K + 1, 3 + N)`` at the steps' ends of the vehicle driven from ``s0`` by
    signed steps ``steps`` (K,) with the steering angle linear from ``pa`` to ``pb`` on each
    (``sub`` RK4 sub-steps per step: by default enough for :data:`SUB_STEP`).

    Examples
    --------
    >>> X = follow_steering(np.zeros(3), np.full(4, 0.25), np.zeros(4), np.zeros(4), 2.7, np.zeros(0))
    >>> X[-1].round(12).tolist()
    [1.0, 0.0, 0.0]
    """
    sub = substeps(steps) if sub is None else int(sub)
    return _drive_all(s0, steps, pa, pb, wheelbase, hitches, sub)[::sub]


@njit(cache=True)
def _follow_steering_tangent(s0, steps, pa, pb, Da, Db, wheelbase, hitches, sub):
    """:func:`_follow_steering`'s last state and its derivative ``(m, nb)`` with respect to ``c``
    where the steering runs from ``pa + Da @ c`` to ``pb + Db @ c`` on each step (``Da``, ``Db``
    (K, nb)), at ``c = 0``: the RK4 map differentiated stage by stage (forward sensitivity), so
    the derivative is that of the discrete map itself, in one pass for every direction."""
    K, m, nb = len(steps), len(s0), Da.shape[1]
    s = s0.copy()
    S = np.zeros((m, nb))
    k1, k2, k3, k4, t = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    d1, d2, d3, d4, dt = (np.empty((m, nb)), np.empty((m, nb)), np.empty((m, nb)), np.empty((m, nb)),
                          np.empty((m, nb)))
    ca, cm, cb = np.empty(nb), np.empty(nb), np.empty(nb)
    for k in range(K):
        v = (1.0 if steps[k] >= 0 else -1.0) * abs(steps[k]) / sub
        d = (pb[k] - pa[k]) / sub
        for j in range(sub):
            # the steering at the stage's arc position, and its derivative (linear along the step)
            fa, fm, fb = j / sub, (j + 0.5) / sub, (j + 1.0) / sub
            ta, tm, tb = math.tan(pa[k] + j * d), math.tan(pa[k] + (j + 0.5) * d), math.tan(pa[k] + (j + 1) * d)
            for i in range(nb):
                ca[i] = (1.0 + ta * ta) / wheelbase * (Da[k, i] + fa * (Db[k, i] - Da[k, i]))
                cm[i] = (1.0 + tm * tm) / wheelbase * (Da[k, i] + fm * (Db[k, i] - Da[k, i]))
                cb[i] = (1.0 + tb * tb) / wheelbase * (Da[k, i] + fb * (Db[k, i] - Da[k, i]))
            train_rates_tangent(s, S, v, ta / wheelbase, ca, hitches, k1, d1)
            for i in range(m):
                t[i] = s[i] + 0.5 * k1[i]
                for q in range(nb):
                    dt[i, q] = S[i, q] + 0.5 * d1[i, q]
            train_rates_tangent(t, dt, v, tm / wheelbase, cm, hitches, k2, d2)
            for i in range(m):
                t[i] = s[i] + 0.5 * k2[i]
                for q in range(nb):
                    dt[i, q] = S[i, q] + 0.5 * d2[i, q]
            train_rates_tangent(t, dt, v, tm / wheelbase, cm, hitches, k3, d3)
            for i in range(m):
                t[i] = s[i] + k3[i]
                for q in range(nb):
                    dt[i, q] = S[i, q] + d3[i, q]
            train_rates_tangent(t, dt, v, tb / wheelbase, cb, hitches, k4, d4)
            for i in range(m):
                s[i] += (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
                for q in range(nb):
                    S[i, q] += (d1[i, q] + 2.0 * d2[i, q] + 2.0 * d3[i, q] + d4[i, q]) / 6.0
    return s, S


@njit(cache=True)
def _stage(s, v, curv, hitches, out, cs, sn):
    """The train's rates (:func:`~nhplan.steering._kernels.train_rates`) at ``s`` into ``out``,
    and the cosines and sines their Jacobian needs: of the yaw (``cs[0]``, ``sn[0]``) and of each
    hitch angle (``cs[1 + i]``, ``sn[1 + i]``)."""
    c, si = math.cos(s[2]), math.sin(s[2])
    cs[0], sn[0] = c, si
    out[0] = v * c
    out[1] = v * si
    out[2] = v * curv
    for i in range(len(hitches)):
        rel = s[2 + i] - s[3 + i]
        cr, sr = math.cos(rel), math.sin(rel)
        cs[1 + i], sn[1 + i] = cr, sr
        out[3 + i] = sr * v / hitches[i]
        v = cr * v


@njit(cache=True)
def _stage_adjoint(L, T, v, cs, sn, hitches, dv):
    """``T = L @ A``, A the rates' Jacobian in the state at a stage (from its cosines and sines,
    :func:`_stage`), without forming A: no rate depends on x or y, x' and y' on the yaw only, a
    trailer's rate on the yaws up to its own. ``dv`` (m,) scratch."""
    m = L.shape[0]
    N = len(hitches)
    for i in range(m):
        T[i, 0] = 0.0
        T[i, 1] = 0.0
        T[i, 2] = -v * sn[0] * L[i, 0] + v * cs[0] * L[i, 1]
        for j in range(3, m):
            T[i, j] = 0.0
    # row 3 + i of A: (sr_i dv_i + cr_i v_i (e_(2+i) - e_(3+i))) / h_i, dv_(i+1) = cr_i dv_i - sr_i v_i (...)
    for j in range(m):
        dv[j] = 0.0
    vi = v
    for t in range(N):
        cr, sr, h = cs[1 + t], sn[1 + t], hitches[t]
        for i in range(m):
            w = L[i, 3 + t] / h
            if w != 0.0:
                for j in range(2, 3 + t):
                    T[i, j] += w * sr * dv[j]
                T[i, 2 + t] += w * cr * vi
                T[i, 3 + t] -= w * cr * vi
        for j in range(2, 3 + t):
            dv[j] = cr * dv[j]
        dv[2 + t] -= sr * vi
        dv[3 + t] = sr * vi
        vi = cr * vi


@njit(cache=True)
def _follow_steering_adjoint(s0, steps, pa, pb, Da, Db, wheelbase, hitches, sub):
    """:func:`_follow_steering_tangent`'s result by reverse mode: the RK4 map differentiated
    stage by stage backwards from the last state (the discrete adjoint), which carries an
    (m, m) matrix instead of (m, nb), then the steering's derivatives at every step's ends
    projected on the modes. The same derivative, to rounding; cheaper where nb > m (the bend's
    hats: one mode per metre of a long run). The forward pass keeps each stage's cosines and
    sines, so the backward one evaluates no trigonometric function."""
    K, m, N = len(steps), len(s0), len(hitches)
    n = K * sub
    CS, SN = np.empty((n, 4, N + 1)), np.empty((n, 4, N + 1))
    s = s0.copy()
    k1, k2, k3, k4, t = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for k in range(K):
        v = (1.0 if steps[k] >= 0 else -1.0) * abs(steps[k]) / sub
        d = (pb[k] - pa[k]) / sub
        for j in range(sub):
            q = k * sub + j
            ca = math.tan(pa[k] + j * d) / wheelbase
            cm = math.tan(pa[k] + (j + 0.5) * d) / wheelbase
            cb = math.tan(pa[k] + (j + 1) * d) / wheelbase
            _stage(s, v, ca, hitches, k1, CS[q, 0], SN[q, 0])
            for i in range(m):
                t[i] = s[i] + 0.5 * k1[i]
            _stage(t, v, cm, hitches, k2, CS[q, 1], SN[q, 1])
            for i in range(m):
                t[i] = s[i] + 0.5 * k2[i]
            _stage(t, v, cm, hitches, k3, CS[q, 2], SN[q, 2])
            for i in range(m):
                t[i] = s[i] + k3[i]
            _stage(t, v, cb, hitches, k4, CS[q, 3], SN[q, 3])
            for i in range(m):
                s[i] += (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
    lam = np.eye(m)                        # d(last state) / d(the state after the sub-step)
    Ga, Gb = np.zeros((K, m)), np.zeros((K, m))
    dv = np.empty(m)
    L1, L2, L3, L4 = np.empty((m, m)), np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
    T1, T2, T3, T4 = np.empty((m, m)), np.empty((m, m)), np.empty((m, m)), np.empty((m, m))
    for k in range(K - 1, -1, -1):
        v = (1.0 if steps[k] >= 0 else -1.0) * abs(steps[k]) / sub
        d = (pb[k] - pa[k]) / sub
        for j in range(sub - 1, -1, -1):
            q = k * sub + j
            fa, fm, fb = j / sub, (j + 0.5) / sub, (j + 1.0) / sub
            ta, tm, tb = math.tan(pa[k] + j * d), math.tan(pa[k] + (j + 0.5) * d), math.tan(pa[k] + (j + 1) * d)
            # s+ = s + (k1 + 2 k2 + 2 k3 + k4) / 6, k_i = f(t_i): the stages' adjoints, the last first
            for i in range(m):
                for c in range(m):
                    L4[i, c] = lam[i, c] / 6.0
            _stage_adjoint(L4, T4, v, CS[q, 3], SN[q, 3], hitches, dv)
            for i in range(m):
                for c in range(m):
                    L3[i, c] = lam[i, c] / 3.0 + T4[i, c]
            _stage_adjoint(L3, T3, v, CS[q, 2], SN[q, 2], hitches, dv)
            for i in range(m):
                for c in range(m):
                    L2[i, c] = lam[i, c] / 3.0 + 0.5 * T3[i, c]
            _stage_adjoint(L2, T2, v, CS[q, 1], SN[q, 1], hitches, dv)
            for i in range(m):
                for c in range(m):
                    L1[i, c] = lam[i, c] / 6.0 + 0.5 * T2[i, c]
            _stage_adjoint(L1, T1, v, CS[q, 0], SN[q, 0], hitches, dv)
            # a stage's rates depend on the curvature through d(yaw)/ds = v curv only
            wa, wm, wb = v * (1.0 + ta * ta) / wheelbase, v * (1.0 + tm * tm) / wheelbase, \
                v * (1.0 + tb * tb) / wheelbase
            for i in range(m):
                ga, gm, gb = L1[i, 2] * wa, (L2[i, 2] + L3[i, 2]) * wm, L4[i, 2] * wb
                Ga[k, i] += ga * (1.0 - fa) + gm * (1.0 - fm) + gb * (1.0 - fb)
                Gb[k, i] += ga * fa + gm * fm + gb * fb
                for c in range(m):
                    lam[i, c] += T1[i, c] + T2[i, c] + T3[i, c] + T4[i, c]
    return s, np.ascontiguousarray(Ga.T) @ Da + np.ascontiguousarray(Gb.T) @ Db


#: the bend's Jacobian by reverse mode (:func:`_follow_steering_adjoint`) from this many modes
#: per state coordinate: forward sensitivity carries nb directions through every stage, the
#: adjoint m
ADJOINT_MODES = 2


def follow_steering_tangent(s0, steps, pa, pb, Da, Db, wheelbase, hitches, sub: int | None = None):
    """The last state ``(3 + N,)`` of :func:`follow_steering` and its derivative ``(3 + N, nb)``
    with respect to ``c``, where the steering runs from ``pa + Da @ c`` to ``pb + Db @ c`` on
    each step (``Da``, ``Db`` (K, nb)), at ``c = 0``: the exact derivative of the RK4 map (what
    forward differences of :func:`follow_steering` approximate), in one pass.

    Examples
    --------
    >>> x, S = follow_steering_tangent(np.zeros(3), np.full(4, 0.25), np.zeros(4), np.zeros(4),
    ...                                np.ones((4, 1)), np.ones((4, 1)), 2.0, np.zeros(0))
    >>> round(float(S[2, 0]), 12)            # yaw per radian of steering: 1 m at curvature 1/2 per rad
    0.5
    """
    sub = substeps(steps) if sub is None else int(sub)
    c = np.ascontiguousarray
    kernel = _follow_steering_adjoint if np.shape(Da)[1] > ADJOINT_MODES * len(s0) else _follow_steering_tangent
    return kernel(np.array(s0, dtype=float), c(steps, dtype=float), c(pa, dtype=float),
                                    c(pb, dtype=float), c(Da, dtype=float), c(Db, dtype=float), float(wheelbase),
                                    c(hitches, dtype=float), int(sub))


def _drive_all(s0, steps, pa, pb, wheelbase, hitches, sub):
    """:func:`_follow_steering` on any array-likes: every sub-step's state."""
    c = np.ascontiguousarray
    return _follow_steering(np.array(s0, dtype=float), c(steps, dtype=float), c(pa, dtype=float),
                            c(pb, dtype=float), float(wheelbase), c(hitches, dtype=float), int(sub))


class DrivenPiece(Gears):
    """One run driven with known inputs: ``q0`` (a configuration: the vehicle's state and its
    steering angle, last), signed ``steps`` (K,) of one gear, the steering angle linear from
    ``steer_a[k]`` to ``steer_b[k]`` along step k (``steer_a[0]`` is ``q0``'s; ``steer_b[k] ==
    steer_a[k + 1]``: continuous). Time is arc length (unit speed).

    Examples
    --------
    >>> import nhplan
    >>> v = nhplan.Vehicle.preset("car-steer")
    >>> p = DrivenPiece(v, [0, 0, 0, 0], np.full(8, 0.25), np.zeros(8), np.full(8, 0.1))
    >>> p.length, p.cusps, p.first_gear, round(float(p.q1[3]), 6)
    (2.0, 0, 1, 0.1)
    """

    variant = "driven"
    #: the certificate's Picard nodes per input piece (constant inputs over at most PIECE_MAX m)
    picard_nodes = 20

    def __init__(self, vehicle, q0, steps, steer_a, steer_b):
        self.vehicle = vehicle
        self.steps = np.asarray(steps, dtype=float)
        self.steer_a = np.asarray(steer_a, dtype=float)
        self.steer_b = np.asarray(steer_b, dtype=float)
        self.q0 = np.asarray(q0, dtype=float).copy()
        self.gear = 1 if self.steps.sum() >= 0 else -1
        self.hitches = np.array(vehicle.hitches, dtype=float)
        self.sub = substeps(self.steps)
        m = len(self.q0) - 1
        X = _drive_all(self.q0[:m], self.steps, self.steer_a, self.steer_b, vehicle.wheelbase, self.hitches,
                       self.sub)
        frac = np.arange(self.sub + 1)[1:] / self.sub
        phi = (self.steer_a[:, None] + (self.steer_b - self.steer_a)[:, None] * frac[None, :]).ravel()
        self._P = np.concatenate([X, np.r_[self.q0[-1], phi][:, None]], axis=1)
        self._s = np.r_[0.0, np.repeat(np.abs(self.steps) / self.sub, self.sub).cumsum()]
        self.q1 = self._P[-1].copy()
        self.duration = float(np.abs(self.steps).sum())
        self.path = self                     # the certificate asks a piece's path for its inputs
        self._upieces = None
        self._rates = None

    @property
    def lengths(self) -> np.ndarray:
        return np.array([self.gear * self.duration]) if self.duration > 0 else np.zeros(0)

    @property
    def empty(self) -> bool:
        return self.duration <= 0.0

    @property
    def length(self) -> float:
        return self.duration

    @property
    def word(self) -> str:
        return "driven"

    def end(self) -> np.ndarray:
        return self.q1.copy()

    def sample(self, step: float = 0.05):
        """States ``(K, m)``, gear and arc length at most ``step`` apart (every RK4 sub-step when
        they are closer)."""
        h = float(np.diff(self._s).max()) if len(self._s) > 1 else 0.0      # the longest sub-step
        every = max(1, int(step / h + 1e-9)) if h > 0 else 1
        idx = np.unique(np.r_[np.arange(0, len(self._s), every), len(self._s) - 1])
        return self._P[idx].copy(), np.full(len(idx), self.gear, dtype=int), self._s[idx].copy()

    def states_near(self, t) -> np.ndarray:
        """The piece's own states at times ``t`` (arc length), interpolated between its RK4
        sub-steps by cubic Hermite (the rates at each sub-step from the kinematics the certificate
        integrates, the chained form's ``rhs``; the steering angle, linear along each step,
        linearly): the certificate's first iterate. Its
        integration does not depend on it (the fixed point is unique), only its iterations do:
        on the suite's L with two trailers the certificate's Picard iteration took 1.30 ms from
        the linear interpolant (1e-5 off), 0.96 ms from this one (1e-9)."""
        t = np.asarray(t, dtype=float)
        P, S = self._P, self._s
        if len(S) < 2:
            return np.broadcast_to(P[0], (len(t), P.shape[1])).copy()
        if self._rates is None:                  # d/ds at unit speed in the run's gear
            U = np.zeros((len(P), 2))
            U[:, 0] = self.gear
            self._rates = self.vehicle.chained_form().rhs(P, U)
        R = self._rates
        k = np.clip(np.searchsorted(S, t, side="right") - 1, 0, len(S) - 2)
        h = (S[k + 1] - S[k])[:, None]
        u = (t[:, None] - S[k][:, None]) / h
        u2, u3 = u * u, u * u * u
        out = (2 * u3 - 3 * u2 + 1) * P[k] + (u3 - 2 * u2 + u) * h * R[k] + (3 * u2 - 2 * u3) * P[k + 1] + \
            (u3 - u2) * h * R[k + 1]
        out[:, -1] = np.interp(t, S, P[:, -1])
        return out

    def input_pieces(self):
        """The inputs (speed, steering rate) as ``(t_start, t_end, coef (1, 2))`` constant pieces,
        steps of the same steering rate merged."""
        if self._upieces is None:
            rate = (self.steer_b - self.steer_a) / np.maximum(np.abs(self.steps), 1e-300)
            out, t = [], 0.0
            for d, w in zip(np.abs(self.steps), rate):
                if d <= 0:
                    continue
                if out and abs(out[-1][2][0, 1] - w) <= 1e-12 * max(1.0, abs(w)) and \
                        out[-1][1] - out[-1][0] + d <= PIECE_MAX:
                    out[-1] = (out[-1][0], t + d, out[-1][2])
                else:
                    out.append((t, t + d, np.array([[float(self.gear), float(w)]])))
                t += d
            self._upieces = out
        return self._upieces

    def segments(self) -> dict:
        return {"steer": "driven", "length": self.length, "cusps": 0, "gear": self.gear,
                "steps": self.steps.tolist(), "steer_start": self.steer_a.tolist(),
                "steer_end": self.steer_b.tolist()}


def driven_chain(vehicle, steering, x0, steps, steer_a, steer_b, goal_steer=None):
    """A :class:`~nhplan.planning.chain.PathChain` of driven runs from configuration ``x0`` along
    signed ``steps`` (K,) with steering ``steer_a`` -> ``steer_b`` on each: one
    :class:`DrivenPiece` per run of one gear, and where the steering angle jumps (at a cusp, and
    at the ends to ``x0``'s and ``goal_steer``: the wheels turn at rest) the steering's exact
    in-place piece."""
    from nhplan.planning.chain import PathChain
    steps = np.asarray(steps, dtype=float)
    steer_a, steer_b = np.asarray(steer_a, dtype=float), np.asarray(steer_b, dtype=float)
    g = np.sign(steps)
    cut = np.flatnonzero(g[1:] != g[:-1]) + 1
    bounds = [0] + cut.tolist() + [len(steps)]
    q = np.asarray(x0, dtype=float).copy()
    pieces = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        if b <= a:
            continue
        if abs(q[-1] - steer_a[a]) > 0.0:
            q2 = q.copy()
            q2[-1] = steer_a[a]
            pieces.append(next(iter(steering.candidates(q, q2))))
            q = q2
        p = DrivenPiece(vehicle, q, steps[a:b], steer_a[a:b], steer_b[a:b])
        pieces.append(p)
        q = p.q1
    if goal_steer is not None and abs(q[-1] - goal_steer) > 0.0:
        q2 = q.copy()
        q2[-1] = goal_steer
        pieces.append(next(iter(steering.candidates(q, q2))))
    return PathChain(pieces)


__all__ = ["DrivenPiece", "driven_chain", "follow_steering", "SUB_STEP"]
