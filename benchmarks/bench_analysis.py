"""Time to analyse each system to its full depth (symbolic brackets along a P. Hall basis,
lambdified, ranks at the point and at 8 + 5 nearby and random points).

    python benchmarks/bench_analysis.py

Target (issue): trailers:3 to its full depth in under 10 s. Each system runs in a
fresh process so that sympy's caches do not help later rows.
"""

import json
import os
import platform
import subprocess
import sys

SYSTEMS = ["car", "car-steer", "hopper", "rolling-sphere", "chained:6", "brockett:4", "nilpotent:5",
           "trailers:1", "trailers:2", "trailers:3", "trailers-steer:2", "trailers-steer:3"]

CODE = ("import time, json, sys; t = time.perf_counter(); from nhplan.analysis import analyze, get_system; "
        "t1 = time.perf_counter(); a = analyze(get_system(sys.argv[1])); "
        "print(json.dumps([a.growth_vector, a.depth, time.perf_counter() - t1, t1 - t]))")


def main():
    print(f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}\n")
    print("| system | growth vector | depth | analysis (s) | import (s) |")
    print("|---|---|---|---|---|")
    for s in SYSTEMS:
        out = subprocess.run([sys.executable, "-c", CODE, s], capture_output=True, text=True, check=True)
        g, d, t, ti = json.loads(out.stdout)
        print(f"| {s} | {tuple(g)} | {d} | {t:.2f} | {ti:.2f} |", flush=True)


if __name__ == "__main__":
    main()
