"""Car-steer parallel parking on slots generated here (issue 16): nobody tuned on them.

Each slot lies between two parked cars (4.6 m x 1.8 m) along a kerb, north or south of a 12 m
street; the car-steer preset comes down the street and parks in it facing the way it drove,
centred. Slot lengths 6.6-7.5 m, placed along the street at different points; seeds 0-2; every
run in a fresh process (OMPL's random stream then depends on the seed alone), `plan()` defaults.
With ``--baseline DIR`` the same runs with an earlier checkout ("nhplan-before").

    python benchmarks/bench_parking_slots.py [--baseline DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from datetime import date
from statistics import median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

#: (slot length, kerb side, the slot's west end)
SLOTS = [(6.6, "south", 12.0), (7.2, "north", 15.0), (6.9, "south", 17.5), (7.5, "north", 11.0)]

RUN = """
import json, sys, time, numpy as np, shapely, nhplan
from nhplan.planning import plan
L, side, x0, seed = float(sys.argv[1]), sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
v = nhplan.Vehicle.preset("car-steer")
cy = 2.1 if side == "south" else 9.9
kerb = shapely.box(0, 0, 36, 1) if side == "south" else shapely.box(0, 11, 36, 12)
obs = [kerb, shapely.box(x0 - 4.9, cy - 0.9, x0 - 0.3, cy + 0.9), shapely.box(x0 + L + 0.3, cy - 0.9, x0 + L + 4.9, cy + 0.9)]
w = nhplan.World((0, 0, 36, 12), obs)
pad = (L - 0.6 - 4.5) / 2
if side == "south":
    start, goal = [3.0, 6.0, 0.0, 0.0], [x0 + 1.2 + pad, cy, 0.0, 0.0]
else:
    start, goal = [33.0, 6.0, np.pi, 0.0], [x0 + L - 1.2 - pad, cy, np.pi, 0.0]
t = time.perf_counter()
r = plan(w, v, start, goal, seed=seed)
print(json.dumps({"status": str(r.status), "cusps": r.chain.cusps if r.solved else None,
                  "length": r.chain.length if r.solved else None, "total": time.perf_counter() - t,
                  "first": r.metrics["time_s"].get("first_path")}))
"""


def run(path, L, side, x0, seed):
    env = dict(os.environ, PYTHONPATH=path)
    out = subprocess.run([sys.executable, "-c", RUN, str(L), side, str(x0), str(seed)], capture_output=True,
                         text=True, env=env, cwd="/" if path != ROOT else ROOT, timeout=600)
    try:
        return json.loads(out.stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        return {"status": "error", "cusps": None, "length": None, "total": None, "first": None}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="a checkout of an earlier nhplan to run as 'nhplan-before'")
    ap.add_argument("--seeds", type=int, default=3)
    a = ap.parse_args()
    methods = [("nhplan", ROOT)] + ([("nhplan-before", os.path.abspath(a.baseline))] if a.baseline else [])
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"{date.today()}; car-steer preset, plan() defaults, seeds 0-{a.seeds - 1}\n")
    print("| slot | method | solved | cusps per seed | cusps median | length median (m) | first path median (s) |")
    print("|---|---|---|---|---|---|---|")
    summary = {m: [] for m, _ in methods}
    for L, side, x0 in SLOTS:
        for m, path in methods:
            rs = [run(path, L, side, x0, s) for s in range(a.seeds)]
            ok = [r for r in rs if r["status"] == "solved"]
            cu = [r["cusps"] for r in ok]
            summary[m] += cu
            print(f"| {L} m, kerb {side} | {m} | {len(ok)}/{len(rs)} | {', '.join(map(str, cu))} | "
                  f"{median(cu) if cu else '-'} | {median(r['length'] for r in ok):.1f} | "
                  f"{median(r['first'] for r in ok):.2f} |" if ok else f"| {L} m, kerb {side} | {m} | 0/{len(rs)} | | | | |")
    print()
    for m, cu in summary.items():
        print(f"- {m}: {len(cu)} parks solved, cusps median {median(cu) if cu else '-'}, at most "
              f"{max(cu) if cu else '-'}, <= 3 in {sum(c <= 3 for c in cu)}/{len(cu)}")


if __name__ == "__main__":
    main()
