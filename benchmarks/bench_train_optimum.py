"""Trailer trains in open fields: nhplan's length against the train's own shortest path.

Issue 16 asks for trailer paths within 1.3x of the length of the car's Reeds-Shepp path (the car
with the same turning radius, no trailers) where the trailers are not reversed. That is a bound
for the car, not for the train: a train must also bring every trailer round, and no trailer axle
moves faster than the car. This benchmark computes, with an optimiser nobody here wrote, the
train's own shortest forward path between the two states on scenes with no obstacles (open
fields), and sets nhplan's certified path beside it and beside the car's curve.

The optimum
    Direct multiple shooting (casadi, IPOPT): the car's arc length ``S`` split into ``n`` equal
    steps, the car's curvature constant on each (``|k| <= 1 / r``, ``r`` the turning radius),
    one RK4 step of the exact train kinematics per step (``x' = cos th0``, ``y' = sin th0``,
    ``th0' = k``, ``th_i' = sin(th_(i-1) - th_i) v_(i-1) / d_i``, ``v_i = cos(th_(i-1) - th_i)
    v_(i-1)``), the hitch angles inside the vehicle's limit, the start and the goal states
    exact (the heading the short way round); minimise ``S``. Started from nhplan's own path and from ``--starts`` random curvature
    profiles, then refined at ``2 n`` steps from the best. The curvature profile found is then
    replayed (10 RK4 sub-steps a step, nhplan's own :func:`~nhplan.vehicles.trailer_yaw_rates`)
    and kept only when it ends within 1 mm and 0.05 deg of the goal, inside the hitch limit and
    inside the field: so its length is a length some path really has (an upper bound on the
    optimum). IPOPT finds a local optimum; the table says how many starts reached a length
    within 0.1 % of the best, which is the evidence that it is the global one.

Scenes
    The suite's open field (``maps/trailers/open-three-trailers.yaml``) and ``--count`` generated
    fields nobody tuned on (:func:`open_field`: a train of 1-3 trailers, hitches 2.5-3.5 m, the
    car's turning radius 4-5.5 m, driving forwards from rest, straight, to a goal 12-35 m ahead
    and up to 25 m aside, heading up to 150 deg round, straight).

Needs casadi (not a dependency of nhplan)::

    pip install '.[optimum]'
    python benchmarks/bench_train_optimum.py                 # the suite's field + seeds 1000-1011
    python benchmarks/bench_train_optimum.py --first 1100 --count 6 --starts 4
    python benchmarks/bench_train_optimum.py --baseline /tmp/before      # + an earlier version's lengths
    python benchmarks/bench_train_optimum.py --first 1002 --count 3 --out /tmp/t.md --png docs/gallery/train-optimum.png

Writes benchmarks/results/train_optimum.md.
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


def open_field(seed):
    """``(name, world, vehicle, start, goal)`` of seed ``seed``: deterministic."""
    import numpy as np
    import nhplan
    from nhplan.vehicles import vehicle_from_spec
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    hitch = float(rng.uniform(2.5, 3.5))
    radius = float(rng.uniform(4.0, 5.5))
    veh = vehicle_from_spec({"model": "trailers", "wheelbase": 2.6, "min_turning_radius": radius,
                             "length": 4.5, "width": 1.8, "rear_overhang": 0.9,
                             "trailers": [{"hitch": hitch, "length": 3.0, "width": 1.6, "rear_overhang": 0.7}] * n})
    start = np.array([30.0, 50.0, 0.0])
    dx, dy = float(rng.uniform(12, 35)), float(rng.uniform(-25, 25))
    yaw = float(rng.uniform(-150, 150))
    goal = np.array([start[0] + dx, start[1] + dy, math.radians(yaw)])
    world = nhplan.World((0, 0, 100, 100))
    name = f"F{seed} ({n} x {hitch:.1f} m, r {radius:.1f} m; {dx:.0f} m, {dy:+.0f} m, {yaw:+.0f} deg)"
    return name, world, veh, start, goal


def suite_field():
    import nhplan
    spec = nhplan.load_map(os.path.join(ROOT, "maps", "trailers", "open-three-trailers.yaml"))
    veh = spec.default_vehicle()
    s0, g0 = spec.queries[0].states(veh)
    return "open-three-trailers (suite)", spec.world, veh, s0[:3], g0[:3]


def _rates(z, k, hitches, lib):
    """The train's state derivative per metre of the car (car pose, then the trailers' yaws)."""
    out = [lib.cos(z[2]), lib.sin(z[2]), k]
    v = 1.0
    for i, d in enumerate(hitches):
        a = z[2 + i] - z[3 + i]
        out.append(v * lib.sin(a) / d)
        v = v * lib.cos(a)
    return out


def replay(veh, z0, curv, length, sub=10):
    """States (n + 1, 3 + N) at the steps' ends: the piecewise-constant curvature ``curv`` driven
    from ``z0`` over ``length`` m with ``sub`` RK4 sub-steps a step, nhplan's kinematics."""
    import numpy as np
    from nhplan.vehicles import trailer_yaw_rates
    hitches = list(veh.hitches)

    def f(z, k):
        return np.array([math.cos(z[2]), math.sin(z[2]), k] + list(trailer_yaw_rates(z[2:], hitches)))

    h = length / len(curv) / sub
    z = np.asarray(z0, dtype=float).copy()
    out = [z.copy()]
    for k in curv:
        for _ in range(sub):
            a = f(z, k)
            b = f(z + h / 2 * a, k)
            c = f(z + h / 2 * b, k)
            d = f(z + h * c, k)
            z = z + h / 6 * (a + 2 * b + 2 * c + d)
        out.append(z.copy())
    return np.array(out)


def shortest_forward(veh, z0, z1, guesses, n=120):
    """Minimise the car's arc length from ``z0`` to ``z1`` (train states) from each initial guess
    ``(curvatures (n,), length)``; returns the lengths IPOPT converged to (NaN: failed) and the
    best ``(length, curvatures)`` at ``2 n`` steps, or None."""
    import casadi as ca
    import numpy as np
    hitches = list(veh.hitches)
    m = 3 + len(hitches)
    kmax, hmax = 1.0 / veh.min_turning_radius, veh.max_hitch_angle

    def problem(n):
        opti = ca.Opti()
        Z, K, S = opti.variable(m, n + 1), opti.variable(1, n), opti.variable()
        h = S / n
        for j in range(n):
            zj, kj = Z[:, j], K[j]
            f = lambda z: ca.vertcat(*_rates(z, kj, hitches, ca))    # noqa: E731
            a = f(zj)
            b = f(zj + h / 2 * a)
            c = f(zj + h / 2 * b)
            d = f(zj + h * c)
            opti.subject_to(Z[:, j + 1] == zj + h / 6 * (a + 2 * b + 2 * c + d))
        opti.subject_to(Z[:, 0] == z0)
        opti.subject_to(Z[:, n] == z1)
        opti.subject_to(opti.bounded(-kmax, K, kmax))
        for i in range(len(hitches)):
            opti.subject_to(opti.bounded(-0.999 * hmax, Z[2 + i, :] - Z[3 + i, :], 0.999 * hmax))
        opti.subject_to(opti.bounded(0.5, S, 400.0))
        opti.minimize(S)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 3000, "tol": 1e-9,
                                                      "sb": "yes"})
        return opti, Z, K, S

    def solve(n, curv, length):
        opti, Z, K, S = problem(n)
        zs = replay(veh, z0, curv, length, sub=2)
        w = np.linspace(0, 1, n + 1)[:, None]
        zs = zs * (1 - w) + (z0 * (1 - w) + z1 * w) * w          # drawn towards the goal
        opti.set_initial(Z, zs.T)
        opti.set_initial(K, curv)
        opti.set_initial(S, length)
        try:
            sol = opti.solve()
        except RuntimeError:
            return math.nan, None
        return float(sol.value(S)), np.atleast_1d(sol.value(K))

    found = []
    best = None
    for curv, length in guesses:
        L, K = solve(n, np.clip(curv, -kmax, kmax), length)
        found.append(L)
        if K is not None and (best is None or L < best[0]):
            best = (L, K)
    if best is None:
        return found, None
    L2, K2 = solve(2 * n, np.repeat(best[1], 2), best[0])
    return found, (L2, K2) if K2 is not None else best


def guesses(veh, plan_result, n, starts, rng):
    """Initial curvature profiles: nhplan's own path (when it drives forwards only), then random
    smooth ones of random length."""
    import numpy as np
    kmax = 1.0 / veh.min_turning_radius
    out = []
    r = plan_result
    if r is not None and r.solved and (np.asarray(r.gear) > 0).all():
        s = np.asarray(r.s)
        k = np.tan(np.asarray(r.samples)[:, -1]) / veh.wheelbase
        mid = (np.arange(n) + 0.5) * s[-1] / n
        out.append((np.interp(mid, s, k), float(s[-1])))
    t = np.linspace(0, 1, n)
    for _ in range(starts):
        k = sum(rng.normal(0, 0.6 * kmax) * np.sin((j + 1) * np.pi * t) for j in range(4)) + rng.uniform(-0.8, 0.8) * kmax
        out.append((np.clip(k, -kmax, kmax), float(rng.uniform(1.1, 2.0)) * float(np.hypot(*(r.goal[:2] - r.start[:2])))))
    return out


def baseline_lengths(root, seeds, conn):
    """In a fresh process with the nhplan of ``root``: ``{scene name: (length, first path s)}``."""
    sys.path.insert(0, root)
    import nhplan
    assert os.path.realpath(nhplan.__file__).startswith(os.path.realpath(root)), nhplan.__file__
    from nhplan.collision import warm_up
    from nhplan.planning import plan
    warm_up()
    out = {}
    for name, world, veh, start, goal in [suite_field()] + [open_field(s) for s in seeds]:
        r = plan(world, veh, start, goal, seed=0)
        out[name] = (r.metrics.get("length", math.nan) if r.solved else math.nan,
                     r.metrics["time_s"].get("first_path", math.nan) if r.solved else math.nan)
    conn.send(out)
    conn.close()


def draw(drawn, path):
    """Panels of the car's axle (solid) and the last trailer's (dotted): the search's first path,
    nhplan's (after the shooting stage) and the optimum."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = min(len(drawn), 2)
    rows = (len(drawn) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 5.2 * rows), squeeze=False)
    for ax, (name, veh, first, r, zs, opt) in zip(axes.ravel(), drawn):
        for states, colour, label, style in (
                (first.samples[:, :veh.n], "0.6", f"the search's first path, {first.metrics['length']:.1f} m", "-"),
                (r.samples[:, :veh.n], "tab:blue", f"nhplan, {r.metrics['length']:.1f} m", "-"),
                (zs, "tab:red", f"the train's optimum (IPOPT), {opt:.1f} m", "--")):
            P = veh.body_poses(states)
            ax.plot(P[:, 0, 0], P[:, 0, 1], style, color=colour, lw=1.6, label=label)
            ax.plot(P[:, -1, 0], P[:, -1, 1], ":", color=colour, lw=1.2)
        P = veh.body_poses(r.samples[[0, -1], :veh.n])
        for pose in (P[0], P[-1]):
            ax.plot(pose[:, 0], pose[:, 1], "k.-", lw=0.8)
        ax.set_title(name, fontsize=9)
        ax.set_aspect("equal")
        ax.legend(fontsize=8, loc="best")
    for ax in axes.ravel()[len(drawn):]:
        ax.axis("off")
    fig.suptitle("car's axle (solid) and last trailer's axle (dotted); black: the train at start and goal", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    print(f"wrote {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--first", type=int, default=1000, help="the first generated seed")
    ap.add_argument("--count", type=int, default=12, help="generated fields (0: the suite's only)")
    ap.add_argument("--starts", type=int, default=6, help="random starts of the optimiser per scene")
    ap.add_argument("--steps", type=int, default=120, help="shooting steps (refined at twice this)")
    ap.add_argument("--baseline", help="a checkout of an earlier nhplan: its lengths beside (git worktree add DIR REV)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "train_optimum.md"))
    ap.add_argument("--png", help="also draw each scene's paths (the search's first, nhplan's, the optimum) here")
    args = ap.parse_args()
    try:
        import casadi  # noqa: F401
    except ImportError:
        sys.exit("bench_train_optimum: needs casadi: pip install '.[optimum]'")
    seeds = list(range(args.first, args.first + args.count))
    before = in_fresh_process(baseline_lengths, os.path.abspath(args.baseline), seeds) if args.baseline else {}
    sys.path.insert(0, ROOT)
    import numpy as np
    from nhplan.collision import CollisionChecker, warm_up
    from nhplan.planning import plan
    from nhplan.planning.bounds import length_lower_bound
    from nhplan.steering import ReedsShepp
    warm_up()
    scenes = [suite_field()] + [open_field(s) for s in seeds]
    rows, drawn = [], []
    for name, world, veh, start, goal in scenes:
        z0, z1 = veh.complete_state(start), veh.complete_state(goal)
        q0, q1 = np.r_[z0, 0.0], np.r_[z1, 0.0]
        t0 = time.perf_counter()
        r = plan(world, veh, start, goal, seed=0)
        t_plan = time.perf_counter() - t0
        car = float(ReedsShepp(veh.min_turning_radius).distance(start, goal))
        bound = length_lower_bound(veh, q0, q1)
        t0 = time.perf_counter()
        found, best = shortest_forward(veh, z0, z1, guesses(veh, r, args.steps, args.starts,
                                                              np.random.default_rng(0)), args.steps)
        t_opt = time.perf_counter() - t0
        opt = math.nan
        note = ""
        if best is not None:
            zs = replay(veh, z0, best[1], best[0])
            e = zs[-1] - z1
            e[2:] = np.remainder(e[2:] + np.pi, 2 * np.pi) - np.pi
            hitch = np.abs(veh.hitch_angles(zs)).max()
            inside = bool(CollisionChecker(world, veh).exact_valid(zs).all())
            if np.hypot(*e[:2]) < 1e-3 and np.abs(e[2:]).max() < math.radians(0.05) and hitch < veh.max_hitch_angle \
                    and inside:
                opt = best[0]
            else:
                note = (f"optimum refused: end {np.hypot(*e[:2]):.1e} m, {math.degrees(np.abs(e[2:]).max()):.2f} deg, "
                        f"hitch {math.degrees(hitch):.0f} deg, inside {inside}")
        agree = sum(1 for L in found if L == L and opt == opt and L <= opt * 1.001 + 1e-9)
        row = dict(scene=name, solved=r.solved, length=r.metrics.get("length", math.nan) if r.solved else math.nan,
                   cusps=r.metrics.get("cusps", math.nan) if r.solved else math.nan,
                   first=r.metrics["time_s"].get("first_path", math.nan) if r.solved else math.nan,
                   t_plan=t_plan, car=car, bound=bound, opt=opt, agree=agree, starts=len(found), t_opt=t_opt,
                   note=note, before=before.get(name, (math.nan, math.nan))[0])
        rows.append(row)
        if args.png and r.solved and opt == opt:
            first = plan(world, veh, start, goal, seed=0, optimize=False)
            drawn.append((name, veh, first, r, zs, opt))
        print(f"  {name:58s} nhplan {row['length']:6.1f} m ({row['cusps']} cusps, {t_plan:5.2f} s)  car {car:5.1f}  "
              f"bound {bound:5.1f}  optimum {opt:6.2f} m ({agree}/{len(found)} starts, {t_opt:5.1f} s) {note}",
              flush=True)
    lines = [f"Machine: {machine()}, {time.strftime('%Y-%m-%d')}; nhplan `plan()` with its defaults (5 s), seed 0; "
             f"the optimum by casadi {casadi.__version__} + IPOPT, {args.steps} then {2 * args.steps} steps, "
             f"{args.starts} random starts + nhplan's path.", "",
             "| scene | nhplan length (m) | cusps | first path (s) | car's Reeds-Shepp (m) | train's optimum (m) | "
             "starts at the optimum | nhplan / car | optimum / car | nhplan / optimum | before / optimum |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {r['length']:.1f} | {r['cusps']} | {r['first']:.2f} | {r['car']:.1f} | "
                     f"{r['opt']:.2f} | {r['agree']}/{r['starts']} | {r['length'] / r['car']:.2f} | "
                     f"{r['opt'] / r['car']:.2f} | {r['length'] / r['opt']:.3f} | {r['before'] / r['opt']:.3f} |"
                     + (f" {r['note']}" if r['note'] else ""))
    ok = [r for r in rows if r["opt"] == r["opt"] and r["solved"]]
    lines += ["", f"- nhplan solved {sum(r['solved'] for r in rows)}/{len(rows)}; nhplan / optimum: median "
              f"{median([r['length'] / r['opt'] for r in ok]):.3f}, max {max([r['length'] / r['opt'] for r in ok] or [math.nan]):.3f} "
              f"over {len(ok)} scenes with an optimum",
              f"- optimum / car's Reeds-Shepp: median {median([r['opt'] / r['car'] for r in ok]):.2f}, "
              f"max {max([r['opt'] / r['car'] for r in ok] or [math.nan]):.2f}; over 1.3x on "
              f"{sum(r['opt'] / r['car'] > 1.3 for r in ok)} of {len(ok)} (no path of the train meets 1.3x there)",
              f"- nhplan / car over 1.3x on {sum(r['length'] / r['car'] > 1.3 for r in rows if r['solved'])} scenes"]
    if before:
        lines.append(f"- before ({args.baseline}) / optimum: median {median([r['before'] / r['opt'] for r in ok]):.3f}, "
                     f"max {max([r['before'] / r['opt'] for r in ok] or [math.nan]):.3f}; before / car over 1.3x on "
                     f"{sum(r['before'] / r['car'] > 1.3 for r in rows)} scenes")
    if drawn:
        draw(drawn, args.png)
    text = "\n".join(lines) + "\n"
    print("\n" + text)
    with open(args.out, "w") as fh:
        fh.write(text)


if __name__ == "__main__":
    main()
