"""Trailers on corridors nobody tuned on, generated here from a seed: nhplan before and after a
change, and (optionally) the Hybrid A* peer.

The trailer suite (`maps/trailers/`) is where the train search's defaults were chosen; these
scenes are not. Each seed draws a train (1-3 trailers, hitches 2.5-3.5 m, the car's turning
radius 4-5.5 m at the rear axle, wheelbase 2.6 m) and a corridor 6.5-9 m wide: an L (every
third seed a U round an island 1-3 m thick), start in one leg and goal in the other, the train
straight at both ends, driving forwards. `plan()` with its defaults (5 s), one process per side,
every result certified by nhplan's certificate; the peer's states checked exactly.

    git worktree add /tmp/before <rev>
    python benchmarks/bench_trailer_fresh.py --baseline /tmp/before            # seeds 600-623
    python benchmarks/bench_trailer_fresh.py --baseline /tmp/before --peer     # + Hybrid A*, 20 s
    python benchmarks/bench_trailer_fresh.py --baseline /tmp/before --peer --docks --first 900 --count 12

With ``--docks``, loading bays instead (:func:`dock`: the truck with one trailer backed into a bay
3.6-4.6 m wide placed at random in a yard's wall, pallets about); with ``--yards``, yards with
boxes scattered about (:func:`yard`: trains of 1-3 trailers crossing to a goal facing east, north
or west; new in session 26). Writes benchmarks/results/trailer_fresh.md (trailer_docks.md with
``--docks``, trailer_yards.md with ``--yards``; another first seed than the family's first set,
600, 900 or 1100, is in the name: trailer_fresh_700.md, trailer_docks_950.md).

    python benchmarks/bench_trailer_fresh.py --baseline /tmp/before --peer --yards --first 1100

With ``--trains``, bays that trains of two or three trailers back into (:func:`train_bay`, new in
session 28; trailer_trains.md); ``--backing`` keeps only the scenes among the seeds whose train
of two trailers or more backs into its goal (the yards' west-facing goals, say:
``--yards --first 1200 --count 100 --backing`` writes trailer_yards_1200_backing.md). With
``--angled``, such bays cut into the wall at 15-40 deg either way (:func:`angled_bay`, new in
session 30, seeds from 1500; trailer_angled.md).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

from _common import in_fresh_process, machine, median

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def _train(n, hitch, radius):
    """The car (wheelbase 2.6 m, turning radius ``radius`` at the rear axle) towing ``n`` trailers
    of ``hitch`` m: the trains of :func:`corridor` and :func:`yard`."""
    from nhplan.vehicles import vehicle_from_spec
    return vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": radius,
                              "length": 4.5, "width": 1.8, "rear_overhang": 0.9,
                              "trailers": [{"hitch": hitch, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * n})


def corridor(seed):
    """``(name, world, vehicle, start, goal)`` of seed ``seed``: deterministic."""
    import numpy as np
    import shapely
    import nhplan
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    width = float(rng.uniform(6.5, 9.0))
    hitch = float(rng.uniform(2.5, 3.5))
    veh = _train(n, hitch, float(rng.uniform(4.0, 5.5)))
    if seed % 3:
        cx, cy = 22 + rng.uniform(-2, 2), 3 + width
        walls = [[(0, 0), (60, 0), (60, 3), (0, 3)], [(0, cy), (cx, cy), (cx, 60), (0, 60)],
                 [(cx + width, 3), (60, 3), (60, 60), (cx + width, 60)]]
        start, goal, bounds, kind = (14.0, 3 + 0.5 * width, 0.0), (cx + 0.5 * width, 40.0, math.pi / 2), \
            (0, 0, 60, 60), "L"
    else:
        wall = 1.0 + rng.uniform(0, 2)                  # the island between the two legs
        top = 3 + width + wall + width
        walls = [[(0, 0), (70, 0), (70, 3), (0, 3)],
                 [(0, 3 + width), (45, 3 + width), (45, 3 + width + wall), (0, 3 + width + wall)],
                 [(0, top), (70, top), (70, top + 3), (0, top + 3)],
                 [(45 + width + 2, 3), (70, 3), (70, top), (45 + width + 2, top)]]
        start, goal, bounds, kind = (12.0, 3 + 0.5 * width, 0.0), (14.0, 3 + width + wall + 0.5 * width, math.pi), \
            (0, 0, 70, top + 3), "U"
    world = nhplan.World(bounds, [shapely.Polygon(p) for p in walls])
    name = f"{kind}{seed} ({n} trailer{'s' if n > 1 else ''} of {hitch:.1f} m, {width:.1f} m wide)"
    return name, world, veh, np.array(start), np.array(goal)


def dock(seed):
    """``(name, world, vehicle, start, goal)``: a loading bay 3.6-4.6 m wide and 14 m deep at a
    random place in the north wall of a 70 m x 45 m yard, up to three pallets in the yard, the
    preset truck with one trailer starting at the yard's west end (east or west), to be backed
    into the bay (the goal faces out of it). Deterministic."""
    import numpy as np
    import shapely
    import nhplan
    rng = np.random.default_rng(seed)
    W, H = 70.0, 45.0
    bx, bw, depth = float(rng.uniform(20, 50)), float(rng.uniform(3.6, 4.6)), 14.0
    top = H - depth
    obst = [shapely.box(0, top, bx - bw / 2, H), shapely.box(bx + bw / 2, top, W, H)]
    for _ in range(int(rng.integers(0, 4))):
        x, y = rng.uniform(5, 65), rng.uniform(5, top - 8)
        if abs(x - bx) < 8 or (x < 25 and y < 14):        # off the bay's mouth and the start
            continue
        obst.append(shapely.box(x, y, x + 2, y + 2))
    world = nhplan.World((0, 0, W, H), obst)
    start = np.array([12.0, 8.0, 0.0 if rng.random() < 0.5 else math.pi])
    goal = np.array([bx, top + 3.0, -math.pi / 2])
    name = f"D{seed} (bay {bw:.1f} m wide at x = {bx:.0f}, {len(obst) - 2} pallets, start {'east' if start[2] == 0 else 'west'})"
    return name, world, nhplan.Vehicle.preset("truck-trailer"), start, goal


def yard(seed):
    """``(name, world, vehicle, start, goal)``: an 80 m x 50 m yard with 6-11 boxes 2-6 m a side
    scattered at random (none within 14 m of either end), a train as :func:`corridor` draws it
    starting at (16, 10) facing east, its goal at (68, 40) facing east, north or west (the train
    straight at both ends). A three-trailer train to face west 12 m from the east wall has no room
    to come round and in forwards: no side solved those until session 28, when nhplan's search
    learnt to line such a train up in front of its goal and back it straight in
    (search.LINEUPS). Deterministic."""
    import numpy as np
    import shapely
    import nhplan
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    hitch = float(rng.uniform(2.5, 3.5))
    veh = _train(n, hitch, float(rng.uniform(4.0, 5.5)))
    start = np.array([16.0, 10.0, 0.0])
    goal = np.array([68.0, 40.0, float(rng.choice([0.0, math.pi / 2, math.pi]))])
    k = int(rng.integers(6, 12))
    boxes = []
    while len(boxes) < k:
        x, y = rng.uniform(5, 75), rng.uniform(5, 45)
        b = shapely.box(x, y, x + rng.uniform(2, 6), y + rng.uniform(2, 6))
        if b.distance(shapely.Point(start[:2])) >= 14 and b.distance(shapely.Point(goal[:2])) >= 14:
            boxes.append(b)
    world = nhplan.World((0, 0, 80, 50), boxes)
    name = (f"Y{seed} ({n} trailer{'s' if n > 1 else ''} of {hitch:.1f} m, goal {math.degrees(goal[2]):.0f} deg, "
            f"{k} boxes)")
    return name, world, veh, start, goal


def _yard_boxes(rng, bx, top, clear):
    """Up to four boxes of 2 m drawn from ``rng`` in the yard south of ``top`` - 8 m, none within
    ``clear`` m of the bay's x = ``bx`` or near the start (the draws in the order the bays have
    always made them)."""
    import shapely
    boxes = []
    for _ in range(int(rng.integers(0, 5))):
        x, y = rng.uniform(5, 75), rng.uniform(5, top - 8)
        if abs(x - bx) < clear or (x < 25 and y < 16):
            continue
        boxes.append(shapely.box(x, y, x + 2, y + 2))
    return boxes


def train_bay(seed):
    """``(name, world, vehicle, start, goal)``: an 80 m x 50 m yard with a bay 4.5-5.5 m wide at a
    random place in its north wall, as deep as the train is long plus 2 m, up to four boxes of
    2 m in the yard (none near the bay's mouth or the start), a train of 2-3 trailers (as
    :func:`corridor` draws them) starting at the yard's west end facing east or west, to be
    backed into the bay (the goal faces out of it, the train in line, its car 1 m inside). New in
    session 28, after the line-ups (search.LINEUPS): not tuned on. Deterministic."""
    import numpy as np
    import shapely
    import nhplan
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 4))
    hitch = float(rng.uniform(2.5, 3.5))
    veh = _train(n, hitch, float(rng.uniform(4.0, 5.5)))
    W, H = 80.0, 50.0
    front = 4.5 - 0.9                                    # the car's front ahead of its rear axle
    long = front + n * hitch + 0.7                       # the train in line, front to back
    bx, bw, depth = float(rng.uniform(20, 60)), float(rng.uniform(4.5, 5.5)), long + 2.0
    top = H - depth
    boxes = _yard_boxes(rng, bx, top, 10.0)
    world = nhplan.World((0, 0, W, H), [shapely.box(0, top, bx - bw / 2, H), shapely.box(bx + bw / 2, top, W, H)]
                         + boxes)
    start = np.array([12.0, 10.0, 0.0 if rng.random() < 0.5 else math.pi])
    goal = np.array([bx, top + front + 1.0, -math.pi / 2])
    name = (f"B{seed} ({n} trailers of {hitch:.1f} m, bay {bw:.1f} m x {depth:.1f} m at x = {bx:.0f}, "
            f"{len(boxes)} boxes, start {'east' if start[2] == 0 else 'west'})")
    return name, world, veh, start, goal


def angled_bay(seed):
    """``(name, world, vehicle, start, goal)``: :func:`train_bay` with the bay cut into the north
    wall at an angle, its axis 15-40 deg off the wall's normal either way (an angled loading bay),
    the yard 80 m x 50 m, up to four boxes of 2 m in it (none near the bay's mouth or the start),
    a train of 2-3 trailers at the west end facing east or west, to be backed in (the goal faces
    out along the bay's axis, the train in line, its car 1 m inside). New in session 30, after
    the farthest line-up: not tuned on. Deterministic."""
    import numpy as np
    import shapely
    from shapely import affinity
    import nhplan
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 4))
    hitch = float(rng.uniform(2.5, 3.5))
    veh = _train(n, hitch, float(rng.uniform(4.0, 5.5)))
    W, H = 80.0, 50.0
    front = 4.5 - 0.9
    long = front + n * hitch + 0.7
    tilt = float(rng.uniform(15, 40)) * (1 if rng.random() < 0.5 else -1)
    bx, bw = float(rng.uniform(25, 55)), float(rng.uniform(4.8, 5.8))
    depth = long + 2.0                                  # along the bay's axis, from the wall's face
    top = H - depth * math.cos(math.radians(tilt)) - 1.0
    # the bay: a rectangle along its axis from well outside the wall to `depth` inside it
    axis = math.radians(90.0 - tilt)                    # the direction into the bay
    ux, uy = math.cos(axis), math.sin(axis)
    bay = shapely.box(-10.0, -bw / 2, depth, bw / 2)
    bay = affinity.translate(affinity.rotate(bay, axis, origin=(0, 0), use_radians=True), bx, top)
    wall = shapely.box(0, top, W, H).difference(bay)
    # two parts where the slot cuts the wall through, passed as polygons (a version before
    # session 30's World kept a MultiPolygon whole, and its field did not see it)
    parts = [p for p in (wall.geoms if hasattr(wall, "geoms") else [wall]) if p.area > 1.0]
    boxes = _yard_boxes(rng, bx, top, 12.0)
    world = nhplan.World((0, 0, W, H), parts + boxes)
    start = np.array([12.0, 10.0, 0.0 if rng.random() < 0.5 else math.pi])
    inside = front + 1.0                                # the car's rear axle along the axis
    goal = np.array([bx + inside * ux, top + inside * uy, axis - math.pi])
    name = (f"A{seed} ({n} trailers of {hitch:.1f} m, bay {bw:.1f} m at {tilt:+.0f} deg, x = {bx:.0f}, "
            f"{len(boxes)} boxes, start {'east' if start[2] == 0 else 'west'})")
    return name, world, veh, start, goal


GENERATORS = {"corridors": corridor, "docks": dock, "yards": yard, "trains": train_bay, "angled": angled_bay}
#: the first seed of each family's first set (its results file has the family's plain name)
FIRST_SEEDS = {"corridors": 600, "docks": 900, "yards": 1100, "trains": 1300, "angled": 1500}


def backs_in(seed, kind):
    """Whether the scene's train has two trailers or more and its goal faces away from the start
    (:func:`nhplan.planning.reversing.arrives_reversing`): ``--backing`` keeps only those."""
    from nhplan.planning.reversing import arrives_reversing
    _, _, veh, s0, g0 = GENERATORS[kind](seed)
    return len(veh.trailers) >= 2 and arrives_reversing(s0, g0)


def worker(method, root, seeds, limit, kind, conn):
    sys.path.insert(0, root)
    import numpy as np
    import nhplan
    assert os.path.realpath(nhplan.__file__).startswith(os.path.realpath(root)), nhplan.__file__
    from nhplan.collision import CollisionChecker, warm_up
    from nhplan.planning import plan
    warm_up()
    rows = []
    for seed in seeds:
        name, world, veh, s0, g0 = GENERATORS[kind](seed)
        if method == "hybrid-A*":
            sys.path.insert(0, HERE)
            from peers.hybrid_astar import hybrid_astar
            cc = CollisionChecker(world, veh)
            a = np.r_[s0, np.full(len(veh.trailers), s0[2])]
            b = np.r_[g0, np.full(len(veh.trailers), g0[2])]
            r = hybrid_astar(cc, veh, a, b, time_limit=limit)
            ok = r.states is not None and bool(cc.exact_valid(r.states).all())
            row = dict(solved=ok, first=r.time if ok else math.nan, total=r.time,
                       length=r.length if ok else math.nan, cusps=r.cusps if ok else math.nan)
        else:
            t0 = time.perf_counter()
            r = plan(world, veh, s0, g0, seed=0)
            row = dict(solved=r.solved, first=r.metrics["time_s"].get("first_path", math.nan) if r.solved
                       else math.nan, total=time.perf_counter() - t0, length=r.metrics.get("length", math.nan),
                       cusps=r.metrics.get("cusps", math.nan))
        row.update(method=method, seed=seed, scene=name)
        rows.append(row)
        print(f"  {method:13s} {name:44s} {'solved' if row['solved'] else 'not solved':10s} "
              f"first {row['first']:6.2f} s  total {row['total']:6.2f} s  {row['length']:6.1f} m", flush=True)
    conn.send(rows)
    conn.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", help="a checkout of an earlier nhplan to run as 'nhplan-before'")
    ap.add_argument("--first", type=int, default=600, help="the first seed")
    ap.add_argument("--count", type=int, default=24, help="how many scenes")
    ap.add_argument("--peer", action="store_true", help="also the Hybrid A* peer (benchmarks/peers)")
    ap.add_argument("--limit", type=float, default=20.0, help="the peer's time limit (s)")
    ap.add_argument("--docks", action="store_true",
                    help="generated loading bays, backed into, instead of corridors (writes trailer_docks.md)")
    ap.add_argument("--yards", action="store_true",
                    help="generated yards with scattered boxes instead of corridors (writes trailer_yards.md)")
    ap.add_argument("--trains", action="store_true",
                    help="generated bays that trains of 2-3 trailers back into (writes trailer_trains.md)")
    ap.add_argument("--angled", action="store_true",
                    help="generated bays cut into the wall at 15-40 deg that trains of 2-3 trailers back into "
                         "(writes trailer_angled.md)")
    ap.add_argument("--backing", action="store_true",
                    help="only the scenes among the seeds whose train of 2+ trailers backs into its goal "
                         "(the file's name says _backing)")
    ap.add_argument("--out", default=os.path.join(HERE, "results"))
    args = ap.parse_args()
    kind = "docks" if args.docks else ("yards" if args.yards else ("trains" if args.trains else
                                                                  ("angled" if args.angled else "corridors")))
    seeds = list(range(args.first, args.first + args.count))
    if args.backing:
        sys.path.insert(0, ROOT)
        seeds = [s for s in seeds if backs_in(s, kind)]
    sides = [("nhplan", ROOT)] + ([("nhplan-before", args.baseline)] if args.baseline else []) + \
        ([("hybrid-A*", ROOT)] if args.peer else [])
    rows = []
    for method, root in sides:
        rows += in_fresh_process(worker, method, root, seeds, args.limit, kind)
    methods = [m for m, _ in sides]
    lines = [f"Machine: {machine()}, {time.strftime('%Y-%m-%d')}; seeds {seeds[0]}-{seeds[-1]}; nhplan `plan()` "
             f"with its defaults (5 s), Hybrid A* {args.limit:g} s.", "",
             "| scene | " + " | ".join(f"{m} first (s) | {m} length (m)"
                                      + (f" | {m} cusps" if kind != "corridors" else "") for m in methods) + " |",
             "|---|" + ("---|---|---|" if kind != "corridors" else "---|---|") * len(methods)]
    by = {(r["method"], r["seed"]): r for r in rows}
    for seed in seeds:
        cells = []
        for m in methods:
            r = by[(m, seed)]
            cells += ([f"{r['first']:.3f}", f"{r['length']:.1f}"] if r["solved"] else ["not solved", "-"]) + \
                ([f"{r['cusps']:.0f}" if r["solved"] else "-"] if kind != "corridors" else [])
        lines.append(f"| {by[(methods[0], seed)]['scene']} | " + " | ".join(cells) + " |")
    lines.append("")
    for m in methods:
        ok = [r for r in rows if r["method"] == m and r["solved"]]
        first = [r["first"] for r in ok]
        lines.append(f"- **{m}**: {len(ok)}/{len(seeds)} solved; first path median {median(first):.3f} s, "
                     f"max {max(first or [math.nan]):.3f} s")
    if args.baseline:
        same = sum(by[("nhplan", s)]["solved"] and by[("nhplan-before", s)]["solved"]
                   and abs(by[("nhplan", s)]["length"] - by[("nhplan-before", s)]["length"]) < 1e-3 for s in seeds)
        both = sum(by[("nhplan", s)]["solved"] and by[("nhplan-before", s)]["solved"] for s in seeds)
        lines.append(f"- the same length (to 1 mm) on both nhplan sides on {same} of the {both} scenes both solved")
    common = [s for s in seeds if all(by[(m, s)]["solved"] for m in methods)]
    if len(methods) > 1 and common:
        lines.append(f"- on the {len(common)} scenes every side solved: " + "; ".join(
            f"{m} length {sum(by[(m, s)]['length'] for s in common):.0f} m in all, "
            f"{sum(by[(m, s)]['cusps'] for s in common):.0f} cusps" for m in methods))
    text = "\n".join(lines) + "\n"
    os.makedirs(args.out, exist_ok=True)
    # each family's first set keeps the plain name; another first seed is in the name
    # (trailer_fresh_700.md, trailer_docks_950.md), so that one run does not overwrite another's
    out = {"docks": "trailer_docks", "yards": "trailer_yards", "trains": "trailer_trains",
           "angled": "trailer_angled"}.get(kind, "trailer_fresh")
    out += ("" if args.first == FIRST_SEEDS[kind] else f"_{args.first}") + ("_backing" if args.backing else "") + ".md"
    with open(os.path.join(args.out, out), "w") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main()
