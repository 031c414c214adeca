"""Reeds-Shepp / Dubins distance throughput against OMPL called from Python, and the
cost of building and sampling one path, measured side by side in one run.

Run:  python benchmarks/bench_steering.py [--pairs 100000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from ompl import base as ob

from _common import best_of, machine, print_table
from nhplan.steering import Dubins, ReedsShepp


def best(fn, reps=5):
    return best_of(fn, reps)[0]


def ompl_loop(space, a, b):
    s0, s1 = space.allocState(), space.allocState()
    d = space.distance
    out = []
    for (x0, y0, t0), (x1, y1, t1) in zip(a.tolist(), b.tolist()):
        s0.setXY(x0, y0); s0.setYaw(t0)
        s1.setXY(x1, y1); s1.setYaw(t1)
        out.append(d(s0, s1))
    return out


def ompl_distance_only(space, a, b):
    """OMPL's cost with the states prepared beforehand (its floor from Python)."""
    s0 = [space.allocState() for _ in range(len(a))]
    s1 = [space.allocState() for _ in range(len(a))]
    for s, (x, y, t) in zip(s0, a.tolist()):
        s.setXY(x, y); s.setYaw(t)
    for s, (x, y, t) in zip(s1, b.tolist()):
        s.setXY(x, y); s.setYaw(t)
    d = space.distance
    return lambda: [d(p, q) for p, q in zip(s0, s1)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100_000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    n = args.pairs
    a = np.c_[rng.uniform(-20, 20, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    b = np.c_[rng.uniform(-20, 20, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    rows = []
    for name, cls, space in (("Reeds-Shepp", ReedsShepp, ob.ReedsSheppStateSpace(2.0)),
                             ("Dubins", Dubins, ob.DubinsStateSpace(2.0))):
        st = cls(2.0)
        st.distance(a[:10], b[:10])  # compile / load the kernel
        ours = best(lambda: st.distance(a, b))
        theirs = best(lambda: ompl_loop(space, a, b), reps=3)
        floor_fn = ompl_distance_only(space, a[:20000], b[:20000])
        floor = best(floor_fn, reps=3) * n / 20000
        agree = np.max(np.abs(st.distance(a, b) - np.array(ompl_loop(space, a, b))))
        rows.append((f"{name} distance, {n:,} pairs: nhplan batch", f"{n / ours / 1e6:.1f} M/s", ""))
        rows.append((f"{name} distance: OMPL in a Python loop (set states + distance)",
                     f"{n / theirs / 1e6:.2f} M/s", f"nhplan x{theirs / ours:.0f}"))
        rows.append((f"{name} distance: OMPL distance() alone, states prepared", f"{n / floor / 1e6:.2f} M/s",
                     f"nhplan x{floor / ours:.0f}"))
        rows.append((f"{name}: max |nhplan - OMPL| over the pairs", f"{agree:.1e} m", ""))
        one = best(lambda: [st.distance(p, q) for p, q in zip(a[:20000], b[:20000])], reps=3) / 20000
        rows.append((f"{name} distance, one pair per call (scalar API)", f"{one * 1e6:.2f} us/call", ""))
    # one typical 20 m path
    rs = ReedsShepp(4.0)
    q0, q1 = np.array([0.0, 0.0, 0.0]), np.array([16.0, 9.0, 1.2])
    p = rs.path(q0, q1)
    p.sample(0.05)
    reps = 2000
    t = time.perf_counter()
    for _ in range(reps):
        rs.path(q0, q1).sample(0.05)
    dt = (time.perf_counter() - t) / reps
    t = time.perf_counter()
    for _ in range(reps):
        p.sample(0.05)
    ds = (time.perf_counter() - t) / reps
    rows.append((f"path(q0, q1).sample(0.05), {p.length:.1f} m {p.word}, {len(p.sample(0.05)[0])} samples",
                 f"{dt * 1e6:.0f} us", "target < 100 us"))
    rows.append(("  of which sample(0.05)", f"{ds * 1e6:.0f} us", ""))
    print(f"machine: {machine()}, numba kernels vs ompl {getattr(__import__('ompl'), '__version__', '2.0')}\n")
    print_table(("measure", "value", "comparison"), rows)


if __name__ == "__main__":
    main()
