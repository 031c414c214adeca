"""Collision checking on a 40 m x 40 m map with 50 obstacles at 0.05 m resolution.

Measures, in one run on this machine:
  * vectorised fast check: poses per second (target >= 1,000,000);
  * scalar fast check: microseconds per call (target <= 5 us);
  * the exact shapely check, for scale;
  * on 100,000 random poses: false frees of the fast check against the exact check
    (must be 0) and the share of poses with exact clearance > 2 cells that the
    fast check rejects (target < 2 %).

Run:  python benchmarks/bench_collision.py [--poses 100000]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
from conftest import random_world  # noqa: E402
from _common import best_of, machine, print_table  # noqa: E402

from nhplan.collision import CollisionChecker  # noqa: E402
from nhplan.vehicles import Vehicle  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=100_000)
    ap.add_argument("--vehicle", default="car")
    args = ap.parse_args()
    world = random_world(0)
    t = time.perf_counter()
    cc = CollisionChecker(world, Vehicle.preset(args.vehicle), cell=0.05)
    t_field = time.perf_counter() - t
    rng = np.random.default_rng(1)
    N = args.poses
    S = np.c_[rng.uniform(0, 40, N), rng.uniform(0, 40, N), rng.uniform(-np.pi, np.pi, N)]
    cc.valid(S[:10])  # compile / load the kernel
    big = np.tile(S, (10, 1))
    tv, tv_med = best_of(lambda: cc.valid(big))
    L = S[:20000].tolist()
    f = cc.scalar_checker()
    ts, ts_med = best_of(lambda: [f(x, y, th) for x, y, th in L])
    ti, _ = best_of(lambda: [cc.is_valid(q) for q in L], reps=3)
    te, _ = best_of(lambda: cc.exact_valid(S[:20000]), reps=2)
    fast = cc.valid(S)
    exact = cc.exact_valid(S)
    clear = cc.clearance(S)
    two_cells = clear > 2 * cc.field.h
    false_free = int(np.sum(fast & ~exact))
    false_reject = float(np.sum(~fast & two_cells) / max(1, two_cells.sum()))
    rows = [
        ("clearance field build (801 x 801 points)", f"{t_field * 1e3:.0f} ms", ""),
        ("fast check, vectorised (numba)", f"{len(big) / tv / 1e6:.2f} M poses/s", ">= 1 M poses/s"),
        ("fast check, scalar closure (OMPL callback)", f"{ts / len(L) * 1e6:.2f} us/call", "<= 5 us"),
        ("fast check, scalar is_valid(state)", f"{ti / len(L) * 1e6:.2f} us/call", ""),
        ("exact check, shapely, vectorised", f"{20000 / te / 1e3:.0f} k poses/s", ""),
        (f"false frees on {N:,} random poses", f"{false_free}", "0"),
        (f"rejected among poses with clearance > 2 cells ({two_cells.sum():,})", f"{100 * false_reject:.3f} %", "< 2 %"),
        ("share of random poses free (exact)", f"{100 * exact.mean():.1f} %", ""),
    ]
    print(f"machine: {machine()}")
    print(f"vehicle {args.vehicle}: {sum(len(d[2]) for d in cc.disks)} covering disks, overshoot {cc.overshoot:.3f} m,"
          f" grid {cc.field.h} m\n")
    print_table(("measure", "value", "target"), rows)


if __name__ == "__main__":
    main()
