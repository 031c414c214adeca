"""City-sized maps: set-up time and memory, old and new side by side, and per-query time.

Generated maps (street grids of city blocks with buildings, 1 m cells, MovingAI format, written
to a temporary folder) and random polygon worlds; every figure is measured in this run:

* grid maps: the old set-up (the field from the cells' polygons, per polygon edge in numpy, at
  the old default resolution; nhplan 0.1's code, reproduced below), a plain
  ``scipy.ndimage.distance_transform_edt`` of the map at the new resolution (the reference the
  issue sets), and the new set-up (load + field, cold and from the disk cache), each in a fresh
  process with its peak memory above the process' baseline;
* an easy query (one street) on the largest map: time to the first certified path after
  set-up, and the whole ``nhplan plan`` command, cold and with a warm cache;
* the fast check on the grid map: false frees and rejections among poses with exact clearance
  over two cells, 100,000 random poses;
* polygon worlds of 10 ... 10,000 random obstacles in 200 x 200 m (nested: each the first n of
  one sequence): set-up and the median time to the first certified path over 20 fixed easy
  queries of a disc robot, free in the densest world.

``python benchmarks/bench_scale.py [--sizes 1024,2048] [--polygons 10,100,1000,10000]``
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from _common import in_fresh_process, machine, median, print_table

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


# ---------------------------------------------------------------------------- maps
def city(n: int, seed: int = 0) -> np.ndarray:
    """An ``n x n`` occupancy grid (True: occupied): blocks of 40-90 m between streets 10-18 m
    wide, each block filled with buildings separated by 2-6 m alleys; row 0 at the top."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), dtype=bool)

    def cuts():
        out, x = [], int(rng.integers(8, 20))
        while x < n:
            w = int(rng.integers(40, 91))
            out.append((x, min(n, x + w)))
            x += w + int(rng.integers(10, 19))
        return out
    for r0, r1 in cuts():
        for c0, c1 in cuts():
            y = r0
            while y < r1:
                h = int(rng.integers(8, 30))
                x = c0
                while x < c1:
                    w = int(rng.integers(8, 30))
                    occ[y:min(r1, y + h), x:min(c1, x + w)] = True
                    x += w + int(rng.integers(2, 7))
                y += h + int(rng.integers(2, 7))
    return occ


def write_movingai(path: str, occ: np.ndarray) -> None:
    rows = np.where(occ, "@", ".")
    with open(path, "w") as fh:
        fh.write(f"type octile\nheight {occ.shape[0]}\nwidth {occ.shape[1]}\nmap\n")
        fh.write("\n".join("".join(r) for r in rows) + "\n")


def easy_query(occ: np.ndarray):
    """A start and goal 30 m apart along a free street row (file frame: y up from the bottom)."""
    n = occ.shape[0]
    free_rows = [i for i in range(n // 2, n - 20) if not occ[i - 6:i + 7, n // 4:n // 4 + 60].any()]
    i = free_rows[0]
    y = n - i - 0.5
    return (n / 4 + 10.0, y, 0.0), (n / 4 + 40.0, y, 0.0)


def obstacles(n: int, size: float = 200.0, seed: int = 7):
    """The first ``n`` of one fixed sequence of random rectangles 0.2-0.8 m across, any
    orientation, in a ``size`` x ``size`` m world (so the worlds are nested: the queries free in
    the densest are free in all)."""
    import shapely
    from nhplan.geometry import rectangle_corners
    from nhplan.world import World
    rng = np.random.default_rng(seed)
    c = rng.uniform(1.0, size - 1.0, (10_000, 2))
    L = rng.uniform(0.2, 0.8, (10_000, 2))
    th = rng.uniform(0, np.pi, 10_000)
    polys = [shapely.Polygon(rectangle_corners(np.r_[c[i], th[i]], -L[i, 0] / 2, L[i, 0] / 2, L[i, 1] / 2))
             for i in range(n)]
    return World((0, 0, size, size), polys, name=f"random{n}")


# ---------------------------------------------------------------------------- the old set-up
def old_polygons(grid):
    """nhplan 0.1's grid obstacles: one box per row run, then their union."""
    import shapely
    occ = grid.occupied
    boxes, r, (x0, y0) = [], grid.resolution, grid.origin
    for i in range(occ.shape[0]):
        d = np.diff(np.concatenate([[False], occ[i], [False]]).astype(np.int8))
        for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)):
            boxes.append(shapely.box(x0 + a * r, y0 + i * r, x0 + b * r, y0 + (i + 1) * r))
    u = shapely.union_all(boxes)
    return list(getattr(u, "geoms", [u]))


def old_field(world, h, band=3.0):
    """nhplan 0.1's field: per polygon, per edge, numpy over the polygon's window."""
    import shapely
    xmin, ymin, xmax, ymax = world.bounds
    nx = int(math.ceil((xmax - xmin) / h - 1e-9)) + 1
    ny = int(math.ceil((ymax - ymin) / h - 1e-9)) + 1
    xs, ys = xmin + h * np.arange(nx), ymin + h * np.arange(ny)
    E = np.minimum(np.minimum(np.minimum(ys - ymin, ymax - ys)[:, None], np.minimum(xs - xmin, xmax - xs)[None, :]),
                   band)
    for poly in world.polygons:
        bx0, by0, bx1, by1 = poly.bounds
        j0, j1 = max(0, int((bx0 - band - xmin) / h)), min(nx, int(math.ceil((bx1 + band - xmin) / h)) + 1)
        i0, i1 = max(0, int((by0 - band - ymin) / h)), min(ny, int(math.ceil((by1 + band - ymin) / h)) + 1)
        X, Y = xs[None, j0:j1], ys[i0:i1, None]
        D = np.full((i1 - i0, j1 - j0), band)
        for ring in [poly.exterior] + list(poly.interiors):
            c = np.asarray(ring.coords)
            for (ax, ay), (bx, by) in zip(c[:-1], c[1:]):
                ex, ey = bx - ax, by - ay
                ll = ex * ex + ey * ey
                t = np.clip(((X - ax) * ex + (Y - ay) * ey) / ll, 0.0, 1.0)
                np.minimum(D, np.hypot(X - ax - t * ex, Y - ay - t * ey), out=D)
        D[shapely.contains_xy(poly, np.broadcast_to(X, D.shape), np.broadcast_to(Y, D.shape))] = 0.0
        np.minimum(E[i0:i1, j0:j1], D, out=E[i0:i1, j0:j1])
    return E


# ---------------------------------------------------------------------------- measured in fresh processes
def _rss_mb():
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def setup_worker(kind, path, h, conn):
    """One set-up, timed, with the process' peak memory above its baseline after imports."""
    import nhplan.world as W

    base = _rss_mb()
    t0 = time.perf_counter()
    out = {}
    if kind == "edt":
        from scipy.ndimage import distance_transform_edt
        spec = W.load_map(path)
        occ = spec.world.grid.occupied
        k = int(round(spec.world.grid.resolution / h))
        t0 = time.perf_counter()
        inside = np.repeat(np.repeat(occ, k, 0), k, 1)
        distance_transform_edt(~inside)
    elif kind == "old":
        W.set_field_cache(False)
        grid = W.load_map(path).world.grid          # the cells as read; the old obstacles and field:
        t0 = time.perf_counter()
        old_field(W.World(grid.extent, old_polygons(grid)), h)
    else:                     # "new" (cache off) or "cached" (cache on, filled by an earlier run)
        from nhplan.collision import CollisionChecker
        from nhplan.vehicles import Vehicle
        W.set_field_cache(kind == "cached")
        spec = W.load_map(path)
        f = CollisionChecker(spec.world, Vehicle.preset("car")).field      # the plan's own field
        out["h"] = f.h
        out["points"] = f.values.size
    out["time"] = time.perf_counter() - t0
    out["peak_mb"] = _rss_mb() - base
    conn.send(out)
    conn.close()


def grid_rows(sizes, tmp):
    rows, extra = [], {}
    for n in sizes:
        occ = city(n, seed=n)
        path = os.path.join(tmp, f"city_{n}.map")
        write_movingai(path, occ)
        os.environ["NHPLAN_CACHE_DIR"] = os.path.join(tmp, "cache")
        new = in_fresh_process(setup_worker, "new", path, 0.0)
        edt = in_fresh_process(setup_worker, "edt", path, new["h"])
        old_h = max(0.05, math.sqrt(n * n / 4.0e6))
        old = in_fresh_process(setup_worker, "old", path, old_h)
        in_fresh_process(setup_worker, "cached", path, 0.0)          # fills the cache
        warm = in_fresh_process(setup_worker, "cached", path, 0.0)
        rows.append([f"city {n} x {n} (1 m cells)", f"{old['time']:.2f} s at {old_h:.3f} m ({old['peak_mb']:.0f} MB)",
                     f"{edt['time']:.2f} s ({edt['peak_mb']:.0f} MB)",
                     f"{new['time']:.2f} s at {new['h']:.4g} m, {new['points'] / 1e6:.1f} M points "
                     f"({new['peak_mb']:.0f} MB)", f"{warm['time']:.2f} s",
                     f"{new['time'] / edt['time']:.2f}"])
        extra[n] = (path, occ)
    return rows, extra


def query_worker(path, start, goal, conn):
    import nhplan
    from nhplan.planning import plan
    import nhplan.world as W
    W.set_field_cache(False)
    from nhplan.collision import CollisionChecker, warm_up
    spec = nhplan.load_map(path)
    veh = spec.default_vehicle()
    cc = CollisionChecker(spec.world, veh)
    cc.field                                        # set-up, not part of the query
    warm_up()
    t0 = time.perf_counter()
    r = plan(spec.world, veh, spec.to_world(np.array(start)), spec.to_world(np.array(goal)), optimize=False,
             checker=cc)
    conn.send({"status": str(r.status), "first": r.metrics["time_s"].get("first_path", math.nan),
               "wall": time.perf_counter() - t0})
    conn.close()


def command(path, start, goal, cache):
    q = [f"--start={start[0]},{start[1]},0", f"--goal={goal[0]},{goal[1]},0"]
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "nhplan", "-q", "plan", "--map", path, *q, "--restarts", "0",
                        "--cache" if cache else "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    return time.perf_counter() - t0, r.returncode


def check_worker(path, conn):
    """The collision benchmark's fast-check measures on a grid map."""
    import nhplan
    from nhplan.collision import CollisionChecker
    from nhplan.vehicles import Vehicle
    spec = nhplan.load_map(path)
    cc = CollisionChecker(spec.world, Vehicle.preset("car"))
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = spec.world.bounds
    S = np.c_[rng.uniform(x0, x1, 100_000), rng.uniform(y0, y1, 100_000), rng.uniform(-np.pi, np.pi, 100_000)]
    fast, exact = cc.valid(S), cc.exact_valid(S)
    clear = cc.clearance(S[exact]) if exact.any() else np.zeros(0)
    two = clear > 2 * cc.field.h
    rejected = float(np.mean(~fast[exact][two])) if two.any() else math.nan
    conn.send({"false_free": int(np.sum(fast & ~exact)), "rejected": rejected, "two": int(two.sum()),
               "h": cc.field.h})
    conn.close()


def easy_polygon_queries(count: int = 20):
    """``count`` fixed queries, free in the densest world: a disc robot's start and goal 6 m
    apart along x, the straight corridor between them clear by 0.3 m."""
    from nhplan.collision import CollisionChecker
    from nhplan.vehicles import Vehicle
    cc = CollisionChecker(obstacles(10_000), Vehicle.preset("point"))
    rng = np.random.default_rng(3)
    out = []
    while len(out) < count:
        x, y = rng.uniform(5, 189), rng.uniform(5, 195)
        line = np.c_[np.linspace(x, x + 6, 40), np.full(40, y), np.zeros(40)]
        if cc.exact_valid(line).all() and cc.clearance(line).min() > 0.3:
            out.append((line[0], line[-1]))
    return out


def polygon_worker(n, queries, conn):
    from nhplan.collision import CollisionChecker, warm_up
    from nhplan.planning import plan
    from nhplan.vehicles import Vehicle
    import nhplan.world as W
    W.set_field_cache(False)
    w = obstacles(n)
    veh = Vehicle.preset("point")
    warm_up()
    t0 = time.perf_counter()
    cc = CollisionChecker(w, veh)
    cc.field
    setup = time.perf_counter() - t0
    firsts = []
    for k, (a, b) in enumerate(queries):
        r = plan(w, veh, a, b, optimize=False, checker=cc, seed=k)
        firsts.append(r.metrics["time_s"]["first_path"] if r.solved else math.nan)
    conn.send({"setup": setup, "first": median(firsts), "solved": int(np.isfinite(firsts).sum()),
               "points": cc.field.values.size})
    conn.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1024,2048")
    ap.add_argument("--polygons", default="10,100,1000,10000")
    args = ap.parse_args()
    sizes = [int(v) for v in args.sizes.split(",") if v]
    with tempfile.TemporaryDirectory() as tmp:
        print(f"Machine: {machine()}; every figure from this run.\n")
        rows, maps = grid_rows(sizes, tmp)
        print_table(("grid map", "old set-up (peak)", "plain scipy EDT at the new resolution (peak)",
                     "new set-up: load + field (peak)", "new, warm disk cache", "new / EDT"), rows)
        n = max(maps)
        path, occ = maps[n]
        start, goal = easy_query(occ)
        q = in_fresh_process(query_worker, path, start, goal)
        small = os.path.join(ROOT, "maps", "parking.yaml")
        t_small, _ = command(small, (4.0, 4.0), (10.0, 4.0), cache=False)
        cold, rc1 = command(path, start, goal, cache=False)
        command(path, start, goal, cache=True)
        warm, rc2 = command(path, start, goal, cache=True)
        print(f"\nEasy query on city {n} (one street, {start[:2]} -> {goal[:2]}): {q['status']}, first certified "
              f"path {q['first']:.3f} s after set-up.")
        print(f"Whole `nhplan plan` on it: cold {cold:.2f} s (exit {rc1}), warm cache {warm:.2f} s (exit {rc2}); "
              f"the command on a small map: {t_small:.2f} s.")
        chk = in_fresh_process(check_worker, path)
        print(f"Fast check on city {n} (field {chk['h']:.4g} m): {chk['false_free']} false frees on 100,000 random "
              f"poses; {100 * chk['rejected']:.2f} % rejected among the {chk['two']:,} free poses with clearance "
              f"> 2 cells.\n")
    prow = []
    queries = easy_polygon_queries()
    for m in [int(v) for v in args.polygons.split(",") if v]:
        r = in_fresh_process(polygon_worker, m, queries)
        prow.append([f"{m:,}", f"{r['setup']:.2f} s ({r['points'] / 1e6:.1f} M points)", f"{r['first']:.4f} s",
                     f"{r['solved']}/{len(queries)}"])
    print_table(("random obstacles 0.2-0.8 m in 200 x 200 m (disc robot)", "set-up (field)",
                 "median first certified path", "easy queries solved"), prow)


if __name__ == "__main__":
    main()
