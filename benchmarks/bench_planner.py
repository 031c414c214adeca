"""nhplan's planner, before and after a change, against planning directly in OMPL's Reeds-Shepp space.

Every query of the bundled car maps (the `car` preset) and the TPCAP cases 1-10 (`tpcap`
vehicle), the same collision checker (nhplan's fast check: the scalar closure for OMPL's state
checks, OMPL's own C++ Reeds-Shepp motion validator calling it every 0.05 m) and the same exact
certification of every returned path:

* nhplan          - `nhplan.planning.plan` with its defaults, this checkout;
* nhplan (before) - the same from another checkout (`--baseline DIR`, e.g. a `git worktree` of an
                    earlier commit), run by this same script;
* RRTConnect-RS   - OMPL RRTConnect in ReedsSheppStateSpace (10 s cap; returns when solved);
* RRT*-RS, BIT*-RS - OMPL's asymptotically optimal planners in ReedsSheppStateSpace, 30 s each:
                    the best of the two is the length reference.

Times: `first` is the time to the first certified path, measured from the start of `plan()`,
which builds the map's clearance field (each worker has its own empty field cache, so the first
query of each map pays for building it, as a fresh `nhplan plan` does); `total` is `plan()`'s
wall time. OMPL seeds its generator once per process, so every (method, seed) runs in its own
spawned process, which plans all queries in order after a warm-up. Also measured: the 7 m
straight drive of `maps/perpendicular.yaml` (a single Reeds-Shepp curve at the lower bound),
`plan()` warm and the whole `nhplan plan` command in a fresh process.

    git worktree add /tmp/before <rev> && python benchmarks/bench_planner.py --baseline /tmp/before
    python benchmarks/bench_planner.py --baseline /tmp/before --reuse --rounds 4   # + 3 alternating rounds
    python benchmarks/bench_planner.py --seeds 1 --peer-time 5            # a quick look

Writes benchmarks/results/planner.csv and planner.md.
"""

from __future__ import annotations

import argparse
import csv
import glob
import math
import os
import subprocess
import sys
import tempfile
import time

from _common import in_fresh_process, machine, median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
STRAIGHT = ["--map", os.path.join(ROOT, "maps", "perpendicular.yaml"), "--start", "3,8.5,0", "--goal", "10,8.5,0"]
PEERS = {"rrtconnect-rs": "rrtconnect", "rrtstar-rs": "rrtstar", "bitstar-rs": "bitstar"}
LABEL = {"nhplan": "nhplan", "nhplan-before": "nhplan (before)", "rrtconnect-rs": "RRTConnect-RS",
         "rrtstar-rs": "RRT*-RS", "bitstar-rs": "BIT*-RS"}


def queries():
    """(map file, query name) of every car query: the bundled maps, then TPCAP 1-10."""
    import nhplan
    out = []
    for f in sorted(glob.glob(os.path.join(ROOT, "maps", "*.yaml"))):
        spec = nhplan.load_map(f)
        if spec.default_vehicle().model != "car":
            continue          # the car-steer and trailer scenarios: bench_trailers.py
        out += [(f, q.name) for q in spec.queries]
    for i in range(1, 11):
        f = os.path.join(ROOT, "tests", "data", "tpcap", f"Case{i}.csv")
        out.append((f, nhplan.load_map(f).queries[0].name))
    return out


def _name(f):
    return os.path.splitext(os.path.basename(f))[0]


def worker(method, seed, limit, jobs, baseline, conn, straight=True):
    os.environ["NHPLAN_CACHE_DIR"] = tempfile.mkdtemp(prefix="nhplan-bench-")     # cold field cache
    if method == "nhplan-before":
        sys.path.insert(0, baseline)
    import numpy as np
    import nhplan
    from nhplan.collision import CollisionChecker
    from nhplan.planning import plan
    from nhplan.planning.certify import certify
    from nhplan.planning.direct import direct_path
    from nhplan.steering import ReedsShepp
    rows = []
    car = nhplan.Vehicle.preset("car")
    plan(nhplan.World((0, 0, 30, 30)), car, np.array([5.0, 5, 0]), np.array([20.0, 20, 1.0]), seed=seed,
         optimize=False)                                        # warm-up: numba load, OMPL import
    from nhplan.collision import warm_up
    warm_up()             # every kernel (a plan that does not optimise loads the shortcuts' later)
    for f, qname in jobs:
        spec = nhplan.load_map(f)
        veh = spec.default_vehicle()
        s0, g0 = spec.query(qname).states(veh)
        t0 = time.perf_counter()
        cc = CollisionChecker(spec.world, veh)
        if method.startswith("nhplan"):
            r = plan(spec.world, veh, s0, g0, seed=seed, checker=cc)
            total = time.perf_counter() - t0
            row = dict(solved=r.solved, time_first=r.metrics["time_s"].get("first_path", math.nan) if r.solved
                       else math.nan, time_total=total, length=r.metrics.get("length", math.nan),
                       cusps=r.metrics.get("cusps", math.nan), status=str(r.status))
        else:
            rs = ReedsShepp(veh.min_turning_radius)
            d = direct_path(cc, s0, g0, rs, planner=PEERS[method], time_limit=limit, seed=seed,
                            iterations=10**9, ompl_validator=True)
            if d.chain is None:
                row = dict(solved=False, time_first=math.nan, time_total=time.perf_counter() - t0,
                           length=math.nan, cusps=math.nan, status=d.status)
            else:
                c = certify(d.chain, cc, s0, g0, radius=rs.radius)
                total = time.perf_counter() - t0
                row = dict(solved=c.ok, time_first=total if c.ok else math.nan, time_total=total,
                           length=d.chain.length, cusps=d.chain.cusps,
                           status="solved" if c.ok else "uncertified: " + "; ".join(c.problems)[:80])
        row.update(method=method, seed=seed, map=_name(f), query=qname)
        rows.append(row)
        print(f"  {method:14s} seed {seed} {_name(f):14s} {qname:14s} {row['status'][:30]:30s} "
              f"{row['time_total']:7.2f} s  {row['length']:7.2f} m  {row['cusps']} cusps", flush=True)
    if not straight:
        conn.send(rows)
        conn.close()
        return
    # the 7 m straight drive, warm
    spec = nhplan.load_map(STRAIGHT[1])
    veh = spec.default_vehicle()
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        plan(spec.world, veh, np.array([3.0, 8.5, 0.0]), np.array([10.0, 8.5, 0.0]), seed=seed)
        ts.append(time.perf_counter() - t0)
    rows.append(dict(method=method, seed=seed, map="straight", query="plan()", solved=True,
                     time_first=math.nan, time_total=median(ts), length=math.nan, cusps=math.nan, status="warm"))
    conn.send(rows)
    conn.close()


def queries_only(method, seed, limit, jobs, baseline, conn):
    """:func:`worker` without the straight drive."""
    worker(method, seed, limit, jobs, baseline, conn, straight=False)


def peer_rows(method, seed, limit, jobs):
    """A peer's rows, each query in its own process with a hard timeout: an OMPL planner that
    does not return (BIT* in the Reeds-Shepp space once ran on past its limit for minutes) is
    killed and recorded as hung."""
    import multiprocessing as mp
    rows = []
    ctx = mp.get_context("spawn")
    for job in jobs:
        a, b = ctx.Pipe(duplex=False)
        p = ctx.Process(target=worker, args=(method, seed, limit, [job], None, b), kwargs={"straight": False})
        p.start()
        if a.poll(2 * limit + 60):
            rows += a.recv()
        else:
            p.kill()
            rows.append(dict(method=method, seed=seed, map=_name(job[0]), query=job[1], solved=False,
                             time_first=math.nan, time_total=math.nan, length=math.nan, cusps=math.nan,
                             status=f"hung: killed after {2 * limit + 60:g} s"))
            print(f"  {method:14s} seed {seed} {_name(job[0]):14s} {job[1]:14s} hung, killed", flush=True)
        p.join()
    return rows


def command_walls(sides, baseline, reps=7):
    """Median wall time (s) of `nhplan plan` on the straight drive in a fresh process, per side;
    the sides alternate rep by rep (this VM's speed drifts over minutes), each run from an empty
    folder with its own checkout first on the path. Python writes its bytecode caches, as it does
    by default and as `pip install` does for a user (this machine's environment turns that off:
    without them every run compiles nhplan's modules again, some 60 ms)."""
    out = {m: [] for m in sides}
    with tempfile.TemporaryDirectory() as cwd:
        for _ in range(reps):
            for m in sides:
                env = dict(os.environ, PYTHONPATH=baseline if m == "nhplan-before" else ROOT)
                env.pop("PYTHONDONTWRITEBYTECODE", None)
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "nhplan", "plan", *STRAIGHT, "-q"], env=env, check=True,
                               capture_output=True, cwd=cwd)
                out[m].append(time.perf_counter() - t0)
    return {m: median(v) for m, v in out.items()}


def _p90(v):
    v = sorted(x for x in v if x == x)
    return v[min(len(v) - 1, int(math.ceil(0.9 * len(v))) - 1)] if v else math.nan


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--baseline", help="a checkout of an earlier nhplan to run as 'nhplan (before)'")
    ap.add_argument("--peer-time", type=float, default=30.0, help="RRT* and BIT* time per query (s)")
    ap.add_argument("--peer-seeds", type=int, default=1)
    ap.add_argument("--rrtconnect-time", type=float, default=10.0)
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    ap.add_argument("--reuse", action="store_true", help="keep the runs already in results/planner.jsonl")
    ap.add_argument("--rounds", type=int, default=1,
                    help="run both nhplan sides this many more times, alternating, and report each round's "
                         "plan() median (this VM's speed drifts; one run cannot tell 10 %% apart)")
    args = ap.parse_args()
    jobs = queries()
    mine = ["nhplan"] + (["nhplan-before"] if args.baseline else [])
    # every (method, seed) is appended to a JSON-lines file as it finishes; --reuse keeps those
    # already there (so that a long run that stopped need not start again)
    import json
    store = os.path.join(args.out, "planner.jsonl")
    os.makedirs(args.out, exist_ok=True)
    done = {}
    if args.reuse and os.path.exists(store):
        for line in open(store):
            r = json.loads(line)
            done.setdefault((r["method"], r["seed"]), []).append(r)
    elif os.path.exists(store):
        os.remove(store)
    rows = []

    def take(method, seed, fn):
        got = done.get((method, seed))
        if got is None:
            got = fn()
            with open(store, "a") as fh:
                for r in got:
                    fh.write(json.dumps(r) + "\n")
        rows.extend(got)

    for seed in range(args.seeds):
        for m in mine:
            take(m, seed, lambda: in_fresh_process(worker, m, seed, 5.0, jobs, args.baseline))
        take("rrtconnect-rs", seed, lambda: peer_rows("rrtconnect-rs", seed, args.rrtconnect_time, jobs))
    for seed in range(args.peer_seeds):
        for m in ("rrtstar-rs", "bitstar-rs"):
            take(m, seed, lambda: peer_rows(m, seed, args.peer_time, jobs))
    wall = command_walls(mine, args.baseline)
    keys = ["map", "query", "method", "seed", "status", "solved", "time_first", "time_total", "length", "cusps"]
    with open(os.path.join(args.out, "planner.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    text = report(rows, jobs, mine, wall, args)
    if args.rounds > 1:
        text += rounds(args, jobs, mine)
    with open(os.path.join(args.out, "planner.md"), "w") as fh:
        fh.write("\n".join(text) + "\n")
    print("\n".join(text))


def rounds(args, jobs, mine):
    """Both nhplan sides again, ``args.rounds - 1`` times, each (side, seed) in a fresh process,
    the sides alternating seed by seed: each round's ``plan()`` total median per side."""
    lines = ["", f"Repeated rounds (both sides alternating, {args.seeds} seeds each, fresh processes): "
                 "plan() total median per round.", "",
             "| round | " + " | ".join(LABEL[m] for m in mine) + " |", "|---|" + "---|" * len(mine)]
    for k in range(1, args.rounds):
        totals = {m: [] for m in mine}
        for seed in range(args.seeds):
            for m in mine:
                got = in_fresh_process(queries_only, m, seed, 5.0, jobs, args.baseline)
                totals[m] += [r["time_total"] for r in got]
        lines.append(f"| {k + 1} | " + " | ".join(f"{median(totals[m]):.2f} s" for m in mine) + " |")
        print(lines[-1], flush=True)
    return lines


def report(rows, jobs, mine, wall, args):
    def sel(m, qn, meth):
        return [r for r in rows if r["map"] == m and r["query"] == qn and r["method"] == meth]

    head = ["map / query"]
    for m in mine:
        head += [f"{LABEL[m]} solved", "first (s)", "total (s)", "length (m)", "cusps"]
    head += ["RRTConnect-RS solved", "time (s)", "length (m)", "best of RRT*/BIT* (m)", "cusps",
             f"{LABEL['nhplan']} / best"]
    lines = [f"Machine: {machine()}, {time.strftime('%Y-%m-%d')}; {args.seeds} seeds for nhplan and RRTConnect-RS "
             f"(cap {args.rrtconnect_time:g} s), {args.peer_seeds} for RRT*-RS and BIT*-RS ({args.peer_time:g} s "
             f"each). Medians over seeds; first = time to the first certified path, including building the "
             f"map's clearance field.", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    stats = {m: dict(first=[], total=[], ratio=[], cusp_ok=0, cusp_n=0, tpcap=[]) for m in mine}
    for f, qn in jobs:
        m = _name(f)
        cells = [f"{m} / {qn}"]
        peers = [r for meth in ("rrtstar-rs", "bitstar-rs") for r in sel(m, qn, meth) if r["solved"]]
        best = min(peers, key=lambda r: r["length"]) if peers else None
        for meth in mine:
            n = sel(m, qn, meth)
            ns = [r for r in n if r["solved"]]
            L, cu = median([r["length"] for r in ns]), median([r["cusps"] for r in ns])
            cells += [f"{len(ns)}/{len(n)}", f"{median([r['time_first'] for r in ns]):.3f}",
                      f"{median([r['time_total'] for r in n]):.2f}", f"{L:.1f}", f"{cu:.0f}"]
            s = stats[meth]
            s["first"] += [r["time_first"] if r["solved"] else math.inf for r in n]
            s["total"] += [r["time_total"] for r in n]
            if best is not None and ns:
                s["ratio"].append(L / best["length"])
                s["cusp_n"] += 1
                s["cusp_ok"] += cu <= best["cusps"] + 1
            if m.startswith("Case"):
                s["tpcap"].append(cu if ns else math.inf)
        c = [r for r in sel(m, qn, "rrtconnect-rs")]
        cs = [r for r in c if r["solved"]]
        cells += [f"{len(cs)}/{len(c)}", f"{median([r['time_first'] for r in cs]):.3f}",
                  f"{median([r['length'] for r in cs]):.1f}"]
        if best is not None:
            cells += [f"{best['length']:.1f} ({LABEL[best['method']]})", f"{best['cusps']}"]
            ratio = stats["nhplan"]["ratio"][-1] if stats["nhplan"]["ratio"] and sel(m, qn, "nhplan") else math.nan
            cells.append(f"{ratio:.2f}")
        else:
            cells += ["-", "-", "-"]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for meth in mine:
        s = stats[meth]
        straight = median([r["time_total"] for r in rows if r["method"] == meth and r["map"] == "straight"])
        lines.append(
            f"- {LABEL[meth]}: {sum(r['solved'] for r in rows if r['method'] == meth and r['map'] != 'straight')}/"
            f"{sum(1 for r in rows if r['method'] == meth and r['map'] != 'straight')} runs solved and certified; "
            f"first certified path median {median(s['first']):.3f} s, 90th percentile {_p90(s['first']):.3f} s; "
            f"plan() total median {median(s['total']):.2f} s; length / best of RRT*, BIT*: median "
            f"{median(s['ratio']):.3f}, max {max(s['ratio']) if s['ratio'] else math.nan:.3f}; cusps <= the peer's "
            f"+ 1 on {s['cusp_ok']}/{s['cusp_n']}; TPCAP 1-10 with <= 4 cusps: "
            f"{sum(c <= 4 for c in s['tpcap'])}/{len(s['tpcap'])}; the 7 m straight drive: plan() "
            f"{straight * 1e3:.1f} ms warm, `nhplan plan` {wall[meth]:.2f} s wall.")
    return lines


if __name__ == "__main__":
    sys.exit(main())
