"""``nhplan track``: drive a planned path in simulation, open loop and with feedback."""

from __future__ import annotations

import json
import math

import click

from nhplan.cli.options import (Number, check_outputs, dump_json, echo, figure_options, parse_numbers,
                                vehicle_option, verbosity_options)
from nhplan.control.controllers import CONTROLLERS


@click.command()
@verbosity_options
@click.option("--plan", "plan_file", metavar="FILE.json", type=click.Path(dir_okay=False), default=None,
              help="A path written by `nhplan plan --json` (its map is read from the map_file it names, "
                   "or give --map).")
@click.option("--map", "map_file", metavar="FILE", type=click.Path(dir_okay=False), default=None,
              help="The map: with --query or --start/--goal, a path is planned for tracking first.")
@click.option("--query", metavar="NAME", default=None, help="A query of the map (default: its first).")
@click.option("--start", metavar="X,Y,YAW", default=None, help="Start pose instead of a query (degrees).")
@click.option("--goal", metavar="X,Y,YAW", default=None, help="Goal pose instead of a query.")
@vehicle_option
@click.option("--controller", "controllers", multiple=True, type=click.Choice(CONTROLLERS), metavar="NAME",
              help=f"{', '.join(CONTROLLERS)} (repeatable; the first decides the exit status). Default: lqr, "
                   "then every other one that applies (pure pursuit and Stanley steer a single car).")
@click.option("--speed", type=Number(0.01, 50, lo_open=True), default=1.0, show_default=True,
              help="Nominal speed along every segment (m/s).")
@click.option("--period", type=Number(0.001, 1.0), default=0.02, show_default=True,
              help="Control period (s).")
@click.option("--initial-error", metavar="DX,DY,DYAW", default=None,
              help="Initial pose error in the vehicle's frame (m ahead, m left, degrees).")
@click.option("--initial-steer", type=Number(-45, 45), default=0.0, show_default=True,
              help="Initial steering-angle error (degrees; the thesis' Fig. 7.1 uses about 3).")
@click.option("--steer-bias", type=Number(-20, 20), default=0.0, show_default=True,
              help="Misaligned steering: wheel angle minus commanded angle (degrees).")
@click.option("--noise", metavar="POS,YAW", default=None,
              help="Measurement noise standard deviations (m, degrees) on x, y and every yaw.")
@click.option("--slip", metavar="SPEED,LATERAL", default=None,
              help="Wheel-slip standard deviations: relative speed error, sideways speed per unit speed.")
@click.option("--max-steer-rate", type=Number(0.1, 10000, lo_open=True), default=None,
              help="Steering servo rate limit (degrees/s). Default: none.")
@click.option("--max-speed", type=Number(0.01, 100, lo_open=True), default=None,
              help="Speed limit (m/s). Default: none.")
@click.option("--trials", type=Number(1, 100000, integer=True), default=1, show_default=True,
              help="Monte-Carlo trials (each controller on the same draws); with --sigma and --bias-range "
                   "each trial draws its own initial error and bias.")
@click.option("--sigma", metavar="POS,YAW", default=None,
              help="Random initial error per trial: standard deviations (m for each of x, y; degrees).")
@click.option("--bias-range", type=Number(0, 20), default=0.0, show_default=True,
              help="Random steering bias per trial, uniform in +-DEG.")
@click.option("--tolerance", metavar="POS,YAW", default="0.1,2", show_default=True,
              help="Final errors (m, degrees) within which a run has reached the goal.")
@click.option("--steer-reserve", type=Number(0, 30), default=5.0, show_default=True,
              help="Planning for tracking: the wheel angle (degrees) the plan leaves to the feedback.")
@click.option("--clearance", type=Number(0, 5), default=None,
              help="Planning for tracking: room (m) kept around the footprint. Default: 0.1, or 80%% of the "
                   "start's and goal's clearance when smaller.")
@click.option("--time", "time_limit", type=Number(0, 86400, lo_open=True), default=10.0, show_default=True,
              help="Planning time budget (s); a plan for tracking is harder than a plain one (a wider "
                   "turn, a bigger footprint).")
@click.option("--seed", type=Number(0, 2 ** 31 - 1, integer=True), default=0, show_default=True,
              help="Seeds the plan, the draws and the noise: the same seed gives the same runs.")
@click.option("--json", "json_out", metavar="FILE|-", default=None,
              help="Write the runs (or the Monte-Carlo summary) as JSON to FILE or '-' for stdout.")
@click.option("--animate", "animate", metavar="FILE", default=None,
              help="Write an animation of the runs (.gif, or .mp4 with ffmpeg); single runs only.")
@figure_options
@click.pass_context
def track(ctx, plan_file, map_file, query, start, goal, vehicle, controllers, speed, period, initial_error,
          initial_steer, steer_bias, noise, slip, max_steer_rate, max_speed, trials, sigma, bias_range, tolerance,
          steer_reserve, clearance, time_limit, seed, json_out, animate, png, svg):
    """Drive a planned path in simulation: open loop and with feedback.

    A plan is open loop: the inputs that take the exact model from start to
    goal. A small error at the start (the thesis' Fig. 7.1: about 3 degrees of
    steering) and it ends far from the goal. Feedback about the reference
    fixes that (Fig. 7.2): moving, the linearisation along the path is
    controllable, so each segment between cusps is tracked on its own and the
    vehicle stops at its end before the next.

    \b
    Controllers:
      open-loop     the plan's own inputs (steering rates for car-steer and
                    trailers, so an initial steering error stays)
      lqr           time-varying LQR on the linearisation along each segment
                    (Riccati backwards over it), with an extended Kalman filter
                    for the pose and the steering bias; forwards and reversing,
                    car, car-steer and trailers; where carrying the start's
                    error along the plan would hit something, it first drives
                    the steering method's local path back to the plan's start
      pure-pursuit  regulated pure pursuit, as Nav2's (one car)
      stanley       the Stanley controller, as PythonRobotics' (one car)

    The simulated vehicle has the true kinematics and a steering servo; the
    executed motion is checked with the exact collision check and every hitch
    angle against its limit (jack-knife). With --map a path is planned for
    tracking first: turning radius of max steer minus --steer-reserve (the
    feedback needs steering authority), footprint grown by --clearance.

    Exit status: 0 the first controller (default lqr) reached the goal (in
    every trial), 1 it did not or there was no path, 2 bad input.

    \b
    Examples:
      nhplan track --map maps/parking-car-steer.yaml --initial-steer 3 --png fig71.png
      nhplan track --map maps/parking.yaml --query park --steer-bias 2 --noise 0.02,0.5
      nhplan track --map maps/loading-dock.yaml --trials 100 --sigma 0.1,2 \\
          --bias-range 3 --noise 0.02,0.5 --png dock-mc.png
      nhplan plan --map maps/parking.yaml --query park --json park.json
      nhplan track --plan park.json --controller lqr --controller stanley --json -
    """
    from nhplan.collision import CollisionChecker
    from nhplan.control import Disturbances, monte_carlo, track as run_track
    from nhplan.control.controllers import make_controller
    from nhplan.errors import NhplanError

    check_outputs({"--json": json_out, "--png": png, "--svg": svg, "--animate": animate},
                  {"--png": (".png", ".svg"), "--svg": (".png", ".svg"), "--animate": (".gif", ".mp4")})
    if animate is not None:
        if trials > 1:
            raise NhplanError("animations show single runs; drop --trials or --animate", entry="--animate")
        from nhplan.animation import check_target
        check_target(animate)
    tol = parse_numbers(tolerance, 2, "--tolerance", lo=0)
    dist = Disturbances(
        initial_error=_error(initial_error), initial_sigma=_pair_deg(sigma, "--sigma"),
        initial_steer=math.radians(initial_steer), steer_bias=math.radians(steer_bias),
        steer_bias_range=math.radians(bias_range),
        max_steer_rate=math.radians(max_steer_rate) if max_steer_rate is not None else math.inf,
        max_speed=max_speed if max_speed is not None else math.inf,
        speed_slip=_pair(slip, "--slip")[0], lateral_slip=_pair(slip, "--slip")[1],
        noise=_pair_deg(noise, "--noise"), period=period)
    spec, veh, ref, planned = _reference(ctx, plan_file, map_file, query, start, goal, vehicle, steer_reserve,
                                         clearance, time_limit, seed)
    names = list(controllers) or [c for c in ("lqr", "open-loop", "pure-pursuit", "stanley")
                                  if not (veh.trailers and c in ("pure-pursuit", "stanley"))]
    for c in names:
        make_controller(c, veh)           # refuses a controller that does not apply, before any work
    checker = CollisionChecker(spec.world, veh) if spec is not None else None
    to_stdout = json_out == "-"
    say = (lambda text: click.echo(text, err=True) if not ctx.obj.get("quiet") else None) if to_stdout \
        else (lambda text: echo(ctx, text))
    options = dict(checker=checker, disturbances=dist, speed=speed, tolerance=(tol[0], math.radians(tol[1])))
    if planned is not None:
        say(planned.summary())
    elif ref.max_steer > veh.max_steer - math.radians(1.0):
        say(f"note: the plan steers at the limit ({math.degrees(ref.max_steer):.1f} of "
            f"{math.degrees(veh.max_steer):.1f} deg): a feedback has no steering left there (a misaligned steering "
            f"cannot be corrected); `nhplan track --map` plans with a reserve (--steer-reserve)")
    say(f"reference: {ref.length:.2f} m, {ref.cusps} cusp{'s' if ref.cusps != 1 else ''}, "
        f"{len(ref.segments)} segment{'s' if len(ref.segments) != 1 else ''}; speed {speed:g} m/s, "
        f"control period {period:g} s")
    if trials == 1:
        runs = [run_track(ref, c, seed=int(seed), **options) for c in names]
        for r in runs:
            say("  " + r.summary())
        doc = {"format": "nhplan-track/1", "runs": [r.to_json() for r in runs]}
        ok = runs[0].reached
        figure = (lambda: _plt_tracking(runs)) if (png or svg) else None
    else:
        bar = None if ctx.obj.get("quiet") else click.progressbar(length=trials, label="trials", file=click.get_text_stream("stderr"))
        if bar is not None:
            bar.__enter__()
        try:
            mc = monte_carlo(ref, names, trials=int(trials), seed=int(seed),
                             progress=(lambda i, n: bar.update(1)) if bar is not None else None, **options)
        finally:
            if bar is not None:
                bar.__exit__(None, None, None)
        summary = mc.summary()
        say(mc.table())
        doc = {"format": "nhplan-track-mc/1", "trials": int(trials), "seed": int(seed),
               "disturbances": dist.to_json(), "summary": summary,
               "runs": {c: [_trial(i, x) for i, x in enumerate(rs)] for c, rs in mc.runs.items()}}
        ok = summary[names[0]]["success_rate"] == 1.0
        figure = (lambda: _plt_mc(mc)) if (png or svg) else None
    if json_out:
        dump_json(doc, json_out)
    for f in (png, svg):
        if f:
            from nhplan.plotting import save_figure
            say(f"  wrote {save_figure(figure(), f)}")
    if animate:
        from nhplan.animation import animate_tracking
        say(f"  wrote {animate_tracking(runs, animate)}")
    ctx.exit(0 if ok else 1)


def _trial(i, x):
    """One Monte-Carlo trial in the JSON: its draw and its outcome (to find the failing ones)."""
    d = x.disturbances
    return {"trial": i, "status": x.status, "event": x.event, "position_error": x.position_error,
            "heading_error_deg": math.degrees(x.heading_error), "max_cross_track": x.max_cross_track,
            "initial_error": [d.initial_error[0], d.initial_error[1], math.degrees(d.initial_error[2])],
            "steer_bias_deg": math.degrees(d.steer_bias)}


def _plt_tracking(runs):
    from nhplan.plotting import plot_tracking
    return plot_tracking(runs)


def _plt_mc(mc):
    from nhplan.plotting import plot_monte_carlo
    return plot_monte_carlo(mc)


def _reference(ctx, plan_file, map_file, query, start, goal, vehicle, steer_reserve, clearance, time_limit, seed):
    """(map spec or None, vehicle, Reference, the PlanResult when one was planned here)."""
    from nhplan.control.reference import Reference, plan_for_tracking
    from nhplan.errors import NhplanError
    from nhplan.vehicles import load_vehicle
    from nhplan.world import load_map
    if plan_file is None and map_file is None:
        raise NhplanError("give --plan FILE.json, or --map FILE (with --query or --start/--goal)", entry="--plan")
    if plan_file is not None:
        if query or start or goal:
            raise NhplanError("--plan already has its start and goal; drop --query/--start/--goal", entry="--plan")
        doc = _read_plan(plan_file)
        mf = map_file or doc.get("map_file")
        if not isinstance(mf, str) or not mf:
            raise NhplanError("the plan names no map_file; give --map", file=plan_file, entry="map_file")
        spec = load_map(mf)
        name = vehicle or doc.get("vehicle")
        try:
            veh = load_vehicle(name) if name is not None else spec.default_vehicle()
        except NhplanError as e:
            raise NhplanError(f"the plan's vehicle {name!r} is not a preset: give --vehicle ({e.message})",
                              file=plan_file, entry="vehicle") from None
        return spec, veh, Reference.from_json(doc, veh, spec.offset, file=plan_file), None
    from nhplan.cli.plan import _queries
    spec = load_map(map_file)
    veh = load_vehicle(vehicle) if vehicle is not None else spec.default_vehicle()
    todo, ends = _queries(spec, veh, map_file, (query,) if query else (), start, goal)
    q, (s0, g0) = todo[0], ends[0]
    r = plan_for_tracking(spec.world, veh, s0, g0, steer_reserve=math.radians(steer_reserve), clearance=clearance,
                          time_limit=time_limit, seed=int(seed), query=q.name)
    if not r.solved:
        click.echo(r.summary(), err=True)
        click.echo(f"not solved: no path to track ({r.status})", err=True)
        ctx.exit(1)
    return spec, veh, Reference.from_plan(r), r


def _read_plan(path):
    """A path JSON file (size-limited, regular files only, no NaN/Infinity), one plan."""
    from nhplan.errors import NhplanError
    from nhplan.spec import read_text
    text = read_text(path)

    def refuse(constant):
        raise ValueError(f"{constant} is not a number")
    try:
        doc = json.loads(text, parse_constant=refuse)
    except RecursionError:
        raise NhplanError("not valid JSON: nested too deeply", file=path) from None
    except ValueError as e:
        raise NhplanError(f"not valid JSON: {' '.join(str(e).split())[:200]}", file=path) from None
    if isinstance(doc, list):
        raise NhplanError("holds several plans (nhplan plan with several queries); write one with --query",
                          file=path)
    return doc


def _error(text):
    if text is None:
        return (0.0, 0.0, 0.0)
    dx, dy, dyaw = parse_numbers(text, 3, "--initial-error")
    return (dx, dy, math.radians(dyaw))


def _pair(text, name):
    return (0.0, 0.0) if text is None else tuple(parse_numbers(text, 2, name, lo=0))


def _pair_deg(text, name):
    a, b = _pair(text, name)
    return (a, math.radians(b))
