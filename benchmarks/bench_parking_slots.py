"""Car-steer parallel parking on slots generated here (issue 16): nobody tuned on them.

Each slot lies between two parked cars (4.6 m x 1.8 m) along a kerb, north or south of a 12 m
street; the car-steer preset comes down the street and parks in it facing the way it drove,
centred. Slot lengths 6.6-7.5 m, placed along the street at different points; seeds 0-2; every
run in a fresh process (OMPL's random stream then depends on the seed alone), `plan()` defaults.
With ``--baseline DIR`` the same runs with an earlier checkout ("nhplan-before").

    python benchmarks/bench_parking_slots.py [--baseline DIR]

With ``--generated``, slots and bays drawn here from seeds (:func:`parallel_slot`,
:func:`perpendicular_bay`; new in session 29, nobody tuned on them): parallel slots 5.9-6.6 m
between the parked cars' ends plus 0.6 m (1.44-1.6 car lengths of gap, tighter than the four
above), and perpendicular bays 2.4-2.9 m wide and 5.5 m deep off a street 6-8 m wide, entered
forwards or backwards at random. ``plan()`` with its defaults and seed 0, one process per side;
every result certified by nhplan's certificate.

    python benchmarks/bench_parking_slots.py --generated --first 0 --count 16 [--baseline DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
from datetime import date
from statistics import median

from _common import in_fresh_process, machine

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


def parallel_slot(seed):
    """``(name, world, start, goal)``: a slot between two parked cars (4.6 m x 1.8 m) along a kerb
    north or south of a 12 m street, 5.9-6.6 m (+ 0.6 m) long, at a random place; the car-steer
    preset comes from the street's west end and parks centred, facing east. Deterministic."""
    import numpy as np
    import shapely
    import nhplan
    rng = np.random.default_rng(seed)
    L, x0, south = float(rng.uniform(5.9, 6.6)), float(rng.uniform(10, 18)), bool(rng.random() < 0.5)
    cy = 2.1 if south else 9.9
    kerb = shapely.box(0, 0, 36, 1) if south else shapely.box(0, 11, 36, 12)
    obs = [kerb, shapely.box(x0 - 4.9, cy - 0.9, x0 - 0.3, cy + 0.9),
           shapely.box(x0 + L + 0.3, cy - 0.9, x0 + L + 4.9, cy + 0.9)]
    pad = (L - 0.6 - 4.5) / 2
    return (f"S{seed} (parallel, {L + 0.6:.2f} m gap, kerb {'south' if south else 'north'})",
            nhplan.World((0, 0, 36, 12), obs), [3.0, 6.0, 0.0, 0.0], [x0 + 1.2 + pad, cy, 0.0, 0.0])


def perpendicular_bay(seed):
    """``(name, world, start, goal)``: a bay 2.4-2.9 m wide and 5.5 m deep in a row of parked cars
    north of a street 6-8 m wide, at a random place; the car-steer preset comes along the street
    from the west and parks 0.5 m short of the bay's end, forwards or backwards at random.
    Deterministic."""
    import numpy as np
    import shapely
    import nhplan
    rng = np.random.default_rng(seed)
    bw, street, bx = float(rng.uniform(2.4, 2.9)), float(rng.uniform(6.0, 8.0)), float(rng.uniform(12, 24))
    fwd = bool(rng.random() < 0.5)
    top = 3 + street + 5.5
    obs = [shapely.box(0, 0, 36, 3), shapely.box(0, 3 + street, bx - bw / 2, top),
           shapely.box(bx + bw / 2, 3 + street, 36, top)]
    # the rear axle 0.9 m ahead of the rear bumper and 3.6 m behind the front one
    goal = [bx, top - 4.1, math.pi / 2, 0.0] if fwd else [bx, top - 1.4, -math.pi / 2, 0.0]
    return (f"P{seed} (perpendicular, {bw:.2f} m wide, street {street:.1f} m, {'forwards' if fwd else 'backwards'})",
            nhplan.World((0, 0, 36, top), obs), [4.0, 3 + street / 2, 0.0, 0.0], goal)


def generated_worker(root, seeds, conn):
    sys.path.insert(0, root)
    import nhplan
    from nhplan.collision import warm_up
    from nhplan.planning import plan
    assert os.path.realpath(nhplan.__file__).startswith(os.path.realpath(root)), nhplan.__file__
    warm_up()
    rows = []
    for gen in (parallel_slot, perpendicular_bay):
        for seed in seeds:
            name, world, start, goal = gen(seed)
            r = plan(world, nhplan.Vehicle.preset("car-steer"), start, goal, seed=0)
            rows.append({"scene": name, "solved": r.solved, "cusps": r.chain.cusps if r.solved else None,
                         "length": r.chain.length if r.solved else None,
                         "first": r.metrics["time_s"].get("first_path") if r.solved else None})
            print(f"  {name:58s} {'solved' if r.solved else str(r.status):10s} "
                  f"cusps {rows[-1]['cusps']}", file=sys.stderr, flush=True)
    conn.send(rows)
    conn.close()


def generated(a, methods):
    seeds = list(range(a.first, a.first + a.count))
    res = {m: in_fresh_process(generated_worker, path, seeds) for m, path in methods}
    print(f"Machine: {machine()}, {date.today()}; car-steer preset, plan() defaults, seed 0; generated scenes, "
          f"seeds {seeds[0]}-{seeds[-1]}\n")
    print("| scene | " + " | ".join(f"{m} cusps | {m} length (m) | {m} first (s)" for m, _ in methods) + " |")
    print("|---|" + "---|---|---|" * len(methods))
    for i, row in enumerate(res[methods[0][0]]):
        cells = []
        for m, _ in methods:
            r = res[m][i]
            cells += [str(r["cusps"]), f"{r['length']:.1f}", f"{r['first']:.2f}"] if r["solved"] else ["not solved", "-", "-"]
        print(f"| {row['scene']} | " + " | ".join(cells) + " |")
    print()
    for m, _ in methods:
        for kind in ("parallel", "perpendicular"):
            rs = [r for r in res[m] if kind in r["scene"]]
            ok = [r for r in rs if r["solved"]]
            cu = [r["cusps"] for r in ok]
            print(f"- {m}, {kind}: {len(ok)}/{len(rs)} solved; cusps median {median(cu) if cu else '-'}, at most "
                  f"{max(cu) if cu else '-'}, <= 3 in {sum(c <= 3 for c in cu)}/{len(cu)}; first path median "
                  f"{median(r['first'] for r in ok) if ok else float('nan'):.2f} s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", help="a checkout of an earlier nhplan to run as 'nhplan-before'")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--generated", action="store_true",
                    help="slots and bays generated from seeds instead of the four fixed slots")
    ap.add_argument("--first", type=int, default=0, help="--generated: the first seed")
    ap.add_argument("--count", type=int, default=16, help="--generated: how many of each kind")
    a = ap.parse_args()
    methods = [("nhplan", ROOT)] + ([("nhplan-before", os.path.abspath(a.baseline))] if a.baseline else [])
    if a.generated:
        return generated(a, methods)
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
