"""SE(2) helpers, angle wrapping and footprint rectangles.

Pure functions on numpy arrays; poses are ``(..., 3)`` arrays ``[x, y, yaw]``.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """Wrap angles to [-pi, pi).

    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    return (np.asarray(a) + math.pi) % TWO_PI - math.pi


def to_local(poses, origin):
    """Express ``poses`` (..., 3) in the frame of ``origin`` (3,)."""
    poses = np.asarray(poses, dtype=float)
    x0, y0, t0 = origin
    c, s = math.cos(t0), math.sin(t0)
    dx, dy = poses[..., 0] - x0, poses[..., 1] - y0
    out = np.empty(np.broadcast(poses[..., 0], dx).shape + (3,))
    out[..., 0] = c * dx + s * dy
    out[..., 1] = -s * dx + c * dy
    out[..., 2] = poses[..., 2] - t0
    return out


def from_local(poses, origin):
    """Inverse of :func:`to_local`."""
    poses = np.asarray(poses, dtype=float)
    x0, y0, t0 = origin
    c, s = math.cos(t0), math.sin(t0)
    out = np.empty(poses.shape[:-1] + (3,))
    out[..., 0] = x0 + c * poses[..., 0] - s * poses[..., 1]
    out[..., 1] = y0 + s * poses[..., 0] + c * poses[..., 1]
    out[..., 2] = poses[..., 2] + t0
    return out


def rectangle_corners(poses, x_back, x_front, half_width):
    """Corners (..., 4, 2) of body rectangles ``[x_back, x_front] x [-w/2, w/2]``.

    Counter-clockwise, starting at the rear right corner.
    """
    poses = np.asarray(poses, dtype=float)
    bx = np.array([x_back, x_front, x_front, x_back])
    by = np.array([-half_width, -half_width, half_width, half_width])
    c = np.cos(poses[..., 2])[..., None]
    s = np.sin(poses[..., 2])[..., None]
    out = np.empty(poses.shape[:-1] + (4, 2))
    out[..., 0] = poses[..., 0:1] + c * bx - s * by
    out[..., 1] = poses[..., 1:2] + s * bx + c * by
    return out


def _cover_layout(length, b, o, q):
    """Disk count and layout of a cover with ``q`` rows of slab disks (see below)."""
    s_max = o / (math.sqrt(2.0) - 1.0)
    m = max(1, math.ceil(b / s_max - 1e-12))       # end cells across the width
    s = b / m
    hy = b / q                                     # half-height of a row's slab
    a_max = math.sqrt((hy + o) ** 2 - hy * hy)     # keeps |y| + r <= b + o
    n_c = 0
    while True:
        mid = length - 4 * s * n_c
        if mid <= 0:
            return None
        k = max(1, math.ceil(mid / (2 * a_max) - 1e-12))
        a = mid / (2 * k)
        # a row disk bulges r - a past its slab's ends: the end cells must be that deep, less o
        if math.hypot(a, hy) - a - o <= 2 * s * n_c + 1e-12:
            return q * k + 2 * n_c * m, (m, s, hy, n_c, mid, k)
        n_c += 1


def rectangle_disk_cover(x_back, x_front, half_width, overshoot):
    """Disks covering the rectangle ``[x_back, x_front] x [-hw, hw]`` (body frame),
    no point of any disk more than ``overshoot`` outside the rectangle.

    The rectangle is cut into ``q`` rows; each row is covered by disks over slabs
    of length 2a (radius ``sqrt(a^2 + hy^2)``, at most ``hy + overshoot`` so the
    outer rows stay inside the long sides). A slab disk bulges ``r - a`` past its
    slab along the row, so the ends get as many columns of small square cells
    (circumscribed disks, bulge ``s (sqrt 2 - 1) <= overshoot``) as that bulge is
    deep. The row count giving the fewest disks is used.

    Returns
    -------
    dx, dy, r : ndarray (k,)
        Disk centres in the body frame and their radii.

    Examples
    --------
    >>> dx, dy, r = rectangle_disk_cover(-0.9, 3.6, 0.9, 0.06)
    >>> len(r)
    32
    """
    o = float(overshoot)
    b = float(half_width)
    length = float(x_front - x_back)
    best = None
    for q in range(1, 9):
        lay = _cover_layout(length, b, o, q)
        if lay is not None and (best is None or lay[0] < best[0]):
            best = lay
    if best is None:  # short body: near-square cells everywhere
        s_max = o / (math.sqrt(2.0) - 1.0)
        nx, ny = max(1, math.ceil(length / (2 * s_max) - 1e-12)), max(1, math.ceil(b / s_max - 1e-12))
        while True:
            sx, sy = length / (2 * nx), b / ny
            if math.hypot(sx, sy) - min(sx, sy) <= o:
                break
            if sx > sy:
                nx += 1
            else:
                ny += 1
        X, Y = np.meshgrid(x_back + sx * (2 * np.arange(nx) + 1), -b + sy * (2 * np.arange(ny) + 1))
        return X.ravel(), Y.ravel(), np.full(X.size, math.hypot(sx, sy))
    _, (m, s, hy, n_c, mid, k) = best
    q = round(b / hy)
    a = mid / (2 * k)
    x_mid0 = x_back + 2 * s * n_c
    mx, my = np.meshgrid(x_mid0 + a * (2 * np.arange(k) + 1), -b + hy * (2 * np.arange(q) + 1))
    dx = [mx.ravel()]
    dy = [my.ravel()]
    r = [np.full(mx.size, math.hypot(a, hy))]
    if n_c:
        cols = np.concatenate([x_back + s * (2 * np.arange(n_c) + 1), x_front - s * (2 * np.arange(n_c) + 1)])
        ex, ey = np.meshgrid(cols, -b + s * (2 * np.arange(m) + 1))
        dx.append(ex.ravel())
        dy.append(ey.ravel())
        r.append(np.full(ex.size, s * math.sqrt(2.0)))
    return np.concatenate(dx), np.concatenate(dy), np.concatenate(r)
