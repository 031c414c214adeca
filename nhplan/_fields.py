"""Compiled kernels that build clearance fields (numba; imported on first use).

:func:`square_distance` — the exact distance from every lattice point of a grid map's field to
its occupied cells (closed squares whose corners lie on the lattice), up to a band. In lattice
units every quantity is an integer: lattice point ``(i, j)``, cell ``(a, b)`` covering
``[a k, (a + 1) k] x [b k, (b + 1) k]``, so ``d^2 = dx^2 + dy^2`` with
``dy = max(a k - i, 0, i - (a + 1) k)`` is exact; the distance is ``sqrt(d^2) h``. Separable,
as Euclidean distance transforms are (Felzenszwalb & Huttenlocher): pass 1 finds, for every
lattice row and cell column, the least ``dy^2`` over the occupied cells of that column within
the band; pass 2 the least ``dx^2 + G`` over the cell columns within the band. The cost is the
field's size times the cells across the band (``2 R + 1``), not the map's obstacle count.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _column_pass(occ, k, R):
    ny, nx = occ.shape
    NI = k * ny + 1
    G = np.full((NI, nx), np.inf)
    for b in range(nx):
        for i in range(NI):
            a0 = i // k
            best = np.inf
            for a in range(max(0, a0 - R), min(ny - 1, a0 + R) + 1):
                if occ[a, b]:
                    lo, hi = a * k, (a + 1) * k
                    dy = lo - i if i < lo else (i - hi if i > hi else 0)
                    v = float(dy * dy)
                    if v < best:
                        best = v
            G[i, b] = best
    return G


@njit(cache=True, nogil=True)
def _row_pass(G, k, R, nx, h, band):
    NI = G.shape[0]
    NJ = k * nx + 1
    out = np.empty((NI, NJ), dtype=np.float32)
    cap = (band / h) ** 2
    for i in range(NI):
        for j in range(NJ):
            b0 = j // k
            best = cap
            for b in range(max(0, b0 - R), min(nx - 1, b0 + R) + 1):
                g = G[i, b]
                if g < best:
                    lo, hi = b * k, (b + 1) * k
                    dx = lo - j if j < lo else (j - hi if j > hi else 0)
                    v = float(dx * dx) + g
                    if v < best:
                        best = v
            out[i, j] = math.sqrt(best) * h
    return out


def square_distance(occupied, k: int, h: float, band: float) -> np.ndarray:
    """Exact distances (m, float32, clipped to ``band``) from the lattice points of a grid's field
    (``k`` per cell side, spacing ``h``; shape ``(k ny + 1, k nx + 1)``) to its occupied cells."""
    occ = np.ascontiguousarray(occupied, dtype=np.bool_)
    R = int(math.ceil(band / (k * h))) + 1
    G = _column_pass(occ, int(k), R)
    return _row_pass(G, int(k), R, occ.shape[1], float(h), float(band))


def band_cells(k: int, h: float, band: float) -> int:
    """The cells across the band that :func:`square_distance` looks at per lattice point."""
    return 2 * (int(math.ceil(band / (k * h))) + 1) + 1


@njit(cache=True, nogil=True)
def _polygons_into(E, x0, y0, h, band, seg, starts, bbox):
    ny, nx = E.shape
    xc = np.empty(max(1, seg.shape[0]))
    for p in range(len(starts) - 1):
        s0, s1 = starts[p], starts[p + 1]
        # the distance to each edge, in the edge's window of the band
        for e in range(s0, s1):
            ax, ay, bx, by = seg[e, 0], seg[e, 1], seg[e, 2], seg[e, 3]
            ex, ey = bx - ax, by - ay
            ll = ex * ex + ey * ey
            if ll == 0.0:
                continue
            j0 = max(0, int(math.floor((min(ax, bx) - band - x0) / h)))
            j1 = min(nx, int(math.ceil((max(ax, bx) + band - x0) / h)) + 1)
            i0 = max(0, int(math.floor((min(ay, by) - band - y0) / h)))
            i1 = min(ny, int(math.ceil((max(ay, by) + band - y0) / h)) + 1)
            for i in range(i0, i1):
                y = y0 + i * h
                for j in range(j0, j1):
                    x = x0 + j * h
                    t = ((x - ax) * ex + (y - ay) * ey) / ll
                    t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
                    dx = x - ax - t * ex
                    dy = y - ay - t * ey
                    d = math.sqrt(dx * dx + dy * dy)
                    if d < E[i, j]:
                        E[i, j] = d
        # inside (every ring's edges, even-odd, so holes stay free): scanlines over the bounding box
        r0 = max(0, int(math.ceil((bbox[p, 1] - y0) / h)))
        r1 = min(ny - 1, int(math.floor((bbox[p, 3] - y0) / h)))
        for i in range(r0, r1 + 1):
            y = y0 + i * h
            cnt = 0
            for e in range(s0, s1):
                ay, by = seg[e, 1], seg[e, 3]
                if (ay <= y) != (by <= y):
                    xc[cnt] = seg[e, 0] + (y - ay) * (seg[e, 2] - seg[e, 0]) / (by - ay)
                    cnt += 1
            xs = np.sort(xc[:cnt])
            for q in range(0, cnt - 1, 2):
                ja = max(0, int(math.ceil((xs[q] - x0) / h)))
                jb = min(nx - 1, int(math.floor((xs[q + 1] - x0) / h)))
                for j in range(ja, jb + 1):
                    E[i, j] = 0.0


def polygons_into(E, x0: float, y0: float, h: float, band: float, polygons) -> None:
    """Lower ``E`` (the field's values, ``(ny, nx)``, points ``(x0 + j h, y0 + i h)``) to the
    exact distance to ``polygons`` within ``band`` of their edges, and to 0 inside them: one
    compiled pass over all edges (each in its own window of the band) and scanlines for the
    insides, so the cost is linear in the edges and the windows' points."""
    import shapely
    polys = np.asarray(list(polygons), dtype=object)
    if not len(polys):
        return
    rings, ring_poly = shapely.get_rings(polys, return_index=True)
    coords, ring_of = shapely.get_coordinates(rings, return_index=True)
    same = ring_of[1:] == ring_of[:-1]                  # consecutive points of one ring: an edge
    seg = np.ascontiguousarray(np.hstack([coords[:-1][same], coords[1:][same]]))
    owner = ring_poly[ring_of[:-1][same]]
    order = np.argsort(owner, kind="stable")
    seg, owner = seg[order], owner[order]
    starts = np.searchsorted(owner, np.arange(len(polys) + 1)).astype(np.int64)
    bbox = np.ascontiguousarray(shapely.bounds(polys), dtype=float)
    _polygons_into(E, float(x0), float(y0), float(h), float(band), seg, starts, bbox)
