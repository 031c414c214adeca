"""Pose and motion validity: fast conservative checks, exact checks, clearance.

Two levels, one contract:

* **fast** (:meth:`CollisionChecker.valid`, vectorised; :meth:`CollisionChecker.is_valid`,
  scalar for OMPL's callbacks): each body is covered by disks (see
  :func:`nhplan.geometry.rectangle_disk_cover`) tested against the world's
  :class:`~nhplan.world.ClearanceField`. It never calls a colliding pose free:
  the field is an exact distance at grid points minus the worst offset
  ``h/sqrt(2)`` to the nearest grid point, and the disks contain the body.
* **exact** (:meth:`CollisionChecker.exact_valid`, :meth:`CollisionChecker.clearance`):
  shapely polygons against the world's polygons, circles analytically. This
  is what certifies a path.

Both include the vehicle's limits (hitch angles below ``max_hitch_angle``,
steering within ``max_steer``).
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from nhplan.vehicles import Vehicle
from nhplan.world import World


def _rectangles(corners):
    """Shapely polygons of ``(N, 4, 2)`` corners, built from one ragged array (the same polygons
    as ``shapely.polygons(corners)``, closed, with the same coordinates, a few times faster)."""
    import shapely
    n = len(corners)
    ring = np.concatenate([corners, corners[:, :1]], axis=1).reshape(-1, 2)
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, np.ascontiguousarray(ring, dtype=float),
                                     (np.arange(0, 5 * n + 1, 5), np.arange(n + 1)))


class CollisionChecker:
    """Validity of vehicle states in a world.

    Parameters
    ----------
    world : World
    vehicle : Vehicle
    cell : float, optional
        Clearance-field grid spacing (m); default ``world.default_resolution()``. (The planner's
        ``resolution`` is the output sample spacing, a different thing.)
    margin : float
        Extra clearance demanded by the fast check (m), e.g. to keep a holonomic
        path in the open free space.
    overshoot : float, optional
        How far the covering disks may poke out of a body (m); default ``0.6 h``.

    Examples
    --------
    >>> from nhplan.world import World
    >>> cc = CollisionChecker(World((0, 0, 20, 10), circles=[(10, 5, 1)]), Vehicle.preset("car"))
    >>> bool(cc.is_valid([3.0, 5.0, 0.0])), bool(cc.is_valid([9.0, 5.0, 0.0]))
    (True, False)
    """

    def __init__(self, world: World, vehicle: Vehicle, cell: float | None = None,
                 margin: float = 0.0, overshoot: float | None = None):
        self.world = world
        self.vehicle = vehicle
        self.margin = float(margin)
        h = float(cell or world.default_resolution())
        # overshoot + h/sqrt(2) < 2h: a pose with clearance over two cells always passes
        self.overshoot = float(overshoot if overshoot is not None else 1.2 * h)
        covers = [b.disk_cover(self.overshoot) for b in vehicle.bodies]
        self.disks = [tuple(np.asarray(a, dtype=float) for a in c) for c in covers]
        self.bound_disks = [b.bounding_disk() for b in vehicle.bodies]
        self._h = h
        self._band = max(3.0, max(r for _, r in self.bound_disks) + self.margin + 2 * h)
        # disks sorted largest first: a collision is usually found by the big ones
        self._scalar_bodies = []
        for (bx, br), (dx, dy, r) in zip(self.bound_disks, self.disks):
            order = np.argsort(-r, kind="stable")
            self._scalar_bodies.append((bx, br, tuple(zip(dx[order].tolist(), dy[order].tolist(),
                                                          r[order].tolist()))))

    @cached_property
    def field(self):
        """The world's clearance field at this checker's cell size, built on first use (the
        exact checks alone, as ``nhplan check`` needs, never build it)."""
        f = self.world.clearance_field(self._h, self._band)
        self._x0, self._y0, self._inv = f.x0, f.y0, 1.0 / f.h
        self._ny, self._nx = f.shape
        self._S = f.safe_flat
        return f

    # ------------------------------------------------------------ limits
    def within_limits(self, states) -> np.ndarray:
        """Hitch angles inside +-max_hitch_angle, steering inside +-max_steer."""
        s = np.atleast_2d(np.asarray(states, dtype=float))
        ok = np.ones(len(s), dtype=bool)
        v = self.vehicle
        if v.trailers:
            ok &= np.all(np.abs(v.hitch_angles(s)) < v.max_hitch_angle, axis=-1)
        if v.model == "car-steer":
            ok &= np.abs(s[:, 3]) <= v.max_steer + 1e-12
        return ok

    # ------------------------------------------------------------ fast, vectorised
    def _pack(self):
        """Disk tables for the kernels: per body the bounding disk and a slice of disks."""
        if not hasattr(self, "_packed"):
            starts = np.cumsum([0] + [len(d[2]) for d in self.disks]).astype(np.int64)
            order = [np.argsort(-d[2], kind="stable") for d in self.disks]
            dx = np.concatenate([d[0][o] for d, o in zip(self.disks, order)])
            dy = np.concatenate([d[1][o] for d, o in zip(self.disks, order)])
            r = np.concatenate([d[2][o] for d, o in zip(self.disks, order)])
            bd = np.array(self.bound_disks, dtype=float).reshape(-1, 2)
            self._packed = (starts, dx, dy, r, bd)
        return self._packed

    def clearance_lb(self, states) -> np.ndarray:
        """A fast lower bound on each state's clearance (m), ``(N,)``; ``<= 0`` means "may collide".

        It is at most the exact clearance, by at most about ``overshoot + h/sqrt(2)``.
        """
        s = np.atleast_2d(np.asarray(states, dtype=float))
        poses = np.ascontiguousarray(self.vehicle.body_poses(s))
        starts, dx, dy, r, bd = self._pack()
        f = self.field
        return _kernel_clearance(poses, f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h,
                                 starts, dx, dy, r)

    def valid(self, states, margin: float | None = None) -> np.ndarray:
        """Fast conservative validity of ``(N, n)`` states, ``(N,)`` bool.

        A bounding disk per body accepts most free poses with one lookup; the
        rest are checked disk by disk, largest first, stopping at the first hit.
        """
        s = np.atleast_2d(np.asarray(states, dtype=float))
        m = self.margin if margin is None else float(margin)
        poses = np.ascontiguousarray(self.vehicle.body_poses(s))
        starts, dx, dy, r, bd = self._pack()
        f = self.field
        ok = _kernel_valid(poses, f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h,
                           bd, starts, dx, dy, r, m)
        if self.vehicle.trailers or self.vehicle.model == "car-steer":
            ok &= self.within_limits(s)
        return ok

    def kernel_args(self, margin: float | None = None):
        """The fast check's tables for a compiled caller that tests poses of a one-body vehicle
        (``S, nx, ny, x0, y0, inv, bdx, bdr, dx, dy, r, m``, as in :meth:`valid`), or None for a
        vehicle of several bodies or with limits beyond its collision check."""
        v = self.vehicle
        if len(v.bodies) != 1 or v.trailers or v.model == "car-steer":
            return None
        m = self.margin if margin is None else float(margin)
        starts, dx, dy, r, bd = self._pack()
        f = self.field
        return (f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0, 1.0 / f.h, float(bd[0, 0]), float(bd[0, 1]),
                dx, dy, r, m)

    def segment_free(self, a, b, reach: float, step: float, margin: float | None = None) -> bool:
        """Fast check of the SE(2) straight motion ``a -> b`` (yaw along the shorter arc) for a
        single-body vehicle: states no more than ``step`` apart for any body point (``reach`` is
        the farthest body point from the reference), checked in bisection order with an early exit."""
        m = self.margin if margin is None else float(margin)
        starts, dx, dy, r, bd = self._pack()
        f = self.field
        return bool(_kernel_segment(float(a[0]), float(a[1]), float(a[2]), float(b[0]), float(b[1]), float(b[2]),
                                    float(reach), float(step), f.safe_flat, f.shape[1], f.shape[0], f.x0, f.y0,
                                    1.0 / f.h, bd[0, 0], bd[0, 1], dx, dy, r, m))

    # ------------------------------------------------------------ fast, scalar
    def is_valid(self, state, margin: float | None = None) -> bool:
        """Scalar fast check of one state (for OMPL's callbacks); same answer as :meth:`valid`."""
        m = self.margin if margin is None else margin
        self.field      # built on first use; it sets the lookup constants below
        S, nx, ny, inv, x0, y0 = self._S, self._nx, self._ny, self._inv, self._x0, self._y0
        v = self.vehicle
        px, py, th = float(state[0]), float(state[1]), float(state[2])
        nb = len(self._scalar_bodies)
        for b in range(nb):
            if b:
                tr = v.trailers[b - 1]
                th_prev = th
                th = float(state[2 + b])
                dth = (th_prev - th + math.pi) % (2 * math.pi) - math.pi
                if not abs(dth) < v.max_hitch_angle:
                    return False
                px -= tr.hitch * math.cos(th)
                py -= tr.hitch * math.sin(th)
            bx, br, disks = self._scalar_bodies[b]
            c, sn = math.cos(th), math.sin(th)
            j = int((px + bx * c - x0) * inv + 0.5)
            i = int((py + bx * sn - y0) * inv + 0.5)
            j = 0 if j < 0 else (nx - 1 if j >= nx else j)
            i = 0 if i < 0 else (ny - 1 if i >= ny else i)
            if S[i * nx + j] > br + m:
                continue
            for dx, dy, r in disks:
                j = int((px + dx * c - dy * sn - x0) * inv + 0.5)
                i = int((py + dx * sn + dy * c - y0) * inv + 0.5)
                j = 0 if j < 0 else (nx - 1 if j >= nx else j)
                i = 0 if i < 0 else (ny - 1 if i >= ny else i)
                if not S[i * nx + j] > r + m:
                    return False
        if v.model == "car-steer" and abs(float(state[3])) > v.max_steer + 1e-12:
            return False
        return True

    def scalar_checker(self, margin: float | None = None):
        """A closure ``f(x, y, yaw) -> bool`` for a car (one body): the fastest scalar form."""
        m = self.margin if margin is None else margin
        if len(self._scalar_bodies) != 1:
            return lambda x, y, th: self.is_valid((x, y, th), m)
        S = self.field.safe_list
        nx, ny, inv, x0, y0 = self._nx, self._ny, self._inv, self._x0, self._y0
        bx, br, disks = self._scalar_bodies[0]
        brm = br + m
        disks = tuple((dx, dy, r + m) for dx, dy, r in disks)
        cos, sin = math.cos, math.sin

        def check(x, y, th):
            c, s = cos(th), sin(th)
            j = int((x + bx * c - x0) * inv + 0.5)
            i = int((y + bx * s - y0) * inv + 0.5)
            if 0 <= i < ny and 0 <= j < nx and S[i * nx + j] > brm:
                return True
            for dx, dy, rm in disks:
                j = int((x + dx * c - dy * s - x0) * inv + 0.5)
                i = int((y + dx * s + dy * c - y0) * inv + 0.5)
                if not (0 <= i < ny and 0 <= j < nx and S[i * nx + j] > rm):
                    return False
            return True
        return check

    # ------------------------------------------------------------ exact
    def _body_geoms(self, s):
        """For each body: ('poly', polygons (N,)) or ('disc', centres (N, 2), radius)."""
        import shapely
        poses = self.vehicle.body_poses(s)
        out = []
        for b, body in enumerate(self.vehicle.bodies):
            if body.radius is not None:
                out.append(("disc", poses[:, b, :2], body.radius))
            else:
                corners = body.corners(poses[:, b])
                out.append(("poly", _rectangles(corners), corners))
        return out

    def exact_valid(self, states) -> np.ndarray:
        """Exact validity (shapely; circles analytic) of ``(N, n)`` states, ``(N,)`` bool."""
        import shapely
        s = np.atleast_2d(np.asarray(states, dtype=float))
        ok = self.within_limits(s)
        w = self.world
        xmin, ymin, xmax, ymax = w.bounds
        for g in self._body_geoms(s):
            if g[0] == "poly":
                polys, corners = g[1], g[2]
                inside = ((corners[..., 0] > xmin) & (corners[..., 0] < xmax)
                          & (corners[..., 1] > ymin) & (corners[..., 1] < ymax)).all(axis=1)
                ok &= inside
                if w.polygons:
                    hit = w.tree.query(polys, predicate="intersects")[0]
                    ok[hit] = False
                for cx, cy, r in w.circles:
                    ok &= shapely.distance(polys, shapely.Point(cx, cy)) > r
            else:
                xy, r = g[1], g[2]
                ok &= ((xy[:, 0] - r > xmin) & (xy[:, 0] + r < xmax)
                       & (xy[:, 1] - r > ymin) & (xy[:, 1] + r < ymax))
                pts = shapely.points(xy)
                if w.polygons:
                    hit = w.tree.query(pts, predicate="dwithin", distance=r)[0]
                    ok[hit] = False
                for cx, cy, rc in w.circles:
                    ok &= np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) > r + rc
        return ok

    def clearance(self, states) -> np.ndarray | float:
        """Exact clearance (m): distance from the footprint to the nearest obstacle or the
        bounds' edge; 0 when touching or colliding. A float for one state, else ``(N,)``."""
        import shapely
        s = np.asarray(states, dtype=float)
        one = s.ndim == 1
        s = np.atleast_2d(s)
        w = self.world
        xmin, ymin, xmax, ymax = w.bounds
        best = np.full(len(s), np.inf)
        for g in self._body_geoms(s):
            if g[0] == "poly":
                polys, corners = g[1], g[2]
                X, Y = corners[..., 0], corners[..., 1]
                db = np.minimum(np.minimum(X - xmin, xmax - X), np.minimum(Y - ymin, ymax - Y)).min(axis=1)
                best = np.minimum(best, db)
                if w.polygons:
                    idx, d = w.tree.query_nearest(polys, return_distance=True, all_matches=False)
                    dd = np.full(len(s), np.inf)
                    np.minimum.at(dd, idx[0], d)
                    best = np.minimum(best, dd)
                for cx, cy, r in w.circles:
                    best = np.minimum(best, shapely.distance(polys, shapely.Point(cx, cy)) - r)
            else:
                xy, r = g[1], g[2]
                db = np.minimum(np.minimum(xy[:, 0] - xmin, xmax - xy[:, 0]),
                                np.minimum(xy[:, 1] - ymin, ymax - xy[:, 1])) - r
                best = np.minimum(best, db)
                if w.polygons:
                    idx, d = w.tree.query_nearest(shapely.points(xy), return_distance=True, all_matches=False)
                    dd = np.full(len(s), np.inf)
                    np.minimum.at(dd, idx[0], d)
                    best = np.minimum(best, dd - r)
                for cx, cy, rc in w.circles:
                    best = np.minimum(best, np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) - r - rc)
        best = np.maximum(best, 0.0)
        return float(best[0]) if one else best

    def describe_collision(self, state) -> str:
        """Words for why a state is invalid: which obstacle, by how much, or which limit."""
        import shapely
        s = np.asarray(state, dtype=float)
        v = self.vehicle
        if v.trailers:
            ha = np.degrees(v.hitch_angles(s))
            for i, a in enumerate(ha):
                if abs(a) >= math.degrees(v.max_hitch_angle):
                    return (f"hitch angle {i + 1} is {a:.1f} deg, beyond the limit "
                            f"{math.degrees(v.max_hitch_angle):.0f} deg (jack-knifed)")
        if v.model == "car-steer" and abs(s[3]) > v.max_steer:
            return f"steering angle {math.degrees(s[3]):.1f} deg beyond +-{math.degrees(v.max_steer):.1f}"
        xmin, ymin, xmax, ymax = self.world.bounds
        names = ["car"] + [f"trailer {i + 1}" for i in range(len(v.trailers))]
        poses = v.body_poses(s[None])[0]
        for name, geom, body, pose in zip(names, v.footprint(s), v.bodies, poses):
            if body.radius is not None:      # a disc: exact distances, not its polygon
                c, r = shapely.Point(pose[0], pose[1]), body.radius
                out = max(xmin - (pose[0] - r), (pose[0] + r) - xmax, ymin - (pose[1] - r), (pose[1] + r) - ymax)
                if out >= 0:
                    return _overlap(f"the {name} leaves the bounds", out, "touches the bounds", name)
                for k, p in enumerate(self.world.polygons):
                    d = c.distance(p) if not p.contains(c) else -p.exterior.distance(c)
                    if d <= r:
                        return _overlap(f"the {name} overlaps obstacle polygon {k}", r - d,
                                        f"touches obstacle polygon {k}", name)
                for k, (cx, cy, rc) in enumerate(self.world.circles):
                    d = math.hypot(pose[0] - cx, pose[1] - cy)
                    if d <= r + rc:
                        return _overlap(f"the {name} overlaps circle {k}", r + rc - d, f"touches circle {k}", name)
                continue
            if not geom.within(self.world.bounds_box) or geom.intersects(self.world.bounds_box.exterior):
                out = geom.difference(self.world.bounds_box)
                if out.is_empty:
                    return f"the {name} touches the bounds"
                return _overlap(f"the {name} leaves the bounds", _depth(geom, self.world.bounds_box),
                                "touches the bounds", name)
            for k, p in enumerate(self.world.polygons):
                if geom.intersects(p):
                    return _overlap(f"the {name} overlaps obstacle polygon {k}", _depth(geom, p, inside=True),
                                    f"touches obstacle polygon {k}", name)
            for k, (cx, cy, r) in enumerate(self.world.circles):
                d = geom.distance(shapely.Point(cx, cy))
                if d <= r:
                    return _overlap(f"the {name} overlaps circle {k}", r - d, f"touches circle {k}", name)
        return "collision-free"


def _overlap(what: str, depth: float, touch: str, name: str) -> str:
    """``what by D m``, or ``the NAME touches ...`` when the overlap rounds to zero."""
    if depth < 0.005:
        return f"the {name} {touch}" + (f" (overlap {depth:.1e} m)" if depth > 0 else "")
    return f"{what} by {depth:.2f} m"


def _depth(geom, other, inside=False) -> float:
    """How deep ``geom`` reaches into ``other`` (inside) or out of it (not inside), in m."""
    import shapely
    pts = np.asarray(geom.exterior.coords)
    if inside:
        part = geom.intersection(other)
        if part.is_empty or part.area <= 0:
            return 0.0
        b = other.exterior
        cs = np.asarray(part.exterior.coords) if hasattr(part, "exterior") else \
            np.vstack([np.asarray(g.exterior.coords) for g in part.geoms if hasattr(g, "exterior")])
        # corners reaching inside, or (when the outlines run along each other) the
        # overlap's thickness: twice its largest inscribed circle
        thick = 2 * shapely.maximum_inscribed_circle(part).length
        return float(max(shapely.distance(shapely.points(cs), b).max(), thick, 0.0))
    return float(shapely.distance(shapely.points(pts), other).max())


# ---------------------------------------------------------------- kernels
from numba import njit  # noqa: E402


@njit(cache=True, inline="always")
def _at(S, nx, ny, x0, y0, inv, x, y):
    # +0.5 then truncate = round for points inside; anything outside lands on
    # the border, where the field is <= 0, so it is rejected
    j = int((x - x0) * inv + 0.5)
    i = int((y - y0) * inv + 0.5)
    if j < 0:
        j = 0
    elif j >= nx:
        j = nx - 1
    if i < 0:
        i = 0
    elif i >= ny:
        i = ny - 1
    return S[i * nx + j]


@njit(cache=True, nogil=True, inline="always")
def _pose_free(poses, k, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, m):
    """Whether pose ``k`` of ``poses`` (n, bodies, 3) is free: each body's bounding disk first,
    then its disks."""
    for b in range(poses.shape[1]):
        px, py, th = poses[k, b, 0], poses[k, b, 1], poses[k, b, 2]
        c, s = np.cos(th), np.sin(th)
        if _at(S, nx, ny, x0, y0, inv, px + bd[b, 0] * c, py + bd[b, 0] * s) > bd[b, 1] + m:
            continue
        for d in range(starts[b], starts[b + 1]):
            if not _at(S, nx, ny, x0, y0, inv, px + dx[d] * c - dy[d] * s,
                       py + dx[d] * s + dy[d] * c) > r[d] + m:
                return False
    return True


@njit(cache=True, nogil=True)
def _kernel_valid(poses, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, m):
    n = poses.shape[0]
    out = np.ones(n, dtype=np.bool_)
    for k in range(n):
        out[k] = _pose_free(poses, k, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, m)
    return out


@njit(cache=True, nogil=True)
def _kernel_all_free(poses, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, m, stride):
    """Whether every pose of ``poses`` (n, bodies, 3) is free (the test of :func:`_kernel_valid`),
    stopping at the first that is not: every ``stride``-th pose and the last first, then the
    rest, so that a motion blocked part of the way along is refused after a few poses."""
    n = poses.shape[0]
    stride = max(1, stride)
    if n and not _pose_free(poses, n - 1, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, m):
        return False
    for phase in range(stride):
        for k in range(phase, n - 1, stride):
            if not _pose_free(poses, k, S, nx, ny, x0, y0, inv, bd, starts, dx, dy, r, m):
                return False
    return True


@njit(cache=True, nogil=True)
def _kernel_clearance(poses, S, nx, ny, x0, y0, inv, starts, dx, dy, r):
    n, nb = poses.shape[0], poses.shape[1]
    out = np.empty(n)
    for k in range(n):
        best = np.inf
        for b in range(nb):
            px, py, th = poses[k, b, 0], poses[k, b, 1], poses[k, b, 2]
            c, s = np.cos(th), np.sin(th)
            for d in range(starts[b], starts[b + 1]):
                v = _at(S, nx, ny, x0, y0, inv, px + dx[d] * c - dy[d] * s, py + dx[d] * s + dy[d] * c) - r[d]
                if v < best:
                    best = v
        out[k] = best
    return out


@njit(cache=True, nogil=True)
def _kernel_segment(ax, ay, ath, bx, by, bth, reach, step, S, nx, ny, x0, y0, inv, bdx, bdr, dx, dy, r, m):
    dth = bth - ath
    dth = (dth + np.pi) % (2 * np.pi) - np.pi
    d = np.hypot(bx - ax, by - ay) + reach * abs(dth)
    n = max(2, int(np.ceil(d / step)) + 1)
    # bisection order (as OMPL's discrete validator): ends first, then midpoints
    k = 1
    while k < n:
        k *= 2
    stride = k
    seen_end = False
    while stride >= 1:
        first = 0 if not seen_end else stride
        inc = stride if not seen_end else 2 * stride
        i = first
        while i <= k:
            if i <= n - 1 or (i == k and not seen_end):
                j = i if i <= n - 1 else n - 1
                t = j / (n - 1)
                px, py, th = ax + t * (bx - ax), ay + t * (by - ay), ath + t * dth
                c, s = np.cos(th), np.sin(th)
                if not _at(S, nx, ny, x0, y0, inv, px + bdx * c, py + bdx * s) > bdr + m:
                    for q in range(len(r)):
                        if not _at(S, nx, ny, x0, y0, inv, px + dx[q] * c - dy[q] * s,
                                   py + dx[q] * s + dy[q] * c) > r[q] + m:
                            return False
            i += inc
        seen_end = True
        stride //= 2
    return True


_warm = set()

#: the kernels a plan needs by stage: "core" (the fields, the collision checks, the Reeds-Shepp
#: curves: every car plan), "optimize" (the shortcut stages' batches, distances and manoeuvre
#: trees), "dubins" (the forward-only car)
WARM_PARTS = ("core", "optimize", "dubins")


def warm_up(parts=WARM_PARTS) -> float:
    """Compile (or load from numba's cache) the kernels of ``parts`` (see :data:`WARM_PARTS`)
    once per process, so that no timed step pays for it; returns the seconds spent (0 when all
    were loaded already). A plan loads "core" first and "optimize" only when it optimises, outside
    its clock: a query answered by its first path never loads the shortcut stages' kernels."""
    import time
    todo = [p for p in parts if p not in _warm]
    if not todo:
        return 0.0
    t = time.perf_counter()
    from nhplan.steering._kernels import warm_up as steering_warm_up
    steering_warm_up(todo)
    if "core" in todo:
        import shapely
        from nhplan._fields import square_distance
        square_distance(np.ones((2, 2), dtype=bool), 2, 0.5, 1.0)           # the grid fields' kernels
        cc = CollisionChecker(World((0.0, 0.0, 6.0, 6.0), [shapely.box(0.2, 0.2, 0.4, 0.4)]),   # the polygons'
                              Vehicle.preset("car"), cell=0.1)
        s = np.array([[3.0, 3.0, 0.1]])
        cc.valid(s)
        cc.clearance_lb(s)
        cc.segment_free(s[0], s[0] + 0.01, 1.0, 0.05, 0.0)
    if "optimize" in todo:
        from nhplan.planning._edges import warm_up as edges_warm_up
        edges_warm_up()
        from nhplan.planning.approach import warm_up as approach_warm_up
        approach_warm_up()
    _warm.update(todo)
    return time.perf_counter() - t
