"""Brockett's necessary condition for continuous stabilisation (thesis Theorem 5.5,
Corollaries 5.5.1 and 5.5.2).

For x' = f(x) + g(x) u with f(x0) = 0, a continuous static feedback u = k(x) can
make x0 asymptotically stable only if F(x, u) = f(x) + g(x) u maps every
neighbourhood of (x0, 0) onto a neighbourhood of 0. The verdicts are never
guesses:

* ``fails`` — driftless with fewer independent input fields than states at x0
  (Corollary 5.5.2; the degree-theory proof needs only continuity, §5.2);
* ``satisfied`` — the Jacobian [df/dx + sum u_i dg_i/dx, g] at (x0, 0) has rank n,
  so F is onto near (x0, 0) (inverse function theorem). This is necessary, not
  sufficient, for stabilisability;
* ``inconclusive`` — anything else (including x0 not being an equilibrium).
"""

from __future__ import annotations

import numpy as np

from nhplan.analysis.rank import numerical_rank


def brockett_condition(system, point, tol: float = 1e-8) -> dict:
    """``{"verdict": "fails" | "satisfied" | "inconclusive", "reason": str, "advice": str}``."""
    import sympy as sp
    x = sp.Matrix(system.x)
    p = np.asarray(point, dtype=float)
    n, m = system.n, system.m
    G = sp.Matrix.hstack(*system.fields)
    g0 = np.array(sp.lambdify([system.x], G, "numpy")(p), dtype=float).reshape(n, m)
    if not np.all(np.isfinite(g0)):
        return {"verdict": "inconclusive", "reason": "the input fields are undefined at this point", "advice": ""}
    rg = numerical_rank(g0, tol)[0]
    if system.drift is None:
        if rg < n:
            return {"verdict": "fails",
                    "reason": (f"driftless with {rg} independent input field{'s' if rg != 1 else ''} at this point "
                               f"and {n} states: near (x0, 0) the velocities g(x)u fill only {rg}-dimensional "
                               f"subspaces, so the image of (x, u) -> g(x)u contains no neighbourhood of 0 "
                               f"(thesis Corollary 5.5.2)"),
                    "advice": ("no continuous static feedback u = k(x) can stabilise this pose; steer open loop "
                               "(as nhplan's planner does) and track the trajectory with feedback, or use "
                               "time-varying or discontinuous feedback")}
        return {"verdict": "satisfied",
                "reason": f"driftless with {rg} = n independent input fields: F(x, u) = g(x)u is onto near (x0, 0)",
                "advice": "the necessary condition holds; it does not by itself give a stabilising feedback"}
    f = system.drift
    f0 = np.array(sp.lambdify([system.x], f, "numpy")(p), dtype=float).reshape(n)
    if np.linalg.norm(f0) > 1e-9:
        return {"verdict": "inconclusive",
                "reason": f"the point is not an equilibrium with u = 0 (|f(x0)| = {np.linalg.norm(f0):.3g}); "
                          "the condition is about equilibria",
                "advice": ""}
    A = np.array(sp.lambdify([system.x], f.jacobian(x), "numpy")(p), dtype=float).reshape(n, n)
    J = np.hstack([A, g0])
    rj = numerical_rank(J, tol)[0]
    if rj == n:
        return {"verdict": "satisfied",
                "reason": f"the Jacobian [A, B] of (x, u) -> f(x) + g(x)u at (x0, 0) has rank {n}, so the map is "
                          "onto a neighbourhood of 0",
                "advice": "the necessary condition holds (for example when the linearisation is controllable); "
                          "it does not by itself give a stabilising feedback"}
    return {"verdict": "inconclusive",
            "reason": f"the Jacobian [A, B] at (x0, 0) has rank {rj} < {n}: the first-order test cannot decide",
            "advice": "higher-order terms decide; nhplan does not guess"}
