"""The batch harness measured: what a run costs beyond planning, how it scales, a street map.

1. Overhead per run beyond ``plan()``: 200 quick runs on a bundled map (one worker), each run a
   fork of a warmed-up worker; per run, (the worker's time from fork to row + the database commit)
   minus plan()'s own total. The other side: what a user scripting it would do, a fresh
   ``nhplan plan`` process per run (its wall time minus its plan() total), 20 runs.
2. Throughput: the same study (bundled car maps, nhplan with restarts=0, 2 seeds) with 1 and 2
   local workers alternately (1, 2, 1, 2, 1, 2, 1); each 2-worker run against the mean of the two
   1-worker runs beside it; the summed path lengths show every run gave the same paths.
3. A MovingAI street map with its scenarios: Berlin_0_256 (bundled in tests/data), 200 sampled
   queries, the car, nhplan and OMPL RRTConnect in the Reeds-Shepp space, 3 seeds; its report.

    python benchmarks/bench_batch.py              # ~10 min on 2 cores
    python benchmarks/bench_batch.py --quick      # fewer runs, a look in ~2 min

Writes benchmarks/results/batch.md (and the Berlin report batch-berlin.{md,png}).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from _common import machine

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
QUICK = "nhplan:optimize=false,restarts=0"


def overhead(n_seeds: int, fresh_runs: int, tmp: str):
    from nhplan.batch import ResultsDB, make_study, run_study
    st = make_study([os.path.join(ROOT, "maps", "perpendicular.yaml")], planners=[QUICK],
                    seeds=list(range(n_seeds)), time_limit=5)
    with ResultsDB(os.path.join(tmp, "overhead.db")) as db:
        s = run_study(st, db, workers=1)
        rows = db.rows()
    per_run = [r["run_overhead"] + c for r, c in zip(rows, s.record_s)]
    plan_t = [r["time_total"] for r in rows]
    fresh, fresh_plan = [], []
    for k in range(fresh_runs):
        t = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "nhplan", "plan", "--map",
                              os.path.join(ROOT, "maps", "perpendicular.yaml"), "--query", "back-in",
                              "--seed", str(k), "--no-optimize", "--restarts", "0", "--json", "-", "-q"],
                             capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t
        doc = json.loads(out.stdout)
        fresh.append(wall - doc["metrics"]["time_s"]["total"])
        fresh_plan.append(doc["metrics"]["time_s"]["total"])
    return dict(runs=len(rows), batch_median=statistics.median(per_run), batch_p90=sorted(per_run)[int(0.9 * len(per_run))],
                plan_median=statistics.median(plan_t), wall=s.wall_s, fresh_runs=fresh_runs,
                fresh_median=statistics.median(fresh), fresh_plan=statistics.median(fresh_plan))


def throughput(seeds: int, tmp: str):
    from nhplan.batch import ResultsDB, make_study, run_study
    maps = [os.path.join(ROOT, "maps", m) for m in ("perpendicular.yaml", "deadend.yaml", "parking.yaml",
                                                     "warehouse.yaml", "cluttered.yaml")]
    out = {}
    # alternately, three times: this VM's speed drifts by tens of per cent over minutes, so each
    # 2-worker run is compared with the 1-worker runs beside it
    for k, w in enumerate((1, 2, 1, 2, 1, 2, 1)):
        st = make_study(maps, vehicles=["car"], planners=["nhplan:restarts=0"], seeds=list(range(seeds)), time_limit=5)
        with ResultsDB(os.path.join(tmp, f"tp{k}.db")) as db:
            s = run_study(st, db, workers=w)
            lengths = round(sum(r["solution_length"] or 0.0 for r in db.rows()), 6)
            out.setdefault(w, []).append((s.finished, s.wall_s, s.solved, lengths))
    one = [t[1] for t in out[1]]
    out["ratios"] = [(one[i] + one[i + 1]) / 2 / out[2][i][1] for i in range(len(out[2]))]
    return out


def berlin(sample: int, seeds: int, tmp: str):
    from nhplan.batch import ResultsDB, make_study, run_study
    from nhplan.batch import report
    st = make_study([os.path.join(ROOT, "tests", "data", "movingai", "Berlin_0_256.map")], sample=sample,
                    vehicles=["car"], planners=["nhplan", "ompl:rrtconnect"], seeds=list(range(seeds)), time_limit=5)
    with ResultsDB(os.path.join(tmp, "berlin.db")) as db:
        s = run_study(st, db, workers=os.cpu_count(), quiet=False)
        rows = db.rows()
    fig = report.figure(rows)
    fig.savefig(os.path.join(HERE, "results", "batch-berlin.png"), dpi=90)
    return s, report.markdown(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        ov = overhead(20 if args.quick else 100, 5 if args.quick else 20, tmp)
        tp = throughput(1 if args.quick else 2, tmp)
        bs, btable = berlin(20 if args.quick else 200, 1 if args.quick else 3, tmp)
    lines = [f"Machine: {machine()}, {time.strftime('%Y-%m-%d')}.", "",
             "| measure | nhplan batch | the other side |", "|---|---|---|",
             f"| overhead per run beyond plan() (median of {ov['runs']} quick runs) | {1000 * ov['batch_median']:.1f} ms "
             f"(p90 {1000 * ov['batch_p90']:.1f} ms; plan() itself {1000 * ov['plan_median']:.1f} ms) | "
             f"a fresh `nhplan plan` process per run: {1000 * ov['fresh_median']:.0f} ms (median of {ov['fresh_runs']}) |",
             f"| throughput, {tp[2][0][0]} runs on the bundled car maps (nhplan:restarts=0), 1 and 2 workers "
             f"alternately | 2 workers: {', '.join(f'{t[1]:.1f}' for t in tp[2])} s | 1 worker: "
             f"{', '.join(f'{t[1]:.1f}' for t in tp[1])} s; speed-up (2 workers vs the mean of the 1-worker "
             f"runs beside it) {', '.join(f'{x:.2f}' for x in tp['ratios'])}x, median "
             f"{statistics.median(tp['ratios']):.2f}x; the same paths every time: "
             f"{'yes' if len({t[3] for t in tp[1] + tp[2]}) == 1 else 'NO'} |",
             f"| Berlin_0_256, {bs.finished} runs | {bs.wall_s:.0f} s on {os.cpu_count()} workers, "
             f"{bs.solved} solved | |", "",
             "Berlin_0_256.map (MovingAI street map, 1 m cells, 200 sampled queries from its .scen, the car):", "",
             btable]
    text = "\n".join(lines)
    if not args.quick:
        with open(os.path.join(HERE, "results", "batch.md"), "w") as fh:
            fh.write(text + "\n")
    print(text)


if __name__ == "__main__":
    sys.exit(main())
