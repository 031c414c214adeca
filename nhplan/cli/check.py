"""``nhplan check``: validate a map, a vehicle and every query; draw them."""

from __future__ import annotations

import math

import click
import numpy as np

from nhplan.cli.options import check_outputs, verbosity_options, dump_json, echo, figure_options, fmt_pose, vehicle_option


@click.command()
@verbosity_options
@click.argument("map_file", metavar="MAP", type=click.Path(dir_okay=False))
@vehicle_option
@figure_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
@click.pass_context
def check(ctx, map_file, vehicle, png, svg, as_json):
    """Validate MAP, the vehicle and every query, and draw them.

    MAP is a nhplan map (YAML, `nhplan: 1`), a ROS map_server YAML, a MovingAI
    `.map` or a TPCAP `.csv`. Every query's start and goal must lie inside the
    bounds and be collision-free for the vehicle's real footprint (exact check);
    their clearances are printed. Exit status 2 names the first problem.

    \b
    Examples:
      nhplan check maps/parking.yaml --png parking.png
      nhplan check maps/warehouse.yaml --vehicle tpcap --json
    """
    from nhplan.world import load_map
    from nhplan.vehicles import load_vehicle
    from nhplan.validate import check_map

    check_outputs({"--png": png, "--svg": svg}, {"--png": (".png", ".svg"), "--svg": (".png", ".svg")})
    spec = load_map(map_file)
    veh = load_vehicle(vehicle) if vehicle is not None else spec.default_vehicle()
    report = check_map(spec, veh)
    w = spec.world
    ang = veh.angle_states
    x0, y0, x1, y1 = spec.to_file(np.reshape(w.bounds, (2, 2))).ravel()   # in the file's frame
    if as_json:
        dump_json({
            "map": map_file, "name": w.name, "bounds": [x0, y0, x1, y1],
            "obstacles": {"polygons": len(w.polygons), "circles": len(w.circles),
                          "grid": None if w.grid is None else list(w.grid.occupied.shape)},
            "vehicle": {"name": veh.name, "model": veh.model, "state_names": list(veh.state_names),
                        "min_turning_radius": veh.min_turning_radius},
            "queries": [{"name": q.name,
                         "start": _deg(spec.to_file(q.start), ang), "goal": _deg(spec.to_file(q.goal), ang),
                         "start_clearance": _num(q.start_clearance), "goal_clearance": _num(q.goal_clearance),
                         "ok": q.ok, "problems": q.problems} for q in report.queries],
            "angle_unit": "deg",
            "ok": report.ok, "problems": [e.line() for e in report.problems],
        }, "-")
    else:
        echo(ctx, f"map      {map_file} ({w.name})")
        echo(ctx, f"bounds   [{x0:.12g}, {y0:.12g}, {x1:.12g}, {y1:.12g}]  ({x1 - x0:.6g} x {y1 - y0:.6g} m)")
        kinds = f"{_n(len(w.polygons), 'polygon')}, {_n(len(w.circles), 'circle')}"
        if w.grid is not None:
            kinds = f"grid {w.grid.occupied.shape[1]} x {w.grid.occupied.shape[0]} cells at {w.grid.resolution:g} m"
        echo(ctx, f"obstacles {w.n_obstacles} ({kinds})")
        echo(ctx, f"vehicle  {veh.describe()}")
        echo(ctx, f"queries  {len(spec.queries)}")
        for q in report.queries:
            status = "ok" if q.ok else "INVALID: " + "; ".join(q.problems)
            echo(ctx, f"  {q.name:<14} start {fmt_pose(spec.to_file(q.start), ang)} clearance "
                      f"{_cl(q.start_clearance)}   goal {fmt_pose(spec.to_file(q.goal), ang)} clearance "
                      f"{_cl(q.goal_clearance)}   {status}")
        if any(spec.offset):
            echo(ctx, f"frame    planned in a local frame: world = file - ({spec.offset[0]:.0f}, {spec.offset[1]:.0f})")
    for path in (png, svg):
        if path:
            from nhplan.plotting import plot_check, save_figure
            save_figure(plot_check(spec, veh, report).figure, path)
            echo(ctx, f"wrote    {path}") if not as_json else None
    if not report.ok:
        more = len(report.problems) - 1
        click.echo(f"Error: {report.problems[0].line()}"
                   + (f" (and {more} more problem{'s' if more > 1 else ''}: see the queries listed above"
                      + (" or the JSON)" if as_json else ")") if more else ""), err=True)
        ctx.exit(2)


def _n(k, word):
    return f"{k} {word}{'' if k == 1 else 's'}"


def _deg(s, idx):
    s = np.asarray(s, dtype=float).copy()
    for i in idx:
        s[i] = math.degrees(s[i])
    return s.tolist()


def _num(v):
    return None if v is None or not math.isfinite(v) else round(float(v), 6)


def _cl(v):
    return "  n/a " if not math.isfinite(v) else f"{v:.2f} m"
