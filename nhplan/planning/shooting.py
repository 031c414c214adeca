"""Shorter driven runs by direct single shooting: the run's own length, minimised locally.

The train search and the bend give a run the vehicle can drive, not the shortest: their curves
are Dubins arcs for the car and a straight that lines the trailers up, and the trailers come
round only as fast as those let them. On 13 open fields they were 1.03-2.6x (median 1.29x) the
train's own shortest path (``benchmarks/bench_train_optimum.py``, where an interior-point
optimiser nobody here wrote computes that shortest path); the longest of them loop. This stage shortens each driven run
between its two ends, which stay as they are (a cusp, the start, the goal), the way that
optimiser does:

The problem
    A run of length ``S`` in ``n`` equal steps, the steering angle linear along each and
    continuous (the driven runs' own form, :class:`~nhplan.planning.driven.DrivenPiece`), its
    values ``phi_0 .. phi_n`` at the joints free (at the ends too: the wheels may turn at rest
    where a run starts and ends, as in the search's paths). Minimise ``S`` subject to: the state
    the run ends in equal to the run's end (``3 + N`` equations: the car's pose and every
    trailer's heading); ``|phi| <=`` :data:`STEER_SHARE` of the steering limit; every hitch angle
    within :data:`HITCH_SHARE` of its limit at every RK4 sub-step; the steering rate
    ``|phi_(j+1) - phi_j| <= RATE S / n``; and every body's axis disks (:func:`axis_disks`)
    ``margin`` + :data:`EXTRA_MARGIN` from the obstacles at every other sub-step (the clearance
    field interpolated bilinearly, so that it has a slope).
The method
    SLSQP (scipy) from the run itself, the length scaled to 1, single shooting (the state is
    integrated from the run's start, not a variable), the Jacobians by forward differences of the compiled RK4 of the
    driven runs (:func:`~nhplan.planning.driven.follow_steering`) on :data:`OPT_SUB` sub-steps a
    step. Driving forwards a train is stable (a trailer's heading error decays over its hitch
    length), so single shooting is well conditioned there; a reversing run is not, and is
    tried only when short (:data:`REVERSE_MAX`). A local optimum keeps the run's loops, so a
    forward run much longer than the car's own Dubins curve between its ends (:data:`ROOM`) is
    also optimised from that curve, where it is free (:func:`_dubins_start`).
Exactness
    The optimum on the coarse sub-steps, within :data:`END_TOL` of the run's end, is then bent
    onto it exactly on the driven runs' own sub-steps (:func:`~nhplan.planning.search.bend_onto`),
    checked by the fast check, and the plan keeps the shorter path only when the certificate
    passes it (``_Query._shortened``): the interpolated clearance is a guide, never the proof.

The iterations are counted (:data:`MAX_ITER`), so the seed and the inputs alone decide the
result.
"""

from __future__ import annotations

import math
import time

import numpy as np

from nhplan.geometry import wrap_angle
from nhplan.planning.chain import PathChain
from nhplan.planning.driven import DrivenPiece, _drive_all, driven_chain
from nhplan.planning.reversing import RATE          # the steering's largest change per metre, as there

#: a step of about this length (m), between MIN_STEPS and MAX_STEPS of them a run
STEP_LENGTH = 1.0
MIN_STEPS, MAX_STEPS = 16, 48
#: RK4 sub-steps a step while optimising (the bend then uses the driven runs' own)
OPT_SUB = 4
#: SLSQP's iterations per run, and the iterations after which a run that has not become
#: MIN_GAIN shorter is given up (on the suite's corridors SLSQP spent its 40 iterations
#: on runs it could not shorten: 0.4-0.55 s per attempt)
MAX_ITER, EARLY_ITER = 40, 16
#: a forward run this many times the car's own shortest forward curve between its ends is
#: also optimised from that curve, stretched by DUBINS_STRETCH (a train needs more: its optimum
#: is 1.05-1.9x the car's on the generated fields of benchmarks/bench_train_optimum.py)
ROOM = 1.3
DUBINS_STRETCH = 1.2
#: runs shorter than this (m) are left alone
MIN_RUN = 6.0
#: reversing runs longer than this (m) are left alone (backwards a train is unstable)
REVERSE_MAX = 15.0
#: a run is replaced only when this share shorter
MIN_GAIN = 0.005
#: the share of the steering limit the optimiser may use (the bend onto the end may use the rest)
STEER_SHARE = 0.97
#: the share of the hitch limit: the train search's
HITCH_SHARE = 0.9
#: SLSQP's tolerance on the length over the run's (its forward differences are good to ~1e-6)
FTOL = 1e-7
#: the optimum may miss the run's end by this much (m, rad): the bend onto the end does the rest
#: (its iterates hover 1e-4 to 1e-2 off it while the length has long settled)
END_TOL = 1e-2
#: ... and the run is final once its length moved less than this share over SETTLE_ITER iterations
SETTLE, SETTLE_ITER = 2e-4, 4
#: clearance beyond this (m) is not a constraint (no slope: far from every obstacle)
CLEARANCE_CAP = 1.0
#: the optimiser's disks: ``ceil(AXIS_DISKS length / width)`` along each body's axis (the
#: checker's fine cover has 20-50 a body; these poke out ~0.1 m at the sides)
AXIS_DISKS = 2.0
#: clearance rows: every this many sub-steps, and only the disks nearer than NEAR (m) to an
#: obstacle on the run as it is (the rest have room; the certificate checks everything)
CLEARANCE_EVERY = 2
NEAR = 1.5
#: extra clearance the optimiser keeps from the obstacles, over the plan's margin (m): the
#: bilinear field is exact only at its grid points
EXTRA_MARGIN = 0.05


def axis_disks(body):
    """``(dx, dy, r)``: disks on the body's axis covering it (a disc body: itself)."""
    if body.radius is not None:
        return np.zeros(1), np.zeros(1), np.array([body.radius])
    k = min(64, max(1, int(math.ceil(AXIS_DISKS * body.length / max(body.width, 1e-9)))))   # a sliver: 64
    half = 0.5 * body.length / k
    dx = body.x_back + half * (1 + 2 * np.arange(k))
    return dx, np.zeros(k), np.full(k, math.hypot(half, 0.5 * body.width))


def _bilinear(f, x, y):
    """The clearance field ``f``'s values interpolated bilinearly at points ``(x, y)`` (any shape);
    points off the grid get the value at the nearest edge minus their distance to it."""
    v = f.values
    ny, nx = f.shape
    gx, gy = (x - f.x0) / f.h, (y - f.y0) / f.h
    cx, cy = np.clip(gx, 0.0, nx - 1.0), np.clip(gy, 0.0, ny - 1.0)
    j = np.minimum(np.floor(cx).astype(np.intp), nx - 2)
    i = np.minimum(np.floor(cy).astype(np.intp), ny - 2)
    tx, ty = cx - j, cy - i
    out = (v[i, j] * (1 - tx) * (1 - ty) + v[i, j + 1] * tx * (1 - ty)
           + v[i + 1, j] * (1 - tx) * ty + v[i + 1, j + 1] * tx * ty)
    return out - f.h * (np.abs(gx - cx) + np.abs(gy - cy))


class _Problem:
    """The shooting problem of one run (see the module docstring): ``x = (phi_0 .. phi_n, S /
    scale)``, the steering angles at the joints and the length over ``scale`` (the run's)."""

    def __init__(self, vehicle, checker, q0, q1, gear, n, margin, scale):
        self.v = vehicle
        self.m = 3 + len(vehicle.trailers)
        self.x0 = np.asarray(q0, dtype=float)[:self.m].copy()
        self.target = np.asarray(q1, dtype=float)[:self.m].copy()
        self.gear, self.n = gear, n
        self.scale = float(scale)         # x[-1] is the length over this (SLSQP likes O(1) variables)
        self.hitches = np.array(vehicle.hitches, dtype=float)
        self.hlim = HITCH_SHARE * vehicle.max_hitch_angle
        self.margin = margin + EXTRA_MARGIN
        self.field = checker.field
        self.disks = [axis_disks(b) for b in vehicle.bodies]
        self.rows = None                  # the clearance rows kept (near an obstacle at the start)
        self._key, self._val = None, None

    def states(self, x):
        """Every sub-step's state (n OPT_SUB + 1, m) of the run ``x``."""
        n = self.n
        phi = self.steering(x)
        steps = np.full(n, self.gear * x[-1] * self.scale / n)
        return _drive_all(self.x0, steps, phi[:-1], phi[1:], self.v.wheelbase, self.hitches, OPT_SUB)

    def _constraints(self, X):
        """(end errors (B, m), inequalities (B, k) >= 0) of the runs' states X (B, T, m)."""
        B = len(X)
        e = X[:, -1] - self.target
        e[:, 2:] = wrap_angle(e[:, 2:])
        parts = []
        if self.m > 3:
            hitch = wrap_angle(X[:, :, 2:-1] - X[:, :, 3:])          # as the limit has it
            parts.append((self.hlim ** 2 - hitch ** 2).reshape(B, -1))
        poses = self.v.body_poses(X[:, ::CLEARANCE_EVERY])           # (B, T, bodies, 3)
        clear = []
        for b, (dx, dy, r) in enumerate(self.disks):
            px, py, th = poses[:, :, b, 0:1], poses[:, :, b, 1:2], poses[:, :, b, 2:3]
            c, s = np.cos(th), np.sin(th)
            d = _bilinear(self.field, px + c * dx - s * dy, py + s * dx + c * dy) - r - self.margin
            clear.append(d.reshape(B, -1))
        clear = np.concatenate(clear, axis=1)
        if self.rows is None:
            self.rows = np.flatnonzero(clear[0] < NEAR)
        parts.append(np.minimum(clear[:, self.rows], CLEARANCE_CAP))
        return e, np.concatenate(parts, axis=1)

    def steering(self, x):
        """The steering angles ``(n + 1,)`` at the joints of the run ``x`` (its ends included: the
        wheels may turn at rest where a run starts and ends, as they do in the search's paths)."""
        return x[:-1]

    def rate(self, x):
        """``RATE S / n - |phi_(j+1) - phi_j|`` as two linear inequalities a step (>= 0)."""
        n = self.n
        d = np.diff(self.steering(x))
        lim = RATE * x[-1] * self.scale / n
        return np.r_[lim - d, lim + d]

    def rate_jacobian(self):
        n = self.n
        D = np.zeros((n, n + 1))                # d(diff phi)/d(phi_0..phi_n), the S column after
        D[np.arange(n), np.arange(n)] = -1.0
        D[np.arange(n), np.arange(n) + 1] = 1.0
        L = np.full((n, 1), RATE * self.scale / n)
        return np.vstack([np.hstack([-D, L]), np.hstack([D, L])])

    def evaluate(self, x):
        """``(e, g, de/dx, dg/dx)``: forward differences (all the runs' constraints in one
        vectorised pass), cached for the last ``x``."""
        key = x.tobytes()
        if key != self._key:
            h = np.full(len(x), 1e-6)
            xs = np.vstack([x, x + np.diag(h)])
            E, G = self._constraints(np.stack([self.states(xi) for xi in xs]))
            dE = E[1:] - E[0]
            dE[:, 2:] = wrap_angle(dE[:, 2:])
            self._key = key
            self._val = (E[0], G[0], (dE / h[:, None]).T, ((G[1:] - G[0]) / h[:, None]).T)
        return self._val


def _dubins_start(vehicle, checker, piece, n, scale, smax, margin):
    """A second start for a forward run much longer than the car's own shortest forward curve
    between its ends (:data:`ROOM`): that curve (Dubins, at the radius of ``smax``), stretched by
    :data:`DUBINS_STRETCH` for the trailers, as joint angles and a scaled length, when it is free
    at ``margin`` with the train straight behind the car; else None."""
    from nhplan.steering import Dubins
    a, b = np.asarray(piece.q0[:3], dtype=float), np.asarray(piece.q1[:3], dtype=float)
    curve = next(iter(Dubins(vehicle.wheelbase / math.tan(smax)).candidates(a, b)), None)
    if curve is None or piece.length <= ROOM * curve.length:
        return None
    Q, _, s = curve.sample(0.05)
    # a start through an obstacle leads SLSQP nowhere (on the suite's U turns: 40 iterations,
    # seconds): the curve must be free with the train straight behind the car, the fast check
    if not checker.valid(vehicle.complete_state(Q[::10]), margin).all():
        return None
    th = np.unwrap(Q[:, 2])
    k = np.gradient(th, s) if len(s) > 2 else np.zeros(len(s))
    length = DUBINS_STRETCH * curve.length
    phi = np.arctan(np.interp(np.arange(n + 1) / n * curve.length, s, k) * vehicle.wheelbase)
    return np.r_[np.clip(phi, -smax, smax), length / scale]


def _solve(pr, x0, smax, deadline=math.inf):
    """SLSQP on ``pr`` from ``x0``: ``(x, feasible, message, iterations)``; stopped at the clock
    time ``deadline`` (a safety net: the counted iterations end it first)."""
    from scipy.optimize import minimize
    n = pr.n
    J_rate = pr.rate_jacobian()
    seen, best, why = [], [None], [None]

    def feasible(x):
        e, g, _, _ = pr.evaluate(x)           # cached: SLSQP evaluates its iterates anyway
        return bool(np.abs(e).max() < END_TOL and g.min() > -1e-6 and (pr.rate(x) > -1e-9).all())

    def settled(x):
        """Keep the shortest feasible iterate; stop once the length has moved less than a share
        SETTLE over SETTLE_ITER iterations on a feasible run (SLSQP's own test waits on its
        forward-difference noise), or when no feasible iterate is MIN_GAIN shorter after
        EARLY_ITER iterations (nothing to gain: a corridor's run against its walls)."""
        seen.append(float(x[-1]))
        ok = feasible(x)
        if ok and (best[0] is None or x[-1] < best[0][-1]):
            best[0] = x.copy()
        if len(seen) >= EARLY_ITER and (best[0] is None or best[0][-1] > 1 - MIN_GAIN):
            why[0] = f"no feasible iterate {MIN_GAIN:.1%} shorter in {EARLY_ITER} iterations"
            raise StopIteration
        if ok and len(seen) > SETTLE_ITER and max(seen[-SETTLE_ITER - 1:]) - min(seen[-SETTLE_ITER - 1:]) < SETTLE:
            why[0] = "settled"
            raise StopIteration
        if time.perf_counter() > deadline:
            why[0] = "the plan's clock"
            raise StopIteration
    res = minimize(lambda x: x[-1], x0, jac=lambda x: np.r_[np.zeros(n + 1), 1.0], method="SLSQP",
                   bounds=[(-smax, smax)] * (n + 1) + [(0.3, 3.0)],
                   constraints=[{"type": "eq", "fun": lambda x: pr.evaluate(x)[0],
                                 "jac": lambda x: pr.evaluate(x)[2]},
                                {"type": "ineq", "fun": lambda x: pr.evaluate(x)[1],
                                 "jac": lambda x: pr.evaluate(x)[3]},
                                {"type": "ineq", "fun": pr.rate, "jac": lambda x: J_rate}],
                   options={"maxiter": MAX_ITER, "ftol": FTOL}, callback=settled)
    x = res.x
    if best[0] is not None and (not feasible(x) or best[0][-1] < x[-1]):
        x = best[0]
    return x, feasible(x), why[0] or str(res.message), len(seen)


def shorten_run(vehicle, checker, piece: DrivenPiece, *, margin: float, deadline: float = math.inf):
    """A shorter run between ``piece``'s two ends (see the module docstring): ``(Driven or None,
    info)``; None when SLSQP does not converge, gains less than :data:`MIN_GAIN` or the bend
    onto the end is refused. SLSQP starts from the run itself and, for a forward run much longer
    than the car's shortest forward curve between its ends, from that curve too (a local optimum
    keeps the run's loops; the curve has none): the shorter optimum is kept."""
    from nhplan.planning.search import _path_free, bend_onto
    S0 = piece.length
    info = {"length": round(S0, 3)}
    if S0 < MIN_RUN or (piece.gear < 0 and S0 > REVERSE_MAX):
        info["skipped"] = "short" if S0 < MIN_RUN else "a long reversing run"
        return None, info
    n = int(min(MAX_STEPS, max(MIN_STEPS, round(S0 / STEP_LENGTH))))
    P = piece._P
    smax = STEER_SHARE * vehicle.max_steer
    phi = np.interp(np.arange(n + 1) * S0 / n, piece._s, P[:, -1])     # the run's own, at the joints
    starts = [("run", np.r_[np.clip(phi, -smax, smax), 1.0])]
    if piece.gear > 0:
        x_d = _dubins_start(vehicle, checker, piece, n, S0, smax, margin)
        if x_d is not None:
            starts.append(("dubins", x_d))
    found = []
    info.update(steps=n, starts={})
    for name, x0 in starts:
        pr = _Problem(vehicle, checker, piece.q0, piece.q1, piece.gear, n, margin, S0)
        x, ok, message, its = _solve(pr, x0, smax, deadline)
        info["starts"][name] = {"iterations": its, "optimum": round(float(x[-1]) * S0, 3) if ok else None}
        if ok:
            found.append((float(x[-1]), name, x, pr))
        else:
            info["starts"][name]["refused"] = message
    hlim = vehicle.max_hitch_angle * HITCH_SHARE

    def free(Q):
        return _path_free(checker, vehicle, Q, margin, hlim)
    info["refused"] = "no feasible optimum" if not found else "no shorter"
    for length, name, x, pr in sorted(found, key=lambda f: f[0]):
        if length > 1 - MIN_GAIN:
            break
        phi = pr.steering(x)
        steps = np.full(n, piece.gear * length * S0 / n)
        d = bend_onto(pr.x0, steps, phi[:-1], phi[1:], wheelbase=vehicle.wheelbase, hitches=pr.hitches,
                      goal=pr.target, kmax=math.tan(vehicle.max_steer) / vehicle.wheelbase, free=free,
                      last=length * S0)
        if d is not None:
            del info["refused"]
            info.update(optimum=round(length * S0, 3), start=name)
            return d, info
        info["refused"] = "the bend onto the end"
    return None, info


def shorten_runs(chain: PathChain, steering, checker, *, margin: float, deadline: float = math.inf):
    """Every driven run of ``chain`` shortened (:func:`shorten_run`), the rest as it is: the new
    chain (``chain`` itself when nothing changed) and a dict of what was done. The plan certifies
    the result before it keeps it."""
    t0 = time.perf_counter()
    v = checker.vehicle
    out, runs, changed = [], [], False
    for p in chain.pieces:
        if not isinstance(p, DrivenPiece) or time.perf_counter() > deadline:
            out.append(p)
            continue
        d, info = shorten_run(v, checker, p, margin=margin, deadline=deadline)
        runs.append(info)
        if d is None:
            out.append(p)
            continue
        part = driven_chain(v, steering, p.q0, d.steps, d.steer_a, d.steer_b, goal_steer=float(p.q1[-1]))
        out.extend(part.pieces)
        changed = True
    stats = {"runs": runs, "time_s": round(time.perf_counter() - t0, 4),
             "cost": [round(chain.length, 3)]}
    if not changed:
        return chain, stats
    new = PathChain(out)
    stats["cost"].append(round(new.length, 3))
    return new, stats


__all__ = ["shorten_run", "shorten_runs"]
