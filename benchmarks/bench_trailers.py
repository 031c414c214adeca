"""nhplan against OMPL's control-based planners for car-steer and trailers (issue 7).

The three scenario maps (truck-trailer backing into a loading dock, car with two trailers
through an L-shaped corridor, car-steer parallel parking), the same collision checker
(nhplan's fast check, scalar, for OMPL's state validity) and the same exact check of every
returned state:

* nhplan     - `nhplan.planning.plan` with its defaults (5 s budget): holonomic path in the
               full configuration space -> chained-form steering by subdivision -> shortcuts ->
               certificate from the integrated kinematics; it reaches the goal exactly;
* oc.RRT, oc.KPIECE1 - OMPL control planning with a Python state propagator (RK4, 0.02 s
               substeps) of the same kinematics: car-steer (x, y, yaw, steer), controls speed
               in [-2, 2] m/s and steering rate in [-1, 1] rad/s; trailers: the car of
               vehicles.py with its curvature as the control (|kappa| <= 1/r, so no steering
               state: an easier model than nhplan's, which keeps the steering angle continuous),
               speed in [-2, 2] m/s; propagation step 0.1 s, 1-20 steps per control; goal: a
               ball of radius 0.5 in (x, y, angles) (OMPL's distance), 30 s.

Success: a path within the time limit whose every propagated state passes the exact check
(nhplan: its certificate). OMPL's RNG can be seeded once per process, so every (method, seed)
runs in its own process.

    python benchmarks/bench_trailers.py              # 3 seeds, ~10 min
    python benchmarks/bench_trailers.py --seeds 1 --limit 10

Writes benchmarks/results/trailers.csv and trailers.md.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import time

from _common import in_fresh_process, machine, median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENARIOS = [("loading-dock.yaml", "dock"), ("l-corridor.yaml", "corner"), ("parking-car-steer.yaml", "park")]


def control_plan(spec, q, planner, limit, seed):
    """One OMPL control planning run; returns a row."""
    import numpy as np
    from ompl import base as ob, control as oc
    from nhplan.collision import CollisionChecker
    veh = spec.default_vehicle()
    cc = CollisionChecker(spec.world, veh)
    s0, g0 = q.states(veh)
    N = len(veh.trailers)
    steer_state = veh.model == "car-steer"
    n = veh.n                           # car-steer: (x, y, yaw, steer); trailers: (x, y, yaw, t1 .. tN)
    space = ob.RealVectorStateSpace(n)
    b = ob.RealVectorBounds(n)
    xmin, ymin, xmax, ymax = spec.world.bounds
    lows = [xmin, ymin] + [-4 * math.pi] * (n - 2)
    highs = [xmax, ymax] + [4 * math.pi] * (n - 2)
    if steer_state:
        lows[3], highs[3] = -veh.max_steer, veh.max_steer
    for i in range(n):
        b.setLow(i, lows[i])
        b.setHigh(i, highs[i])
    space.setBounds(b)
    cspace = oc.RealVectorControlSpace(space, 2)
    cb = ob.RealVectorBounds(2)
    cb.setLow(0, -2.0)
    cb.setHigh(0, 2.0)
    if steer_state:
        cb.setLow(1, -1.0)
        cb.setHigh(1, 1.0)
    else:
        cb.setLow(1, -1.0 / veh.min_turning_radius)
        cb.setHigh(1, 1.0 / veh.min_turning_radius)
    cspace.setBounds(cb)
    hitch = [t.hitch for t in veh.trailers]
    l = veh.wheelbase

    def f(x, u):
        dx = np.zeros(n)
        th = x[2]
        dx[0], dx[1] = math.cos(th) * u[0], math.sin(th) * u[0]
        if steer_state:
            dx[2] = math.tan(x[3]) / l * u[0]
            dx[3] = u[1]
        else:
            dx[2] = u[1] * u[0]          # curvature x speed
            v, prev = u[0], th
            for i in range(N):
                ti = x[3 + i]
                dx[3 + i] = math.sin(prev - ti) * v / hitch[i]
                v *= math.cos(prev - ti)
                prev = ti
        return dx

    def integrate(x, u, T, h=0.02):
        k = max(1, int(math.ceil(T / h)))
        h = T / k
        for _ in range(k):
            k1 = f(x, u)
            k2 = f(x + 0.5 * h * k1, u)
            k3 = f(x + 0.5 * h * k2, u)
            k4 = f(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if steer_state:
            x[3] = min(max(x[3], -veh.max_steer), veh.max_steer)
        return x

    def propagate(start, control, duration, result):
        x = np.array([start[i] for i in range(n)])
        x = integrate(x, (control[0], control[1]), duration)
        for i in range(n):
            result[i] = float(x[i])

    def valid(s):
        return bool(space.satisfiesBounds(s) and cc.is_valid(tuple(s[i] for i in range(n)), 0.0))
    ss = oc.SimpleSetup(cspace)
    ss.setStateValidityChecker(valid)
    ss.setStatePropagator(propagate)
    si = ss.getSpaceInformation()
    si.setPropagationStepSize(0.1)
    si.setMinMaxControlDuration(1, 20)
    a, g = space.allocState(), space.allocState()
    for i in range(n):
        a[i] = float(s0[i])
        g[i] = float(g0[i])
    ss.setStartAndGoalStates(a, g, 0.5)
    ss.setPlanner(oc.RRT(si) if planner == "oc.RRT" else oc.KPIECE1(si))
    t0 = time.perf_counter()
    solved = ss.solve(float(limit))
    t = time.perf_counter() - t0
    row = dict(status="timeout", solved=False, time_first=math.nan, time_total=t, length=math.nan,
               goal_distance=math.nan)
    if bool(solved) and ss.haveExactSolutionPath():
        cp = ss.getSolutionPath()
        states = [np.array([s[i] for i in range(n)]) for s in cp.getStates()]
        controls = [(c[0], c[1]) for c in cp.getControls()]
        durs = list(cp.getControlDurations())
        # re-propagate densely (0.02 s) and check every state exactly
        X = [states[0]]
        x = states[0].copy()
        for u, d in zip(controls, durs):
            k = max(1, int(math.ceil(d / 0.02)))
            for _ in range(k):
                x = integrate(x, u, d / k)
                X.append(x.copy())
        X = np.array(X)
        ok = cc.exact_valid(X).all()
        e = X[-1] - np.asarray(g0, dtype=float)
        e[2:] = np.remainder(e[2:] + np.pi, 2 * np.pi) - np.pi
        total = time.perf_counter() - t0
        row.update(status="solved" if ok else "collides (exact check)", solved=bool(ok),
                   time_first=total if ok else math.nan, time_total=total,
                   length=float(np.hypot(*np.diff(X[:, :2], axis=0).T).sum()),
                   goal_distance=float(np.linalg.norm(e)))
    del ss, si
    return row


def worker(method, seed, limit, conn):
    import numpy as np
    import nhplan
    from nhplan.planning import plan
    from nhplan.planning import _ompl
    _ompl.seed_rng(seed)
    rows = []
    w0 = nhplan.World((0, 0, 30, 30))         # warm-up: numba, imports
    plan(w0, nhplan.Vehicle.preset("car"), np.array([5.0, 5, 0]), np.array([20.0, 20, 1.0]), seed=seed,
         optimize=False)
    for mname, qname in SCENARIOS:
        spec = nhplan.load_map(os.path.join(ROOT, "maps", mname))
        q = spec.query(qname)
        if method == "nhplan":
            t0 = time.perf_counter()
            s0, g0 = q.states(spec.default_vehicle())
            r = plan(spec.world, spec.default_vehicle(), s0, g0, seed=seed)
            total = time.perf_counter() - t0
            row = dict(status=str(r.status), solved=r.solved,
                       time_first=r.metrics["time_s"].get("first_path", math.nan) if r.solved else math.nan,
                       time_total=total, length=r.metrics.get("length", math.nan),
                       goal_distance=r.stats.get("certificate", {}).get("end_error", math.nan))
        else:
            row = control_plan(spec, q, method, limit, seed)
        row.update(method=method, seed=seed, map=mname, query=qname)
        rows.append(row)
        print(f"  {method:10s} seed {seed} {mname:24s} {row['status'][:28]:28s} {row['time_total']:7.2f} s "
              f"{row['length']:7.1f} m  goal {row['goal_distance']:.1e}", flush=True)
    conn.send(rows)
    conn.close()


def run(method, seed, limit):
    return in_fresh_process(worker, method, seed, limit)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--limit", type=float, default=30.0)
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    ap.add_argument("--table-only", action="store_true", help="Rewrite trailers.md from trailers.csv.")
    args = ap.parse_args()
    methods = ["nhplan", "oc.RRT", "oc.KPIECE1"]
    keys = ["map", "query", "method", "seed", "status", "solved", "time_first", "time_total", "length",
            "goal_distance"]
    if args.table_only:
        with open(os.path.join(args.out, "trailers.csv")) as fh:
            rows = list(csv.DictReader(fh))
        for r in rows:
            r["solved"] = r["solved"] == "True"
            r["seed"] = int(r["seed"])
            for k in ("time_first", "time_total", "length", "goal_distance"):
                r[k] = float(r[k])
        args.seeds = len({r["seed"] for r in rows})
    else:
        rows = []
        for seed in range(args.seeds):
            for m in methods:
                rows += run(m, seed, args.limit)
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "trailers.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, keys)
            w.writeheader()
            for r in rows:
                w.writerow({k: r[k] for k in keys})
    lines = [f"Machine: {machine()}, "
             f"{time.strftime('%Y-%m-%d')}; {args.seeds} seeds; OMPL control planners {args.limit:g} s, "
             f"goal ball 0.5; nhplan default budget 5 s.", "",
             "| scenario | method | solved | median time to a certified path (s) | median length (m) | "
             "median distance to the goal |", "|---|---|---|---|---|---|"]
    for mname, qname in SCENARIOS:
        for m in methods:
            rr = [r for r in rows if r["map"] == mname and r["method"] == m]
            ok = [r for r in rr if r["solved"]]
            lines.append(f"| {mname[:-5]} | {m} | {len(ok)}/{len(rr)} | {median([r['time_first'] for r in ok]):.2f} | "
                         f"{median([r['length'] for r in ok]):.1f} | {median([r['goal_distance'] for r in ok]):.1e} |")
    allm = {m: [r for r in rows if r["method"] == m] for m in methods}
    lines.append("")
    for m in methods:
        ok = [r for r in allm[m] if r["solved"]]
        lines.append(f"- {m}: {len(ok)}/{len(allm[m])} solved, median time to a certified path "
                     f"{median([r['time_first'] for r in ok]):.2f} s (over the solved runs)")
    # the speed-up: where the peer solved, its time / nhplan's; where it did not within the limit,
    # at least limit / nhplan's time
    lower = []
    for r in rows:
        if r["method"] == "nhplan" or r["solved"]:
            continue
        nh = [x for x in rows if x["map"] == r["map"] and x["seed"] == r["seed"] and x["method"] == "nhplan"]
        if nh and nh[0]["solved"]:
            lower.append(r["time_total"] / nh[0]["time_first"])
    if lower:
        lines.append(f"- where an OMPL control planner found no certified path within its limit: at least "
                     f"{median(lower):.0f}x slower than nhplan's first certified path (median over "
                     f"{len(lower)} runs; minimum {min(lower):.0f}x)")
    both = []
    for mname, qname in SCENARIOS:
        for seed in range(args.seeds):
            nh = [r for r in rows if r["map"] == mname and r["seed"] == seed and r["method"] == "nhplan"]
            for m in methods[1:]:
                oc_ = [r for r in rows if r["map"] == mname and r["seed"] == seed and r["method"] == m]
                if nh and oc_ and nh[0]["solved"] and oc_[0]["solved"]:
                    both.append(oc_[0]["time_first"] / nh[0]["time_first"])
    if both:
        lines.append(f"- where both solved: OMPL control time / nhplan time, median {median(both):.1f}x "
                     f"({len(both)} pairs)")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "trailers.md"), "w") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
