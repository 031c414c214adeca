"""Where plan()'s optimisation time goes: the wall time of each shortcut stage (vertex, roadmap,
random), summed over a query's attempts, on four bundled car queries with plan()'s defaults.

    python benchmarks/profile_optimize.py [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
QUERIES = (("parking.yaml", "park"), ("deadend.yaml", "turn-around"), ("warehouse.yaml", "pick"),
           ("cluttered.yaml", "across"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    import nhplan
    import nhplan.planning.optimize as O
    from nhplan.planning import plan
    spent = {}
    for name in ("vertex_shortcut", "roadmap_shortcut", "shortcut"):
        f = getattr(O, name)

        def timed(*a, _f=f, _n=name, **k):
            t = time.perf_counter()
            out = _f(*a, **k)
            spent[_n] = spent.get(_n, 0.0) + time.perf_counter() - t
            return out
        setattr(O, name, timed)          # optimize() looks its stages up in the module at call time
    print("| query | plan() total (s) | optimize (s) | vertex (s) | roadmap (s) | random (s) | attempt costs |")
    print("|---|---|---|---|---|---|---|")
    for m, qn in QUERIES:
        spent.clear()
        spec = nhplan.load_map(os.path.join(ROOT, "maps", m))
        v = spec.default_vehicle()
        s0, g0 = spec.query(qn).states(v)
        r = plan(spec.world, v, s0, g0, seed=args.seed)
        t = r.metrics["time_s"]
        print(f"| {m[:-5]} / {qn} | {t['total']:.2f} | {t['optimize']:.2f} | {spent.get('vertex_shortcut', 0):.2f} | "
              f"{spent.get('roadmap_shortcut', 0):.2f} | {spent.get('shortcut', 0):.2f} | {r.stats.get('restart_costs')} |")


if __name__ == "__main__":
    main()
