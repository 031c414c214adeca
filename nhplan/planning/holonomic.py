"""Step 1: a holonomic path in SE(2) for the vehicle's footprint (rolling constraint ignored).

OMPL plans in ``SE2StateSpace`` with nhplan's fast conservative collision
check at a clearance ``margin`` > 0, so the path lies in the *open* free space
(the hypothesis of thesis Lemma 5.7 that makes subdivision terminate). Motions
are straight lines in (x, y) with the yaw along the shorter arc, checked by one
vectorised call per motion at spacing ``step`` of the farthest body point.
The path is then shortened by deterministic random shortcuts (seeded numpy,
not OMPL's simplifier, whose generator cannot be reseeded within a process).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nhplan.geometry import wrap_angle  # the yaw step of SE(2) interpolation, as the collision kernel takes it

from nhplan.planning import _ompl


@dataclass
class HolonomicPath:
    """Outcome of :func:`holonomic_path`.

    Attributes
    ----------
    states : ndarray (K, 3) or None
        Vertices, yaw unwrapped (consecutive yaws differ by at most pi).
    status : str
        ``"solved"``, ``"timeout"`` or ``"no-path"``.
    time : float
    raw_vertices : int
        Vertices of OMPL's path before shortcutting.
    message : str
    """

    states: np.ndarray | None
    status: str
    time: float
    raw_vertices: int = 0
    iterations: int = 0
    message: str = ""


def body_reach(vehicle) -> float:
    """Farthest distance of any footprint point from the reference point (m)."""
    best = 0.0
    for body, pose in zip(vehicle.bodies, vehicle.body_poses(np.zeros(vehicle.n))):
        if body.radius is not None:
            r = math.hypot(pose[0], pose[1]) + body.radius
        else:
            r = float(np.hypot(*(body.corners(pose) - 0.0).T).max())
        best = max(best, r)
    return best


def segment_states(a, b, reach: float, step: float) -> np.ndarray:
    """States along the SE(2) straight motion a -> b, no body point moving more than ``step``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    dth = float(wrap_angle(b[2] - a[2]))
    d = math.hypot(b[0] - a[0], b[1] - a[1]) + reach * abs(dth)
    n = max(2, int(math.ceil(d / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    out = a[None, :3] + t * np.array([b[0] - a[0], b[1] - a[1], dth])[None, :]
    return out


def motion_checker(checker, margin: float, step: float):
    """A vectorised SE(2) motion check ``f(a, b) -> bool`` at clearance ``margin``."""
    reach = body_reach(checker.vehicle)
    if len(checker.vehicle.bodies) == 1:
        def check(a, b):     # one numba call, bisection order, early exit
            return checker.segment_free(a, b, reach, step, margin)
        return check

    def check_many(a, b):
        return bool(checker.valid(segment_states(a, b, reach, step), margin).all())
    return check_many


def holonomic_path(checker, start, goal, *, margin: float, planner: str = "rrtconnect",
                   time_limit: float = 5.0, seed: int = 0, step: float | None = None,
                   iterations: int | None = None, shortcut_rounds: int = 200) -> HolonomicPath:
    """Plan an obstacle-avoiding SE(2) path for the vehicle's footprint.

    Parameters
    ----------
    checker : CollisionChecker
    start, goal : array_like (3,)
    margin : float
        Clearance (m) the fast check demands along the path.
    step : float, optional
        Motion checking spacing of the farthest body point; default the field's cell.
    shortcut_rounds : int
        Random shortcut attempts on the result (0 keeps OMPL's path).

    Returns
    -------
    HolonomicPath
    """
    step = float(step or checker.field.h)
    is_valid = checker.scalar_checker(margin)
    mc = motion_checker(checker, margin, step)
    out = _ompl.solve("se2", checker.world.bounds, start, goal, is_valid, motion_check=mc, planner=planner,
                      time_limit=time_limit, iterations=iterations, seed=seed, resolution=step,
                      rotation_weight=max(0.5, 0.5 * body_reach(checker.vehicle)))
    if out.states is None:
        return HolonomicPath(None, out.status, out.time, 0, out.iterations, out.message)
    S = out.states.copy()
    S[0] = np.asarray(start, dtype=float)[:3]
    S[-1] = np.asarray(goal, dtype=float)[:3]
    raw = len(S)
    if shortcut_rounds:
        S = shortcut_polyline(S, mc, np.random.default_rng(seed), shortcut_rounds)
        S = orient_polyline(S, mc)
    S[:, 2] = _unwrap_shortest(S[:, 2])
    return HolonomicPath(S, "solved", out.time, raw, out.iterations)


def _unwrap_shortest(yaw: np.ndarray) -> np.ndarray:
    """Yaws such that each step is the shorter arc (what SE(2) interpolation does)."""
    return np.concatenate([[yaw[0]], yaw[0] + np.cumsum(wrap_angle(np.diff(yaw)))])


def shortcut_polyline(S: np.ndarray, check, rng, rounds: int) -> np.ndarray:
    """Random shortcuts between vertices of an SE(2) polyline (OMPL's reduceVertices idea)."""
    S = [np.asarray(s, dtype=float) for s in S]
    fails = 0
    for _ in range(rounds):
        if len(S) < 3 or fails > 40:
            break
        i, j = sorted(rng.choice(len(S), 2, replace=False))
        if j - i < 2:
            fails += 1
            continue
        if check(S[i], S[j]):
            S = S[:i + 1] + S[j:]
            fails = 0
        else:
            fails += 1
    return np.array(S)


def orient_polyline(S: np.ndarray, check, max_gap: float = 3.0) -> np.ndarray:
    """Turn the path's headings towards its direction of travel where the motions stay free.

    OMPL's SE(2) vertices carry random headings; a car approximating them drives
    sideways and backwards. Long segments get intermediate vertices every
    ``max_gap`` m; each interior vertex then takes the heading of its travel
    direction (or the opposite, reversing) when both motions at the vertex stay
    valid, else keeps its own. Subdivision then mostly produces forward motion.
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
    return P


def interpolate_polyline(S: np.ndarray, u: np.ndarray, reach: float) -> np.ndarray:
    """States at fractions ``u`` of the polyline's length (distance: xy + reach * |dyaw|)."""
    d = np.hypot(np.diff(S[:, 0]), np.diff(S[:, 1])) + reach * np.abs(np.diff(S[:, 2]))
    c = np.concatenate([[0.0], np.cumsum(d)])
    L = c[-1] if c[-1] > 0 else 1.0
    t = np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * L
    return np.stack([np.interp(t, c, S[:, k]) for k in range(S.shape[1])], axis=-1)
