"""The world: workspace bounds and obstacles, the loaders for map files, and the
clearance field that makes collision checking fast.

A :class:`World` holds polygons and circles (exact geometry). Grid maps (ROS
occupancy grids, MovingAI maps) keep their grid and are also turned into the
exact union of their occupied cells, so one collision checker serves both: the
cells are the truth for a grid map.

Loaders are chosen by file suffix and content (see :data:`LOADERS`):

- ``.yaml``/``.yml`` with ``nhplan: 1``: map format 1 (docs/design.md);
- ``.yaml`` with ``image:``: a ROS map_server occupancy grid;
- ``.map``: a MovingAI grid map (queries from the ``.map.scen`` beside it);
- ``.csv``: a TPCAP parking case.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable

import numpy as np

from nhplan.errors import MapError, QueryError, NhplanError
from nhplan.spec import mapping, number, numbers, positive, read_text, read_yaml, read_bytes

FORMAT_VERSION = 1
#: the most cells a grid map may have (a 5000 x 5000 grid)
MAX_GRID_CELLS = 25_000_000
#: the most row runs of occupied cells a grid may have (the exact check's boxes are at most as
#: many) before the exact check (shapely) on them is too slow to promise answers within a budget
MAX_GRID_RUNS = 200_000
#: coordinates (m) beyond this are refused: a double keeps ~2e-6 m of resolution there
MAX_COORDINATE = 1.0e10
#: the largest side of a map (m)
MAX_EXTENT = 1.0e5
#: the most points a grid map's default clearance field has (float32: 4 bytes each, twice)
GRID_FIELD_POINTS = 17_000_000
#: maps reaching further than this from the origin (m) are planned in a local frame
LOCAL_FRAME_BEYOND = 1.0e4


# --------------------------------------------------------------------------- grid
@dataclass
class OccupancyGrid:
    """A boolean occupancy grid; ``occupied[0]`` is the bottom row (smallest y).

    Cell ``(i, j)`` covers ``x in origin_x + [j, j+1] * resolution`` and
    ``y in origin_y + [i, i+1] * resolution``. Unknown cells count as occupied.
    """

    occupied: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    #: the source's cell values where it has them (ROS: 0 free, 100 occupied, -1 unknown)
    occupancy: np.ndarray | None = None

    @property
    def extent(self) -> tuple[float, float, float, float]:
        h, w = self.occupied.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + w * self.resolution, y0 + h * self.resolution)

    def runs(self) -> int:
        """The number of horizontal runs of occupied cells (the boxes :meth:`polygons` merges)."""
        occ = np.asarray(self.occupied, dtype=bool)
        pad = np.zeros((occ.shape[0], 1), dtype=bool)
        return int(np.count_nonzero(np.diff(np.hstack([pad, occ]).astype(np.int8), axis=1) == 1))

    def rectangles(self):
        """The occupied cells as rectangles that cover exactly them without overlapping (shapely
        boxes): row runs merged with the identical runs of the rows above them, so a building of
        a city map is one box. What grid worlds check against: no union to compute (an
        intersection with any box is one with the union, the nearest box is as near as the
        union)."""
        import shapely
        occ = np.asarray(self.occupied, dtype=bool)
        pad = np.zeros((occ.shape[0], 1), dtype=bool)
        d = np.diff(np.hstack([pad, occ, pad]).astype(np.int8), axis=1)
        rows_s, cols_s = np.nonzero(d == 1)
        _, cols_e = np.nonzero(d == -1)            # row-major: the ends pair with the starts
        at = np.searchsorted(rows_s, np.arange(occ.shape[0] + 1))
        open_, rects = {}, []                        # run (a, b) -> the row its box started in
        for i in range(occ.shape[0]):
            runs = set(zip(cols_s[at[i]:at[i + 1]].tolist(), cols_e[at[i]:at[i + 1]].tolist()))
            for key in [k for k in open_ if k not in runs]:
                rects.append((key[0], open_.pop(key), key[1], i))
            for key in runs:
                open_.setdefault(key, i)
        rects += [(a, r0, b, occ.shape[0]) for (a, b), r0 in open_.items()]
        if not rects:
            return []
        R = np.array(rects, dtype=float)
        r, (x0, y0) = self.resolution, self.origin
        return list(shapely.box(x0 + R[:, 0] * r, y0 + R[:, 1] * r, x0 + R[:, 2] * r, y0 + R[:, 3] * r))


# -------------------------------------------------------------------------- world
def _polygon_parts(geoms) -> list:
    """The obstacles as a list of shapely Polygons: multi-part geometries (a MultiPolygon, say, what
    a box minus a slot cut right through it is) split into their polygons, empty ones dropped.
    The field is built from polygons' rings, and a multi-part obstacle has none of its own: kept
    whole, the fast check would not see it (the exact one would). Anything else is a TypeError."""
    import shapely
    geoms = list(geoms)
    arr = np.empty(len(geoms), dtype=object)
    arr[:] = geoms
    try:
        if len(arr) == 0 or ((shapely.get_type_id(arr) == 3).all() and not shapely.is_empty(arr).any()):
            return geoms                    # all polygons already (a grid map's many cells): as they are
    except TypeError:                       # (not all geometries: the loop names the first)
        pass
    out = []
    stack = geoms[::-1]
    while stack:
        g = stack.pop()
        if isinstance(g, shapely.Polygon):
            if not g.is_empty:
                out.append(g)
        elif isinstance(g, (shapely.MultiPolygon, shapely.GeometryCollection)):
            stack.extend(list(g.geoms)[::-1])
        elif isinstance(g, shapely.Geometry) and g.is_empty:
            continue
        else:
            kind = g.geom_type if isinstance(g, shapely.Geometry) else type(g).__name__
            raise TypeError(f"an obstacle must be a shapely Polygon (or made of them), not {kind}")
    return out


class World:
    """Bounds plus obstacles.

    Parameters
    ----------
    bounds : (xmin, ymin, xmax, ymax)
        The workspace; leaving it counts as a collision.
    polygons : list of shapely.Polygon
        Multi-part geometries (MultiPolygon, GeometryCollection) are split into their polygons.
    circles : array_like (k, 3)
        ``[cx, cy, r]`` rows (kept exact, not as polygons).
    grid : OccupancyGrid, optional
        For grid maps; its cells are also among ``polygons``.
    """

    def __init__(self, bounds, polygons=(), circles=(), grid: OccupancyGrid | None = None,
                 name: str = "", offset=(0.0, 0.0)):
        self.bounds = tuple(float(b) for b in bounds)
        self.polygons = _polygon_parts(polygons)
        self.circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        self.grid = grid
        self.name = name
        #: world coordinates = file coordinates - offset (TPCAP cases live near 1e9 m)
        self.offset = tuple(offset)
        self._fields: dict = {}

    @property
    def n_obstacles(self) -> int:
        return len(self.polygons) + len(self.circles)

    @property
    def size(self) -> tuple[float, float]:
        x0, y0, x1, y1 = self.bounds
        return (x1 - x0, y1 - y0)

    @cached_property
    def tree(self):
        """STRtree over the polygons (exact queries)."""
        import shapely
        return shapely.STRtree(self.polygons)

    @cached_property
    def bounds_box(self):
        import shapely
        return shapely.box(*self.bounds)

    def default_resolution(self) -> float:
        """The clearance field's spacing: 0.05 m, coarsened for large maps so that the field stays
        near 4 M points. Grid maps: a whole fraction of their cell (so that the field is an exact
        distance transform, see :class:`ClearanceField`), half a cell or finer where the field
        stays within ``GRID_FIELD_POINTS``, and at most the coarser of 0.05 m and what that
        many points allow."""
        w, h = self.size
        g = self.grid
        if g is None or _lattice_factor(self, g.resolution) != 1:
            return max(0.05, math.sqrt(w * h / 4.0e6))
        cell = g.resolution
        k = max(1, math.floor(cell / max(0.05, math.sqrt(w * h / GRID_FIELD_POINTS)) + 1e-9))
        ny, nx = g.occupied.shape
        if k < 2 and (2 * ny + 1) * (2 * nx + 1) <= GRID_FIELD_POINTS:
            k = 2
        return cell / k

    def clearance_field(self, resolution: float | None = None, band: float = 3.0) -> "ClearanceField":
        """The clearance field at this resolution: built once per world and resolution (every
        checker, query and plan of this world shares it) and, for big fields, kept in the disk
        cache (:func:`cached_field`) so that the next process starts at once."""
        h = float(resolution or self.default_resolution())
        key = (h, float(band))
        if key not in self._fields:
            self._fields[key] = cached_field(self, h, float(band))
        return self._fields[key]

    def __repr__(self) -> str:
        return f"World({self.name!r}, bounds={self.bounds}, {len(self.polygons)} polygons, {len(self.circles)} circles)"


class ClearanceField:
    """Exact distance to the nearest obstacle (or the bounds) at the points of a grid.

    ``values[i, j]`` is the Euclidean distance from grid point
    ``(x0 + j h, y0 + i h)`` to the obstacles and the outside of the bounds,
    exact up to ``band`` and clipped to ``band`` beyond (a valid lower bound
    everywhere). For polygon worlds it is computed per polygon edge and per circle in a window
    of width ``band`` around each (compiled: :func:`nhplan._fields.polygons_into`), so no
    rasterisation error enters.

    For grid maps whose cell is a whole number ``k`` of field cells (the default resolution of a
    grid world is chosen so), it is an exact Euclidean distance transform instead
    (:func:`grid_distance`): every occupied cell is a closed square whose corners lie on the
    field's lattice, and the nearest point of a union of such squares to a lattice point is
    itself a lattice point (a corner, or the foot of a perpendicular on an axis-parallel edge,
    both on the lattice), so the distance transform of the lattice points inside the squares is
    the exact distance at every lattice point: no bound is lost, and the cost is that of one
    compiled transform, linear in the field's size.

    For any point p with nearest grid point g, ``d(p) >= values[g] - |p - g|
    >= values[g] - h/sqrt(2)`` since the distance is 1-Lipschitz; ``safe``
    stores ``values - h/sqrt(2)`` (minus a hair for float32), so a disk of
    radius rho centred at p is collision-free when ``safe[g(p)] > rho``.
    """

    def __init__(self, world: World, resolution: float, band: float = 3.0, values: np.ndarray | None = None):
        h = self.h = float(resolution)
        self.band = float(band)
        xmin, ymin, xmax, ymax = world.bounds
        self.x0, self.y0 = xmin, ymin
        self.shape = field_shape(world.bounds, h)
        ny, nx = self.shape
        xs = xmin + h * np.arange(nx)
        ys = ymin + h * np.arange(ny)
        self.xs, self.ys = xs, ys
        if values is None:
            values = self._build(world, xs, ys)
        self.values = values
        # float32 keeps the hot array small; the extra 1e-5 covers its rounding
        self.safe = np.subtract(values, np.float32(h * math.sqrt(0.5) + 1e-5), dtype=np.float32)
        self.safe_flat = self.safe.ravel()
        self._safe_list = None

    def _build(self, world, xs, ys) -> np.ndarray:
        h, B = self.h, self.band
        xmin, ymin, xmax, ymax = world.bounds
        ny, nx = self.shape
        # distance to the outside of the bounds (negative outside)
        dbx = np.minimum(xs - xmin, xmax - xs)
        dby = np.minimum(ys - ymin, ymax - ys)
        k = _lattice_factor(world, h)
        if k:       # grid maps: the exact transform, float32 throughout (big maps)
            E = grid_distance(world.grid.occupied, k, h, B)
            np.minimum(E, dby[:, None].astype(np.float32), out=E)
            np.minimum(E, dbx[None, :].astype(np.float32), out=E)
        else:
            E = np.minimum(np.minimum(dby[:, None], dbx[None, :]), B)

        def window(x_lo, x_hi, y_lo, y_hi):
            j0 = max(0, int(math.floor((x_lo - xmin) / h))); j1 = min(nx, int(math.ceil((x_hi - xmin) / h)) + 1)
            i0 = max(0, int(math.floor((y_lo - ymin) / h))); i1 = min(ny, int(math.ceil((y_hi - ymin) / h)) + 1)
            return i0, i1, j0, j1

        if not k and world.polygons:
            from nhplan._fields import polygons_into
            polygons_into(E, xmin, ymin, h, B, world.polygons)
        for cx, cy, r in world.circles:
            i0, i1, j0, j1 = window(cx - r - B, cx + r + B, cy - r - B, cy + r + B)
            if i0 >= i1 or j0 >= j1:
                continue
            D = np.maximum(np.hypot(xs[None, j0:j1] - cx, ys[i0:i1, None] - cy) - r, 0.0)
            sub = E[i0:i1, j0:j1]
            np.minimum(sub, D, out=sub)
        return E            # float64 (polygon worlds: exact to rounding), float32 for grids (big)

    @property
    def safe_list(self):
        """``safe`` flat, for scalar Python code: a memoryview of the float32 array (indexing
        returns a Python float about as fast as a list does, with no copy: 4 bytes a point
        instead of a list's 32)."""
        if self._safe_list is None:
            self._safe_list = memoryview(self.safe_flat)
        return self._safe_list

    def lower_bound(self, x, y):
        """A lower bound on the distance to the nearest obstacle at points (x, y).

        Points off the grid get ``-inf`` (they are outside the bounds).
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        j = np.rint((x - self.x0) / self.h)
        i = np.rint((y - self.y0) / self.h)
        ny, nx = self.shape
        ok = (i >= 0) & (i < ny) & (j >= 0) & (j < nx)
        ii = np.where(ok, i, 0).astype(np.intp)
        jj = np.where(ok, j, 0).astype(np.intp)
        out = self.safe[ii, jj].astype(float)
        return np.where(ok, out, -np.inf)


def field_shape(bounds, h: float) -> tuple[int, int]:
    """``(ny, nx)``: the points of a field of spacing ``h`` over ``bounds``."""
    xmin, ymin, xmax, ymax = bounds
    return (int(math.ceil((ymax - ymin) / h - 1e-9)) + 1, int(math.ceil((xmax - xmin) / h - 1e-9)) + 1)


#: fields smaller than this are built, not cached (building is quicker than reading a file)
CACHE_MIN_POINTS = 1_000_000
#: bump when the field's definition changes: older cache entries are then never read
FIELD_FORMAT = 2
_cache_enabled = [True]


def set_field_cache(enabled: bool) -> None:
    """Turn the disk cache of clearance fields on or off for this process (``--no-cache``)."""
    _cache_enabled[0] = bool(enabled)


def field_cache_dir() -> str | None:
    """Where fields are cached: ``$NHPLAN_CACHE_DIR``, else the user's cache directory
    (platformdirs); None when the cache is off (``set_field_cache(False)``, ``NHPLAN_NO_CACHE``)."""
    if not _cache_enabled[0] or os.environ.get("NHPLAN_NO_CACHE"):
        return None
    root = os.environ.get("NHPLAN_CACHE_DIR")
    if not root:
        import platformdirs
        root = platformdirs.user_cache_dir("nhplan")
    return os.path.join(root, "fields")


def field_key(world, h: float, band: float) -> str:
    """A key for the field of ``world`` at ``h`` and ``band``: a SHA-256 of everything the field
    depends on (the obstacles' exact content, the bounds, the spacing, the band, the field's
    format, the cache entry's layout and nhplan's version)."""
    import hashlib
    from nhplan import __version__
    # the entry's tag too: another layout of the entry lives in another file, so two versions of
    # nhplan sharing a cache do not overwrite each other's entries
    d = hashlib.sha256(f"nhplan {__version__} field {FIELD_FORMAT} {_ENTRY_TAG!r} {world.bounds!r} {h!r} "
                       f"{band!r}".encode())
    g = world.grid
    if g is not None:
        d.update(repr((g.occupied.shape, float(g.resolution), tuple(map(float, g.origin)))).encode())
        d.update(np.packbits(np.asarray(g.occupied, dtype=bool)).tobytes())
    if g is None or _lattice_factor(world, h) == 0:
        import shapely
        for wkb in shapely.to_wkb(np.asarray(world.polygons, dtype=object)) if world.polygons else ():
            d.update(wkb)
    d.update(np.ascontiguousarray(world.circles, dtype=float).tobytes())
    return d.hexdigest()


def _digest(values) -> str:
    """The CRC-32 of an array's bytes (8 hex digits), read in place (``tobytes`` would copy a
    city's field). It finds a corrupted or truncated entry, as a SHA-256 would, at twice the
    speed: neither can stop someone who rewrites the entry and its checksum (the cache is the
    user's own directory), so the cheaper one serves."""
    import zlib
    return f"{zlib.crc32(memoryview(np.ascontiguousarray(values)).cast('B')) & 0xFFFFFFFF:08x}"


#: a cache entry: this tag, the key (64 hex digits), the values' CRC-32 (8), then the values as
#: a ``.npy`` array (read with one ``fromfile``: a zip archive copied them through Python)
_ENTRY_TAG = b"nhplan-field-4\n"
_DIGITS = 8


def _write_entry(path, key: str, values) -> None:
    """Write a cache entry atomically (a reader sees the old entry or the new, never half)."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "wb") as fh:
        fh.write(_ENTRY_TAG + key.encode() + _digest(values).encode())
        np.lib.format.write_array(fh, np.ascontiguousarray(values), allow_pickle=False)
    os.replace(tmp, path)


def _read_entry(path, key: str, shape, dtype):
    """The values of a cache entry when its tag, key, shape, type and checksum all match, else
    None (a missing, truncated, foreign or tampered entry)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(_ENTRY_TAG) + 64 + _DIGITS)
            if head[:len(_ENTRY_TAG)] != _ENTRY_TAG or head[len(_ENTRY_TAG):len(_ENTRY_TAG) + 64] != key.encode():
                return None
            values = np.lib.format.read_array(fh, allow_pickle=False)
    except Exception:   # noqa: BLE001 - unreadable or truncated: a bad entry is rebuilt
        return None
    if values.dtype != dtype or values.shape != tuple(shape) or \
            head[len(_ENTRY_TAG) + 64:].decode("ascii", "replace") != _digest(values):
        return None
    return values


def cached_field(world, h: float, band: float) -> "ClearanceField":
    """The field from the disk cache when a valid entry is there (its key, shape, type and
    checksum all match; anything else is rebuilt and the entry replaced), else built (and stored
    when it has at least ``CACHE_MIN_POINTS`` points)."""
    root = field_cache_dir()
    ny, nx = field_shape(world.bounds, h)
    if root is None or ny * nx < CACHE_MIN_POINTS:
        return ClearanceField(world, h, band)
    key = field_key(world, h, band)
    path = os.path.join(root, key + ".field")
    dtype = np.float32 if _lattice_factor(world, h) else np.float64
    values = _read_entry(path, key, (ny, nx), dtype)
    if values is not None:
        return ClearanceField(world, h, band, values=values)
    f = ClearanceField(world, h, band)
    try:
        os.makedirs(root, exist_ok=True)
        _write_entry(path, key, f.values)
    except OSError:
        pass                           # a read-only or full disk: the cache is an optimisation
    return f


def _lattice_factor(world, h: float) -> int:
    """``k`` when ``world`` is a grid map whose cells are ``k`` field cells of ``h`` each and whose
    bounds are the grid's extent (the exact distance transform applies); else 0."""
    g = world.grid
    if g is None or tuple(world.bounds) != tuple(float(v) for v in g.extent):
        return 0
    k = g.resolution / h
    return int(round(k)) if round(k) >= 1 and abs(k - round(k)) < 1e-9 * max(1.0, k) else 0


#: above this many cells across the band, scipy's full transform is cheaper than the banded one
BANDED_CELLS = 100


def grid_distance(occupied, k: int, h: float, band: float = math.inf) -> np.ndarray:
    """The exact distance (m, float32) from every lattice point of a grid's field (``k`` points
    per cell and side, spacing ``h``; shape ``(k ny + 1, k nx + 1)``) to the union of its
    occupied cells as closed squares (see :class:`ClearanceField`), clipped to ``band``: the
    banded separable transform of :mod:`nhplan._fields` (integer arithmetic, exact) when the band
    spans at most ``BANDED_CELLS`` cells, else scipy's exact Euclidean distance transform."""
    occ = np.asarray(occupied, dtype=bool)
    ny, nx = occ.shape
    if not occ.any():
        return np.full((k * ny + 1, k * nx + 1), band, dtype=np.float32)
    if math.isfinite(band):
        from nhplan._fields import band_cells, square_distance
        if band_cells(k, h, band) <= BANDED_CELLS:
            return square_distance(occ, k, h, band)
    from scipy.ndimage import distance_transform_edt
    sq = np.repeat(np.repeat(occ, k, axis=0), k, axis=1) if k > 1 else occ    # lattice squares
    inside = np.zeros((k * ny + 1, k * nx + 1), dtype=bool)
    for di in (0, 1):               # a lattice point is in the squares of its four neighbours
        for dj in (0, 1):
            inside[di:di + k * ny, dj:dj + k * nx] |= sq
    del sq
    D = distance_transform_edt(~inside)
    D *= h
    return D.astype(np.float32)


# ------------------------------------------------------------------------ queries
@dataclass
class Query:
    """A named planning problem. Poses are in radians, world frame."""

    name: str
    start: np.ndarray
    goal: np.ndarray
    entry: str = ""

    def states(self, vehicle) -> tuple[np.ndarray, np.ndarray]:
        """Start and goal as full states of ``vehicle`` (trailers aligned when omitted)."""
        out = []
        for which, pose in (("start", self.start), ("goal", self.goal)):
            if len(pose) not in (3, vehicle.n):
                names = ", ".join(vehicle.state_names)
                counts = "3" if vehicle.n == 3 else f"3 or {vehicle.n}"
                raise QueryError(f"expected {counts} numbers ({names}), got {len(pose)}",
                                 entry=f"{self.entry or self.name}.{which}")
            out.append(vehicle.input_state(pose))      # headings of any size wrapped
        return out[0], out[1]


@dataclass
class MapSpec:
    """A loaded map file: the world, its default vehicle spec (if any) and its queries."""

    world: World
    queries: list[Query] = field(default_factory=list)
    vehicle: Any = None       # a spec (preset name or mapping) to build lazily
    path: str = ""
    angles: str = "deg"
    description: str = ""
    #: a file beside the map that its queries came from (Bench-MR worlds' ``NAME_queries.json``)
    sidecar: str = ""

    @property
    def offset(self) -> tuple[float, float]:
        """File coordinates = world coordinates + offset (design.md, Local frame)."""
        return tuple(self.world.offset)

    def to_file(self, states) -> np.ndarray:
        """States (..., n) from the world frame to the file's frame (x and y shifted back)."""
        return to_file_frame(states, self.world.offset)

    def to_world(self, states) -> np.ndarray:
        """States (..., n) from the file's frame to the world frame."""
        return to_file_frame(states, (-self.world.offset[0], -self.world.offset[1]))

    def query(self, name: str) -> Query:
        for q in self.queries:
            if q.name == name:
                return q
        names = ", ".join(q.name for q in self.queries) or "none"
        raise QueryError(f"no query named {name!r}; queries in this map: {names}", file=self.path, entry="query")

    def default_vehicle(self):
        from nhplan.vehicles import Vehicle, vehicle_from_spec
        if self.vehicle is None:
            return Vehicle.preset("car")
        try:
            return vehicle_from_spec(self.vehicle, angles=self.angles)
        except NhplanError as e:
            raise e.within(file=self.path)


def to_file_frame(states, offset) -> np.ndarray:
    """``states`` with ``offset`` added to their x and y columns (a copy)."""
    s = np.array(states, dtype=float, copy=True)
    if s.size and any(offset):
        s[..., 0] += offset[0]
        s[..., 1] += offset[1]
    return s


def local_offset(bounds) -> tuple[float, float]:
    """The translation of a map into its local frame: (0, 0) near the origin, else the integer
    lower-left corner (integers are exact in a double, and x - offset is then exact too)."""
    xmin, ymin, xmax, ymax = bounds
    if max(abs(v) for v in bounds) <= LOCAL_FRAME_BEYOND:
        return (0.0, 0.0)
    return (float(math.floor(xmin)), float(math.floor(ymin)))


def check_extent(bounds, entry="bounds"):
    """Refuse maps too far from the origin or too large to plan on."""
    big = max(abs(v) for v in bounds)
    if big > MAX_COORDINATE:
        raise MapError(f"coordinates up to {big:.3g} m; nhplan plans within +-{MAX_COORDINATE:.0e} m "
                       "(a double keeps about 1e-6 m of resolution at 1e10 m)", entry=entry)
    w, h = bounds[2] - bounds[0], bounds[3] - bounds[1]
    if max(w, h) > MAX_EXTENT:
        raise MapError(f"the map is {w:.3g} x {h:.3g} m; at most {MAX_EXTENT:.0e} m on a side", entry=entry)


def _translated(world_args, queries, offset):
    """Polygons, circles and query poses moved by -offset (exact for integer offsets)."""
    import shapely
    polys, circles = world_args
    if not any(offset):
        return polys, circles, queries
    o = np.array(offset)
    polys = [shapely.transform(p, lambda c: c - o) for p in polys]
    circles = [(cx - o[0], cy - o[1], r) for cx, cy, r in circles]
    _shift_queries(queries, offset)
    return polys, circles, queries


def _shift_queries(queries, offset) -> None:
    """Move the queries' poses from the file's frame into the world frame (by -offset)."""
    for q in queries:
        q.start = to_file_frame(q.start, (-offset[0], -offset[1]))
        q.goal = to_file_frame(q.goal, (-offset[0], -offset[1]))


# ------------------------------------------------------------------------ loaders
_MAP_KEYS = ("nhplan", "name", "description", "angles", "bounds", "obstacles", "vehicle", "queries")


def _pose(value, entry, to_rad) -> np.ndarray:
    if isinstance(value, (list, tuple)) and len(value) > 64:
        raise MapError(f"expected a pose [x, y, yaw, ...], got {len(value)} numbers", entry=entry)
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        n = len(value) if isinstance(value, (list, tuple)) else None
        raise MapError("expected a pose [x, y, yaw, ...] of at least 3 numbers"
                       + (f", got {n}" if n is not None else f", got {value!r}"), entry=entry)
    v = numbers(value, entry, err=MapError)
    return np.array(v[:2] + [to_rad(a) for a in v[2:]])


def _polygon(value, entry):
    import shapely
    from shapely.validation import explain_validity
    if not isinstance(value, (list, tuple)):
        raise MapError(f"expected a list of [x, y] vertices, got {value!r}", entry=entry)
    pts = [numbers(p, f"{entry}[{i}]", 2, MapError, "vertex [x, y]") for i, p in enumerate(value)]
    if len(pts) >= 2 and pts[0] == pts[-1]:
        pts = pts[:-1]
    if len(pts) < 3:
        raise MapError(f"needs at least 3 vertices, got {len(pts)}", entry=entry)
    poly = shapely.Polygon(pts)
    if not poly.is_valid:
        raise MapError(f"not a simple polygon ({explain_validity(poly)})", entry=entry)
    if poly.area <= 0:
        raise MapError("has zero area (collinear vertices)", entry=entry)
    return shapely.orient_polygons(poly) if hasattr(shapely, "orient_polygons") else poly


def _obstacle(value, entry, to_rad):
    import shapely
    kinds = ("polygon", "rectangle", "circle")
    if not isinstance(value, dict):
        raise MapError(f"expected one of {', '.join(kinds)} as a mapping, got {value!r}", entry=entry)
    present = [k for k in value if k in kinds]
    unknown = [k for k in value if k not in kinds]
    if unknown:
        raise MapError(f"unknown obstacle kind {unknown[0]!r}; each obstacle is exactly one of "
                       f"{', '.join(kinds)}", entry=entry)
    if len(present) != 1:
        raise MapError(f"each obstacle is exactly one of {', '.join(kinds)}; got "
                       + (" and ".join(present) if present else "none"), entry=entry)
    kind = present[0]
    e = f"{entry}.{kind}"
    v = value[kind]
    if kind == "polygon":
        return "polygon", _polygon(v, e)
    if kind == "rectangle":
        v = mapping(v, e, ("center", "size", "yaw"), required=("center", "size"), err=MapError)
        cx, cy = numbers(v["center"], f"{e}.center", 2, MapError)
        L, W = numbers(v["size"], f"{e}.size", 2, MapError)
        if L <= 0 or W <= 0:
            raise MapError(f"sizes must be positive, got [{L:g}, {W:g}]", entry=f"{e}.size")
        yaw = to_rad(number(v.get("yaw", 0.0), f"{e}.yaw", MapError))
        from nhplan.geometry import rectangle_corners
        c = rectangle_corners(np.array([cx, cy, yaw]), -L / 2, L / 2, W / 2)
        return "polygon", shapely.Polygon(c)
    v = mapping(v, e, ("center", "radius"), required=("center", "radius"), err=MapError)
    cx, cy = numbers(v["center"], f"{e}.center", 2, MapError)
    r = positive(v["radius"], f"{e}.radius", MapError)
    return "circle", (cx, cy, r)


def load_format1(doc: dict, path: str) -> MapSpec:
    """Map format 1 (docs/design.md, "Map format 1")."""
    mapping(doc, "", _MAP_KEYS, err=MapError)
    if "nhplan" not in doc:
        raise MapError("missing format version: add 'nhplan: 1' at the top")
    ver = doc["nhplan"]
    if ver != FORMAT_VERSION or isinstance(ver, bool):
        raise MapError(f"unsupported format version {ver!r}; this nhplan reads version {FORMAT_VERSION}",
                       entry="nhplan")
    angles = doc.get("angles", "deg")
    if angles not in ("deg", "rad"):
        raise MapError(f"expected 'deg' or 'rad', got {angles!r}", entry="angles")
    to_rad = math.radians if angles == "deg" else float
    if "bounds" not in doc:
        raise MapError("missing required key 'bounds' ([xmin, ymin, xmax, ymax])")
    b = numbers(doc["bounds"], "bounds", 4, MapError)
    if b[0] >= b[2]:
        raise MapError(f"xmin ({b[0]:g}) must be less than xmax ({b[2]:g})", entry="bounds")
    if b[1] >= b[3]:
        raise MapError(f"ymin ({b[1]:g}) must be less than ymax ({b[3]:g})", entry="bounds")
    check_extent(b)
    obs = doc.get("obstacles") or []
    if not isinstance(obs, list):
        raise MapError("expected a list of obstacles", entry="obstacles")
    polys, circles = [], []
    for i, o in enumerate(obs):
        kind, g = _obstacle(o, f"obstacles[{i}]", to_rad)
        (polys if kind == "polygon" else circles).append(g)
    name = doc.get("name", os.path.splitext(os.path.basename(path))[0])
    if not isinstance(name, (str, int, float)) or isinstance(name, bool):
        raise MapError(f"expected a name, got {type(name).__name__}", entry="name")
    queries = []
    qs = doc.get("queries") or []
    if not isinstance(qs, list):
        raise MapError("expected a list of queries", entry="queries")
    seen = set()
    for i, q in enumerate(qs):
        e = f"queries[{i}]"
        q = mapping(q, e, ("name", "start", "goal", "description"), required=("start", "goal"), err=MapError)
        qname = query_name(q.get("name", f"query{i + 1}"), f"{e}.name")
        if qname in seen:
            raise MapError(f"duplicate query name {qname!r}", entry=f"{e}.name")
        seen.add(qname)
        e = f"queries[{qname}]"
        queries.append(Query(qname, _pose(q["start"], f"{e}.start", to_rad),
                             _pose(q["goal"], f"{e}.goal", to_rad), entry=e))
    veh = doc.get("vehicle")
    if veh is not None and not isinstance(veh, (str, dict)):
        raise MapError("expected a preset name or a vehicle mapping", entry="vehicle")
    desc = doc.get("description", "")
    if not isinstance(desc, (str, int, float)):
        raise MapError(f"expected text, got {type(desc).__name__}", entry="description")
    offset = local_offset(b)
    polys, circles, queries = _translated((polys, circles), queries, offset)
    bw = (b[0] - offset[0], b[1] - offset[1], b[2] - offset[0], b[3] - offset[1])
    world = World(bw, polys, circles, name=str(name), offset=offset)
    return MapSpec(world, queries, veh, path, angles, str(desc))


_NAME_OK = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-")


def query_name(value, entry) -> str:
    """A query name: it becomes part of output file names, so letters, digits, '.', '_', '-' only."""
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise MapError(f"expected a name, got {value!r}"[:120], entry=entry)
    name = str(value)
    if not name or len(name) > 100 or not set(name) <= _NAME_OK or name.startswith("."):
        raise MapError(f"query names may hold letters, digits, '.', '_' and '-' (up to 100, not starting "
                       f"with '.'), got {name[:60]!r}", entry=entry)
    return name


def load_ros(doc: dict, path: str) -> MapSpec:
    """A ROS map_server YAML + image (docs/design.md, "Map format 1": other formats)."""
    keys = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
    mapping(doc, "", keys, required=("image", "resolution", "origin"), err=MapError)
    res = positive(doc["resolution"], "resolution", MapError)
    if not 1e-4 <= res <= 1e3:
        raise MapError(f"expected metres per cell between 1e-4 and 1e3, got {res:g}", entry="resolution")
    origin = numbers(doc["origin"], "origin", 3, MapError)
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"expected 0 or 1, got {negate!r}", entry="negate")
    occ_t = number(doc.get("occupied_thresh", 0.65), "occupied_thresh", MapError)
    free_t = number(doc.get("free_thresh", 0.196), "free_thresh", MapError)
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise MapError(f"expected trinary, scale or raw, got {mode!r}", entry="mode")
    img_name = doc["image"]
    if not isinstance(img_name, str):
        raise MapError(f"expected a file name, got {img_name!r}", entry="image")
    img_path = os.path.join(os.path.dirname(path), img_name)
    if not os.path.exists(img_path):
        raise MapError(f"image file {img_path!r} does not exist", entry="image")
    import io
    from PIL import Image
    try:
        raw = read_bytes(img_path, MapError)
    except MapError as e:
        raise MapError(f"image file {img_path!r}: {e.message}", entry="image") from None
    try:
        with Image.open(io.BytesIO(raw)) as im:
            if im.width * im.height > MAX_GRID_CELLS:
                raise MapError(f"image of {im.width} x {im.height} pixels; at most {MAX_GRID_CELLS:,} cells",
                               entry="image")
            if im.width * im.height == 0:
                raise MapError("the image has no pixels", entry="image")
            a = np.asarray(im.convert("L") if im.mode not in ("L", "I", "I;16") else im, dtype=float)
    except MapError:
        raise
    except Exception as e:  # PIL raises many kinds  # noqa: BLE001
        msg = " ".join(str(e).split())[:200]
        raise MapError(f"cannot read image {img_path!r}: {msg}", entry="image") from None
    # nav2 map_io semantics: p >= occupied_thresh -> 100, p <= free_thresh -> 0, else -1 (unknown)
    if mode == "raw":
        occ = np.where((a >= 0) & (a <= 100), a, -1).astype(np.int8)
    else:
        p = a / 255.0 if negate else (255.0 - a) / 255.0
        occ = np.full(a.shape, -1, dtype=np.int8)
        if mode == "scale":
            mid = (p > free_t) & (p < occ_t)
            occ[mid] = np.rint(100 * (p[mid] - free_t) / (occ_t - free_t)).astype(np.int8)
        occ[p >= occ_t] = 100
        occ[p <= free_t] = 0
    occupancy = np.ascontiguousarray(occ[::-1])  # row 0 of the grid is the bottom image row
    occupied = occupancy != 0  # unknown and partly occupied cells count as obstacles
    grid = OccupancyGrid(occupied, res, (origin[0], origin[1]), occupancy=occupancy)
    if origin[2] != 0:
        warnings.warn(f"{path}: origin yaw {origin[2]:g} is ignored (as map_server's consumers do)")
    return MapSpec(_grid_world(grid, os.path.splitext(os.path.basename(path))[0]), [], None, path, "rad")


def _grid_world(grid: OccupancyGrid, name: str, queries=()) -> World:
    """A world of a grid map, in its local frame, refusing grids too large or too fragmented."""
    check_extent(grid.extent, "origin")
    offset = local_offset(grid.extent)
    if any(offset):
        grid.origin = (grid.origin[0] - offset[0], grid.origin[1] - offset[1])
        _shift_queries(queries, offset)
    runs = grid.runs()
    if runs > MAX_GRID_RUNS:
        raise MapError(f"the grid's occupied cells form {runs:,} row runs; nhplan checks at most "
                       f"{MAX_GRID_RUNS:,} exactly (noise-like maps: smooth or threshold them first)")
    return World(grid.extent, grid.rectangles(), grid=grid, name=name, offset=offset)


def load_movingai(path: str, scale: float = 1.0) -> MapSpec:
    """A MovingAI ``.map`` (cell (0, 0) upper left, x = column), queries from ``.map.scen``."""
    lines = read_text(path, MapError).splitlines()
    header, i = {}, 0
    while i < len(lines) and lines[i].strip() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0]] = parts[1]
        elif parts:
            raise MapError(f"bad header line {lines[i][:60]!r}", file=path, entry=f"line {i + 1}")
        i += 1
    try:
        H, W = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise MapError("header needs 'height H' and 'width W' before 'map'", file=path) from None
    if H < 1 or W < 1:
        raise MapError(f"height and width must be at least 1, got {H} x {W}", file=path)
    if H * W > MAX_GRID_CELLS:
        raise MapError(f"{W} x {H} cells; at most {MAX_GRID_CELLS:,}", file=path)
    rows = lines[i + 1:i + 1 + H]
    if len(rows) != H or any(len(r) < W for r in rows):
        raise MapError(f"expected {H} rows of {W} characters after 'map'", file=path)
    chars = np.frombuffer("".join(r[:W] for r in rows).encode("utf-32-le"), dtype=np.uint32).reshape(H, W)
    free = (chars == ord(".")) | (chars == ord("G"))
    grid = OccupancyGrid(np.ascontiguousarray(~free[::-1]), scale)
    queries = []
    scen = path + ".scen"
    if os.path.lexists(scen):
        queries = parse_scen(scen, H, scale)
    world = _grid_world(grid, os.path.basename(path), queries)
    return MapSpec(world, queries, None, path, "rad")


def parse_scen(path: str, height: int, scale: float = 1.0) -> list[Query]:
    """MovingAI scenarios; lines that do not parse are skipped with one warning."""
    out, bad = [], 0
    for ln, line in enumerate(read_text(path, MapError).splitlines(), 1):
        parts = line.split("\t")
        if ln == 1 and line.startswith("version"):
            continue
        try:
            sx, sy, gx, gy = (int(parts[k]) for k in (4, 5, 6, 7))
            if not math.isfinite(float(parts[8])):
                raise ValueError
        except (IndexError, ValueError):
            if line.strip():
                bad += 1
            continue

        def pose(cx, cy):
            return np.array([(cx + 0.5) * scale, (height - cy - 0.5) * scale, 0.0])
        out.append(Query(f"scen{len(out)}", pose(sx, sy), pose(gx, gy), entry=f"line {ln}"))
    if bad:
        warnings.warn(f"{path}: skipped {bad} line(s) that are not scenarios")
    return out


def load_tpcap(path: str, margin: float = 5.0) -> MapSpec:
    """A TPCAP case (one CSV line; radians; rear-axle poses), in a local frame."""
    import shapely
    text = read_text(path, MapError)
    try:
        V = [float(t) for t in text.replace("\n", ",").split(",") if t.strip()]
    except ValueError as e:
        raise MapError(f"not a TPCAP case: {' '.join(str(e).split())[:120]}", file=path) from None
    if len(V) < 7 or not all(math.isfinite(v) for v in V):
        raise MapError("not a TPCAP case: needs x0, y0, th0, xf, yf, thf, N, ...", file=path)
    if V[6] != int(V[6]) or not 0 <= V[6] <= len(V):
        raise MapError(f"the obstacle count N = {V[6]:g} is not a whole number up to the numbers given",
                       file=path)
    n = int(V[6])
    counts = V[7:7 + n]
    if len(counts) != n or any(c != int(c) or c < 0 for c in counts):
        raise MapError(f"expected {n} whole vertex counts after N", file=path)
    counts = [int(c) for c in counts]
    if len(V) != 7 + n + 2 * sum(counts):
        raise MapError(f"expected {7 + n + 2 * sum(counts)} numbers for {n} obstacles, got {len(V)}", file=path)
    check_extent([min(V[0], V[3]), min(V[1], V[4]), max(V[0], V[3]), max(V[1], V[4])], "case")
    ox, oy = round(V[0]), round(V[1])  # local frame: coordinates near 1e9 lose precision
    k = 7 + n
    polys = []
    for i, c in enumerate(counts):
        pts = np.array(V[k:k + 2 * c]).reshape(c, 2) - (ox, oy)
        k += 2 * c
        if c < 3:
            raise MapError(f"needs at least 3 vertices, got {c}", file=path, entry=f"obstacle {i + 1}")
        if np.abs(pts).max() > MAX_EXTENT:
            raise MapError(f"lies more than {MAX_EXTENT:.0e} m from the start", file=path, entry=f"obstacle {i + 1}")
        p = shapely.Polygon(pts)
        if not p.is_valid:
            p = p.buffer(0)
        if p.is_empty or p.area <= 0:
            raise MapError("has zero area (collinear vertices)", file=path, entry=f"obstacle {i + 1}")
        polys.extend(getattr(p, "geoms", [p]))
    from nhplan.geometry import wrap_angle
    start = np.array([V[0] - ox, V[1] - oy, float(wrap_angle(V[2]))])
    goal = np.array([V[3] - ox, V[4] - oy, float(wrap_angle(V[5]))])
    pts = np.vstack([start[:2], goal[:2]] + [np.asarray(p.exterior.coords) for p in polys])
    lo, hi = pts.min(0) - margin, pts.max(0) + margin
    world = World((lo[0], lo[1], hi[0], hi[1]), polys, name=os.path.basename(path), offset=(ox, oy))
    return MapSpec(world, [Query("case", start, goal, entry="case")], "tpcap", path, "rad")


def _load_yaml(path: str) -> MapSpec:
    """A YAML map: ROS map_server when it names an ``image`` (and no ``nhplan`` version), else format 1."""
    doc = read_yaml(path, MapError)
    if isinstance(doc, dict) and "image" in doc and "nhplan" not in doc:
        return load_ros(doc, path)
    if not isinstance(doc, dict):
        raise MapError("expected a mapping with 'nhplan: 1' at the top"
                       + ("" if doc is None else f", got {type(doc).__name__}"))
    return load_format1(doc, path)


#: map loaders by file suffix; each takes the path and returns a MapSpec
LOADERS: dict[str, Callable[[str], MapSpec]] = {
    ".yaml": _load_yaml, ".yml": _load_yaml, ".map": load_movingai, ".csv": load_tpcap,
    ".svg": lambda p: _load_svg(p)}


def _load_svg(path: str) -> MapSpec:
    from nhplan.svgworld import load_svg
    return load_svg(path)


def load_map(path: str | os.PathLike) -> MapSpec:
    """Load any supported map file (chosen by suffix, see :data:`LOADERS`, and content).

    Raises
    ------
    MapError
        One line naming the file, the entry and the problem.
    """
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if not os.path.exists(p):
        raise MapError("no such file", file=p)
    loader = LOADERS.get(ext)
    if loader is None:
        raise MapError(f"unknown map format {ext!r}; expected .yaml (nhplan or ROS), .map (MovingAI) "
                       "or .csv (TPCAP) or .svg (Bench-MR)", file=p)
    try:
        return loader(p)
    except NhplanError as e:
        raise e.within(file=p)
