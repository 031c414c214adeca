"""The thesis' systems steered in free space (chapter 6), with the true vector fields integrated.

Each function returns an :class:`OpenLoopPath`: the inputs as functions of time
(piecewise, stage by stage), the states obtained by integrating the *true*
system (DOP853, tolerances 1e-12) with them, and the goal error.

* :func:`steer_hopper` — §6.1, Figure 6.2: leg angle and extension return, the body
  turns by the requested angle; the amplitude is solved for on the true system.
* :func:`steer_brockett` — eq. 6.3 with m inputs, the two-step algorithm: constants
  for x_i, then one period of sinusoids at distinct frequencies 2 pi k per pair.
* :func:`steer_rolling_sphere` — eq. 6.11 with sinusoids designed on the approximate
  chained system 6.12, then Newton steps on the amplitudes against the true system
  until the goal is reached (errors before and after reported).
* :func:`parallel_parking` — Figure 6.6: the same net sideways motion of the car by
  several manoeuvres (amplitude, phase, number of cycles).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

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


def _newton(F, p0, target, tol=1e-12, iters=30, h=1e-7):
    """Solve F(p) = target by Newton's method with a finite-difference Jacobian."""
    p = np.asarray(p0, dtype=float).copy()
    best = math.inf
    for _ in range(iters):
        r = F(p) - target
        err = float(np.max(np.abs(r)))
        if err < tol or err > 0.5 * best:      # converged, or stalled at the integrator's noise
            break
        best = err
        J = np.empty((len(r), len(p)))
        for j in range(len(p)):
            e = np.zeros(len(p))
            e[j] = h * max(1.0, abs(p[j]))
            J[:, j] = (F(p + e) - F(p - e)) / (2 * e[j])
        p = p - np.linalg.lstsq(J, r, rcond=None)[0]
    return p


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
                      "rotations", entry="--to")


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


#: amplitude of the driving sinusoid: the contact coordinate u_f swings by 2 a / w, which must
#: stay small (the approximation 6.12 is local, and sec(u_f) is singular at 90 degrees)
SPHERE_A = 1.0


def _sphere_stages(P):
    c1, c2, b3, b4, b5 = P
    a = SPHERE_A
    return [InputStage(1.0, [(0, "const", c1, 0, 0.0), (1, "const", c2, 0, 0.0)]),
            InputStage(1.0, [(0, "sin", a, 1, 0.0), (1, "cos", b3, 1, 0.0)]),
            InputStage(1.0, [(0, "sin", a, 1, 0.0), (1, "cos", b4, 2, 0.0)]),
            InputStage(1.0, [(1, "sin", a, 1, 0.0), (0, "cos", b5, 2, 0.0)])]


def steer_rolling_sphere(q0, q1, rho: float = 1.0, tol: float = 1e-8, rounds: int = 4) -> OpenLoopPath:
    """Spherical finger on a plane (6.11). Sinusoids are designed on the approximate chained
    system (6.12) - constants for (x1, x2), then ``sin wt / cos wt`` for x3, ``sin / cos 2wt``
    for x5 and the roles swapped for x4 - and applied to the true system, which leaves an
    error. The correction re-steers from where the true system arrived (the approximation is
    good near the goal, so the error shrinks round by round) until it is below ``tol``.
    ``notes`` and ``errors`` give the error after each round."""
    s = get_system("rolling-sphere")
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    A = _approx_system()
    x1 = sphere_to_approx(q1, rho)
    stages, cur, errors = [], q0.copy(), []
    for r in range(rounds):
        x0 = sphere_to_approx(cur, rho)
        F_approx = lambda P, x0=x0: OpenLoopPath(A, x0, x1, _sphere_stages(P)).end()      # noqa: E731
        P = _newton(F_approx, np.array([x1[0] - x0[0], x1[1] - x0[1], 0.0, 0.0, 0.0]), x1, tol=1e-14)
        start = cur
        if r:   # later rounds: Newton steps on the amplitudes against the true system
            F_true = lambda P, start=start: OpenLoopPath(s, start, q1, _sphere_stages(P)).end()   # noqa: E731
            P = _newton(F_true, P, q1, tol=tol * 0.1, iters=6)
        new = _sphere_stages(P)
        cur = OpenLoopPath(s, start, q1, new).end()
        stages += new
        errors.append(float(np.max(np.abs(cur - q1))))
        if errors[-1] < tol:
            break
    out = OpenLoopPath(s, q0, q1, stages)
    out.errors = errors
    out.notes = [f"designed on the approximate system (6.12): error on the true system {errors[0]:.2e}",
                 "corrected (re-steered from the arrival, Newton steps on the amplitudes against the true "
                 "system): " + ", ".join(f"{e:.1e}" for e in errors[1:])]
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


def steer_example(name: str, q0, q1) -> OpenLoopPath:
    """Dispatch by system name: ``hopper``, ``rolling-sphere``, ``brockett:m``, ``chained-canonical:m,k``."""
    from nhplan.errors import NhplanError
    base, _, arg = name.partition(":")
    if base == "hopper":
        return steer_hopper(q0, q1)
    if base == "rolling-sphere":
        return steer_rolling_sphere(q0, q1)
    if base == "brockett":
        return steer_brockett(int(arg or 2), q0, q1)
    if base == "chained-canonical":
        from nhplan.analysis.systems import _two_ints
        return steer_chained_canonical(*_two_ints(base, arg, "3,2"), q0, q1)
    raise NhplanError(f"no sinusoidal steering for {name!r}", entry="--system")
