"""The lift: from a holonomic path to a path the vehicle can almost follow (the one stage that
differs from vehicle to vehicle; Laumond et al. 1994 leave it to the steering, which works but
leaves subdivision deep and the path full of manoeuvres).

* **car** (:func:`orient_polyline`): OMPL's SE(2) vertices carry random headings; each interior
  vertex takes the heading of its direction of travel (or the opposite) where both motions at it
  stay free, so subdivision mostly produces forward motion.
* **trailers** (:func:`lift_articulated`): vertex headings by dynamic programming over free
  motions (:func:`_orient`: least turning, a price per cusp, straight stubs at cusps and a
  straight approach to a goal that is backed into); then every run between cusps is made
  kinematically exact through the flat output (:func:`flat_lift`: the last trailer's axle, or the
  car's rear axle, follows a smoothed polyline whose jet gives every state by the chained form's
  closed-form inverse). Where that fails, Reeds-Shepp/Dubins curves with the trailers integrated
  (:func:`curve_lift`), or rounded corners (:func:`_smooth`).
* **car-steer** (:func:`reeds_shepp_runs`): the certified path of the same car as a Reeds-Shepp
  car, its steering angle following the curvature (the planner makes that path; the
  flat-output lift is the fallback).

A lift returns *runs*: arrays of configurations, one per gear, which subdivision approximates in
turn (:func:`nhplan.planning.subdivide.approximate`) and bridges where one run does not start
where the one before ended.
"""

from __future__ import annotations

import math

import numpy as np

from nhplan.errors import NhplanError
from nhplan.geometry import wrap_angle
from nhplan.steering import jets

#: the car's vertex spacing (m) when orienting: long motions get intermediate vertices
CAR_VERTEX_GAP = 3.0
#: the articulated vehicles' vertex spacing (m): their heading assignment prices whole motions,
#: so fewer, longer ones
ARTICULATED_VERTEX_GAP = 4.0
#: spacing (m) at which the lifted runs are sampled
SPACING = 0.25


def orient_polyline(S: np.ndarray, check, max_gap: float = CAR_VERTEX_GAP) -> np.ndarray:
    """Turn the path's headings towards its direction of travel where the motions stay free.

    OMPL's SE(2) vertices carry random headings; a car approximating them drives
    sideways and backwards. Long segments get intermediate vertices every
    ``max_gap`` m; each interior vertex then takes the heading of its travel
    direction (or the opposite, reversing) when both motions at the vertex stay
    valid, else keeps its own. Subdivision then mostly produces forward motion.
    Yaws come out unwrapped along the shorter arcs (what SE(2) interpolation does).
    """
    pts = [np.asarray(S[0], dtype=float)]
    for a, b in zip(S[:-1], S[1:]):
        d = math.hypot(b[0] - a[0], b[1] - a[1])
        k = int(d // max_gap)
        dth = float(wrap_angle(b[2] - a[2]))
        for i in range(1, k + 1):
            t = i / (k + 1)
            pts.append(np.array([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * dth]))
        pts.append(np.asarray(b, dtype=float))
    P = np.array(pts)
    for i in range(1, len(P) - 1):
        d = P[i + 1, :2] - P[i - 1, :2]
        if np.hypot(*d) < 1e-9:
            continue
        heading = math.atan2(d[1], d[0])
        for cand in (heading, heading + math.pi):
            q = np.array([P[i, 0], P[i, 1], cand])
            if check(P[i - 1], q) and check(q, P[i + 1]):
                P[i] = q
                break
    P[:, 2] = np.concatenate([[P[0, 2]], P[0, 2] + np.cumsum(wrap_angle(np.diff(P[:, 2])))])
    return P


def lift(space, H, checker, start, goal, motion, variant: int = 0) -> list:
    """The runs (configurations) to approximate, from the holonomic path ``H`` (OMPL
    coordinates of ``space``); ``motion(a, b)`` is the holonomic motion check. ``variant``
    varies the articulated lift between attempts (see :func:`lift_articulated`)."""
    if space.kind == "se2":
        return [orient_polyline(H, motion)]
    return lift_articulated(H, space, checker, start, goal, motion, variant)


def lift_articulated(H, hs, checker, start, goal, motion, variant: int = 0) -> list:
    """:func:`_approaches` (even variants), :func:`_orient` (cusps priced pi/2, or pi/4 for
    variants 2 and 3 mod 4), then :func:`flat_lift`, else :func:`curve_lift`, else
    :func:`_smooth`: attempts after a failed one vary the lift (without the goal's approach
    stubs, cheaper cusps)."""
    if variant % 2 == 0:
        H = _approaches(H, hs, motion)
    H = _orient(H, hs, motion, cusp_cost=math.pi / 2 if variant % 4 < 2 else math.pi / 4)
    runs = flat_lift(H, hs, checker, start, goal)
    if runs is None:
        runs = curve_lift(H, hs, checker, start, goal)
    if runs is None:
        runs = [hs.from_h(_smooth(H, hs, motion, hs.vehicle.min_turning_radius))]
    return runs


def _approaches(H, hs, motion):
    """Leave the start and reach the goal straight along their headings for about the vehicle's
    length (forwards or backwards, whichever is free and nearer the rest of the path), so that
    the trailers and the steering settle there; shorter when the full length is not free."""
    L0 = 2.0 * hs.reach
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


def _orient(H, hs, motion, max_gap: float = ARTICULATED_VERTEX_GAP, cusp_cost: float | None = None):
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
    return _cusp_stubs(Q, hs, motion)


def _cusp_stubs(Q, hs, motion, length: float | None = None):
    """At every interior vertex where the gear changes, straight stubs along its heading on both
    sides (arriving and leaving), shortened until free."""
    L0 = length if length is not None else 1.5 * hs.reach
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
    P = np.zeros((len(xy), hs.n))
    P[:, :2] = xy
    y0 = run[0, 2] / hs.rho
    head = y0 + np.concatenate([[0.0], np.cumsum(wrap_angle(np.diff(head)))]) + float(wrap_angle(head[0] - y0))
    P[:, 2] = head
    P[0, 2], P[-1, 2] = run[0, 2] / hs.rho, run[-1, 2] / hs.rho
    ds = np.hypot(*np.gradient(xy, axis=0).T)
    kappa = np.gradient(P[:, 2]) / np.maximum(ds, 1e-9) * gear
    kappa = np.clip(kappa, -1 / radius, 1 / radius)
    v = hs.vehicle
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


def reeds_shepp_runs(space, samples, gear, radius: float):
    """For ``car-steer``: the runs (configurations, split at the cusps) of a certified path of the
    same car as a Reeds-Shepp car of turning radius ``radius`` (samples ``(K, 3)`` and gear
    ``(K,)``), the steering angle following the curvature: only the steering's jumps between arcs
    remain for the chained steering to smooth."""
    S, gear = np.asarray(samples, dtype=float), np.asarray(gear)
    v = space.vehicle
    P = np.zeros((len(S), space.n))
    P[:, :3] = S
    ds = np.hypot(*np.diff(S[:, :2], axis=0).T)
    kappa = np.where(ds > 1e-9, np.diff(S[:, 2]) / np.maximum(ds, 1e-12), 0.0) * gear[:-1]
    steer = np.arctan(v.wheelbase * np.clip(kappa, -1 / radius, 1 / radius))
    sc = space.steer_column
    runs = []
    k = 0
    while k < len(S) - 1:
        j = k
        while j < len(S) - 1 and gear[j] == gear[k]:
            j += 1
        R = P[k:j + 1].copy()
        R[:-1, sc] = steer[k:j]
        R[-1, sc] = steer[j - 1]
        runs.append(R)
        k = j
    return runs


def _flat_point(hs, P):
    """The flat output (the last axle's centre, the car's rear axle without trailers) and its
    heading, for planner states ``(K, n)``."""
    poses = hs.vehicle.body_poses(hs.pose_states(P))
    return poses[:, -1, :2], poses[:, -1, 2]


def flat_lift(H, hs, checker, start, goal, spacing: float = SPACING):
    """:func:`_flat_lift` with a few smoothing widths and two placements of the flat output's
    polyline (behind the vertices, or on them); the first whose runs are all free."""
    best = None
    for on_vertices in (False, True):
        for f in (1.0, 2.0, 0.5, 3.0):
            runs = _flat_lift(H, hs, checker, start, goal, spacing, f, on_vertices)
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


def _flat_lift(H, hs, checker, start, goal, spacing, sigma_factor, on_vertices):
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
    A[1:-1, 3:3 + hs.N] = A[1:-1, 2:3]
    F, th = _flat_point(hs, A)
    if on_vertices:                  # the flat output passes where the car's vertices are
        F[1:-1] = A[1:-1, :2]
    # cusps: where the flat output's motion reverses relative to its heading
    seg = np.diff(F, axis=0)
    g = np.where(seg[:, 0] * np.cos(th[:-1]) + seg[:, 1] * np.sin(th[:-1]) >= 0, 1, -1)
    cuts = [0] + [i for i in range(1, len(V) - 1) if g[i] != g[i - 1]] + [len(V) - 1]
    runs = []
    v = hs.vehicle
    sigma = sigma_factor * (0.5 * v.min_turning_radius + 0.5 * sum(t.hitch for t in v.trailers))
    for a, b in zip(cuts[:-1], cuts[1:]):
        gear = g[a]
        t0 = gear * np.array([math.cos(th[a]), math.sin(th[a])])
        t1 = gear * np.array([math.cos(th[b]), math.sin(th[b])])
        R = run_from_flat(hs, F[a:b + 1], gear, t0, t1, sigma, spacing, V[a, 2])
        if R is None:
            runs.append((V[a:b + 1], None))
            continue
        runs.append((V[a:b + 1], R if hs.valid(checker, R).all() else None))
    return runs


def run_from_flat(hs, F, gear, t0, t1, sigma, spacing, yaw0):
    """The states ``(m, n)`` of a run in one gear whose flat output follows the polyline ``F``
    smoothed by :func:`_smooth_curve` (end tangents ``t0``, ``t1``; the car's first yaw near
    ``yaw0``, for the turn count), from the curve's jet by the closed-form inverse; None when
    the curve stalls or the inverse fails."""
    ch = hs.chain
    n = ch.n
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
            Ql = ch.from_chained(z)
        except NhplanError:
            return None
    if not np.all(np.isfinite(Ql)):
        return None
    # back to the world: the local frame is each point's flat heading
    Q = Ql.copy()
    Q[:, 0] = D[0, :, 0] + c * Ql[:, 0] - s_ * Ql[:, 1]
    Q[:, 1] = D[0, :, 1] + s_ * Ql[:, 0] + c * Ql[:, 1]
    Q[:, ch.angle_columns] = Ql[:, ch.angle_columns] + heading[:, None]
    off = 2 * np.pi * np.round((yaw0 - Q[0, 2]) / (2 * np.pi))
    Q[:, 2:3 + hs.N] += off
    return Q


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


def curve_lift(H, hs, checker, start, goal, spacing: float = SPACING, slack: float = 1.15, tries: int = 6):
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
    v = hs.vehicle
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
                    if dp.length <= rp.length + 2 * hs.reach * rp.cusps:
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
        runs = _fill_runs(P, gear, hs, np.asarray(start), np.asarray(goal))
        bad = set()
        for (a, b), R in runs:
            ok = hs.valid(checker, R)
            if not ok.all():
                bad.update(owner[a + np.nonzero(~ok)[0].clip(0, b - a - 1)].tolist())
        if not bad:
            return [R for _, R in runs]
        bad = np.array(sorted(bad))
        if np.all(level[bad] >= 2):
            return None
        level[bad] += 1
    return None


def _fill_runs(P, gear, hs, start, goal):
    """Split ``P`` at every gear change into runs ``((a, b), states)`` and give each run its
    steering and trailer angles (see :func:`curve_lift`). ``gear[k]`` is the gear from sample k to
    k + 1; 0: a motion kept straight, whose angles stay interpolated."""
    v = hs.vehicle
    N = len(v.trailers)
    sc = hs.steer_column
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
    from nhplan.vehicles import trailer_yaw_rates
    N = len(v.trailers)
    hitches = v.hitches
    sincos = (lambda x: (math.sin(x), math.cos(x)))

    def f(th0, th, sgn):          # the trailers' yaw rates per metre of the car's travel
        return sgn * np.array(trailer_yaw_rates([th0, *th], hitches, sincos))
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
