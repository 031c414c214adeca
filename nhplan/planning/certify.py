"""Step 4: certify a feasible path before anyone calls it solved.

One certificate for every vehicle; only where the samples come from differs:

* **curves** (Reeds-Shepp, Dubins: :func:`_closed_form`): each piece is sampled in closed form
  (spacing at most ``step`` in arc length, hence in x, y) and integrated in closed form from its
  own start, so the ends are the start and the goal and the pieces join, to ``tol`` (1e-6);
* **sinusoids** (``car-steer``, ``trailers``: :func:`_integrated`): the pieces' inputs (speed,
  steering rate), as functions of time, are integrated by the *true* kinematics from the start
  through the whole path (Picard iteration on Chebyshev nodes, exact to rounding), so the end is
  where the vehicle really arrives; it must be the goal to ``tol``.

Then, on the dense samples, the same checks:

* every sample is collision-free and inside the vehicle's limits (hitch angles; the steering
  angle): free where the clearance field's lower bound on its clearance is positive (never above
  the exact clearance: :meth:`~nhplan.collision.CollisionChecker.clearance_lb`), else by the
  **exact** check (shapely; circles analytic);
* the rolling constraint of every axle: each chord between samples lies along the mean heading
  (no sideways motion: exact for arcs and straights, within the heading change for integrated
  curves), its direction matches the gear; for the car the curvature ``|dyaw| / ds`` is at most
  ``1/r`` and a forward-only vehicle never reverses;
* **between** samples: no footprint point moves more than the motion bound ``delta`` from one
  sample to the next (:meth:`~nhplan.vehicles.Vehicle.motion_bound`, one bound for one body or
  many: per body its axle's travel + its radius x |dyaw|, the travel the arc length for curves),
  so the motion is free if the exact clearances satisfy
  ``c_i + c_(i+1) > delta``; intervals where this cannot be shown yet are resampled finer (up to
  ``levels`` levels). A path that passes is collision-free continuously, not only at the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from nhplan.geometry import wrap_angle


#: the most samples one segment of an integrated solution is cut into
MAX_SEGMENT_SAMPLES = 4000
#: ... and the most steering (rad) between two samples where the wheels turn at rest
STEER_SAMPLE = 0.05


@dataclass
class Certificate:
    """Outcome of :func:`certify`: ``ok``, and ``problems`` in words when not.

    ``samples`` ``(K, n)`` (configurations), ``gear`` ``(K,)``, arc length ``s`` ``(K,)``; for
    integrated paths also the times ``t`` and inputs ``inputs`` ``(K, 2)`` at the samples."""

    ok: bool
    problems: list = field(default_factory=list)
    samples: np.ndarray | None = None
    gear: np.ndarray | None = None
    s: np.ndarray | None = None
    t: np.ndarray | None = None
    inputs: np.ndarray | None = None
    min_clearance: float = 0.0
    end_error: float = 0.0
    max_lateral: float = 0.0
    max_curvature: float = 0.0
    max_steer: float = 0.0
    max_hitch: float = 0.0
    continuous: bool | None = None
    refined: int = 0

    def summary(self) -> dict:
        """The JSON form of ``stats["certificate"]``."""
        out = {"ok": self.ok, "end_error": self.end_error, "max_lateral": self.max_lateral,
               "continuous": self.continuous, "refined": self.refined, "problems": list(self.problems)}
        if self.t is not None:
            out.update(max_steer_deg=math.degrees(self.max_steer), max_hitch_deg=math.degrees(self.max_hitch))
        return out


@dataclass
class _Trace:
    """Dense samples of a path and how to look between them."""

    P: np.ndarray                 # configurations (K, n)
    gear: np.ndarray              # (K,); gear[k] is the gear from sample k to k + 1
    s: np.ndarray                 # arc length of the reference point (K,)
    T: np.ndarray                 # the samples' parameter: arc length (curves) or time (K,)
    state_at: Callable            # parameters (M,) -> configurations (M, n)
    bound: Callable               # (configurations (M, n), parameters (M,)) -> motion bound (M - 1,)
    exact: bool                   # samples of exact arcs and straights (closed form)
    misses: str = "the path misses the goal by"
    end_error: float = 0.0
    problems: list = field(default_factory=list)
    inputs: np.ndarray | None = None


def certify(chain, checker, start, goal, *, space=None, radius: float | None = None, step: float = 0.05,
            tol: float = 1e-6, forward_only: bool = False, levels: int = 4) -> Certificate:
    """Check a :class:`~nhplan.planning.chain.PathChain`; see the module docstring.

    Parameters
    ----------
    chain : PathChain
    checker : CollisionChecker
    start, goal : array_like (n,)
        Configurations of ``space``.
    space : SE2Space or ArticulatedSpace, optional
        Default: the configuration space of the checker's vehicle.
    radius : float, optional
        The car's turning radius (curves): the curvature bound.
    step : float
        Sample spacing (m).
    forward_only : bool
        The vehicle may not reverse.

    Returns
    -------
    Certificate
    """
    from nhplan.planning.space import configuration_space
    space = space or configuration_space(checker.vehicle, checker.world.bounds)
    if len(chain) == 0:
        return Certificate(False, ["the path is empty"])
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    tr = _integrated(chain, space, start, goal, step) if space.kind == "real" else \
        _closed_form(chain, space, start, goal, step, tol)
    problems = list(tr.problems)
    cert = Certificate(False, problems, tr.P, tr.gear, tr.s, inputs=tr.inputs,
                       t=tr.T if tr.inputs is not None else None, end_error=tr.end_error)
    if not cert.end_error <= tol:
        problems.append(f"{tr.misses} {cert.end_error:.2e} (> {tol:g})")
    V = space.pose_states(tr.P) if space.kind == "real" else tr.P
    _rolling(cert, space.vehicle, V, tr, tol, forward_only, radius if space.kind == "se2" else None)
    if space.kind == "real":
        cert.max_steer = float(np.abs(tr.P[:, space.steer_column]).max())
        if not space.within_steer(tr.P).all():
            problems.append(f"steering angle {math.degrees(cert.max_steer):.1f} deg beyond the limit "
                            f"{math.degrees(space.max_steer):.1f} deg")
        hitch = space.vehicle.hitch_angles(V)
        cert.max_hitch = float(np.abs(hitch).max()) if hitch.size else 0.0
    # every sample: free where the field's lower bound on its clearance is positive (the bound
    # never exceeds the exact clearance: the same bound that proves the motion between samples
    # below), else by the exact check; the limits at every sample
    lb = checker.clearance_lb(V)
    ok = checker.within_limits(V)
    near = np.flatnonzero(ok & ~(lb > 0))
    if len(near):
        ok[near] = checker.exact_valid(V[near])
    if not ok.all():
        k = int(np.argmin(ok))
        problems.append(f"sample {k} (s = {tr.s[k]:.2f} m, x = {tr.P[k, 0]:.2f}, y = {tr.P[k, 1]:.2f}) collides "
                        f"or breaks a hitch limit: {checker.describe_collision(V[k])}")
        return cert
    ell = tr.bound(tr.P, tr.T) if len(V) > 1 else None      # how far any footprint point moves
    clr = _Clearance(checker, V, ell, lb=lb)
    if len(V) > 1:
        cert.continuous, cert.refined = _swept_free(tr, ell, space, checker, clr, levels)
        if not cert.continuous:
            problems.append("the motion between two samples could not be shown collision-free "
                            "(it grazes an obstacle within the sampling step)")
    cert.min_clearance = clr.min()
    cert.ok = not problems
    return cert


def _closed_form(chain, space, start, goal, step, tol) -> _Trace:
    """Samples of curves in closed form; ends and joints by closed-form integration of every
    piece from its own start (joined to ``tol``)."""
    S, gear, s = chain.sample(step)
    tr = _Trace(S, gear, s, s, lambda ts: np.array([chain.state(t) for t in ts]),
                lambda P, T: space.vehicle.motion_bound(P, np.diff(T)), exact=True,
                misses="the pieces miss the start, each other or the goal by")

    def err(a, b):
        return [float(np.hypot(*(a[:2] - b[:2]))), abs(math.remainder(float(a[2]) - float(b[2]), 2 * math.pi))]
    errs = err(chain.pieces[0].q0, start)
    for p, nxt in zip(chain.pieces[:-1], chain.pieces[1:]):
        errs += err(p.end(), nxt.q0)
    errs += err(chain.pieces[-1].end(), goal)
    tr.end_error = max(errs)
    chord = np.hypot(*np.diff(S[:, :2], axis=0).T)
    # within a curve a chord is never longer than its arc, nor than the step; across a joint it
    # may be by the gap between the pieces, which the ends check holds to ``tol`` (the motion
    # bound between samples takes the longer of chord and arc, so such a gap is covered there too)
    if len(chord) and chord.max() > step * (1 + 1e-9) + tol:
        tr.problems.append(f"samples {chord.max():.3f} m apart (> {step:g})")
    if (chord > np.diff(s) + tol).any():
        tr.problems.append("a chord longer than its arc")
    return tr


def _joined_linspace(a, b, k):
    """``np.linspace(a[j], b[j], k[j])`` for every j, joined, each after the first without its
    first point (the one before's last): the same floats as the loop, in one pass."""
    k = np.asarray(k, dtype=np.int64)
    ends = np.cumsum(k)
    firsts = ends - k
    seg = np.repeat(np.arange(len(k)), k)
    i = np.arange(len(seg)) - np.repeat(firsts, k)
    step = (b - a) / (k - 1)
    T = a[seg] + i * step[seg]
    T[ends - 1] = b                         # linspace's last point is its end exactly
    keep = np.ones(len(T), dtype=bool)
    keep[firsts[1:]] = False
    return T[keep]


def _integrated(chain, space, start, goal, step) -> _Trace:
    """The true kinematics integrated from ``start`` with every piece's inputs in turn."""
    from nhplan.steering.chained import _picard_pieces
    from nhplan.steering.sinusoid import PiecewiseChebyshev
    rhs = space.chain.rhs
    q = np.asarray(start, dtype=float)
    segs = []                      # (t0, t1, state coefficients, input (a, b, coefficients)), absolute times
    off = 0.0
    for piece in chain.pieces:
        nodes = getattr(piece, "picard_nodes", None)
        guess = getattr(piece, "states_near", None)     # a driven run's own states: fewer iterations
        ins = piece.path.input_pieces()
        sol, q = _picard_pieces(rhs, q, ins, nodes=nodes, guess=guess)
        # each solved interval's input: the piece's own (a halved piece's halves share it)
        k = 0
        for qa, qb, cc in sol:
            while qa >= ins[k][1] and k + 1 < len(ins):
                k += 1
            a, b, coef = ins[k]
            segs.append((qa + off, qb + off, cc, (a + off, b + off, coef)))
        off += piece.duration

    states = [(qa, qb, cc) for qa, qb, cc, _ in segs]
    controls = [u for *_, u in segs]

    state_at = PiecewiseChebyshev(states, space.n)
    inputs_at = PiecewiseChebyshev(controls, 2)    # at a joint of two segments, the later one's

    # each segment sampled so that no footprint point moves more than ``step`` between samples
    # (its motion from 17 points of it), all segments evaluated at once
    qa = np.array([a for a, _, _ in states])
    qb = np.array([b for _, b, _ in states])
    coarse = state_at((qa[:, None] + (qb - qa)[:, None] * np.linspace(0.0, 1.0, 17)).ravel())
    motion = np.r_[space.vehicle.motion_bound(coarse), 0.0].reshape(len(states), 17)[:, :16].sum(axis=1)
    K = np.ceil(1.3 * motion / step)
    if space.steer_column is not None:
        # ... and no more than STEER_SAMPLE of steering apart where the wheels turn at rest (the
        # footprint does not move there, and two samples would show the wheels jump)
        turn = np.abs(np.diff(coarse[:, space.steer_column].reshape(len(states), 17), axis=1)).sum(axis=1)
        K = np.maximum(K, np.ceil(turn / STEER_SAMPLE))
    K = np.minimum(MAX_SEGMENT_SAMPLES, K).astype(int) + 2
    T = _joined_linspace(qa, qb, K)
    P = state_at(T)
    U = inputs_at(0.5 * (T[1:] + T[:-1]))
    gear_i = np.where(U[:, 0] >= 0, 1, -1)
    # standing still (wheels turning in place) keeps the gear it had: no cusp there
    for k in np.nonzero(np.abs(U[:, 0]) < 1e-12)[0]:
        gear_i[k] = gear_i[k - 1] if k else gear_i[min(k + 1, len(gear_i) - 1)]
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))]
    tr = _Trace(P, np.r_[gear_i, gear_i[-1]], s, T, state_at, lambda Q, _T: space.vehicle.motion_bound(Q),
                exact=False, inputs=inputs_at(T),    # at the samples (at a joint: the input leaving it)
                misses="the integrated path ends this far from the goal:")
    e = P[-1] - goal
    e[2:] = wrap_angle(e[2:])
    tr.end_error = float(np.abs(e).max())
    if np.abs(P[0] - start).max() > 1e-12:
        tr.problems.append("the path does not start at the start")
    return tr


def _rolling(cert, vehicle, V, tr, tol, forward_only, radius):
    """The rolling constraint of every axle, the gear, the curvature (see the module docstring)."""
    if len(V) < 2:
        return
    poses = vehicle.body_poses(V)
    d = np.diff(poses, axis=0)
    mean = poses[:-1, :, 2] + 0.5 * d[..., 2]
    lateral = np.abs(-d[..., 0] * np.sin(mean) + d[..., 1] * np.cos(mean))
    chord = np.hypot(d[..., 0], d[..., 1])
    g = tr.gear[:-1]
    if tr.exact:
        allowed = np.full_like(lateral, tol)
    else:
        # an integrated curve's heading may wander inside an interval; through a cusp inside an
        # interval the chord need not follow it at all
        allowed = chord * (np.abs(d[..., 2]) + 1e-4) + 1e-8
        allowed[np.r_[False, g[1:] != g[:-1]] | np.r_[g[1:] != g[:-1], False]] = np.inf
    cert.max_lateral = float(lateral.max())
    if np.any(lateral > allowed):
        k = int(np.argmax((lateral - allowed).max(axis=1)))
        cert.problems.append(f"sideways motion of {lateral[k].max():.2e} m between samples {k} and {k + 1} "
                             f"(s = {tr.s[k]:.2f} m): the wheels would slip")
    along = d[:, 0, 0] * np.cos(mean[:, 0]) + d[:, 0, 1] * np.sin(mean[:, 0])
    wrong = (np.sign(along) != g) & (np.abs(along) > (1e-9 if tr.exact else 1e-7))
    if wrong.any():
        k = int(np.argmax(wrong))
        cert.problems.append(f"motion against the gear at s = {tr.s[k]:.2f} m")
    if forward_only and (tr.gear < 0).any():
        cert.problems.append("a forward-only vehicle reverses")
    if radius is not None:
        # |dyaw| <= ds / r, with an absolute slack for intervals of 1e-9 m and less
        dth, ds = np.diff(V[:, 2]), np.diff(tr.s)
        over = np.abs(dth) - ds / radius * (1 + 1e-6) - 1e-9
        nz = ds > 1e-6
        cert.max_curvature = float((np.abs(dth[nz]) / ds[nz]).max()) if nz.any() else 0.0
        if (over > 0).any():
            k = int(np.argmax(over))
            cert.problems.append(f"curvature {abs(dth[k]) / max(ds[k], 1e-300):.4f} 1/m beyond 1/r = "
                                 f"{1 / radius:.4f} at s = {tr.s[k]:.2f} m")


class _Clearance:
    """Exact clearances computed only where they matter.

    The fast lower bound ``lb`` (never above the exact clearance, and at most
    ``delta = sqrt(2) h + overshoot`` below it) decides most questions; the
    exact value (shapely) is computed on demand, and for every sample whose
    bound is within ``delta`` of the smallest, so that the minimum is exact.

    Where the field is clipped (every body farther from the obstacles than the field's band
    can tell), the bound is the motion instead: the clearance is 1-Lipschitz in the footprint's
    motion, and no footprint point moves more than ``ell[k]`` from sample ``k`` to ``k + 1``
    (the vehicle's motion bound), so a sample ``j`` has at least ``c(i) - (ell[i] + ... +
    ell[j - 1])`` for any sample ``i`` known exactly. Every ``CLIPPED_STRIDE``-th sample is
    computed, then every sample whose bound is below the least exact value, until none is: the
    same minimum from a fraction of the shapely work.
    """

    #: where the field is clipped, every this-many-th sample is computed exactly first
    CLIPPED_STRIDE = 32

    def __init__(self, checker, S, ell=None, lb=None):
        self.cc, self.S = checker, S
        self.lb = np.maximum(checker.clearance_lb(S) if lb is None else lb, 0.0)
        self.exact = np.full(len(S), np.nan)
        f = checker.field
        delta = math.sqrt(2) * f.h + checker.overshoot + 1e-5
        clipped = self.lb.min() + delta >= f.band - max(r for _, r in checker.bound_disks) - 2 * f.h
        if not clipped:
            self._fill(np.flatnonzero(self.lb <= self.lb.min() + delta))
        elif ell is None or len(S) <= 2 * self.CLIPPED_STRIDE:
            self._fill(np.arange(len(S)))
        else:
            self._by_motion(np.asarray(ell, dtype=float))

    def _by_motion(self, ell):
        n = len(self.S)
        L = np.r_[0.0, np.cumsum(ell)]                  # motion bound from sample 0 to each sample
        self._fill(np.unique(np.r_[np.arange(0, n, self.CLIPPED_STRIDE), n - 1]))
        while True:
            known = np.flatnonzero(~np.isnan(self.exact))
            # the nearest samples known exactly on either side (the first and the last are)
            right = np.searchsorted(known, np.arange(n))
            kl, kr = known[np.maximum(right - 1, 0)], known[right]
            bound = np.maximum(self.exact[kl] - np.abs(L - L[kl]), self.exact[kr] - np.abs(L[kr] - L))
            self.lb = np.maximum(self.lb, np.where(np.isnan(self.exact), bound, self.lb))
            todo = np.flatnonzero(np.isnan(self.exact) & (self.lb < np.nanmin(self.exact)))
            if not len(todo):
                return
            self._fill(todo)

    def _fill(self, idx):
        idx = idx[np.isnan(self.exact[idx])]
        if len(idx):
            self.exact[idx] = self.cc.clearance(self.S[idx])

    def min(self):
        return float(np.nanmin(self.exact))

    def best(self, idx):
        """Exact where known, else the lower bound."""
        return np.where(np.isnan(self.exact[idx]), self.lb[idx], self.exact[idx])


def _swept_free(tr, ell, space, checker, clr, levels: int = 4, split: int = 8):
    """Prove every interval between samples free (see the module docstring); refine where needed.
    ``ell`` ``(K - 1,)``: the motion bound of each interval. Returns (free, states looked at in the
    refinement)."""
    idx = np.arange(len(tr.P))
    c = clr.best(idx)
    bad = np.flatnonzero(c[:-1] + c[1:] <= ell)
    if len(bad):                      # the bound was not enough: use the exact clearances there
        clr._fill(np.unique(np.concatenate([bad, bad + 1])))
        c = clr.best(idx)
        bad = np.flatnonzero(c[:-1] + c[1:] <= ell)
    refined = 0
    for k in bad:
        todo = [(tr.T[k], tr.T[k + 1], 0)]
        while todo:
            a, b, lev = todo.pop()
            ts = np.linspace(a, b, split + 1)
            Sa = tr.state_at(ts)
            Va = space.pose_states(Sa) if space.kind == "real" else Sa
            refined += len(ts)
            if not checker.exact_valid(Va).all():
                return False, refined
            ca = checker.clearance(Va)
            ella = tr.bound(Sa, ts)
            for j in np.flatnonzero(ca[:-1] + ca[1:] <= ella):
                if lev + 1 >= levels:
                    return False, refined
                todo.append((ts[j], ts[j + 1], lev + 1))
    return True, refined
