"""Every hostile input and command of ``tests/hostile_cases.py``, one at a time, timed.

The promise is that each ends within 10 s (a fresh process each: start-up included) with the
exit status the cases say; the test suite checks the statuses with two commands at once and a
30 s hang bound, this script measures the times on an idle machine and prints the slowest, the
count over 10 s and a table by command.

Run:  python benchmarks/bench_hostile.py [--slowest 15] [--md benchmarks/results/hostile.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
from hostile_cases import commands, make_generated  # noqa: E402

HOSTILE = HERE.parent / "tests" / "data" / "hostile"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slowest", type=int, default=15)
    ap.add_argument("--md", default=None, help="also write the tables to this Markdown file")
    args = ap.parse_args()
    base = Path(tempfile.mkdtemp())
    work = base / "work"
    shutil.copytree(HOSTILE, work)
    make_generated(work)
    rows = []
    for cid, argv, codes, words, _ in commands(work):
        t0 = time.perf_counter()
        try:
            r = subprocess.run([sys.executable, "-m", "nhplan", *argv], cwd=work, capture_output=True, text=True,
                               timeout=60, stdin=subprocess.DEVNULL)
            rc = r.returncode
        except subprocess.TimeoutExpired:
            rc = None
        rows.append((cid, argv[0], time.perf_counter() - t0, rc, rc in codes))
    shutil.rmtree(base, ignore_errors=True)
    out = [f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}", ""]
    secs = [r[2] for r in rows]
    out.append(f"{len(rows)} commands: {sum(r[4] for r in rows)} ended with the promised status, "
               f"{sum(s > 10 for s in secs)} took over 10 s; slowest {max(secs):.2f} s, "
               f"median {sorted(secs)[len(secs) // 2]:.2f} s")
    out += ["", "| command | runs | median s | max s |", "|---|---|---|---|"]
    by = defaultdict(list)
    for r in rows:
        by[r[1]].append(r[2])
    for k, v in sorted(by.items()):
        v = sorted(v)
        out.append(f"| {k} | {len(v)} | {v[len(v) // 2]:.2f} | {v[-1]:.2f} |")
    out += ["", f"slowest {args.slowest}:", "", "| case | s | exit | as promised |", "|---|---|---|---|"]
    for cid, _, s, rc, ok in sorted(rows, key=lambda r: -r[2])[:args.slowest]:
        out.append(f"| {cid} | {s:.2f} | {rc} | {'yes' if ok else 'NO'} |")
    text = "\n".join(out)
    print(text)
    if args.md:
        Path(args.md).write_text("# Hostile inputs, timed one at a time\n\n`python benchmarks/bench_hostile.py`\n\n"
                                 + text + "\n")


if __name__ == "__main__":
    main()
