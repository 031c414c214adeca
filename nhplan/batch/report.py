"""A results database as tables and figures: per planner x scenario set, solved %, time to the first
certified path (median, 90th percentile), length relative to the best certified path of the same
query, cusps; success rates, the time-to-solution ECDF, length-ratio box plots."""

from __future__ import annotations

import csv
import math
import os
import statistics

import numpy as np


def _pct(v, q):
    v = [x for x in v if x is not None and x == x]
    return float(np.percentile(v, q)) if v else math.nan


def median(v):
    """The median of the values that are numbers (None and NaN skipped); NaN when none are."""
    v = [x for x in v if x is not None and x == x]
    return statistics.median(v) if v else math.nan


def length_ratios(rows) -> list:
    """Each solved row's length over the shortest certified path of its problem (same scenario
    hash, query and vehicle) over all planners and seeds in the database (1.0 = the best)."""
    best = {}
    for r in rows:
        if r["solved"]:
            k = (r["scenario_hash"], r["query"], r["vehicle"])
            best[k] = min(best.get(k, math.inf), r["solution_length"])
    out = []
    for r in rows:
        k = (r["scenario_hash"], r["query"], r["vehicle"])
        ok = r["solved"] and best.get(k, 0) > 0
        out.append(r["solution_length"] / best[k] if ok else math.nan)
    return out


def summarize(rows) -> list[dict]:
    """One dict per (planner, scenario set): runs, solved, solved_pct, first_path_median,
    first_path_p90, length_ratio_median, cusps_median, and the statuses that were not solved."""
    ratios = length_ratios(rows)
    groups = {}
    for r, q in zip(rows, ratios):
        groups.setdefault((r["planner"], os.path.basename(r["scenario"])), []).append((r, q))
    out = []
    for (planner, scen), items in sorted(groups.items()):
        rs = [r for r, _ in items]
        ok = [r for r in rs if r["solved"]]
        fails = {}
        for r in rs:
            if not r["solved"]:
                fails[r["nhplan_status"]] = fails.get(r["nhplan_status"], 0) + 1
        out.append({"planner": planner, "scenarios": scen, "runs": len(rs), "solved": len(ok),
                    "solved_pct": 100.0 * len(ok) / len(rs),
                    "first_path_median": median([r["time_first_path"] for r in ok]),
                    "first_path_p90": _pct([r["time_first_path"] for r in ok], 90),
                    "length_ratio_median": median([q for _, q in items]),
                    "cusps_median": median([r["cusps"] for r in ok]),
                    "not_solved": ", ".join(f"{k} {v}" for k, v in sorted(fails.items()))})
    return out


def markdown(rows) -> str:
    """The summary table in Markdown (paste into a paper or a README)."""
    lines = ["| planner | scenarios | runs | solved | first path median (s) | first path p90 (s) | "
             "length / best | cusps | not solved |", "|---|---|---|---|---|---|---|---|---|"]
    for s in summarize(rows):
        lines.append(f"| {s['planner']} | {s['scenarios']} | {s['runs']} | {s['solved']} ({s['solved_pct']:.0f} %) | "
                     f"{_f(s['first_path_median'], 3)} | {_f(s['first_path_p90'], 3)} | "
                     f"{_f(s['length_ratio_median'], 3)} | {_f(s['cusps_median'], 0)} | {s['not_solved'] or '-'} |")
    return "\n".join(lines)


def _f(v, nd):
    return "-" if v != v else f"{v:.{nd}f}"


def write_csv(rows, path: str) -> str:
    """Every run, one line each (the database's run columns)."""
    from nhplan.batch.db import RUN_NAMES
    names = [c for c in RUN_NAMES if c != "path"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r.get(c) for c in names])
    return path


def figure(rows):
    """Success rate per planner and scenario set, time-to-solution ECDF per planner, length
    ratio box plots; returns the matplotlib Figure."""
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "svg", "pdf", "cairo") and not os.environ.get("DISPLAY"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    summ = summarize(rows)
    planners = sorted({r["planner"] for r in rows})
    scens = sorted({s["scenarios"] for s in summ})
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    ax = axes[0]
    w = 0.8 / max(1, len(planners))
    for i, p in enumerate(planners):
        vals = [next((s["solved_pct"] for s in summ if s["planner"] == p and s["scenarios"] == sc), 0.0) for sc in scens]
        ax.bar(np.arange(len(scens)) + i * w - 0.4 + w / 2, vals, w, label=p)
    ax.set_xticks(np.arange(len(scens)), [s[:18] for s in scens], rotation=30, ha="right", fontsize=8)
    ax.set_ylim(0, 105)
    ax.set_ylabel("solved and certified (%)")
    ax.set_title("success rate")
    ax.legend(fontsize=7)
    ax = axes[1]
    for p in planners:
        rs = [r for r in rows if r["planner"] == p]
        t = np.sort([r["time_first_path"] for r in rs if r["solved"] and r["time_first_path"] is not None])
        if len(t):
            ax.step(np.concatenate([[t[0]], t]), np.concatenate([[0], np.arange(1, len(t) + 1) / len(rs)]),
                    where="post", label=p)
    ax.set_xscale("log")
    ax.set_xlabel("time to the first certified path (s)")
    ax.set_ylabel("share of runs solved")
    ax.set_ylim(0, 1.02)
    ax.set_title("time to solution (ECDF)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax = axes[2]
    ratios = length_ratios(rows)
    data = [[q for r, q in zip(rows, ratios) if r["planner"] == p and q == q] for p in planners]
    keep = [i for i, d in enumerate(data) if d]
    if keep:
        ax.boxplot([data[i] for i in keep], showfliers=True)
        ax.set_xticks(np.arange(1, len(keep) + 1), [planners[i] for i in keep], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("length / best certified of the same query")
    ax.set_title("path length")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def write_html(rows, path: str, title: str = "nhplan batch report") -> str:
    """A self-contained HTML page: the table and the figure (inline SVG)."""
    import html
    import io
    fig = figure(rows)
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    import matplotlib.pyplot as plt
    plt.close(fig)
    svg = buf.getvalue()
    svg = svg[svg.index("<svg"):]
    summ = summarize(rows)
    head = ["planner", "scenarios", "runs", "solved", "first path median (s)", "first path p90 (s)",
            "length / best", "cusps", "not solved"]
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in (
            s["planner"], s["scenarios"], s["runs"], f"{s['solved']} ({s['solved_pct']:.0f} %)",
            _f(s["first_path_median"], 3), _f(s["first_path_p90"], 3), _f(s["length_ratio_median"], 3),
            _f(s["cusps_median"], 0), s["not_solved"] or "-")) + "</tr>" for s in summ)
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}</style></head><body>"
            f"<h1>{html.escape(title)}</h1><p>{len(rows)} runs.</p><table><tr>"
            + "".join(f"<th>{h}</th>" for h in head) + f"</tr>{body}</table>{svg}</body></html>")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(page)
    return path
