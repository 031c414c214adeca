"""Planning for the car with steering angle and for trailers: the decomposition with
chained-form steering (Laumond et al. 1994; Sekhavat & Laumond 1998).

1. **Holonomic path** in the full configuration space — position, heading, every hitch angle,
   the steering angle — with the articulated footprint at a clearance margin, hitch and steering
   angles kept inside 80 % of their limits (the open set subdivision needs). OMPL plans in a
   ``RealVectorStateSpace`` of (x, y, rho yaw, rho hitch_i ..., l steer), every angle scaled to
   metres (``rho``: half the vehicle's reach), so distances approximate body motion.
2. **Lift** (:func:`_orient`, :func:`flat_lift`): vertex headings by dynamic programming over free
   motions (least turning, a price per cusp, straight stubs at cusps and a straight reversing
   approach to a goal that is backed into); then every run between cusps is made kinematically
   exact through the flat output — the last trailer's axle, or the car's rear axle — whose
   polyline is smoothed and whose jet gives every state by the chained form's closed-form
   inverse. For ``car-steer`` the lift is nhplan's own Reeds-Shepp path of the same car
   (:func:`reeds_shepp_runs`). Where neither applies, Reeds-Shepp/Dubins curves with the trailers
   integrated (:func:`lift`), or rounded corners.
3. **Subdivision** with local paths from :class:`~nhplan.steering.chained.SinusoidSteering` in a
   frame rotated to each piece's start: first polynomial inputs (``v1`` constant: no cusp inside the
   piece), then the one-step sinusoids whose amplitude shrinks with the distance (locally
   controllable: the recursion ends), and turning the wheels in place where only the steering
   angle changes. A piece is kept when its samples are free by the fast check and inside the
   hitch and steering limits.
4. **Shortcuts** between path vertices with the same steering, kept when they lower
   length + cusp_cost x cusps; further holonomic paths while none has succeeded, and ``restarts``.
5. **Certification** from the true kinematics: the pieces' inputs (speed, steering rate), as
   functions of time, are integrated from the start through the whole path (Picard iteration on
   Chebyshev nodes, exact to rounding); every sample is checked exactly (shapely), the hitch and
   steering limits, the rolling constraint of every axle, the gear, the end at the goal to 1e-6,
   and the motion between samples by clearances (``c_i + c_(i+1) > max body-point motion``).

A car towing trailers has a curvature limit (its turning radius) like any car. The chained form
of the thesis' eq. 5.10 — trailers with the *steering angle* as a state — enforces it exactly
(``|steer| <= max_steer``) and lets the car stop and reverse at cusps; so trailers are planned
in that form and the steering angle is reported as an extra state, ``steer``, after the trailer
yaws.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nhplan.errors import NhplanError
from nhplan.planning import _ompl
from nhplan.geometry import wrap_angle
from nhplan.planning.holonomic import body_reach, shortcut_polyline
from nhplan.steering import jets


# ---------------------------------------------------------------------------- the vehicle
class ChainedVehicle:
    """A ``car-steer`` or ``trailers`` vehicle and its chained form.

    Planner states ("P layout"): ``car-steer`` (x, y, yaw, steer); ``trailers``
    (x, y, yaw, trailer1_yaw ... trailerN_yaw, steer). The chain's own layout for trailers is
    (x, y, steer, yaw, trailer yaws) (:class:`~nhplan.steering.chained.TrailerChain`).
    """

    def __init__(self, vehicle):
        from nhplan.steering.chained import CarSteerChain, TrailerChain
        self.vehicle = vehicle
        if vehicle.model == "car-steer":
            self.chain = CarSteerChain(vehicle.wheelbase)
            self.names = tuple(vehicle.state_names)
            self.steer_column = 3
        elif vehicle.model == "trailers":
            self.chain = TrailerChain(len(vehicle.trailers), [t.hitch for t in vehicle.trailers], steer=True,
                                      wheelbase=vehicle.wheelbase)
            self.names = tuple(vehicle.state_names) + ("steer",)
            self.steer_column = len(self.names) - 1
        else:
            raise NhplanError(f"no chained form for model {vehicle.model!r}", entry="vehicle")
        self.n = len(self.names)
        self.max_steer = vehicle.max_steer
        self.reach = body_reach(vehicle)
        # farthest footprint point of each body from its own axle centre
        r = []
        for body in vehicle.bodies:
            if body.radius is not None:
                r.append(body.radius)
            else:
                r.append(math.hypot(max(abs(body.x_back), abs(body.x_front)), 0.5 * body.width))
        self.body_r = np.array(r)

    # layouts
    def to_chain(self, P):
        P = np.asarray(P, dtype=float)
        if self.vehicle.model == "car-steer":
            return P.copy()
        C = np.empty_like(P)
        C[..., :2] = P[..., :2]
        C[..., 2] = P[..., -1]
        C[..., 3:] = P[..., 2:-1]
        return C

    def from_chain(self, C):
        C = np.asarray(C)
        if self.vehicle.model == "car-steer":
            return np.array(C, dtype=float)
        P = np.empty(C.shape, dtype=float)
        P[..., :2] = C[..., :2]
        P[..., 2:-1] = C[..., 3:]
        P[..., -1] = C[..., 2]
        return P

    def vehicle_states(self, P):
        P = np.asarray(P, dtype=float)
        return P if self.vehicle.model == "car-steer" else P[..., :-1]

    def complete(self, q) -> np.ndarray:
        """A planner state from a pose (x, y, yaw), a vehicle state, or a planner state."""
        q = np.asarray(q, dtype=float).ravel()
        if len(q) >= self.n:
            return q[:self.n].copy()
        v = self.vehicle.complete_state(q)
        return v if self.vehicle.model == "car-steer" else np.r_[v, 0.0]

    def motion_bound(self, P) -> np.ndarray:
        """For consecutive states ``(K, n)``: the farthest any footprint point can have moved
        between them, ``(K - 1,)`` (|axle displacement| + body radius x |yaw change|, per body)."""
        poses = self.vehicle.body_poses(self.vehicle_states(P))
        d = np.diff(poses, axis=0)
        return (np.hypot(d[..., 0], d[..., 1]) + self.body_r * np.abs(d[..., 2])).max(axis=1)

    def within_steer(self, P, slack: float = 1e-9) -> np.ndarray:
        return np.abs(np.asarray(P)[..., self.steer_column]) <= self.max_steer + slack

    def valid(self, checker, P, margin: float = 0.0) -> np.ndarray:
        """Fast conservative validity (collision, hitch limits, steering limit) of ``(K, n)``."""
        P = np.atleast_2d(P)
        return checker.valid(self.vehicle_states(P), margin) & self.within_steer(P)


# ---------------------------------------------------------------------------- local paths
class ChainedPiece:
    """One steered local path: a :class:`~nhplan.steering.chained.SinusoidPath` read in the
    planner's layout. ``sample(step)`` -> states ``(K, n)``, gear ``(K,)``, arc length ``(K,)``."""

    def __init__(self, cv: ChainedVehicle, path, variant: str):
        self.cv, self.path, self.variant = cv, path, variant
        self.q0 = cv.from_chain(path.q0)
        self.q1 = cv.from_chain(path.q1)
        self.duration = path.duration
        self._cache = {}

    def states_at(self, t) -> np.ndarray:
        z = self.path.chained.z_at(t)
        return self.cv.from_chain(self.path._to_world(self.cv.chain.from_chained(z)))

    def speed_at(self, t) -> np.ndarray:
        """The car's speed (the sign is the gear) at times ``t``."""
        z = self.path.chained.z_at(t)
        ql = self.cv.chain.from_chained(z)
        return self.cv.chain.inputs(ql, z, self.path.chained.inputs_at(t))[:, 0]

    def extent(self) -> float:
        """The total footprint motion (m), from a coarse sampling."""
        if "extent" not in self._cache:
            P = self.states_at(np.linspace(0.0, self.duration, 65))
            self._cache["extent"] = float(self.cv.motion_bound(P).sum())
        return self._cache["extent"]

    def sample(self, step: float = 0.05):
        if step not in self._cache:
            K = int(min(20000, math.ceil(1.5 * self.extent() / step))) + 2
            t = np.linspace(0.0, self.duration, K)
            P = self.states_at(t)
            P[0], P[-1] = self.q0, self.q1
            u = self.speed_at(0.5 * (t[1:] + t[:-1]))
            g = np.where(u >= 0, 1, -1)
            gear = np.r_[g, g[-1]]
            s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))]
            self._cache[step] = (P, gear, s, t)
        P, gear, s, _ = self._cache[step]
        return P, gear, s

    def runs(self, step: float = 0.05) -> list:
        """Signed lengths of the runs of constant gear (for the cusp count)."""
        P, gear, s = self.sample(step)
        out = []
        ds = np.diff(s)
        for g, d in zip(gear[:-1], ds):
            if out and np.sign(out[-1]) == g:
                out[-1] += g * d
            else:
                out.append(g * d if d > 0 else g * 1e-12)
        return out

    @property
    def length(self) -> float:
        return float(self.sample()[2][-1])

    @property
    def cusps(self) -> int:
        r = self.runs()
        return int(sum(1 for a, b in zip(r[:-1], r[1:]) if np.sign(a) != np.sign(b)))

    def first_gear(self) -> int:
        return int(np.sign(self.runs()[0]))

    def last_gear(self) -> int:
        return int(np.sign(self.runs()[-1]))

    def segments(self) -> dict:
        cp = self.path.chained
        return {"steer": "sinusoid-onestep" if self.variant == "onestep" else "sinusoid-straight",
                "frame": [float(v) for v in self.path.frame], "length": self.length, "cusps": self.cusps,
                "stages": [{"T": st.T, "omega": st.omega, "a0": st.a0, "a1": st.a1, "b0": st.b0,
                            "b": [float(v) for v in st.b]} for st in cp.stages]}


class ChainedSteering:
    """Local steering for the planner: candidates from the sinusoid-free variant, then the
    locally controllable one-step variant."""

    name = "sinusoid-onestep"
    locally_controllable = True
    reversible = True

    def __init__(self, cv: ChainedVehicle, max_extent: float = 60.0, scales=(1.0, 4.0, 0.25)):
        from nhplan.steering.chained import SinusoidSteering
        self.cv = cv
        self.variants = (("straight", SinusoidSteering(cv.chain, "straight")),) + tuple(
            ("onestep", SinusoidSteering(cv.chain, "onestep", onestep_scale=2 * math.pi * k)) for k in scales)
        self.max_extent = float(max_extent)

    def candidates(self, a, b):
        """Local paths from ``a`` to ``b`` (planner layout), most direct first; a variant that
        leaves the chained form's domain or is singular is skipped. When only the steering angle
        differs, the one candidate turns the wheels in place."""
        ca, cb = self.cv.to_chain(a), self.cv.to_chain(b)
        only_steer = np.abs(np.delete(np.asarray(b) - np.asarray(a), self.cv.steer_column)).max() < 1e-12
        if only_steer:
            yield self._in_place(ca, cb)
            return
        for name, st in self.variants:
            try:
                with np.errstate(all="ignore"):
                    sp = st.path(ca, cb)
                    if not sp.goal_error < 1e-8:
                        continue
                    p = ChainedPiece(self.cv, sp, name)
                    ext = p.extent()
            except (NhplanError, np.linalg.LinAlgError, FloatingPointError, ValueError):
                continue
            if not math.isfinite(ext) or ext > self.max_extent + 3 * _dist(a, b):
                continue
            yield p

    def _in_place(self, ca, cb):
        from nhplan.steering.chained import SinusoidPath
        from nhplan.steering.sinusoid import ChainedPath, Stage
        ch = self.cv.chain
        frame, local = self.variants[0][1].local_frame(ca)
        z0, z1 = ch.to_chained(local(ca)), ch.to_chained(local(cb))
        z1[np.arange(len(z1)) != 1] = z0[np.arange(len(z0)) != 1]     # only z2 moves
        cp = ChainedPath(z0, z1, [Stage(1.0, b0=z1[1] - z0[1])], "in-place")
        return ChainedPiece(self.cv, SinusoidPath(ca, cb, cp, ch, frame, "in-place"), "in-place")

    def first_valid(self, a, b, checker, step):
        for p in self.candidates(a, b):
            S = p.sample(step)[0]
            if np.all(np.isfinite(S)) and self.cv.valid(checker, S).all():
                return p
        return None


def _dist(a, b):
    return float(math.hypot(b[0] - a[0], b[1] - a[1]))


# ---------------------------------------------------------------------------- holonomic step
class HolonomicSpace:
    """The coordinates OMPL plans in: (x, y, rho yaw, rho hitch_1 ... rho hitch_N) for trailers,
    (x, y, rho yaw, l steer) for car-steer; bounds from the world, yaw within +-3 pi, hitch and
    steering angles within ``limit_fraction`` of their limits."""

    def __init__(self, cv: ChainedVehicle, bounds, limit_fraction: float = 0.8):
        self.cv = cv
        v = cv.vehicle
        self.rho = max(0.5, 0.5 * cv.reach)
        self.N = len(v.trailers)
        xmin, ymin, xmax, ymax = bounds
        low = [xmin, ymin, -3 * math.pi * self.rho]
        high = [xmax, ymax, 3 * math.pi * self.rho]
        if v.model == "trailers":
            hm = limit_fraction * v.max_hitch_angle * self.rho
            low += [-hm] * self.N
            high += [hm] * self.N
        sm = limit_fraction * cv.max_steer * v.wheelbase       # the steering angle, last
        low.append(-sm)
        high.append(sm)
        self.low, self.high = np.array(low), np.array(high)

    def to_h(self, P) -> np.ndarray:
        P = np.atleast_2d(np.asarray(P, dtype=float))
        H = np.empty((len(P), len(self.low)))
        H[:, :2] = P[:, :2]
        H[:, 2] = self.rho * P[:, 2]
        if self.N:
            yaws = P[:, 2:3 + self.N]
            H[:, 3:-1] = self.rho * wrap_angle(yaws[:, :-1] - yaws[:, 1:])
        H[:, -1] = self.cv.vehicle.wheelbase * P[:, self.cv.steer_column]
        return H

    def from_h(self, H) -> np.ndarray:
        H = np.atleast_2d(np.asarray(H, dtype=float))
        P = np.zeros((len(H), self.cv.n))
        P[:, :2] = H[:, :2]
        P[:, 2] = H[:, 2] / self.rho
        if self.N:
            P[:, 3:3 + self.N] = P[:, 2:3] - np.cumsum(H[:, 3:-1] / self.rho, axis=1)
        P[:, self.cv.steer_column] = H[:, -1] / self.cv.vehicle.wheelbase
        return P

    def segment(self, a, b, step: float) -> np.ndarray:
        """Planner states along the straight motion a -> b (h coordinates), no footprint point
        moving more than about ``step`` between two of them."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        d = b - a
        ang = np.abs(d[2:-1]).sum() / self.rho
        D = math.hypot(d[0], d[1]) + self.cv.reach * ang
        k = max(2, int(math.ceil(D / step)) + 1)
        t = np.linspace(0.0, 1.0, k)[:, None]
        return self.from_h(a[None, :] + t * d[None, :])


def holonomic_path(cv, hs, checker, start, goal, *, margin, planner, time_limit, seed, step,
                   shortcut_rounds: int = 200, variant: int = 0):
    """OMPL in :class:`HolonomicSpace`, then deterministic shortcuts, headings along the travel,
    and :func:`lift` (or, where that fails, corner rounding). Returns the
    :class:`~nhplan.planning.holonomic.HolonomicPath` and the runs (planner-state arrays) to
    approximate in turn."""
    from nhplan.planning.holonomic import HolonomicPath

    def motion(a, b):
        return bool(cv.valid(checker, hs.segment(a, b, step), margin).all())

    def state_ok(h):
        P = hs.from_h(np.asarray(h))[0]
        return checker.is_valid(cv.vehicle_states(P), margin)
    h0, h1 = hs.to_h(start)[0], hs.to_h(goal)[0]
    out = _ompl.solve_real(hs.low, hs.high, h0, h1, state_ok, motion_check=motion, planner=planner,
                           time_limit=time_limit, seed=seed, resolution=step)
    if out.states is None:
        return HolonomicPath(None, out.status, out.time, 0, out.iterations, out.message), None
    H = out.states.copy()
    H[0], H[-1] = h0, h1
    raw = len(H)
    if shortcut_rounds:
        H = shortcut_polyline(H, motion, np.random.default_rng(seed), shortcut_rounds)
        # attempts after a failed one vary the lift: without the goal's approach stubs, cheaper cusps
        if variant % 2 == 0:
            H = _approaches(H, hs, motion, cv)
        H = _orient(H, hs, motion, cusp_cost=math.pi / 2 if variant % 4 < 2 else math.pi / 4)
        runs = flat_lift(H, hs, cv, checker, start, goal)
        if runs is None:
            runs = lift(H, hs, cv, checker, start, goal, step)
        if runs is None:
            runs = [hs.from_h(_smooth(H, hs, motion, cv.vehicle.min_turning_radius))]
    else:
        runs = [hs.from_h(H)]
    return HolonomicPath(np.concatenate(runs), "solved", out.time, raw, out.iterations), runs


def _approaches(H, hs, motion, cv):
    """Leave the start and reach the goal straight along their headings for about the vehicle's
    length (forwards or backwards, whichever is free and nearer the rest of the path), so that
    the trailers and the steering settle there; shorter when the full length is not free."""
    L0 = 2.0 * cv.reach
    out = [H[0]] + list(H[1:-1]) + [H[-1]]
    for end in (-1,):
        q = out[end]
        nxt = out[1] if end == 0 else out[-2]
        yaw = q[2] / hs.rho
        best = None
        for L in (L0, 0.5 * L0, 0.25 * L0):
            for sgn in (1, -1):
                a = q.copy()
                a[0] += sgn * L * math.cos(yaw)
                a[1] += sgn * L * math.sin(yaw)
                a[3:] = 0.0
                if not motion(q, a):
                    continue
                pts = [a]
                if sgn > 0 and end == -1:
                    # arriving backwards: first drive forwards, straight, to a cusp a further
                    # length ahead, so that the vehicle reverses all the way in
                    c = a.copy()
                    c[0] += L * math.cos(yaw)
                    c[1] += L * math.sin(yaw)
                    if motion(c, a) and motion(nxt, c):
                        pts = [c, a]
                if not motion(nxt, pts[0]):
                    continue
                d = math.hypot(nxt[0] - pts[0][0], nxt[1] - pts[0][1])
                if best is None or d < best[0]:
                    best = (d, pts)
            if best is not None:
                break
        if best is not None and math.hypot(best[1][0][0] - nxt[0], best[1][0][1] - nxt[1]) > 0.5:
            pts = best[1]
            reach = max(math.hypot(p[0] - q[0], p[1] - q[1]) for p in pts)
            out = out[:-1] + pts + out[-1:]
            k = len(out) - 1 - len(pts)          # the last original vertex before the stubs
            # vertices the stubs have passed are dropped when the path can skip them
            while k > 1 and math.hypot(out[k][0] - q[0], out[k][1] - q[1]) < 1.2 * reach \
                    and motion(out[k - 1], pts[0]):
                del out[k]
                k -= 1
    return np.array(out)


def _orient(H, hs, motion, max_gap: float = 4.0, cusp_cost: float | None = None):
    """Headings for the vertices of the holonomic path (one every ``max_gap`` m at most): each
    faces its direction of travel forwards or backwards, or keeps OMPL's, chosen together by
    dynamic programming over free motions only — least total turning, plus ``cusp_cost`` radians
    per change of gear, between the fixed start and goal headings; hitch and steering angles
    straightened. Where a cusp results, the vehicle arrives and leaves straight for a stub of
    about its length (:func:`_cusp_stubs`), so that the trailers stand aligned there."""
    pts = [H[0]]
    for a, b in zip(H[:-1], H[1:]):
        k = int(math.hypot(b[0] - a[0], b[1] - a[1]) // max_gap)
        for i in range(1, k + 1):
            pts.append(a + i / (k + 1) * (b - a))
        pts.append(b)
    P = np.array(pts, dtype=float)
    n = len(P)
    if n < 3:
        return P
    cusp_cost = math.pi / 2 if cusp_cost is None else cusp_cost
    cands = [[P[0]]]
    for i in range(1, n - 1):
        t = math.atan2(P[i + 1, 1] - P[i - 1, 1], P[i + 1, 0] - P[i - 1, 0])
        row = []
        for h in (t, t + math.pi):
            q = P[i].copy()
            q[2] = hs.rho * h
            q[3:] = 0.0
            row.append(q)
        row.append(P[i].copy())
        cands.append(row)
    cands.append([P[-1]])

    def yaw(q):
        return q[2] / hs.rho

    def gear(a, b, at):          # the gear of the motion a -> b seen from the heading of `at`
        return 1 if math.cos(math.atan2(b[1] - a[1], b[0] - a[0]) - yaw(at)) >= 0 else -1
    # cost[i][c] with the gear of arrival at vertex i; a motion that leaves in one gear and
    # arrives in the other hides a cusp inside (no stubs possible): three times as dear
    cost = [[0.0]]
    back = [[-1]]
    gin = [[0]]
    for i in range(1, n):
        ci, bi, gi = [], [], []
        for c, q in enumerate(cands[i]):
            best = (math.inf, -1, 0)
            for pc, p in enumerate(cands[i - 1]):
                if not math.isfinite(cost[i - 1][pc]):
                    continue
                dep, arr = gear(p, q, p), gear(p, q, q)
                cc = cost[i - 1][pc] + abs(float(wrap_angle(yaw(q) - yaw(p))))
                cc += 3 * cusp_cost if dep != arr else 0.0
                cc += cusp_cost if (i > 1 and dep != gin[i - 1][pc]) else 0.0
                if cc < best[0] and motion(p, q):
                    best = (cc, pc, arr)
            ci.append(best[0])
            bi.append(best[1])
            gi.append(best[2])
        cost.append(ci)
        back.append(bi)
        gin.append(gi)
    if not math.isfinite(cost[-1][0]):
        return P
    choice = [0] * n
    for i in range(n - 1, 0, -1):
        choice[i - 1] = back[i][choice[i]]
    Q = np.array([cands[i][choice[i]] for i in range(n)])
    for i in range(1, n):             # headings continuous (the turn count of the path)
        Q[i, 2] = Q[i - 1, 2] + hs.rho * float(wrap_angle(yaw(Q[i]) - yaw(Q[i - 1])))
    Q[-1, 2:] = P[-1, 2:]
    Q[-1, 2] = Q[-2, 2] + hs.rho * float(wrap_angle(yaw(P[-1]) - yaw(Q[-2])))
    if not all(motion(a, b) for a, b in zip(Q[:-1], Q[1:])):
        return P
    return _cusp_stubs(Q, hs, motion, None)


def _cusp_stubs(Q, hs, motion, seg, length: float | None = None):
    """At every interior vertex where the gear changes, straight stubs along its heading on both
    sides (arriving and leaving), shortened until free."""
    L0 = length if length is not None else 1.5 * hs.cv.reach
    out = [Q[0]]
    for i in range(1, len(Q) - 1):
        yaw = Q[i, 2] / hs.rho
        g_in = 1 if math.cos(math.atan2(Q[i, 1] - Q[i - 1, 1], Q[i, 0] - Q[i - 1, 0]) - yaw) >= 0 else -1
        g_out = 1 if math.cos(math.atan2(Q[i + 1, 1] - Q[i, 1], Q[i + 1, 0] - Q[i, 0]) - yaw) >= 0 else -1
        if g_in == g_out:
            out.append(Q[i])
            continue
        done = False
        for L in (L0, 0.5 * L0, 0.25 * L0):
            a, b = Q[i].copy(), Q[i].copy()
            # arriving in gear g_in, the stub's start lies behind the cusp along that gear
            a[0] -= g_in * L * math.cos(yaw)
            a[1] -= g_in * L * math.sin(yaw)
            b[0] += g_out * L * math.cos(yaw)
            b[1] += g_out * L * math.sin(yaw)
            if motion(out[-1], a) and motion(a, Q[i]) and motion(Q[i], b) and motion(b, Q[i + 1]):
                out += [a, Q[i], b]
                done = True
                break
        if not done:
            out.append(Q[i])
    out.append(Q[-1])
    return np.array(out)


def _smooth(H, hs, motion, radius: float, rounds: int = 5):
    """Round the corners of the holonomic polyline (Chaikin's corner cutting in the plane), the
    heading along the tangent in each run's gear, and the hitch (or steering) angles those of
    steady turning at the local curvature: a holonomic path the vehicle can almost follow, so
    that subdivision ends at shallow depths. Runs between cusps are smoothed separately; a run
    whose smoothed motions are not all free keeps its polyline."""
    P = hs.from_h(H)
    n = len(P)
    if n < 3:
        return H
    seg = np.diff(P[:, :2], axis=0)
    gear = np.where(seg[:, 0] * np.cos(P[:-1, 2]) + seg[:, 1] * np.sin(P[:-1, 2]) >= 0, 1, -1)
    cuts = [0] + [i for i in range(1, n - 1) if gear[i] != gear[i - 1]] + [n - 1]
    out = [H[0]]
    for a, b in zip(cuts[:-1], cuts[1:]):
        run = H[a:b + 1]
        new = _chaikin(run, hs, gear[a], radius, rounds)
        if new is not None and all(motion(x, y) for x, y in zip(new[:-1], new[1:])):
            out.extend(new[1:])
        else:
            out.extend(run[1:])
    return np.array(out)


def _chaikin(run, hs, gear, radius, rounds):
    if len(run) < 3:
        return None
    xy = run[:, :2]
    for _ in range(rounds):
        q = 0.75 * xy[:-1] + 0.25 * xy[1:]
        r = 0.25 * xy[:-1] + 0.75 * xy[1:]
        mid = np.empty((2 * len(q), 2))
        mid[0::2], mid[1::2] = q, r
        xy = np.vstack([xy[:1], mid[1:-1], xy[-1:]])
    d = np.gradient(xy, axis=0)
    head = np.arctan2(d[:, 1], d[:, 0]) + (0.0 if gear > 0 else math.pi)
    P = np.zeros((len(xy), hs.cv.n))
    P[:, :2] = xy
    y0 = run[0, 2] / hs.rho
    head = y0 + np.concatenate([[0.0], np.cumsum(wrap_angle(np.diff(head)))]) + float(wrap_angle(head[0] - y0))
    P[:, 2] = head
    P[0, 2], P[-1, 2] = run[0, 2] / hs.rho, run[-1, 2] / hs.rho
    ds = np.hypot(*np.gradient(xy, axis=0).T)
    kappa = np.gradient(P[:, 2]) / np.maximum(ds, 1e-9) * gear
    kappa = np.clip(kappa, -1 / radius, 1 / radius)
    v = hs.cv.vehicle
    if v.model == "trailers":
        R = np.where(np.abs(kappa) > 1e-9, 1.0 / np.where(np.abs(kappa) > 1e-9, kappa, 1.0), np.inf)
        prev = P[:, 2].copy()
        for i, tr in enumerate(v.trailers):      # steady turning: sin(hitch) = d / R of the axle ahead
            ratio = np.where(np.isfinite(R), tr.hitch / np.where(np.isfinite(R), R, 1.0), 0.0)
            alpha = np.arcsin(np.clip(ratio, -0.95, 0.95))
            P[:, 3 + i] = prev - alpha
            prev = P[:, 3 + i]
            R = np.where(np.isfinite(R), np.sign(R) * np.sqrt(np.maximum(R ** 2 - tr.hitch ** 2, 1e-6)), np.inf)
    else:
        P[:, 3] = np.arctan(v.wheelbase * kappa)
    if v.model == "trailers":         # the trailers settle over about a hitch length, not at once
        sarc = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
        rel = hs.to_h(P)[:, 3:] / hs.rho
        w = max(t.hitch for t in v.trailers)
        sm = np.empty_like(rel)
        for k in range(len(sarc)):
            m = np.abs(sarc - sarc[k]) <= 0.5 * w
            sm[k] = rel[m].mean(axis=0)
        P[:, 3:3 + len(v.trailers)] = P[:, 2:3] - np.cumsum(sm, axis=1)
    Hn = hs.to_h(P)
    Hn[0], Hn[-1] = run[0], run[-1]
    Hn[:, 3:] = np.clip(Hn[:, 3:], hs.low[3:], hs.high[3:])
    return Hn


def reeds_shepp_runs(world, cv, start, goal, *, seed, time_limit, resolution, slack: float = 1.3):
    """For ``car-steer``: the holonomic path is the certified Reeds-Shepp path of the same car
    with ``slack`` x its turning radius (nhplan's own car planner), split at its cusps into runs
    whose steering angle follows the curvature; only the steering's jumps between arcs remain
    for the chained steering to smooth. Returns (HolonomicPath, runs) or (None, None)."""
    from dataclasses import replace
    from nhplan.planning.holonomic import HolonomicPath
    from nhplan.planning.pipeline import plan as plan_car
    v = cv.vehicle
    car = replace(v, model="car", min_turning_radius=slack * v.min_turning_radius)
    # a long optimisation budget, so that counted rounds (patience 100), not the clock, end the
    # car's shortcuts: the seed alone decides the path
    r = plan_car(world, car, start[:3], goal[:3], time_limit=time_limit, seed=seed,
                 resolution=max(resolution, 0.1), restarts=0, optimize_time=10.0, patience=100)
    if not r.solved:
        return None, None
    S, gear = r.samples, r.gear
    P = np.zeros((len(S), cv.n))
    P[:, :3] = S
    ds = np.hypot(*np.diff(S[:, :2], axis=0).T)
    kappa = np.where(ds > 1e-9, np.diff(S[:, 2]) / np.maximum(ds, 1e-12), 0.0) * gear[:-1]
    steer = np.arctan(v.wheelbase * np.clip(kappa, -1 / car.min_turning_radius, 1 / car.min_turning_radius))
    runs = []
    k = 0
    while k < len(S) - 1:
        j = k
        while j < len(S) - 1 and gear[j] == gear[k]:
            j += 1
        R = P[k:j + 1].copy()
        R[:-1, 3] = steer[k:j]
        R[-1, 3] = steer[j - 1]
        runs.append(R)
        k = j
    hp = HolonomicPath(np.concatenate(runs), "solved", r.metrics["time_s"]["total"], len(S), 0)
    return hp, runs


def _flat_point(cv, P):
    """The flat output (the last axle's centre, the car's rear axle without trailers) and its
    heading, for planner states ``(K, n)``."""
    poses = cv.vehicle.body_poses(cv.vehicle_states(P))
    return poses[:, -1, :2], poses[:, -1, 2]


def flat_lift(H, hs, cv, checker, start, goal, spacing: float = 0.25):
    """:func:`_flat_lift` with a few smoothing widths and two placements of the flat output's
    polyline (behind the vertices, or on them); the first whose runs are all free."""
    best = None
    for on_vertices in (False, True):
        for f in (1.0, 2.0, 0.5, 3.0):
            runs = _flat_lift(H, hs, cv, checker, start, goal, spacing, f, on_vertices)
            if runs is None:
                continue
            if best is None:
                best = runs
            else:          # run by run, the first variant that is free
                best = [b if b[1] is not None else r for b, r in zip(best, runs)]
            if all(r[1] is not None for r in best):
                break
        if best is not None and all(r[1] is not None for r in best):
            break
    if best is None:
        return None
    # a run no variant could lift keeps its holonomic vertices (subdivision copes, less neatly)
    return [R if R is not None else np.concatenate([hs.segment(hs.to_h(x)[0], hs.to_h(y)[0], 4 * spacing)[:-1]
                                                   for x, y in zip(Vr[:-1], Vr[1:])] + [Vr[-1:]])
            for Vr, R in best]


def _flat_lift(H, hs, cv, checker, start, goal, spacing, sigma_factor, on_vertices):
    """A holonomic path the vehicle can follow exactly, run by run (runs end at the cusps of the
    oriented vertices): the flat output — the last trailer's axle centre, or the car's rear axle —
    follows a smoothed version of its polyline through the vertices (Gaussian smoothing with
    exact derivative filters, padded straight along each run's end headings), and every state
    comes from that curve's jet by the chained form's closed-form inverse (the chained coordinates of a state
    are the jet of the flat output's path as a graph over its heading). Exact kinematics,
    smooth steering; returns a list of runs (planner states), or None when a run breaks a limit
    or collides (fast check)."""
    V = hs.from_h(H)
    # interior vertices as if the trailers stood straight behind the car (their own hitch angles
    # are OMPL's, arbitrary); the ends exactly
    A = V.copy()
    A[1:-1, 3:3 + len(cv.vehicle.trailers)] = A[1:-1, 2:3]
    F, th = _flat_point(cv, A)
    if on_vertices:                  # the flat output passes where the car's vertices are
        F[1:-1] = A[1:-1, :2]
    # cusps: where the flat output's motion reverses relative to its heading
    seg = np.diff(F, axis=0)
    g = np.where(seg[:, 0] * np.cos(th[:-1]) + seg[:, 1] * np.sin(th[:-1]) >= 0, 1, -1)
    cuts = [0] + [i for i in range(1, len(V) - 1) if g[i] != g[i - 1]] + [len(V) - 1]
    runs = []
    v = cv.vehicle
    sigma = sigma_factor * (0.5 * v.min_turning_radius + 0.5 * sum(t.hitch for t in v.trailers))
    for a, b in zip(cuts[:-1], cuts[1:]):
        gear = g[a]
        t0 = gear * np.array([math.cos(th[a]), math.sin(th[a])])
        t1 = gear * np.array([math.cos(th[b]), math.sin(th[b])])
        R = run_from_flat(cv, F[a:b + 1], gear, t0, t1, sigma, spacing, V[a, 2])
        if R is None:
            runs.append((V[a:b + 1], None))
            continue
        runs.append((V[a:b + 1], R if cv.valid(checker, R).all() else None))
    return runs


def run_from_flat(cv, F, gear, t0, t1, sigma, spacing, yaw0):
    """The states ``(m, n)`` of a run in one gear whose flat output follows the polyline ``F``
    smoothed by :func:`_smooth_curve` (end tangents ``t0``, ``t1``; the car's first yaw near
    ``yaw0``, for the turn count), from the curve's jet by the closed-form inverse; None when
    the curve stalls or the inverse fails."""
    n = cv.chain.n
    D = _smooth_curve(F, t0, t1, sigma, spacing, n - 2)
    if D is None or np.any(np.hypot(D[1, :, 0], D[1, :, 1]) < 1e-6):
        return None
    m = D.shape[1]
    heading = np.unwrap(np.arctan2(D[1, :, 1], D[1, :, 0])) + (0.0 if gear > 0 else math.pi)
    c, s_ = np.cos(heading), np.sin(heading)
    # Taylor coefficients of the curve in each point's own frame (heading along +x)
    fact = np.array([math.factorial(j) for j in range(n - 1)])[:, None]
    D = D[:n - 1]
    Xl = (D[..., 0] * c + D[..., 1] * s_) / fact
    Yl = (-D[..., 0] * s_ + D[..., 1] * c) / fact
    Xl[0], Yl[0] = 0.0, 0.0
    z = np.zeros((m, n))
    dx = jets.deriv(Xl)
    f = Yl
    for j in range(1, n - 1):
        f = jets.div(jets.deriv(f), dx)
        z[:, n - 1 - j] = f[0]
    with np.errstate(all="ignore"):
        try:
            Ql = cv.chain.from_chained(z)
        except NhplanError:
            return None
    if not np.all(np.isfinite(Ql)):
        return None
    # back to the world: the local frame is each point's flat heading
    ch = cv.chain
    Q = Ql.copy()
    Q[:, 0] = D[0, :, 0] + c * Ql[:, 0] - s_ * Ql[:, 1]
    Q[:, 1] = D[0, :, 1] + s_ * Ql[:, 0] + c * Ql[:, 1]
    Q[:, ch.angle_columns] = Ql[:, ch.angle_columns] + heading[:, None]
    R = cv.from_chain(Q)
    off = 2 * np.pi * np.round((yaw0 - R[0, 2]) / (2 * np.pi))
    R[:, 2:2 + 1 + len(cv.vehicle.trailers)] += off
    return R


def _smooth_curve(F, t0, t1, sigma, spacing, orders: int):
    """The polyline ``F`` resampled every ``spacing`` m, padded with straight runs along the end
    tangents, and smoothed with a Gaussian of width ``sigma`` (m); its ends are then restored
    exactly by a linear shift. Returns the derivatives ``(orders + 1, m, 2)`` of the smooth curve
    with respect to the resampled arc length (exact: derivative-of-Gaussian filters), or None."""
    seg = np.hypot(*np.diff(F, axis=0).T)
    u = np.r_[0.0, np.cumsum(seg)]
    if u[-1] < 1e-6:
        return None
    m = max(3, int(math.ceil(u[-1] / spacing)) + 1)
    uu = np.linspace(0.0, u[-1], m)
    P = np.stack([np.interp(uu, u, F[:, 0]), np.interp(uu, u, F[:, 1])], -1)
    h = uu[1] - uu[0]
    pad = int(math.ceil(4 * sigma / h))
    pre = P[0] - t0[None, :] * h * np.arange(pad, 0, -1)[:, None]
    post = P[-1] + t1[None, :] * h * np.arange(1, pad + 1)[:, None]
    Q = np.vstack([pre, P, post])
    x = np.arange(-pad, pad + 1) * h
    gk = np.exp(-0.5 * (x / sigma) ** 2)
    gk /= gk.sum()
    # derivatives of the Gaussian: G^(j)(x) = (-1/sigma)^j He_j(x/sigma) G(x), He the probabilists' Hermite
    from numpy.polynomial import hermite_e as He
    D = np.empty((orders + 1, m, 2))
    for jd in range(orders + 1):
        c = np.zeros(jd + 1)
        c[jd] = 1.0
        kern = (-1.0 / sigma) ** jd * He.hermeval(x / sigma, c) * gk
        for ax in range(2):
            D[jd, :, ax] = np.convolve(Q[:, ax], kern, mode="same")[pad:pad + m]
    w = (uu / uu[-1])[:, None]
    c0, c1 = P[0] - D[0, 0], P[-1] - D[0, -1]
    D[0] += (1 - w) * c0 + w * c1
    if orders >= 1:
        D[1] += (c1 - c0)[None, :] / uu[-1]
    return D


def lift(H, hs, cv, checker, start, goal, step, spacing: float = 0.25, slack: float = 1.15, tries: int = 6):
    """A nearly feasible holonomic path, as runs of one gear: the car follows Dubins curves in
    the gear of each holonomic motion (or, where those collide, Reeds-Shepp curves), radius
    ``slack`` x its turning radius, between the holonomic vertices, the steering angle is
    that of the curve's curvature, and the trailers' yaws are integrated along each run — forward
    runs from their start (stable), reverse runs backwards from their end (the stable direction:
    from the goal, or with the trailers straight behind the car at a reverse-to-forward cusp).
    Consecutive runs meet at the cusps, where the steering angle (and, for trailers after a forward
    run, the hitch angles) may differ: the planner bridges them there. Vertex pairs whose curve is
    not free (fast check) keep their straight motion as a run of their own.

    Returns a list of planner-state arrays, or None when the lifted runs are not free."""
    from nhplan.steering import Dubins, ReedsShepp
    v = cv.vehicle
    r = slack * v.min_turning_radius
    if v.trailers:        # wide enough that in steady turning no hitch angle exceeds 35 degrees
        R = 0.0
        for t in reversed(v.trailers):
            R = math.hypot(max(R, t.hitch / math.sin(math.radians(35))), t.hitch)
        r = max(r, R)
    rs, du = ReedsShepp(r), Dubins(r)
    V = hs.from_h(H)
    # per vertex pair: 0 a Dubins curve in the pair's gear (no cusp), 1 Reeds-Shepp, 2 straight
    level = np.zeros(len(V) - 1, dtype=int)
    for _ in range(3 * tries):
        P, owner, gear = [V[:1]], [], []
        for k, (a, b) in enumerate(zip(V[:-1], V[1:])):
            if level[k] >= 2:
                Sk = hs.segment(hs.to_h(a)[0], hs.to_h(b)[0], spacing)
                gk = np.zeros(len(Sk) - 1, dtype=int)          # not lifted: left as it is
            else:
                rp = rs.path(a[:3], b[:3])
                S, g, _ = rp.sample(spacing)
                if level[k] == 0:
                    # a Dubins curve in the motion's gear unless a cusp of the Reeds-Shepp curve
                    # is cheaper than the Dubins loop (a cusp priced at twice the vehicle's reach)
                    fwd = math.cos(math.atan2(b[1] - a[1], b[0] - a[0]) - a[2]) >= 0
                    fl = np.array([0.0, 0.0, 0.0 if fwd else math.pi])
                    dp = du.path(a[:3] + fl, b[:3] + fl)
                    if dp.length <= rp.length + 2 * cv.reach * rp.cusps:
                        S, g, _ = dp.sample(spacing)
                        S = S - fl
                        g = np.asarray(g) * (1 if fwd else -1)
                # the other angles interpolated between the vertices' until they are filled in
                ha, hb = hs.to_h(a)[0], hs.to_h(b)[0]
                u = np.linspace(0.0, 1.0, len(S))[:, None]
                Sk = hs.from_h(ha[None, :] + u * (hb - ha)[None, :])
                Sk[:, :2] = S[:, :2]
                yaw = a[2] + np.concatenate([[0.0], np.cumsum(wrap_angle(np.diff(S[:, 2])))])
                if len(v.trailers):
                    Sk[:, 3:3 + len(v.trailers)] += (yaw - Sk[:, 2])[:, None]   # same hitch angles
                Sk[:, 2] = yaw
                gk = np.asarray(g[:-1], dtype=int)
            P.append(Sk[1:])
            owner += [k] * (len(Sk) - 1)
            gear.append(gk)
        P = np.concatenate(P)
        P[:, 2] = np.unwrap(P[:, 2])
        gear = np.concatenate(gear)
        owner = np.array(owner)
        runs = _fill_runs(P, gear, cv, np.asarray(start), np.asarray(goal))
        bad = set()
        for (a, b), R in runs:
            ok = cv.valid(checker, R)
            if not ok.all():
                bad.update(owner[a + np.nonzero(~ok)[0].clip(0, b - a - 1)].tolist())
        if not bad:
            return [R for _, R in runs]
        bad = np.array(sorted(bad))
        if np.all(level[bad] >= 2):
            return None
        level[bad] += 1
    return None


def _fill_runs(P, gear, cv, start, goal):
    """Split ``P`` at every gear change into runs ``((a, b), states)`` and give each run its
    steering and trailer angles (see :func:`lift`). ``gear[k]`` is the gear from sample k to
    k + 1; 0: a motion kept straight, whose angles stay interpolated."""
    v = cv.vehicle
    N = len(v.trailers)
    sc = cv.steer_column
    d = np.diff(P[:, :2], axis=0)
    ds = np.hypot(d[:, 0], d[:, 1])
    kappa = np.where(ds > 1e-9, np.diff(P[:, 2]) / np.maximum(ds, 1e-12), 0.0) * np.where(gear < 0, -1, 1)
    steer = np.arctan(v.wheelbase * kappa)
    bounds = []
    k = 0
    while k < len(gear):
        j = k
        while j < len(gear) and gear[j] == gear[k]:
            j += 1
        bounds.append((k, j, int(gear[k])))
        k = j
    runs = []
    for a, b, g in bounds:
        R = P[a:b + 1].copy()
        if g != 0:
            R[:-1, sc] = steer[a:b]
            R[-1, sc] = steer[b - 1]
        runs.append([(a, b), R, g])
    # the ends keep the start's and goal's poses; their steering (and the trailers' angles where a
    # run's integration does not start or end there) may differ: the planner bridges them
    if N:
        # consistency first: every run continues from where the one before ended (forward runs
        # are stable that way; a reverse run is too when short, and a jack-knife shows up as a
        # hitch-limit violation, which sends its vertex pair to the next fallback); only a final
        # reverse run is integrated backwards from the goal, so that the trailers reach it exactly
        for r, ((a, b), R, g) in enumerate(runs):
            last_reverse = g < 0 and r == len(runs) - 1
            if g == 0 or last_reverse:
                continue
            R[0, 3:3 + N] = start[3:3 + N] if r == 0 else runs[r - 1][1][-1, 3:3 + N]
            _integrate_trailers(R, 0, len(R) - 1, g, v, backwards=False)
        (a, b), R, g = runs[-1]
        if g < 0:
            R[-1, 3:3 + N] = goal[3:3 + N]
            _integrate_trailers(R, 0, len(R) - 1, g, v, backwards=True)
    return [((a, b), R) for (a, b), R, g in runs]


def _integrate_trailers(P, a, b, gear, v, backwards):
    """Trailer yaws along samples a .. b of the car's path (RK4 in the car's arc length)."""
    N = len(v.trailers)
    hitch = np.array([t.hitch for t in v.trailers])

    def f(th0, th, sgn):
        out = np.empty(N)
        prev, vel = th0, sgn
        for i in range(N):
            out[i] = math.sin(prev - th[i]) * vel / hitch[i]
            vel *= math.cos(prev - th[i])
            prev = th[i]
        return out
    idx = range(b, a, -1) if backwards else range(a, b)
    for k in idx:
        k2 = k - 1 if backwards else k + 1
        ds = math.hypot(P[k2, 0] - P[k, 0], P[k2, 1] - P[k, 1])
        sgn = gear * (-1 if backwards else 1)      # the car's direction of travel along this step
        n_sub = max(1, int(math.ceil(ds / 0.05)))
        h = ds / n_sub
        th = P[k, 3:3 + N].copy()
        for j in range(n_sub):
            t0 = P[k, 2] + (P[k2, 2] - P[k, 2]) * j / n_sub
            t1 = P[k, 2] + (P[k2, 2] - P[k, 2]) * (j + 0.5) / n_sub
            t2 = P[k, 2] + (P[k2, 2] - P[k, 2]) * (j + 1) / n_sub
            k1 = f(t0, th, sgn)
            k2_ = f(t1, th + 0.5 * h * k1, sgn)
            k3 = f(t1, th + 0.5 * h * k2_, sgn)
            k4 = f(t2, th + h * k3, sgn)
            th = th + h / 6 * (k1 + 2 * k2_ + 2 * k3 + k4)
        P[k2, 3:3 + N] = th


def _interpolator(H):
    c = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(H, axis=0), axis=1))]
    L = c[-1] if c[-1] > 0 else 1.0

    def at(u):
        t = min(max(u, 0.0), 1.0) * L
        return np.array([np.interp(t, c, H[:, k]) for k in range(H.shape[1])])
    return at


def approximate(H, hs, steering, checker, *, step, max_depth=14, max_steers=6000, deadline=math.inf):
    """Subdivision (:func:`nhplan.planning.subdivide.subdivide`) of the holonomic polyline ``H``
    (h coordinates) with chained local paths."""
    from nhplan.planning.subdivide import subdivide
    at = _interpolator(H)
    return subdivide(lambda u: hs.from_h(at(u))[0],
                     lambda a, b: steering.first_valid(a, b, checker, step),
                     hs.from_h(H[0])[0], hs.from_h(H[-1])[0], max_depth=max_depth, max_steers=max_steers,
                     deadline=deadline, limits="obstacles or limits")


def approximate_runs(runs, start, goal, hs, steering, checker, *, step, max_depth=14, deadline=math.inf):
    """:func:`approximate` run by run, so that no local path crosses a cusp.

    Where a run does not start as the one before ended: if only the steering angle differs (at a
    cusp) the wheels turn in place, one exact piece; if the trailers' angles differ too, the first
    ``bridge`` metres of the run are replaced by one local path from where the vehicle is to the
    run's state there, which corrects the angles while driving. The goal is reached the same way
    when the last run does not end on it exactly."""
    from nhplan.planning.subdivide import Approximation
    v = hs.cv.vehicle
    sc = hs.cv.steer_column
    bridge = 1.5 * sum(t.hitch for t in v.trailers) if v.trailers else 2.0 * v.wheelbase
    g = np.asarray(goal, dtype=float).copy()
    cols = [2] + list(range(3, 3 + len(v.trailers)))
    g[cols] += 2 * np.pi * np.round((runs[-1][-1, 2] - g[2]) / (2 * np.pi))   # the path's turn count

    def cut(R, from_end=False):
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(R[:, :2], axis=0).T))]
        L = min(bridge, 0.5 * s[-1])
        return int(np.searchsorted(s, s[-1] - L)) if from_end else int(np.searchsorted(s, L))

    seq = []
    prev = np.asarray(start, dtype=float)
    for r, R in enumerate(runs):
        R = R.copy()
        if abs(R[0, sc] - prev[sc]) > 1e-12:
            turned = prev.copy()
            turned[sc] = R[0, sc]
            seq.append(np.array([prev, turned]))
            prev = turned
        if np.abs(R[0] - prev).max() > 1e-9:
            k = max(1, cut(R))
            seq.append(np.array([prev, R[k]]))
            R = R[k:]
            prev = R[0]
        R[0] = prev
        if r == len(runs) - 1 and np.abs(R[-1] - g).max() > 1e-9:
            k = min(len(R) - 2, cut(R, from_end=True))
            if k > 0:
                seq.append(R[:k + 1])
            seq.append(np.array([R[k], g]))
        else:
            seq.append(R)
        prev = seq[-1][-1]
    out = Approximation()
    for R in seq:
        if len(R) < 2 or np.abs(R[-1] - R[0]).max() < 1e-12:
            continue
        ap = approximate(hs.to_h(R), hs, steering, checker, step=step, max_depth=max_depth, deadline=deadline)
        out.depth = max(out.depth, ap.depth)
        out.steers += ap.steers
        if not ap.ok:
            ap.steers, ap.depth = out.steers, out.depth
            return ap
        out.pieces += ap.pieces
    out.ok = True
    return out


# ---------------------------------------------------------------------------- the path
class PieceChain:
    """The planned local paths in order (what ``PlanResult.chain`` holds for these vehicles)."""

    def __init__(self, pieces):
        self.pieces = list(pieces)

    def __len__(self):
        return len(self.pieces)

    @property
    def length(self) -> float:
        return float(sum(p.length for p in self.pieces))

    @property
    def cusps(self) -> int:
        moving = [p for p in self.pieces if p.length > 1e-9]      # in-place pieces have no gear
        c = sum(p.cusps for p in moving)
        c += sum(1 for a, b in zip(moving[:-1], moving[1:]) if a.last_gear() != b.first_gear())
        return int(c)

    def cost(self, cusp_cost: float) -> float:
        return self.length + cusp_cost * self.cusps

    def segments(self) -> list:
        return [p.segments() for p in self.pieces]

    def words(self) -> str:
        return " ".join(p.variant for p in self.pieces)


def shortcut_vertices(chain: PieceChain, steering, checker, *, step, cusp_cost, seed, rounds=60,
                      patience=20, deadline=math.inf):
    """Random shortcuts between the path's vertices (piece ends), kept when they are valid and
    lower length + cusp_cost x cusps. Deterministic for a seed (numpy's generator)."""
    rng = np.random.default_rng(seed)
    pieces = list(chain.pieces)
    fails = attempts = accepted = 0
    cur = PieceChain(pieces).cost(cusp_cost)
    tried = set()
    while attempts < rounds and fails < patience and time.perf_counter() < deadline and len(pieces) > 1:
        attempts += 1
        pairs = [(i, j) for i in range(len(pieces)) for j in range(i + 2, len(pieces) + 1)
                 if (id(pieces[i]), id(pieces[j - 1])) not in tried]
        if not pairs:
            break
        i, j = pairs[int(rng.integers(len(pairs)))]
        tried.add((id(pieces[i]), id(pieces[j - 1])))
        a, b = pieces[i].q0, pieces[j - 1].q1
        best = None
        for p in steering.candidates(a, b):
            trial = pieces[:i] + [p] + pieces[j:]
            c = PieceChain(trial).cost(cusp_cost)
            if c < cur - 1e-9 and steering.cv.valid(checker, p.sample(step)[0]).all():
                best = (trial, c)
                break
        if best is None:
            fails += 1
            continue
        pieces, cur = best
        accepted += 1
        fails = 0
    return PieceChain(pieces), {"attempts": attempts, "accepted": accepted}


# ---------------------------------------------------------------------------- certificate
@dataclass
class ChainedCertificate:
    ok: bool
    problems: list
    samples: np.ndarray | None = None
    gear: np.ndarray | None = None
    s: np.ndarray | None = None
    t: np.ndarray | None = None
    inputs: np.ndarray | None = None
    min_clearance: float = 0.0
    end_error: float = 0.0
    max_lateral: float = 0.0
    max_steer: float = 0.0
    max_hitch: float = 0.0
    continuous: bool | None = None
    refined: int = 0


def integrate_chain(chain: PieceChain, cv: ChainedVehicle, start, step: float):
    """The true kinematics integrated from ``start`` with every piece's inputs in turn.

    Returns the solution as segments ``[(t0, t1, state coefficients, input (a, b, coef))]``
    (chain layout, world frame, absolute times), and the dense sample times and states (planner
    layout)."""
    from nhplan.steering.chained import _picard
    q = cv.to_chain(start)
    segs = []
    off = 0.0
    for piece in chain.pieces:
        for a, b, coef in piece.path.input_pieces():
            sol, q = _picard(cv.chain.rhs, q, a, b, coef)
            for qa, qb, cc in sol:
                segs.append((qa + off, qb + off, cc, (a + off, b + off, coef)))
        off += piece.duration
    T, P = [], []
    for k, (qa, qb, cc, _) in enumerate(segs):
        tt = np.linspace(qa, qb, 17)
        Pk = cv.from_chain(_eval(cc, qa, qb, tt))
        K = int(min(4000, math.ceil(1.3 * cv.motion_bound(Pk).sum() / step))) + 2
        tt = np.linspace(qa, qb, K)
        Pk = cv.from_chain(_eval(cc, qa, qb, tt))
        if k:
            tt, Pk = tt[1:], Pk[1:]
        T.append(tt)
        P.append(Pk)
    return segs, np.concatenate(T), np.concatenate(P)


def _eval(cc, a, b, t):
    from numpy.polynomial import chebyshev as C
    x = np.clip(2 * (np.asarray(t) - a) / (b - a) - 1, -1, 1)
    return C.chebval(x, cc).T                     # every state at once: (K, n)


def _inputs_at(segs, t):
    """Vehicle inputs ``(K, 2)`` at times ``t`` (from the input interpolants; at a joint of two
    segments, the later one's)."""
    from numpy.polynomial import chebyshev as C
    out = np.zeros((len(t), 2))
    for qa, qb, _, (a, b, coef) in segs:
        m = (t >= qa) & (t <= qb)
        x = np.clip(2 * (t[m] - a) / (b - a) - 1, -1, 1)
        out[m] = C.chebval(x, coef).T
    return out


def _state_at(segs, cv, t):
    for qa, qb, cc, _ in segs:
        if qa <= t <= qb:
            return cv.from_chain(_eval(cc, qa, qb, np.array([t])))[0]
    return None


def certify_chained(chain: PieceChain, cv: ChainedVehicle, checker, start, goal, *, step: float = 0.05,
                    tol: float = 1e-6, levels: int = 4) -> ChainedCertificate:
    """Certify a chain of sinusoidal pieces from the true kinematics (see the module docstring)."""
    problems = []
    segs, T, P = integrate_chain(chain, cv, start, step)
    U = _inputs_at(segs, 0.5 * (T[1:] + T[:-1]))
    gear_i = np.where(U[:, 0] >= 0, 1, -1)
    # standing still (wheels turning in place) keeps the gear it had: no cusp there
    still = np.abs(U[:, 0]) < 1e-12
    for k in np.nonzero(still)[0]:
        gear_i[k] = gear_i[k - 1] if k else gear_i[min(k + 1, len(gear_i) - 1)]
    gear = np.r_[gear_i, gear_i[-1]]
    cert = ChainedCertificate(False, problems)
    # ends
    e = P[-1] - np.asarray(goal, dtype=float)
    ang = [i for i in range(2, cv.n)]
    e[ang] = np.remainder(e[ang] + np.pi, 2 * np.pi) - np.pi
    cert.end_error = float(np.abs(e).max())
    if not cert.end_error <= tol:
        problems.append(f"the integrated path ends {cert.end_error:.2e} from the goal (tolerance {tol:g})")
    if np.abs(P[0] - cv.complete(start)).max() > 1e-12:
        problems.append("the path does not start at the start")
    # every sample, exactly
    V = cv.vehicle_states(P)
    ok = checker.exact_valid(V)
    if not ok.all():
        k = int(np.argmin(ok))
        problems.append(f"sample {k} at x={P[k, 0]:.2f}, y={P[k, 1]:.2f} collides or breaks a hitch limit: "
                        f"{checker.describe_collision(V[k])}")
    st_ok = cv.within_steer(P)
    cert.max_steer = float(np.abs(P[:, cv.steer_column]).max())
    if not st_ok.all():
        problems.append(f"steering angle {math.degrees(cert.max_steer):.1f} deg beyond the limit "
                        f"{math.degrees(cv.max_steer):.1f} deg")
    hitch = cv.vehicle.hitch_angles(V)
    cert.max_hitch = float(np.abs(hitch).max()) if hitch.size else 0.0
    # rolling without slipping: every axle's chord lies within half the heading change of its mean heading
    poses = cv.vehicle.body_poses(V)
    d = np.diff(poses, axis=0)
    mean = poses[:-1, :, 2] + 0.5 * d[..., 2]
    lateral = np.abs(-d[..., 0] * np.sin(mean) + d[..., 1] * np.cos(mean))
    chord = np.hypot(d[..., 0], d[..., 1])
    allowed = chord * (np.abs(d[..., 2]) + 1e-4) + 1e-8      # the heading may wander inside an interval
    # through a cusp inside an interval the chord need not follow the heading
    turn = np.r_[False, gear_i[1:] != gear_i[:-1]] | np.r_[gear_i[1:] != gear_i[:-1], False]
    allowed[turn] = np.inf
    cert.max_lateral = float(lateral.max()) if lateral.size else 0.0
    if np.any(lateral > allowed):
        k = int(np.argmax((lateral - allowed).max(axis=1)))
        problems.append(f"sideways motion {lateral[k].max():.2e} m between samples {k} and {k + 1} (slip)")
    along = d[:, 0, 0] * np.cos(mean[:, 0]) + d[:, 0, 1] * np.sin(mean[:, 0])
    wrong = (np.sign(along) != gear_i) & (np.abs(along) > 1e-7)
    if np.any(wrong):
        problems.append(f"the car moves against its gear between samples {int(np.argmax(wrong))} and the next")
    # between samples: clearances against the farthest motion of any footprint point
    if ok.all():
        cont, refined, cmin = _continuous(segs, cv, checker, T, P, levels)
        cert.continuous, cert.refined, cert.min_clearance = cont, refined, cmin
        if not cont:
            problems.append("the motion between two samples could not be shown free (clearance below the "
                            "motion bound after refinement)")
    cert.ok = not problems
    cert.samples, cert.gear, cert.t = P, gear, T
    cert.inputs = _inputs_at(segs, T)          # at the samples (at a joint: the input leaving it)
    cert.s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))]
    return cert


def _continuous(segs, cv, checker, T, P, levels):
    V = cv.vehicle_states(P)
    c = np.maximum(checker.clearance_lb(V), 0.0)
    delta = cv.motion_bound(P)
    bad = np.nonzero(c[:-1] + c[1:] <= delta)[0]
    exact = {}

    def exact_c(k, state):
        if k not in exact:
            exact[k] = float(checker.clearance(cv.vehicle_states(state[None]))[0])
        return exact[k]
    refined = 0
    for k in bad:
        ca, cb = exact_c(("s", k), P[k]), exact_c(("s", k + 1), P[k + 1])
        if ca + cb > delta[k]:
            continue
        # refine the interval: states in between from the integrated solution
        ok = False
        for lev in range(1, levels + 1):
            tt = np.linspace(T[k], T[k + 1], 2 ** lev + 1)
            Q = np.array([_state_at(segs, cv, t) for t in tt])
            cs = np.array([float(checker.clearance(cv.vehicle_states(q[None]))[0]) for q in Q])
            dd = cv.motion_bound(Q)
            refined += 1
            if np.all(cs[:-1] + cs[1:] > dd):
                ok = True
                break
        if not ok:
            return False, refined, float(c.min())
    # the smallest clearance, exactly, among the samples the lower bound puts lowest
    low = np.argsort(c)[:20]
    cmin = min([exact_c(("s", int(k)), P[k]) for k in low] + list(exact.values()))
    return True, refined, cmin


# ---------------------------------------------------------------------------- the planner
def plan_chained(world, vehicle, start, goal, *, planner="auto", time_limit=5.0, seed=0, resolution=0.05,
                 margin=None, optimize=True, cusp_cost=1.0, optimize_time=1.5, restarts=2, max_depth=14,
                 checker=None, query=""):
    """Plan a certified path for a ``car-steer`` or ``trailers`` vehicle (see the module
    docstring); the arguments are those of :func:`nhplan.planning.plan`."""
    from nhplan.collision import warm_up
    from nhplan.export import path_metrics
    from nhplan.planning.pipeline import ends_and_margin
    from nhplan.result import PlanResult, PlanStatus
    warm = warm_up()
    t_start = time.perf_counter()
    # the arguments were checked by planning.plan (check_arguments)
    planner = "rrtconnect" if planner in (None, "auto") else planner
    _ompl.check_planner(planner, "real")
    cv = ChainedVehicle(vehicle)
    start, goal = cv.complete(start), cv.complete(goal)
    start[2] = math.remainder(start[2], 2 * math.pi)
    goal[2] = start[2] + float(wrap_angle(goal[2] - start[2]))
    for P in (start, goal):             # trailer yaws continuous with the car's
        for i in range(len(vehicle.trailers)):
            P[3 + i] = P[2 + i] + float(wrap_angle(P[3 + i] - P[2 + i]))
    steer = ChainedSteering(cv)
    times = {"global": 0.0, "approximate": 0.0, "optimize": 0.0, "certify": 0.0, "total": 0.0}
    stats = {"planner": planner, "seed": int(seed), "steering": steer.name, "locally_controllable": True,
             "resolution": resolution, "method": "decomposition", "warm_up_s": warm,
             "chained_form": type(cv.chain).__name__ + (f"(N={cv.chain.N}, steer)" if vehicle.model == "trailers"
                                                       else "")}
    base = dict(vehicle=vehicle, world=world, start=start, goal=goal, query=query, stats=stats,
                state_names=cv.names)

    def finish(status, message="", **kw):
        times["total"] = time.perf_counter() - t_start
        metrics = kw.pop("metrics", {})
        metrics["time_s"] = times
        return PlanResult(status, message=message, metrics=metrics, **base, **kw)

    def steering_limit(which):
        q = start if which == "start" else goal
        return None if cv.within_steer(q) else f"steering angle beyond +-{math.degrees(cv.max_steer):.1f} deg"
    cc, m, refusal = ends_and_margin(world, vehicle, cv.vehicle_states(start), cv.vehicle_states(goal), checker,
                                     margin, stats, limits=steering_limit)
    if refusal is not None:
        return finish(*refusal)
    hs = HolonomicSpace(cv, world.bounds)
    for which, q in (("start", start), ("goal", goal)):
        h = hs.to_h(q)[0]
        if np.any(h[3:] < hs.low[3:] - 1e-12) or np.any(h[3:] > hs.high[3:] + 1e-12):
            return finish(PlanStatus.INVALID_START if which == "start" else PlanStatus.INVALID_GOAL,
                          f"the {which}'s hitch or steering angle is beyond 80 % of its limit, where the "
                          f"planner keeps its holonomic path")
    deadline = t_start + time_limit
    best = first = failure = None
    tries = []
    extra = 4                  # holonomic paths tried beyond --restarts while none has succeeded
    for k in range(restarts + 1 + extra):
        left = deadline - time.perf_counter()
        if k > restarts and best is not None:
            break
        if k and left < 0.3:
            stats["restarts_skipped"] = max(0, restarts - k + 1)
            break
        t0 = time.perf_counter()
        hp, H = None, None
        if vehicle.model == "car-steer":
            hp, H = reeds_shepp_runs(world, cv, start, goal, seed=seed + k, time_limit=max(left, 0.1),
                                     resolution=resolution)
        if hp is None or hp.states is None:
            hp, H = holonomic_path(cv, hs, cc, start, goal, margin=m, planner=planner,
                                   time_limit=max(deadline - time.perf_counter(), 0.1), seed=seed + k,
                                   step=cc.field.h, variant=k if best is None else 0)
        times["global"] += time.perf_counter() - t0
        if hp.states is None:
            failure = failure or (PlanStatus.TIMEOUT if hp.status == "timeout" else PlanStatus.NO_PATH,
                                  f"no holonomic path: {hp.message}", None)
            continue
        t0 = time.perf_counter()
        # an attempt whose subdivision gets stuck leaves time for another holonomic path
        share = 0.35 if best is None and k < restarts + extra else 1.0
        ap = approximate_runs(H, start, goal, hs, steer, cc, step=resolution, max_depth=max_depth,
                              deadline=t0 + max(share * (deadline - t0), 1.0))
        times["approximate"] += time.perf_counter() - t0
        if first is None:
            stats["holonomic_vertices"] = [hp.raw_vertices, len(hp.states)]
            stats["ompl_iterations"] = hp.iterations
            stats["depth"] = ap.depth
            stats["steering_calls"] = ap.steers
        if not ap.ok:
            if failure is None:
                stats["stuck"] = None if ap.stuck is None else [float(v) for v in ap.stuck]
                failure = (PlanStatus.TIMEOUT if ap.timeout else PlanStatus.NO_PATH, ap.message, hp.states)
            continue
        ch = PieceChain(ap.pieces)
        is_first = first is None
        if is_first:
            stats["cusps_before"] = ch.cusps
            stats["length_before"] = ch.length
            stats["pieces_before"] = len(ch)
            t0 = time.perf_counter()
            first = certify_chained(ch, cv, cc, start, goal, step=resolution)
            times["certify"] += time.perf_counter() - t0
            times["first_path"] = time.perf_counter() - t_start
            if first.ok:
                best = (ch, first, hp.states)
        if optimize:
            t0 = time.perf_counter()
            # counted rounds decide (so that a seed gives one path); the time cap is a safety net
            budget = 4 * optimize_time if is_first else min(optimize_time, max(0.1, deadline - time.perf_counter()))
            ch, info = shortcut_vertices(ch, steer, cc, step=resolution, cusp_cost=cusp_cost, seed=seed + k,
                                         deadline=t0 + budget)
            times["optimize"] += time.perf_counter() - t0
            if is_first:
                stats["optimization"] = info
        c = ch.cost(cusp_cost)
        tries.append(round(c, 3))
        if best is None or c < best[0].cost(cusp_cost) - 1e-9:
            t0 = time.perf_counter()
            ck = certify_chained(ch, cv, cc, start, goal, step=resolution)
            times["certify"] += time.perf_counter() - t0
            if ck.ok:
                best = (ch, ck, hp.states)
            elif is_first and best is None:
                stats["first_rejected"] = list(ck.problems)
    stats["restart_costs"] = tries
    stats["attempts"] = k + 1
    if best is None:
        if first is None and failure is not None:
            status, message, holo = failure
            return finish(status, message, holonomic=holo)
        why = stats.get("first_rejected", first.problems if first is not None else [])
        return finish(PlanStatus.NO_PATH, "the path failed certification: " + "; ".join(why))
    ch, cert, holo = best
    stats["certificate"] = {"ok": cert.ok, "end_error": cert.end_error, "max_lateral": cert.max_lateral,
                            "continuous": cert.continuous, "refined": cert.refined,
                            "max_steer_deg": math.degrees(cert.max_steer),
                            "max_hitch_deg": math.degrees(cert.max_hitch), "problems": list(cert.problems)}
    metrics = path_metrics(cert.samples, cert.gear, cert.s)
    metrics["min_clearance"] = cert.min_clearance
    metrics["pieces"] = len(ch)
    metrics["duration"] = float(cert.t[-1])
    metrics["max_hitch_deg"] = math.degrees(cert.max_hitch)
    metrics["max_steer_deg"] = math.degrees(cert.max_steer)
    return finish(PlanStatus.SOLVED, "", samples=cert.samples, gear=cert.gear, s=cert.s, chain=ch,
                  holonomic=holo, metrics=metrics, times=cert.t, inputs=cert.inputs)
