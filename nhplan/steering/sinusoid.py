"""Sinusoidal steering of chained-form systems (thesis §6.1-6.3; Murray & Sastry 1993;
Sekhavat & Laumond 1998).

Chained form with two inputs::

    z1' = v1,  z2' = v2,  z_k' = z_(k-1) v1   (k = 3 .. n)

Inputs are, stage by stage, ``v1 = a0 + a1 sin(w t)`` and
``v2 = b0 + sum_k b_k cos(k w t)`` on ``[0, T]``, ``T = 2 pi / w``. Every ``z_k`` is
then an entire function of ``t``; nhplan integrates the chain *spectrally*
(values at Chebyshev points, exact integration of the interpolating
polynomial), which is exact to rounding for these inputs (errors ~1e-14), so
the goal is reached to 1e-10 and better, not to an integrator's tolerance.

Two algorithms:

* :func:`steer_chained` ``method="sinusoid"`` — the thesis' algorithm (Theorem 6.4):
  a first stage steers z1, z2 with constant inputs; stage k (k = 1 .. n-2) uses
  ``v1 = a sin(w t)``, ``v2 = b cos(k w t)``, which returns z1 ... z_(k+1) and moves
  ``z_(k+2)`` by ``(a / 2w)^k b / k! * 2 pi / w``;
* ``method="onestep"`` — one stage, ``a0``, ``b0`` fix z1, z2 and z3 ... zn are affine
  in ``b_1 ... b_(n-2)``: one linear solve. ``a1`` shrinks with the distance
  (``a1 = d^(1/(n-1))``), so that the local path stays in a ball that shrinks to
  the start as the goal approaches it: the topological property subdivision needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

_M = 160          # Chebyshev-Lobatto points per stage


def _cheb_ops(M=_M):
    """Nodes on [0, 1] and the operators values -> coefficients and values -> running integral."""
    from numpy.polynomial import chebyshev as C
    j = np.arange(M)
    x = -np.cos(np.pi * j / (M - 1))                 # -1 .. 1
    V = C.chebvander(x, M - 1)
    Vinv = np.linalg.inv(V)
    # integral from -1 of each basis polynomial, evaluated at the nodes
    Iv = np.empty((M, M))
    for k in range(M):
        e = np.zeros(M)
        e[k] = 1.0
        Iv[:, k] = C.chebval(x, C.chebint(e, lbnd=-1))
    Q = Iv @ Vinv                                   # values -> running integral on [-1, 1]
    return 0.5 * (x + 1.0), Vinv, Q


def chebyshev_at(pieces, t, width: int) -> np.ndarray:
    """A piecewise Chebyshev series at times ``t`` ``(K,)`` -> ``(K, width)``: ``pieces`` are
    ``(t0, t1, coef (M, width))``, each series on ``[t0, t1]`` mapped to ``[-1, 1]``; at a joint
    the later piece's value (they agree to rounding); zero outside every piece. The one
    evaluation every piecewise solution and input interpolant here uses
    (:class:`PiecewiseChebyshev` packs the pieces once for many evaluations)."""
    return PiecewiseChebyshev(pieces, width)(t)


class PiecewiseChebyshev:
    """:func:`chebyshev_at` of fixed ``pieces``, packed once: a callable ``t (K,) -> (K, width)``.

    Pieces in order of time (each starting where or after the last ended) are evaluated together:
    every time finds its piece by bisection, and one Clenshaw recurrence runs over all of them
    with each time's own coefficients (the same recurrence as numpy's ``chebval``)."""

    def __init__(self, pieces, width: int):
        self.pieces, self.width = pieces, int(width)
        self.A = np.array([p[0] for p in pieces], dtype=float)
        self.B = np.array([p[1] for p in pieces], dtype=float)
        self.overlapping = len(pieces) > 1 and bool(np.any(self.A[1:] < self.B[:-1]))
        if len(pieces) and not self.overlapping:
            cs = [np.asarray(c, dtype=float).reshape(len(c), -1) for _, _, c in pieces]
            self.lens = np.array([len(c) for c in cs])
            self.coefs = np.zeros((len(pieces), int(self.lens.max()), width))
            for k, c in enumerate(cs):
                self.coefs[k, :len(c)] = c

    def __call__(self, t) -> np.ndarray:
        from numpy.polynomial import chebyshev as C
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((len(t), self.width))
        if not len(self.pieces) or not len(t):
            return out
        if self.overlapping:
            for a, b, coef in self.pieces:            # overlapping pieces: the later one wins
                m = (t >= a) & (t <= b)
                if m.any():
                    out[m] = C.chebval(np.clip(2 * (t[m] - a) / (b - a) - 1, -1, 1), coef).T
            return out
        idx = np.searchsorted(self.A, t, side="right") - 1
        ok = idx >= 0
        ok[ok] = t[ok] <= self.B[idx[ok]]
        if not ok.any():
            return out
        idx[~ok] = -1
        _clenshaw(self.A, self.B, self.coefs, self.lens, t, idx, out)
        return out


@njit(cache=True, nogil=True)
def _clenshaw(A, B, coefs, lens, t, idx, out):
    """``out[j] = sum_k coefs[i, k] T_k(x)`` for each time ``t[j]`` in piece ``i = idx[j]`` (rows
    with ``i < 0`` left alone), ``x`` the time mapped from ``[A[i], B[i]]`` onto ``[-1, 1]``: the
    Clenshaw recurrence of numpy's ``chebval``, term by term in its order (the same floats), each
    time with its own series' length. Compiled: most calls evaluate a few hundred times, where
    numpy's per-term array operations cost more than the arithmetic."""
    for j in range(len(t)):
        i = idx[j]
        if i < 0:
            continue
        x = 2.0 * (t[j] - A[i]) / (B[i] - A[i]) - 1.0
        x = min(max(x, -1.0), 1.0)
        for w in range(out.shape[1]):
            b1 = 0.0
            b2 = 0.0
            for k in range(lens[i] - 1, 0, -1):
                b1, b2 = coefs[i, k, w] + 2.0 * x * b1 - b2, b1
            out[j, w] = coefs[i, 0, w] + x * b1 - b2


_OPS = {}


def _ops(M: int = _M):
    """:func:`_cheb_ops` for ``M`` points, computed once."""
    if M not in _OPS:
        _OPS[M] = _cheb_ops(M)
    return _OPS[M]


def trim(coef, rel: float = 1e-17):
    """A Chebyshev series ``(M, width)`` without its trailing terms below ``rel`` x its largest
    (they change no value by more than ``M rel`` of it; evaluating the rest is faster)."""
    return coef[:int(trimmed_lengths(coef[None], rel)[0])]


def trimmed_lengths(coefs, rel: float = 1e-17) -> np.ndarray:
    """How many terms :func:`trim` keeps of each series of a stack ``(K, M, width)``, ``(K,)``:
    the last term whose magnitude exceeds ``rel`` x the series' largest, at least one."""
    mag = np.abs(coefs).max(axis=2)
    big = mag > rel * np.maximum(mag.max(axis=1), 1e-300)[:, None]
    return np.where(big.any(axis=1), coefs.shape[1] - np.argmax(big[:, ::-1], axis=1), 1)


@dataclass
class Stage:
    """One stage of inputs on ``[0, T]``: ``v1 = a0 + a1 sin(w t + p)``, ``v2 = b0 + sum_k b[k-1] cos(k (w t + p))``.

    The phase ``p`` shifts the harmonics in time together (thesis Fig. 6.6: another manoeuvre
    with the same net motion); 0 by default."""

    T: float
    a0: float = 0.0
    a1: float = 0.0
    b0: float = 0.0
    b: np.ndarray = field(default_factory=lambda: np.zeros(0))
    phase: float = 0.0
    bp: np.ndarray = field(default_factory=lambda: np.zeros(0))     # (t / T)^k terms of v2, k = 1 ..

    @property
    def omega(self) -> float:
        return 2 * math.pi / self.T

    def inputs(self, t) -> np.ndarray:
        """``(len(t), 2)``: v1, v2 at times ``t`` in ``[0, T]``."""
        t = np.asarray(t, dtype=float)
        w = self.omega
        wt = w * t + self.phase
        v1 = self.a0 + self.a1 * np.sin(wt)
        v2 = self.b0 + sum(bk * np.cos((k + 1) * wt) for k, bk in enumerate(self.b)) if len(self.b) \
            else self.b0 + 0 * t
        if len(self.bp):
            v2 = v2 + sum(bk * (t / self.T) ** (k + 1) for k, bk in enumerate(self.bp))
        return np.stack([v1, np.broadcast_to(v2, t.shape)], axis=-1)

    def describe(self) -> str:
        parts = []
        ph = f" + {self.phase:.3g}" if self.phase else ""
        if self.a0 or self.a1:
            parts.append(f"v1 = {self.a0:.4g} + {self.a1:.4g} sin({self.omega:.4g} t{ph})")
        else:
            parts.append("v1 = 0")
        terms = [f"{bk:.4g} cos({k + 1}*({self.omega:.4g} t{ph}))" for k, bk in enumerate(self.b) if bk]
        terms += [f"{bk:.4g} (t/{self.T:.4g})^{k + 1}" for k, bk in enumerate(self.bp) if bk]
        parts.append("v2 = " + " + ".join([f"{self.b0:.4g}"] + terms))
        return f"T = {self.T:.4g}: " + "; ".join(parts)


def integrate_stage(stage: Stage, z0) -> tuple[np.ndarray, np.ndarray]:
    """The chain through one stage, exactly (spectral). Returns node times ``(M,)`` and states ``(M, n)``."""
    s, _, Q = _ops()
    t = s * stage.T
    v = stage.inputs(t)
    z0 = np.asarray(z0, dtype=float)
    n = len(z0)
    Z = np.empty((len(t), n))
    h = 0.5 * stage.T                                # d t = T/2 d x
    Z[:, 0] = z0[0] + h * (Q @ v[:, 0])
    Z[:, 1] = z0[1] + h * (Q @ v[:, 1])
    for k in range(2, n):
        Z[:, k] = z0[k] + h * (Q @ (Z[:, k - 1] * v[:, 0]))
    return t, Z


def _stage_end(stage, z0):
    return integrate_stage(stage, z0)[1][-1]


@dataclass
class ChainedPath:
    """Sinusoidal inputs for a chained system, stage by stage, and the states they produce.

    Attributes
    ----------
    z0, z1 : ndarray (n,)
        Start and goal in chained coordinates.
    stages : list of Stage
    method : str
    """

    z0: np.ndarray
    z1: np.ndarray
    stages: list
    method: str = "sinusoid"

    @property
    def n(self) -> int:
        return len(self.z0)

    @property
    def duration(self) -> float:
        return float(sum(st.T for st in self.stages))

    def end(self) -> np.ndarray:
        z = np.asarray(self.z0, dtype=float)
        for st in self.stages:
            z = _stage_end(st, z)
        return z

    @property
    def goal_error(self) -> float:
        return float(np.max(np.abs(self.end() - self.z1)))

    def sample(self, per_stage: int = 200):
        """Times ``(K,)``, states ``(K, n)``, inputs ``(K, 2)`` at evenly spaced times in every stage
        (the interpolant of the exact spectral solution)."""
        from numpy.polynomial import chebyshev as C
        _, Vinv, _ = _ops()
        ts, zs, vs = [], [], []
        z = np.asarray(self.z0, dtype=float)
        off = 0.0
        for i, st in enumerate(self.stages):
            _, Z = integrate_stage(st, z)
            coef = Vinv @ Z                              # per state, Chebyshev coefficients
            tt = np.linspace(0.0, st.T, per_stage + 1)
            if i:
                tt = tt[1:]
            x = 2 * tt / st.T - 1
            ts.append(tt + off)
            zs.append(C.chebval(x, coef).T)          # all states at once: (K, n)
            vs.append(st.inputs(tt))
            z = Z[-1]
            off += st.T
        return np.concatenate(ts), np.concatenate(zs), np.concatenate(vs)

    def _coefs(self):
        if not hasattr(self, "_cache"):
            _, Vinv, _ = _ops()
            z = np.asarray(self.z0, dtype=float)
            self._cache = []
            for st in self.stages:
                _, Z = integrate_stage(st, z)
                self._cache.append(Vinv @ Z)
                z = Z[-1]
        return self._cache

    def z_at(self, t) -> np.ndarray:
        """Chained state at absolute times ``t`` (``(K, n)``), from the exact spectral solution."""
        t0 = np.cumsum([0.0] + [st.T for st in self.stages])
        pieces = list(zip(t0[:-1], t0[1:], self._coefs()))
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return chebyshev_at(pieces, np.clip(t, 0.0, t0[-1]), self.n)

    def inputs_at(self, t) -> np.ndarray:
        """Inputs at absolute times ``t`` (``(K, 2)``)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((len(t), 2))
        start = 0.0
        for i, st in enumerate(self.stages):
            last = i == len(self.stages) - 1
            m = (t >= start) & ((t < start + st.T) | (last & (t <= start + st.T + 1e-12)))
            out[m] = st.inputs(t[m] - start)
            start += st.T
        return out


def stage_increment(a: float, b: float, k: int, omega: float) -> float:
    """Thesis §6.3: with v1 = a sin(w t), v2 = b cos(k w t) over one period, the change of
    z_(k+2) is (a / 2w)^k * b / k! * 2 pi / w."""
    return (a / (2 * omega)) ** k * b / math.factorial(k) * 2 * math.pi / omega


def steer_chained(z0, z1, method: str = "sinusoid", a: float | None = None, T: float = 1.0,
                  onestep_scale: float | None = None) -> ChainedPath:
    """Steer the chained system from ``z0`` to ``z1`` (any length ``n >= 2``).

    Parameters
    ----------
    method : {"sinusoid", "onestep", "polynomial"}
        The thesis' stage-by-stage algorithm, the one-step variant, or ``polynomial``: ``v1``
        constant and ``v2 = b0 + sum_k bp_k (t/T)^k`` (polynomial inputs; no sign change of ``v1``, so no cusp;
        not locally controllable — ``z1`` must move — and singular when it does not).
    a : float, optional
        ``sinusoid``: the amplitude of ``v1`` in each stage (``b`` is solved for); default
        ``w = 2 pi / T``, which keeps ``(a / 2w)^k`` from making ``b`` huge for long chains.
    T : float
        Duration of each stage (the period of the base frequency).
    onestep_scale : float, optional
        ``onestep``: ``a1 = onestep_scale * d^(1/(n-1))`` with ``d`` the largest coordinate change;
        default ``w`` (the harmonics' responses then stay well scaled: goal errors ~1e-11 for n = 8).

    Examples
    --------
    >>> p = steer_chained([0, 0, 0, 0], [1, 0, 0, 0.5])
    >>> p.goal_error < 1e-10
    True
    """
    z0 = np.asarray(z0, dtype=float)
    z1 = np.asarray(z1, dtype=float)
    n = len(z0)
    if n < 2 or len(z1) != n:
        raise ValueError("z0 and z1 must have the same length n >= 2")
    w = 2 * math.pi / T
    a = w if a is None else float(a)
    if method == "sinusoid":
        stages = [Stage(T, a0=(z1[0] - z0[0]) / T, b0=(z1[1] - z0[1]) / T)]
        z = _stage_end(stages[0], z0)
        for k in range(1, n - 1):
            need = z1[k + 1] - z[k + 1]
            # b from the thesis' formula; the actual stage is integrated, so the next stage
            # sees where this one really arrived
            b = need / stage_increment(a, 1.0, k, w) if need else 0.0
            bvec = np.zeros(k)
            bvec[k - 1] = b
            st = Stage(T, a1=a, b=bvec)
            stages.append(st)
            z = _stage_end(st, z)
        return ChainedPath(z0, z1, stages, "sinusoid")
    if method == "polynomial":
        # v1 = a0 constant (the speed keeps its sign: no cusp), v2 = b0 + sum_k bp_k (t/T)^k
        # (Murray & Sastry's polynomial inputs): with v1 constant the chain is linear in
        # (b0, bp): one solve for z2 .. zn (singular when z1 does not move)
        a0 = (z1[0] - z0[0]) / T
        m = n - 2

        def stage(c):
            return Stage(T, a0, 0.0, c[0], bp=np.asarray(c[1:], dtype=float))
        base = _stage_end(stage(np.zeros(m + 1)), z0)[1:]
        A = np.empty((m + 1, m + 1))
        for j in range(m + 1):
            e = np.zeros(m + 1)
            e[j] = 1.0
            A[:, j] = _stage_end(stage(e), z0)[1:] - base
        c = np.linalg.solve(A, z1[1:] - base)
        for _ in range(2):
            c = c + np.linalg.solve(A, z1[1:] - _stage_end(stage(c), z0)[1:])
        return ChainedPath(z0, z1, [stage(c)], "polynomial")
    if method == "onestep":
        a0 = (z1[0] - z0[0]) / T
        b0 = (z1[1] - z0[1]) / T
        d = float(np.max(np.abs(z1 - z0)))
        onestep_scale = w if onestep_scale is None else float(onestep_scale)
        a1 = onestep_scale * d ** (1.0 / max(1, n - 1)) if n > 2 else 0.0
        if n <= 2 or d == 0:
            return ChainedPath(z0, z1, [Stage(T, a0=a0, b0=b0)], "onestep")
        m = n - 2
        base = _stage_end(Stage(T, a0, a1, b0, np.zeros(m)), z0)[2:]
        A = np.empty((m, m))
        for j in range(m):
            e = np.zeros(m)
            e[j] = 1.0
            A[:, j] = _stage_end(Stage(T, a0, a1, b0, e), z0)[2:] - base
        bsol = np.linalg.solve(A, z1[2:] - base)
        st = Stage(T, a0, a1, b0, bsol)
        # Newton refinements absorb the rounding of the solve
        for _ in range(2):
            res = z1[2:] - _stage_end(st, z0)[2:]
            st.b = st.b + np.linalg.solve(A, res)
        return ChainedPath(z0, z1, [st], "onestep")
    raise ValueError(f"unknown method {method!r}")
