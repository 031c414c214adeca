"""The car's holonomic path: OMPL's RRTConnect alone, the default portfolio with OMPL's default
RRTConnect range, and the default portfolio (planner "auto": RRTConnect and BKPIECE1 in turn, each
resuming its own search; holonomic.PORTFOLIO; RRTConnect's range a third of the car's length,
holonomic.RRTCONNECT_RANGE), in one run, on the queries where the planner matters - TPCAP cases 8
and 9 (narrow passages), the generated scenes of bench_heldout.py where OMPL is called at all
(random clutter, the garage) and, with ``--fresh N``, N fresh clutter scenes of its recipe.

Each side plans `holonomic_path(..., direct=False)` at the pipeline's margin, seeds 0 .. N-1, in
one process per side (OMPL's generator is seeded once per process, so both sides see the same
sequence of seeds); time to a path, 5 s cap.

    python benchmarks/bench_holonomic.py [--seeds 12] [--fresh 20]

Writes benchmarks/results/holonomic.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from _common import in_fresh_process, machine, median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SIDES = {"rrtconnect": "RRTConnect alone", "auto-default-range": "portfolio, OMPL's range",
         "auto": "portfolio (auto)"}


def problems(fresh=0):
    """(name, checker, start, goal) of every query measured."""
    sys.path.insert(0, HERE)
    import nhplan
    from bench_heldout import scenes
    from nhplan.collision import CollisionChecker
    out = []
    for case in (8, 9):
        spec = nhplan.load_map(os.path.join(ROOT, "tests", "data", "tpcap", f"Case{case}.csv"))
        veh = spec.default_vehicle()
        s0, g0 = spec.queries[0].states(veh)
        out.append((f"TPCAP {case}", CollisionChecker(spec.world, veh), s0, g0))
    car = nhplan.Vehicle.preset("car")
    for name, w, s0, g0 in scenes():
        if name in ("clutter1", "clutter3", "clutter4", "garage"):
            out.append((name, CollisionChecker(w, car), s0, g0))
    for name, w, s0, g0 in scenes(fresh) if fresh else []:
        out.append((name, CollisionChecker(w, car), s0, g0))
    return out


def worker(side, seeds, fresh, conn):
    sys.path.insert(0, ROOT)
    import numpy as np
    from nhplan.collision import warm_up
    from nhplan.planning import _ompl, holonomic
    from nhplan.planning.holonomic import holonomic_path
    planner = "auto" if side.startswith("auto") else side
    if side == "auto-default-range":
        holonomic.RRTCONNECT_RANGE = None
    from nhplan.planning.pipeline import DEFAULT_MARGIN, MARGIN_SHARE
    _ompl.seed_rng(0)
    warm_up()
    rows = []
    for name, cc, s0, g0 in problems(fresh):
        margin = min(DEFAULT_MARGIN, MARGIN_SHARE * float(cc.clearance_lb(np.array([s0, g0])).min()))
        for seed in range(seeds):
            hp = holonomic_path(cc, s0, g0, margin=margin, planner=planner, time_limit=5.0, seed=seed, direct=False)
            rows.append(dict(side=side, problem=name, seed=seed, solved=hp.states is not None, time=hp.time,
                             planner=hp.planner))
            print(f"  {side:18s} {name:9s} seed {seed:2d} {hp.time:6.3f} s {hp.planner or hp.status}", flush=True)
    conn.send(rows)
    conn.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=12)
    ap.add_argument("--fresh", type=int, default=0, metavar="N",
                    help="also N fresh clutter scenes of bench_heldout.py's recipe (seeds 300, 301, ...)")
    args = ap.parse_args()
    rows = []
    for side in SIDES:
        rows += in_fresh_process(worker, side, args.seeds, args.fresh)
    names = list(dict.fromkeys(r["problem"] for r in rows))
    lines = [f"Machine: {machine()}, {time.strftime('%Y-%m-%d')}; {args.seeds} seeds per query and side, 5 s cap; time to a holonomic "
             f"path, median / max (unsolved count as 5 s).", "",
             "| query | " + " | ".join(f"{v} median (s) | max (s) | solved" for v in SIDES.values()) + " |",
             "|---|" + "---|---|---|" * len(SIDES)]
    for n in names:
        cells = []
        for side in SIDES:
            rs = [r for r in rows if r["problem"] == n and r["side"] == side]
            t = [r["time"] if r["solved"] else 5.0 for r in rs]
            cells.append(f"{median(t):.3f} | {max(t):.3f} | {sum(r['solved'] for r in rs)}/{len(rs)}")
        lines.append(f"| {n} | " + " | ".join(cells) + " |")
    lines.append("")
    for side, label in SIDES.items():
        rs = [r for r in rows if r["side"] == side]
        med = [median([r["time"] if r["solved"] else 5.0 for r in rs if r["problem"] == n]) for n in names]
        lines.append(f"- {label}: {sum(r['solved'] for r in rs)}/{len(rs)} solved; the medians sum to "
                     f"{sum(med):.2f} s over {len(names)} queries; all runs {sum(r['time'] if r['solved'] else 5.0 for r in rs):.1f} s")
    text = "\n".join(lines) + "\n"
    os.makedirs(os.path.join(HERE, "results"), exist_ok=True)
    with open(os.path.join(HERE, "results", "holonomic.md"), "w") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
