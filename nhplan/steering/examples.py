"""The thesis' systems steered in free space (chapter 6), with the true vector fields integrated.

Each function returns an :class:`OpenLoopPath`: the inputs as functions of time
(piecewise, stage by stage), the states obtained by integrating the *true*
system (DOP853, tolerances 1e-12) with them, and the goal error.

* :func:`steer_hopper` — §6.1, Figure 6.2: leg angle and extension return, the body
  turns by the requested angle; the amplitude is solved for on the true system.
* :func:`steer_brockett` — eq. 6.3 with m inputs, the two-step algorithm: constants
  for x_i, then one period of sinusoids at distinct frequencies 2 pi k per pair.
* :func:`steer_rolling_sphere` — eq. 6.11 with sinusoids designed on the approximate
  chained system 6.12, in sub-steps with bounded amplitudes, the last corrected by Newton
  with a line search on the true system (integrated by a compiled RK4, 1600 steps a stage)
  until the goal is reached to 1e-8.
* :func:`parallel_parking` — Figure 6.6: the same net sideways motion of the car by
  several manoeuvres (amplitude, phase, number of cycles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from nhplan.analysis.systems import get_system


@dataclass
class InputStage:
    """Inputs ``u(t)`` on ``[0, T]``: a list of (input index, kind, amplitude, frequency multiple, phase)."""

    T: float
    terms: list = field(default_factory=list)     # (i, "const"|"sin"|"cos", amp, k, phase)

    def u(self, t, m: int) -> np.ndarray:
        out = np.zeros(m)
        w = 2 * math.pi / self.T
        for i, kind, a, k, ph in self.terms:
            if kind == "const":
                out[i] += a
            elif kind == "sin":
                out[i] += a * math.sin(k * w * t + ph)
            else:
                out[i] += a * math.cos(k * w * t + ph)
        return out

    def describe(self, names) -> str:
        w = 2 * math.pi / self.T
        parts = []
        for i, kind, a, k, ph in self.terms:
            if kind == "const":
                parts.append(f"{names[i]} = {a:.4g}")
            else:
                parts.append(f"{names[i]} = {a:.4g} {kind}({k:g}*{w:.4g} t" + (f" + {ph:.3g})" if ph else ")"))
        return f"T = {self.T:.4g}: " + ("; ".join(parts) if parts else "all inputs 0")


@dataclass
class OpenLoopPath:
    """A steered trajectory of a :class:`~nhplan.analysis.systems.System`."""

    system: object
    q0: np.ndarray
    q1: np.ndarray
    stages: list
    notes: list = field(default_factory=list)
    steer: str = "sinusoid"

    def simulate(self, per_stage: int = 200, q0=None, rtol: float = 1e-12):
        """Times, states ``(K, n)`` and inputs ``(K, m)``: the true system integrated."""
        from scipy.integrate import solve_ivp
        s = self.system
        f = _fields(s)
        q = np.asarray(self.q0 if q0 is None else q0, dtype=float)
        ts, qs, us = [], [], []
        start = 0.0
        for i, st in enumerate(self.stages):
            tt = np.linspace(0.0, st.T, per_stage + 1)
            sol = solve_ivp(lambda t, x: f(x) @ st.u(t, s.m), (0, st.T), q, method="DOP853", rtol=rtol,
                            atol=rtol, t_eval=tt)
            Y = sol.y.T
            U = np.array([st.u(t, s.m) for t in tt])
            if i:
                tt, Y, U = tt[1:], Y[1:], U[1:]
            ts.append(tt + start)
            qs.append(Y)
            us.append(U)
            q = sol.y[:, -1]
            start += st.T
        return np.concatenate(ts), np.concatenate(qs), np.concatenate(us)

    def end(self) -> np.ndarray:
        return self.simulate(per_stage=2)[1][-1]

    @property
    def goal_error(self) -> float:
        return float(np.max(np.abs(self.end() - self.q1)))

    @property
    def duration(self) -> float:
        return float(sum(st.T for st in self.stages))

    def to_json(self, per_stage: int = 200, tol: float = 1e-6) -> dict:
        """The ``nhplan-path/1`` dictionary: the true system integrated (``per_stage`` samples a
        stage), its arc length in the state space, each stage's terms, the times, the inputs; status
        ``solved`` only when the goal error is at most ``tol``."""
        from nhplan.export import path_json
        s_ = self.system
        t, Q, U = self.simulate(per_stage=per_stage)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
        segs = [{"steer": "sinusoid", "T": st.T, "terms": [
            {"input": s_.input_names[i], "kind": k, "amplitude": a, "frequency": kk * 2 * np.pi / st.T,
             "phase": ph} for i, k, a, kk, ph in st.terms]} for st in self.stages]
        err = self.goal_error
        return path_json(Q, np.ones(len(Q), dtype=int), s, segs, s_.state_names,
                         status="solved" if err <= tol else "not-converged",
                         metrics={"duration": self.duration, "goal_error": err},
                         extra={"system": s_.name, "method": "sinusoid", "t": t.tolist(), "inputs": U.tolist(),
                                "input_names": list(s_.input_names), "notes": self.notes, "goal_error": err})


def _fields(system):
    """The input fields as one numeric function ``x -> (n, m)``, cached on the system itself
    (not by ``id()``: a collected system's id is reused by the next one)."""
    f = getattr(system, "_numeric_fields", None)
    if f is None:
        import sympy as sp
        G = sp.Matrix.hstack(*system.fields)
        g = sp.lambdify([system.x], G, "numpy")
        n, m = system.n, system.m

        def f(x):
            return np.asarray(g(x), dtype=float).reshape(n, m)
        system._numeric_fields = f
    return f


# ---------------------------------------------------------------- hopper
def steer_hopper(q0, q1, leg_amplitude: float = 1.0) -> OpenLoopPath:
    """Hopping robot in flight (thesis §6.1): states (leg angle psi, extension l, body angle theta).

    Stage 1 drives psi and l to their goals (constant rates); stage 2 applies
    ``u1 = a sin(wt)``, ``u2 = b cos(wt)`` for one period: psi and l return and the
    body turns. ``a`` is ``leg_amplitude``; ``b`` is solved on the true system so the
    body angle reaches its goal (a scalar root, not read off a plot).
    """
    s = get_system("hopper")
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    st1 = InputStage(1.0, [(0, "const", q1[0] - q0[0], 0, 0.0), (1, "const", q1[1] - q0[1], 0, 0.0)])
    p = OpenLoopPath(s, q0, q1, [st1], steer="sinusoid")
    mid = p.end()

    from scipy.optimize import brentq
    need = q1[2]
    # leg extension l = (b / w) sin(wt) must keep the leg longer than zero: |b| < w (1 + l)
    w = 2 * math.pi
    bmax = 0.95 * w * (1 + mid[1])
    a = float(leg_amplitude)
    for _ in range(6):          # a larger leg swing reaches a larger body rotation
        def f(b, a=a):
            pp = OpenLoopPath(s, mid, q1, [InputStage(1.0, [(0, "sin", a, 1, 0.0), (1, "cos", b, 1, 0.0)])])
            return pp.end()[2] - need
        if f(-bmax) * f(bmax) <= 0:
            b = brentq(f, -bmax, bmax, xtol=1e-15, rtol=1e-15)
            p.stages.append(InputStage(1.0, [(0, "sin", a, 1, 0.0), (1, "cos", b, 1, 0.0)]))
            if a != leg_amplitude:
                p.notes.append(f"leg amplitude raised to {a:g} to reach the body rotation in one cycle")
            return p
        a *= 2
    from nhplan.errors import NhplanError
    raise NhplanError("this body rotation is out of reach in one cycle of the leg; split it into smaller "
                      "rotations", entry="goal")


# ---------------------------------------------------------------- Brockett
def steer_brockett(m: int, q0, q1) -> OpenLoopPath:
    """Brockett's system (6.3) with m inputs, two steps (thesis §6.2): constant inputs steer
    x_1..x_m; then one period with ``u_i = a_ij sin(2 pi k t)``, ``u_j = cos(2 pi k t)`` for each
    pair i < j at its own frequency k, which returns the x_i and moves x_ij by ``-a_ij / (4 pi k)``
    (distinct frequencies do not interact over a period)."""
    s = get_system(f"brockett:{m}")
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    st1 = InputStage(1.0, [(i, "const", q1[i] - q0[i], 0, 0.0) for i in range(m)])
    p = OpenLoopPath(s, q0, q1, [st1])
    mid = p.end()
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    terms = []
    for k, (i, j) in enumerate(pairs, start=1):
        need = q1[m + k - 1] - mid[m + k - 1]
        a = -need * 4 * math.pi * k
        terms += [(i, "sin", a, k, 0.0), (j, "cos", 1.0, k, 0.0)]
    p.stages.append(InputStage(1.0, terms))
    return p


def steer_chained_canonical(m: int, k: int, q0, q1) -> OpenLoopPath:
    """The chained canonical system (6.9) steered chain by chain (Theorem 6.5; Algorithm of
    §6.3 for each input pair): constants steer the ``h0``; then for each pair ``i < j``, level by
    level, one period of ``u_i = a sin(w t)``, ``u_j = b cos(l w t)`` moves ``hl_ij`` (and, with
    the roles of the inputs swapped, ``hl_ji``) while every lower level and every other chain
    returns. The motion is affine in ``b``, so ``b`` is solved exactly from two integrations of
    the true system."""
    from nhplan.analysis.systems import chained_canonical
    s = chained_canonical(m, k)
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    p = OpenLoopPath(s, q0, q1, [InputStage(1.0, [(i, "const", q1[i] - q0[i], 0, 0.0) for i in range(m)])])
    idx = {str(x): n for n, x in enumerate(s.x)}
    a = 2 * math.pi
    here = p.end()
    for i in range(m):
        for j in range(i + 1, m):
            plan = [(f"h1_{i + 1}{j + 1}", i, j, 1)]
            plan += [(f"h{lv}_{i + 1}{j + 1}", i, j, lv) for lv in range(2, k + 1)]
            plan += [(f"h{lv}_{j + 1}{i + 1}", j, i, lv) for lv in range(2, k + 1)]
            for name, sin_in, cos_in, lv in plan:
                r = idx[name]

                def stage(b, sin_in=sin_in, cos_in=cos_in, lv=lv):
                    return InputStage(1.0, [(sin_in, "sin", a, 1, 0.0), (cos_in, "cos", b, lv, 0.0)])
                e0 = OpenLoopPath(s, here, q1, [stage(0.0)]).end()[r]
                e1 = OpenLoopPath(s, here, q1, [stage(1.0)]).end()[r]
                if abs(e1 - e0) < 1e-300:
                    continue
                st = stage((q1[r] - e0) / (e1 - e0))
                p.stages.append(st)
                here = OpenLoopPath(s, here, q1, [st]).end()
    return p


# ---------------------------------------------------------------- rolling sphere
def sphere_to_approx(eta, rho: float = 1.0) -> np.ndarray:
    """Eq. 6.12's coordinates: x = (u_f, v_f, -psi, u_o - rho u_f, v_o + rho v_f)."""
    uf, vf, uo, vo, psi = np.asarray(eta, dtype=float)
    return np.array([uf, vf, -psi, uo - rho * uf, vo + rho * vf])


def _approx_system():
    import sympy as sp
    from nhplan.analysis.systems import System
    x = sp.symbols("x1:6")
    g1 = sp.Matrix([1, 0, 0, 0, x[2]])
    g2 = sp.Matrix([0, 1, x[0], x[2], 0])
    return System("rolling-sphere-approx", x, [g1, g2], description="eq. 6.12")




def _sphere_stages(P):
    c1, c2, b3, b4, b5 = (float(v) for v in P)
    a = SPHERE_DRIVE
    return [InputStage(1.0, [(0, "const", c1, 0, 0.0), (1, "const", c2, 0, 0.0)]),
            InputStage(1.0, [(0, "sin", a, 1, 0.0), (1, "cos", b3, 1, 0.0)]),
            InputStage(1.0, [(0, "sin", a, 1, 0.0), (1, "cos", b4, 2, 0.0)]),
            InputStage(1.0, [(1, "sin", a, 1, 0.0), (0, "cos", b5, 2, 0.0)])]


def _sphere_end(P, x0, true: bool, rho: float = 1.0, steps: int = 400, a: float | None = None):
    """End states ``(B, 5)`` of the four stages of :func:`_sphere_stages` for amplitude rows
    ``P (B, 5)`` from ``x0 (5,)``: the true system (6.11) or its approximation (6.12), by classical
    Runge-Kutta with ``steps`` steps a stage (compiled; all rows in one call)."""
    P = np.ascontiguousarray(np.atleast_2d(np.asarray(P, dtype=float)))
    return _sphere_rk4(P, np.asarray(x0, dtype=float), bool(true), float(rho), int(steps),
                       float(SPHERE_DRIVE if a is None else a))


def _sphere_traj_py(p, x0, true, rho, steps, a, every):
    """States every ``every`` RK4 steps through the four stages of one amplitude row ``p``
    (the first row is ``x0``): ``(4 steps / every + 1, 5)``."""
    n_out = 4 * steps // every + 1
    out = np.empty((n_out, 5))
    w = 2.0 * math.pi
    h = 1.0 / steps
    x = np.empty(5)
    k = np.empty((4, 5))
    y = np.empty(5)
    frac = np.array([0.0, 0.5, 0.5, 1.0])
    c1, c2, b3, b4, b5 = p[0], p[1], p[2], p[3], p[4]
    for i in range(5):
        x[i] = x0[i]
        out[0, i] = x0[i]
    row = 1
    for stage in range(4):
        for s in range(steps):
            for e in range(4):
                tt = (s + frac[e]) * h
                if e == 0:
                    for i in range(5):
                        y[i] = x[i]
                else:
                    f = 1.0 if e == 3 else 0.5
                    for i in range(5):
                        y[i] = x[i] + f * h * k[e - 1, i]
                if stage == 0:
                    u1, u2 = c1, c2
                elif stage == 1:
                    u1, u2 = a * math.sin(w * tt), b3 * math.cos(w * tt)
                elif stage == 2:
                    u1, u2 = a * math.sin(w * tt), b4 * math.cos(2 * w * tt)
                else:
                    u1, u2 = b5 * math.cos(2 * w * tt), a * math.sin(w * tt)
                if true:
                    cp, sp_ = math.cos(y[4]), math.sin(y[4])
                    k[e, 0] = u1
                    k[e, 1] = u2 / math.cos(y[0])
                    k[e, 2] = rho * (cp * u1 - sp_ * u2)
                    k[e, 3] = -rho * (sp_ * u1 + cp * u2)
                    k[e, 4] = -math.tan(y[0]) * u2
                else:
                    k[e, 0] = u1
                    k[e, 1] = u2
                    k[e, 2] = y[0] * u2
                    k[e, 3] = y[2] * u2
                    k[e, 4] = y[2] * u1
            for i in range(5):
                x[i] += h / 6.0 * (k[0, i] + 2 * k[1, i] + 2 * k[2, i] + k[3, i])
            if (stage * steps + s + 1) % every == 0 and row < n_out:
                for i in range(5):
                    out[row, i] = x[i]
                row += 1
    return out


def _sphere_rk4_py(P, x0, true, rho, steps, a):
    out = np.empty((P.shape[0], 5))
    for b in range(P.shape[0]):
        out[b] = _sphere_traj(P[b], x0, true, rho, steps, a, 4 * steps)[-1]
    return out


_sphere_traj = njit(cache=True)(_sphere_traj_py)
_sphere_rk4 = njit(cache=True)(_sphere_rk4_py)
_sphere_warm: list = []


def warm_up() -> float:
    """Compile (or load from numba's cache) the sphere's kernels once per process; the seconds
    spent. Outside the steering's deadline, as a plan's warm-up is outside its clock: after an
    install the compile alone took longer than ``--time`` on a slow machine."""
    if _sphere_warm:
        return 0.0
    import time
    t = time.perf_counter()
    _sphere_end(np.zeros((1, 5)), np.zeros(5), True, steps=1)
    _sphere_traj(np.zeros(5), np.zeros(5), True, 1.0, 1, SPHERE_DRIVE, 1)
    _sphere_warm.append(True)
    return time.perf_counter() - t


def _newton_batch(F, p0, target, tol, iters=20, h=1e-6, deadline=None):
    """Solve ``F(p) = target`` (F maps rows to rows) by Newton's method with a central-difference
    Jacobian evaluated in one batch and a backtracking line search. Returns (p, error)."""
    import time
    p = np.asarray(p0, dtype=float).copy()
    n = len(p)
    r = F(p[None])[0] - target
    err = float(np.max(np.abs(r)))
    for _ in range(iters):
        if err < tol or (deadline is not None and time.perf_counter() > deadline):
            break
        steps = h * np.maximum(1.0, np.abs(p))
        E = np.diag(steps)
        Y = F(np.vstack([p + E, p - E]))
        J = ((Y[:n] - Y[n:]) / (2 * steps[:, None])).T
        if not np.all(np.isfinite(J)):
            break
        dp = np.linalg.lstsq(J, r, rcond=None)[0]
        lam = 1.0
        while lam > 1e-3:     # backtracking: accept the first step that lowers the error
            trial = p - lam * dp
            rt = F(trial[None])[0] - target
            et = float(np.max(np.abs(rt))) if np.all(np.isfinite(rt)) else math.inf
            if et < err:
                p, r, err = trial, rt, et
                break
            lam *= 0.5
        else:
            break
    return p, err


#: the driving amplitude of the sinusoids (rad/s): the contact point then swings by at most
#: 2 a / w ~ 0.64 rad in u_f, away from the chart's singularity at 90 degrees
SPHERE_DRIVE = 2.0
#: the largest amplitude a sub-step's design may need; a larger one means the sub-step is halved
SPHERE_MAX_AMPLITUDE = 2.0
#: at most this many four-stage sub-steps before the steering reports "not converged"
SPHERE_MAX_SUBSTEPS = 400


class SpherePath(OpenLoopPath):
    """Rolling-sphere steering: sub-steps of four stages each, integrated by a compiled RK4
    (1600 steps a stage to check the end, 400 for the design)."""

    def _rows(self):
        return [np.array([st.terms[0][2], st.terms[1][2], self.stages[4 * k + 1].terms[1][2],
                          self.stages[4 * k + 2].terms[1][2], self.stages[4 * k + 3].terms[1][2]])
                for k, st in enumerate(self.stages[::4])]

    def simulate(self, per_stage: int = 50, q0=None, rtol: float = 0.0, steps: int = 1600):
        per_stage = max(1, min(per_stage, steps))
        every = steps // per_stage
        x = np.asarray(self.q0 if q0 is None else q0, dtype=float)
        qs = [x[None]]
        for P in self._rows():
            tr = _sphere_traj(P, x, True, self.rho, steps, SPHERE_DRIVE, every)
            qs.append(tr[1:])
            x = tr[-1]
        Q = np.concatenate(qs)
        T = len(self.stages)
        t = np.linspace(0.0, float(T), len(Q))
        U = np.array([self._u(tt) for tt in t])
        return t, Q, U

    def _u(self, t):
        k = min(int(t), len(self.stages) - 1)
        return self.stages[k].u(t - k, 2)

    def end(self) -> np.ndarray:
        return self.simulate(per_stage=1)[1][-1]


def _sphere_design(x0, x1, rho):
    """Amplitudes that steer the approximate system (6.12) from x0 to x1 (approx coordinates)."""
    P, err = _newton_batch(lambda Q: _sphere_end(Q, x0, False, rho, steps=100, a=SPHERE_DRIVE),
                           np.array([x1[0] - x0[0], x1[1] - x0[1], 0.0, 0.0, 0.0]), x1, 1e-13)
    return P, err


def steer_rolling_sphere(q0, q1, rho: float = 1.0, tol: float = 1e-8, deadline: float | None = None) -> OpenLoopPath:
    """Spherical finger on a plane (6.11), steered by sinusoids designed on its approximate
    chained system (6.12): constants for (x1, x2), then ``sin wt / cos wt`` for x3, ``sin / cos 2wt``
    for x5 and the roles swapped for x4. The approximation is local and the third-order motions
    (x4, x5) grow like a^2 b, so a step is split into sub-steps whose design needs amplitudes of at
    most :data:`SPHERE_MAX_AMPLITUDE` (halving the sub-step until it does), each steered from where
    the true system arrived; the last sub-step is corrected on the true system by Newton's method
    with a line search until the goal is reached to ``tol``. ``errors`` holds the arrival error of
    every sub-step, ``design_error`` the last one's before its correction; ``converged`` says whether the goal was reached within ``tol`` before
    ``deadline`` (a ``time.perf_counter()`` value) and :data:`SPHERE_MAX_SUBSTEPS`."""
    import time
    warm = warm_up()
    if deadline is not None:
        deadline += warm
    s = get_system("rolling-sphere")
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    X1 = sphere_to_approx(q1, rho)
    stages, cur, errors, why, design_error = [], q0.copy(), [], "", math.nan
    while True:
        if deadline is not None and time.perf_counter() > deadline:
            why = "the time ran out"
            break
        if len(errors) >= SPHERE_MAX_SUBSTEPS:
            why = f"{SPHERE_MAX_SUBSTEPS} sub-steps were not enough (the step is too long for local steering)"
            break
        x0 = sphere_to_approx(cur, rho)
        frac = 1.0
        while True:               # the longest sub-step toward the goal whose design is gentle
            target = x0 + frac * (X1 - x0)
            P, err = _sphere_design(x0, target, rho)
            if err < 1e-9 and np.max(np.abs(P[2:])) <= SPHERE_MAX_AMPLITUDE and abs(P[0]) < 1.0:
                break
            frac *= 0.5
            if frac < 1e-4:
                break
        last = frac == 1.0
        if last:      # the final sub-step: Newton on the true system, to the goal itself
            design_error = float(np.max(np.abs(_sphere_end(P, cur, True, rho, steps=1600)[0] - q1)))
            P, _ = _newton_batch(lambda Q, c=cur: _sphere_end(Q, c, True, rho, steps=800, a=SPHERE_DRIVE), P, q1,
                                 tol * 0.05, deadline=deadline)
        stages += _sphere_stages(P)
        cur = _sphere_end(P, cur, True, rho, steps=1600, a=SPHERE_DRIVE)[0]    # as SpherePath.end integrates
        errors.append(float(np.max(np.abs(cur - q1))))
        if last and errors[-1] < tol:
            break
        if not np.all(np.isfinite(cur)) or abs(cur[0]) > 1.4:
            why = "the contact point left the chart (|u_f| near 90 degrees)"
            break
    out = SpherePath(s, q0, q1, stages)
    out.rho = rho
    out.errors = errors
    #: the last sub-step's error on the true system before the correction (the approximation's miss)
    out.design_error = design_error
    out.converged = not why and errors[-1] < tol
    out.notes = [f"{len(errors)} sub-step{'s' if len(errors) > 1 else ''} of four stages, designed on the "
                 "approximate system (6.12) with amplitudes <= "
                 f"{SPHERE_MAX_AMPLITUDE:g}; the last corrected on the true system (Newton with a line "
                 f"search): final error {errors[-1]:.1e}"]
    if not out.converged:
        out.notes.append(f"not converged after {len(errors)} sub-steps, error {errors[-1]:.2e}: {why}")
    return out


# ---------------------------------------------------------------- parallel parking
def parallel_parking(dy: float = 0.5, wheelbase: float = 2.7, variants=None, front: bool = False):
    """The same sideways motion of the car with steering angle, (x, y, yaw, steer) from 0 to
    (0, dy, 0, 0), by several sinusoidal manoeuvres (thesis Figure 6.6).

    Each variant is ``(a, phase, cycles)``: ``cycles`` periods of the chained inputs
    ``v1 = a sin(w t + phase)``, ``v2 = b cos(2 (w t + phase))``. In the car's chained
    coordinates (``CarSteerChain``) x, yaw and steer return over every period whatever the
    phase, and y moves by an amount linear in ``b``, which is therefore solved exactly
    (two evaluations); the amplitude, the phase and the number of cycles change the
    manoeuvre, not where it ends.

    Returns a list of ``(label, SinusoidPath)``; ``path.simulate()`` gives times, states and
    the car's inputs (speed, steering rate).
    """
    from nhplan.steering.chained import CarSteerChain, SinusoidPath
    from nhplan.steering.sinusoid import ChainedPath, Stage
    chain = CarSteerChain(wheelbase, front=front)
    q0 = np.zeros(4)
    q1 = np.array([0.0, dy, 0.0, 0.0])
    z0, z1 = chain.to_chained(q0), chain.to_chained(q1)
    variants = variants or [(6.0, 0.0, 1), (8.0, 0.0, 1), (6.0, math.pi / 2, 1), (6.0, 0.0, 2)]
    out = []
    for a, ph, cycles in variants:
        def path(b, a=a, ph=ph, cycles=cycles):
            stages = [Stage(1.0, a1=a, b=np.array([0.0, b]), phase=ph) for _ in range(cycles)]
            return SinusoidPath(q0, q1, ChainedPath(z0, z1, stages, "sinusoid"), chain, np.zeros(3))
        y0, y1 = path(0.0).chained.end()[3], path(1.0).chained.end()[3]
        p = path((dy - y0) / (y1 - y0))
        out.append((f"a = {a:g}, phase {math.degrees(ph):g} deg, {cycles} cycle{'s' if cycles > 1 else ''}", p))
    return out


def steer_example(name: str, q0, q1, deadline: float | None = None) -> OpenLoopPath:
    """Dispatch by system name: ``hopper``, ``rolling-sphere``, ``brockett:m``, ``chained-canonical:m,k``."""
    from nhplan.errors import NhplanError
    base, _, arg = name.partition(":")
    if base == "hopper":
        return steer_hopper(q0, q1)
    if base == "rolling-sphere":
        return steer_rolling_sphere(q0, q1, deadline=deadline)
    if base == "brockett":
        return steer_brockett(int(arg or 2), q0, q1)
    if base == "chained-canonical":
        from nhplan.analysis.systems import _two_ints
        return steer_chained_canonical(*_two_ints(base, arg, "3,2"), q0, q1)
    raise NhplanError(f"no sinusoidal steering for {name!r}", entry="system")
