"""Closed-loop execution of nhplan's plans (issue 17): open loop, LQR, pure pursuit, Stanley.

1. The thesis' Fig. 7.1 on nhplan's own car-steer parallel park (`maps/parking-car-steer.yaml`,
   planned as it is, no reserve): a 3 degree initial steering error, every controller.
2. Monte Carlo, every query of the bundled car maps, each planned for tracking (5 degree steering
   reserve, 0.1 m room; `nhplan.control.plan_for_tracking`, seed 0, 5 s; trailers 20 s): trials with an initial
   error of sigma 0.1 m (x and y) and 2 deg, a steering bias uniform in +-3 deg, measurement noise
   sigma 0.02 m and 0.5 deg, 50 Hz; the same draws for every controller (trial i: seed i).
   Success: no collision (exact check of every 5 mm of the executed motion), no jack-knife, final
   error <= 0.1 m and 2 deg.
3. The truck-trailer backing into `maps/loading-dock.yaml` and the car with two trailers of
   `maps/l-corridor.yaml` under the same disturbances: LQR and open loop.
4. Point stabilisation: `chained:3` and the car from 20 random starts within 1 m / 30 deg
   (homogeneous law), car-steer and chained:4 (sampled law).
5. Simulation speed: simulated seconds per wall-clock second of a whole LQR run (controller,
   filter, plant, exact checks) on the trailer scenarios at 50 Hz.

    python benchmarks/bench_tracking.py               # 100 trials, ~15 min on 2 cores
    python benchmarks/bench_tracking.py --trials 20

Writes benchmarks/results/tracking.md and tracking.csv.
"""

from __future__ import annotations

import argparse
import csv
import math
import multiprocessing as mp
import os
import time

from _common import machine, median, print_table

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CAR_MAPS = ["parking.yaml", "perpendicular.yaml", "deadend.yaml", "cluttered.yaml", "slalom.yaml", "warehouse.yaml"]
TRAILER_MAPS = ["loading-dock.yaml", "l-corridor.yaml"]
CONTROLLERS = ["lqr", "open-loop", "pure-pursuit", "stanley"]


def disturbances():
    from nhplan.control import Disturbances
    return Disturbances(initial_sigma=(0.1, math.radians(2.0)), steer_bias_range=math.radians(3.0),
                        noise=(0.02, math.radians(0.5)), period=0.02)


def monte_carlo_query(args):
    """Plan one query for tracking and run the trials; returns rows."""
    map_name, query, trials = args
    from nhplan.collision import CollisionChecker
    from nhplan.control import Reference, monte_carlo
    from nhplan.control.reference import plan_for_tracking
    from nhplan.world import load_map
    spec = load_map(os.path.join(ROOT, "maps", map_name))
    veh = spec.default_vehicle()
    s0, g0 = spec.query(query).states(veh)
    t = time.perf_counter()
    r = plan_for_tracking(spec.world, veh, s0, g0, time_limit=20.0 if veh.trailers else 5.0, seed=0, query=query)
    t_plan = time.perf_counter() - t
    if not r.solved:
        return [{"map": map_name, "query": query, "controller": c, "plan": str(r.status)} for c in CONTROLLERS]
    ref = Reference.from_plan(r)
    names = [c for c in CONTROLLERS if not (veh.trailers and c in ("pure-pursuit", "stanley"))]
    t = time.perf_counter()
    mc = monte_carlo(ref, names, trials=trials, checker=CollisionChecker(spec.world, veh),
                     disturbances=disturbances())
    wall = time.perf_counter() - t
    simulated = sum(float(x.t[-1]) for runs in mc.runs.values() for x in runs)
    rows = []
    for c, s in mc.summary().items():
        rows.append({"map": map_name, "query": query, "vehicle": veh.name, "controller": c, "plan": "solved",
                     "length": round(r.metrics["length"], 2), "cusps": r.metrics["cusps"],
                     "plan_s": round(t_plan, 2), "trials": s["trials"], "success": s["success_rate"],
                     "collisions": s["collisions"], "jack_knifes": s["jack_knifes"],
                     "pos_median": s["final_position_error"]["median"], "pos_p95": s["final_position_error"]["p95"],
                     "yaw_p95_deg": s["final_heading_error_deg"]["p95"],
                     "cross_median": s["max_cross_track"]["median"], "realtime_x": simulated / wall})
    return rows


def fig_7_1():
    from nhplan.collision import CollisionChecker
    from nhplan.control import Disturbances, Reference, track
    from nhplan.control.reference import plan_for_tracking
    from nhplan.world import load_map
    spec = load_map(os.path.join(ROOT, "maps", "parking-car-steer.yaml"))
    veh = spec.default_vehicle()
    s0, g0 = spec.query("park").states(veh)
    r = plan_for_tracking(spec.world, veh, s0, g0, steer_reserve=0.0, clearance=0.0, time_limit=5.0, seed=0)
    ref = Reference.from_plan(r)
    cc = CollisionChecker(spec.world, veh)
    err = Disturbances(initial_steer=math.radians(3.0))
    runs = [track(ref, c, checker=cc, disturbances=err) for c in CONTROLLERS]
    return ({"length": r.metrics["length"], "cusps": r.metrics["cusps"]},
            [{"controller": x.controller, "status": x.status, "position_error": x.position_error,
              "heading_error": x.heading_error, "max_cross_track": x.max_cross_track} for x in runs])


def stabilisation():
    import numpy as np
    from nhplan.control.stabilize import stabilize
    rng = np.random.default_rng(17)
    rows = []
    for system, law in (("chained:3", "homogeneous"), ("car", "homogeneous"), ("car", "sampled"),
                        ("car-steer", "sampled"), ("chained:4", "sampled")):
        res = []
        t = time.perf_counter()
        for _ in range(20):
            u = rng.uniform(-1, 1, 4)
            if system == "car":
                q = [u[0], u[1], math.radians(30) * u[2]]
            elif system == "car-steer":
                q = [u[0], u[1], math.radians(30) * u[2], math.radians(15) * u[3]]
            else:
                q = list(u[:int(system.split(":")[1])])
            res.append(stabilize(system, q, law=law, time=40.0))
        wall = time.perf_counter() - t
        rates = [x.rate for x in res]
        rows.append({"system": system, "law": law, "reached": sum(x.reached for x in res), "starts": len(res),
                     "t_median": median([x.time_to_tolerance or math.nan for x in res]),
                     "t_max": max(x.time_to_tolerance or math.inf for x in res),
                     "rate_min": min(rates), "rate_median": median(rates), "final_max": max(x.distance[-1] for x in res),
                     "wall_s": wall})
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--maps", nargs="*", default=None, help="only these maps (file names)")
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    from nhplan.world import load_map
    jobs = []
    for m in CAR_MAPS + TRAILER_MAPS:
        if a.maps and m not in a.maps:
            continue
        for q in load_map(os.path.join(ROOT, "maps", m)).queries:
            jobs.append((m, q.name, a.trials))
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(a.workers) as pool:
        results = pool.map(monte_carlo_query, jobs, chunksize=1)
        fig = pool.apply_async(fig_7_1)
        stab = pool.apply_async(stabilisation)
        plan71, runs71 = fig.get()
        stab_rows = stab.get()
    rows = [r for rs in results for r in rs]
    with open(os.path.join(a.out, "tracking.csv"), "w", newline="") as f:
        keys = sorted({k for r in rows for k in r}, key=lambda k: list(rows[0]).index(k) if k in rows[0] else 99)
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print(f"# Closed-loop tracking ({machine()}; {a.trials} trials per query and controller; "
              f"{time.perf_counter() - t0:.0f} s)\n")
        print(f"## Fig. 7.1: car-steer parallel park ({plan71['length']:.1f} m, {plan71['cusps']} "
              f"cusps), 3 deg initial steering error\n")
        print_table(["controller", "status", "final position error (m)", "final heading error (deg)",
                     "max cross-track (m)"],
                    [[x["controller"], x["status"], f"{x['position_error']:.3f}",
                      f"{math.degrees(x['heading_error']):.2f}", f"{x['max_cross_track']:.3f}"] for x in runs71])
        print("\n## Monte Carlo: initial error sigma 0.1 m / 2 deg, steering bias U(+-3 deg), noise 0.02 m / 0.5 deg\n")
        table = []
        for r in rows:
            if r.get("plan") != "solved":
                table.append([r["map"].replace(".yaml", ""), r["query"], r["controller"], f"plan: {r['plan']}"]
                         + [""] * 6)
                continue
            table.append([r["map"].replace(".yaml", ""), r["query"], r["controller"], f"{100 * r['success']:.0f} %",
                          r["collisions"], r["jack_knifes"], f"{r['pos_median']:.3f} / {r['pos_p95']:.3f}",
                          f"{r['yaw_p95_deg']:.2f}", f"{r['length']:.1f} m, {r['cusps']}", f"{r['realtime_x']:.0f}x"])
        print_table(["map", "query", "controller", "success", "collisions", "jack-knifes",
                     "final error median / p95 (m)", "heading p95 (deg)", "plan (length, cusps)",
                     "simulated / wall"], table)
        print("\nPer controller over all car queries:\n")
        agg = []
        for c in CONTROLLERS:
            rs = [r for r in rows if r["controller"] == c and r.get("plan") == "solved" and r["map"] in CAR_MAPS]
            if rs:
                agg.append([c, f"{100 * sum(r['success'] * r['trials'] for r in rs) / sum(r['trials'] for r in rs):.1f} %",
                            f"{100 * min(r['success'] for r in rs):.0f} %", sum(r["collisions"] for r in rs),
                            f"{median([r['pos_median'] for r in rs]):.3f}"])
        print_table(["controller", "success (all trials)", "worst query", "collisions", "median final error (m)"], agg)
        print("\n## Point stabilisation (20 random starts within 1 m / 30 deg; chained: |z_i| <= 1), 40 s\n")
        print_table(["system", "law", "reached 1e-3", "time to 1e-3 median / max (s)", "rate min / median (1/s)",
                     "final distance max", "wall (s, 20 runs)"],
                    [[s["system"], s["law"], f"{s['reached']}/{s['starts']}", f"{s['t_median']:.2f} / {s['t_max']:.2f}",
                      ("finite time" if math.isinf(s["rate_min"]) else f"{s['rate_min']:.3f} / {s['rate_median']:.3f}"),
                      f"{s['final_max']:.1e}", f"{s['wall_s']:.1f}"] for s in stab_rows])
    text = buf.getvalue()
    print(text)
    with open(os.path.join(a.out, "tracking.md"), "w") as f:
        f.write(text)


if __name__ == "__main__":
    main()
