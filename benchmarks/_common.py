"""What the benchmarks share: the machine line, a markdown table, a fresh process per run (OMPL
seeds its generator once per process), and a median that skips NaN."""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import platform
import statistics
import time


def machine() -> str:
    """E.g. ``x86_64, 2 cores, Python 3.11.7``."""
    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def print_table(header, rows) -> None:
    """A markdown table: ``header`` the column names, ``rows`` sequences of cells."""
    print("| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(str(c) for c in r) + " |")


def in_fresh_process(target, *args):
    """``target(*args, conn)`` in a new (spawned) process; returns what it sends on ``conn``."""
    ctx = mp.get_context("spawn")
    a, b = ctx.Pipe(duplex=False)
    p = ctx.Process(target=target, args=args + (b,))
    p.start()
    out = a.recv()
    p.join()
    return out


def median(v):
    v = [x for x in v if x == x]
    return statistics.median(v) if v else math.nan


def best_of(fn, reps: int = 5):
    """The fastest and the median of ``reps`` timed calls of ``fn()`` (s)."""
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts), statistics.median(ts)
