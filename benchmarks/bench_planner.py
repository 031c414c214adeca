"""nhplan's planner against planning directly in OMPL's Reeds-Shepp space.

Every query of the bundled maps, the `car` preset, the same collision checker
(nhplan's fast check: the scalar closure for OMPL's state checks; OMPL's own
C++ Reeds-Shepp motion validator calling it every 0.05 m), and the same exact
certification of the returned path for every side:

* nhplan  - `nhplan.planning.plan` with its defaults (RRTConnect in SE(2) ->
            Reeds-Shepp subdivision -> shortcuts -> certification);
* RRTConnect-RS - OMPL RRTConnect in ReedsSheppStateSpace, 10 s;
* RRT*-RS       - OMPL RRTstar in ReedsSheppStateSpace, 30 s (its length is the reference).

OMPL's RNG can be seeded once per process, so every (method, seed) runs in its
own process (spawned), which plans all queries in order after a warm-up.

    python benchmarks/bench_planner.py                 # 3 seeds, ~15 min
    python benchmarks/bench_planner.py --seeds 1 --rrtstar-time 5   # quick look

Writes benchmarks/results/planner.csv and planner.md.
"""

from __future__ import annotations

import argparse
import csv
import glob
import math
import os
import sys
import time

from _common import in_fresh_process, machine, median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def queries():
    import nhplan
    out = []
    for f in sorted(glob.glob(os.path.join(ROOT, "maps", "*.yaml"))):
        spec = nhplan.load_map(f)
        if spec.default_vehicle().model != "car":
            continue          # the car-steer and trailer scenarios: bench_trailers.py
        for q in spec.queries:
            out.append((f, q.name))
    return out


def worker(method, seed, limit, jobs, conn):
    import numpy as np
    import nhplan
    from nhplan.collision import CollisionChecker
    from nhplan.planning import plan
    from nhplan.planning.certify import certify
    from nhplan.planning.direct import direct_path
    from nhplan.steering import ReedsShepp
    veh = nhplan.Vehicle.preset("car")
    rows = []
    # warm-up (numba load, OMPL import) on a free-space query
    w0 = nhplan.World((0, 0, 30, 30))
    plan(w0, veh, np.array([5.0, 5, 0]), np.array([20.0, 20, 1.0]), seed=seed, optimize=False)
    for f, qname in jobs:
        spec = nhplan.load_map(f)
        q = spec.query(qname)
        s0, g0 = q.states(veh)
        cc = CollisionChecker(spec.world, veh)
        t0 = time.perf_counter()
        if method == "nhplan":
            r = plan(spec.world, veh, s0, g0, seed=seed, checker=cc)
            total = time.perf_counter() - t0
            ok = r.solved
            row = dict(solved=ok, time_first=r.metrics["time_s"].get("first_path", math.nan) if ok else math.nan,
                       time_total=total, length=r.metrics.get("length", math.nan),
                       cusps=r.metrics.get("cusps", math.nan), status=str(r.status))
        else:
            planner = "rrtconnect" if method == "rrtconnect-rs" else "rrtstar"
            rs = ReedsShepp(veh.min_turning_radius)
            d = direct_path(cc, s0, g0, rs, planner=planner, time_limit=limit, seed=seed,
                            iterations=10**9, ompl_validator=True)
            t_plan = time.perf_counter() - t0
            if d.chain is None:
                row = dict(solved=False, time_first=math.nan, time_total=t_plan, length=math.nan,
                           cusps=math.nan, status=d.status)
            else:
                c = certify(d.chain, cc, s0, g0, radius=rs.radius)
                total = time.perf_counter() - t0
                row = dict(solved=c.ok, time_first=total if c.ok else math.nan, time_total=total,
                           length=d.chain.length, cusps=d.chain.cusps,
                           status="solved" if c.ok else "uncertified: " + "; ".join(c.problems)[:80])
        row.update(method=method, seed=seed, map=os.path.basename(f), query=qname)
        rows.append(row)
        print(f"  {method:14s} seed {seed} {os.path.basename(f):18s} {qname:15s} {row['status'][:40]:40s} "
              f"{row['time_total']:7.2f} s  {row['length']:7.2f} m", flush=True)
    conn.send(rows)
    conn.close()


def run(method, seed, limit, jobs):
    return in_fresh_process(worker, method, seed, limit, jobs)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--rrtconnect-time", type=float, default=10.0)
    ap.add_argument("--rrtstar-time", type=float, default=30.0)
    ap.add_argument("--rrtstar-seeds", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    args = ap.parse_args()
    jobs = queries()
    rows = []
    for seed in range(args.seeds):
        rows += run("nhplan", seed, 5.0, jobs)
        rows += run("rrtconnect-rs", seed, args.rrtconnect_time, jobs)
    for seed in range(args.rrtstar_seeds):
        rows += run("rrtstar-rs", seed, args.rrtstar_time, jobs)
    os.makedirs(args.out, exist_ok=True)
    keys = ["map", "query", "method", "seed", "status", "solved", "time_first", "time_total", "length", "cusps"]
    with open(os.path.join(args.out, "planner.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    # the table: per query, success and median times/lengths
    lines = [f"Machine: {machine()}, "
             f"{time.strftime('%Y-%m-%d')}; {args.seeds} seeds (RRT*: {args.rrtstar_seeds}); "
             f"RRTConnect-RS {args.rrtconnect_time:g} s, RRT*-RS {args.rrtstar_time:g} s.", "",
             "| map / query | nhplan solved | nhplan first path (s) | nhplan total (s) | nhplan length (m) | "
             "nhplan cusps | RRTConnect-RS solved | RRTConnect-RS time (s) | RRTConnect-RS length (m) | "
             "RRT*-RS length (m) | nhplan / RRT* |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    firsts, ratios, both_n, both_p = [], [], [], []
    for f, qn in jobs:
        m = os.path.basename(f)

        def sel(meth):
            return [r for r in rows if r["map"] == m and r["query"] == qn and r["method"] == meth]
        n, c, s = sel("nhplan"), sel("rrtconnect-rs"), sel("rrtstar-rs")
        ns = [r for r in n if r["solved"]]
        cs = [r for r in c if r["solved"]]
        ss = [r for r in s if r["solved"]]
        nl, sl = median([r["length"] for r in ns]), median([r["length"] for r in ss])
        ratio = nl / sl if sl == sl and nl == nl else math.nan
        if ratio == ratio:
            ratios.append(ratio)
        firsts += [r["time_first"] for r in ns]
        if ns and cs:
            both_n.append(median([r["time_first"] for r in ns]))
            both_p.append(median([r["time_first"] for r in cs]))
        lines.append(f"| {m[:-5]} / {qn} | {len(ns)}/{len(n)} | {median([r['time_first'] for r in ns]):.3f} | "
                     f"{median([r['time_total'] for r in ns]):.2f} | {nl:.1f} | "
                     f"{median([r['cusps'] for r in ns]):.0f} | {len(cs)}/{len(c)} | "
                     f"{median([r['time_first'] for r in cs]):.3f} | {median([r['length'] for r in cs]):.1f} | "
                     f"{sl:.1f} | {ratio:.2f} |")
    lines += ["", f"nhplan: {sum(r['solved'] for r in rows if r['method'] == 'nhplan')}/"
                  f"{sum(1 for r in rows if r['method'] == 'nhplan')} runs solved and certified; "
                  f"median time to the first certified path {median(firsts):.3f} s.",
              f"RRTConnect-RS: {sum(r['solved'] for r in rows if r['method'] == 'rrtconnect-rs')}/"
              f"{sum(1 for r in rows if r['method'] == 'rrtconnect-rs')} runs solved and certified. "
              f"Where both solve: median of per-query medians, nhplan {median(both_n):.3f} s vs "
              f"RRTConnect-RS {median(both_p):.3f} s.",
              f"Length nhplan / RRT*-RS (per-query medians): median {median(ratios):.2f}, "
              f"max {max(ratios) if ratios else math.nan:.2f}."]
    text = "\n".join(lines)
    with open(os.path.join(args.out, "planner.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)


if __name__ == "__main__":
    sys.exit(main())
