"""``nhplan steer``: one local path between two poses."""

from __future__ import annotations

import math

import click
import numpy as np

from nhplan.errors import NhplanError as NhplanErrorT

from nhplan.cli.options import (Number, check_outputs, dump_json, echo, figure_options, fmt_pose, parse_state,
                                verbosity_options)


@click.command()
@verbosity_options
@click.option("--model", "model", type=click.Choice(["reeds-shepp", "dubins"]), default="reeds-shepp",
              show_default=True, help="Steering method. Dubins is forward only and NOT locally "
                                      "controllable (no small-time local controllability: sideways steps "
                                      "need loops).")
@click.option("--radius", type=Number(0.01, 1e4), default=None,
              help="Turning radius in metres (0.01 to 1e4). Default: the vehicle's minimum turning radius.")
@click.option("--system", "system_name", default=None, metavar="NAME",
              help="Steer a system with sinusoids instead: car-steer, car-steer:front, trailers:N, "
                   "trailers-steer:N, chained:n, chained-canonical:m,k, hopper, rolling-sphere, brockett:m. STATEs then follow the system's state "
                   "names (angles in degrees).")
@click.option("--method", type=click.Choice(["sinusoid", "sinusoid-onestep", "reeds-shepp", "dubins"]),
              default=None, help="With --system: sinusoid (the thesis' stage-by-stage algorithm, default) or "
                                 "sinusoid-onestep (one linear solve; locally controllable).")
@click.option("--from", "from_", required=True, metavar="STATE", help="Start (x,y,yaw; angles in degrees).")
@click.option("--to", "to", required=True, metavar="STATE", help="Goal (x,y,yaw; angles in degrees).")
@click.option("--vehicle", default="car", show_default=True, metavar="NAME|FILE",
              help="Vehicle whose footprint is drawn (and whose radius is the default).")
@click.option("--step", type=Number(1e-4, 100), default=0.05, show_default=True,
              help="Sample spacing (m) for --json (1e-4 to 100).")
@click.option("--time", "time_limit", type=Number(0, 3600, lo_open=True), default=8.0, show_default=True,
              help="Time budget in seconds; a steering not done by then ends with the status 'timeout'.")
@click.option("--json", "json_out", metavar="FILE|-", default=None,
              help="Write the path (nhplan-path/1) to FILE, or '-' for stdout.")
@figure_options
@click.pass_context
def steer(ctx, model, system_name, method, radius, from_, to, vehicle, step, time_limit, json_out, png, svg):
    """Steer between two states: Reeds-Shepp/Dubins curves, or sinusoids (--system).

    Curves: prints the word (L/S/R with + forward, - reverse), the signed segment
    lengths and the total length, and draws the curve with the car's footprint along it.

    Every result is checked before it is called solved: the end reached (curves:
    closed-form end to 1e-6 m; sinusoids: the true system integrated, to 1e-6, the
    rolling sphere to 1e-8), the length finite, the samples as promised. Exit
    status 0 solved, 1 not reached (status in the JSON), 2 bad input, 3 internal error.

    Sinusoids (thesis chapter 6): --system car-steer, car-steer:front, trailers:N,
    trailers-steer:N or chained:n is steered through its chained form (sinusoid: the thesis' stage-by-stage
    algorithm; sinusoid-onestep: one linear solve, the amplitude shrinking with the
    distance); hopper, rolling-sphere (designed on its approximate system, then
    corrected) and brockett:m have their own algorithms. Prints each stage's amplitudes
    and frequencies, the duration and the final error; the figure shows the path,
    states and inputs against time and the inputs' phase portrait.

    \b
    Examples:
      nhplan steer --from 0,0,0 --to 0,2,0 --radius 4          # a sideways step: cusps
      nhplan steer --model dubins --from 0,0,0 --to 10,5,90 --png dubins.png
      nhplan steer --from 0,0,0 --to -6,1,30 --json - | jq .metrics
      nhplan steer --system car-steer --from 0,0,0,0 --to 0,2,0,0 --png park.png
      nhplan steer --system chained:5 --method sinusoid-onestep --from 0,0,0,0,0 --to 1,0,0,0,1
    """
    try:
        return _steer(ctx, model, system_name, method, radius, from_, to, vehicle, step, time_limit, json_out,
                      png, svg)
    except (NhplanErrorT, click.exceptions.Exit, click.ClickException):
        raise
    except Exception as e:  # noqa: BLE001 - a bug: the JSON still says so, then exit 3
        if json_out:
            from nhplan.cli import internal_error_line
            dump_json({"format": "nhplan-path/1", "status": "error", "message": internal_error_line(e)}, json_out)
        raise


def _steer(ctx, model, system_name, method, radius, from_, to, vehicle, step, time_limit, json_out, png, svg):
    from nhplan.errors import NhplanError
    from nhplan.steering import make_steering
    from nhplan.vehicles import load_vehicle

    check_outputs({"--json": json_out, "--png": png, "--svg": svg}, {"--png": (".png", ".svg"), "--svg": (".png", ".svg")})
    if system_name is not None and method not in ("reeds-shepp", "dubins"):
        return _steer_system(ctx, system_name, method or "sinusoid", from_, to, json_out, png, svg, time_limit)
    if method in ("reeds-shepp", "dubins"):
        model = method

    veh = load_vehicle(vehicle)
    r = veh.min_turning_radius if radius is None else radius
    q0 = _pose(from_, "--from")
    q1 = _pose(to, "--to")
    st = make_steering(model, r)
    p = st.path(q0, q1)
    if not math.isfinite(p.length) or p.length / step > MAX_SAMPLES:
        raise NhplanError(f"the path is {p.length:.3g} m long: {p.length / step:.2g} samples at --step "
                          f"{step:g}; at most {MAX_SAMPLES:.0e} (raise --step or bring the poses closer)",
                          entry="--step")
    S, gear, s = p.sample(step)
    problem = check_curve(p, q0, q1, S, s, step)
    status = "solved" if problem is None else "failed"
    if json_out:
        from nhplan.export import path_json
        dump_json(path_json(samples=S, direction=gear, s=s, segments=[p.segments()], state_names=["x", "y", "yaw"],
                            status=status, extra={"model": model, "radius": r, "message": problem or "",
                                                  "locally_controllable": st.locally_controllable}), json_out)
    if json_out != "-":
        echo(ctx, f"{model}, radius {r:g} m: {fmt_pose(q0)} -> {fmt_pose(q1)}")
        echo(ctx, f"word     {p.word}")
        echo(ctx, "segments " + "  ".join(f"{k}{l:+.3f}" for k, l in zip(p.kinds, p.lengths)) + "  (m; - = reverse)")
        echo(ctx, f"length   {p.length:.4f} m, {p.cusps} cusp{'s' if p.cusps != 1 else ''}")
        if not st.locally_controllable:
            echo(ctx, "note     Dubins steering is not locally controllable: the planner's subdivision "
                      "loses its completeness guarantee with it.")
    for path in (png, svg):
        if path:
            from nhplan.plotting import plot_local_path, save_figure
            save_figure(plot_local_path(p, veh).figure, path)
            if json_out != "-":
                echo(ctx, f"wrote    {path}")
    if problem is not None:
        click.echo(f"Error: the steered path failed its check: {problem}", err=True)
        ctx.exit(1)


#: the most samples a steered path may have
MAX_SAMPLES = 2_000_000
#: coordinates (m) a pose may have
MAX_COORDINATE = 1.0e7
#: how close (max over the state) a sinusoidal steering must end to its goal to be called solved
from nhplan.steering.chained import TOL as SYSTEM_TOL  # noqa: E402


def _pose(text, entry):
    from nhplan.errors import NhplanError
    q = parse_state(text, entry, 3)
    if max(abs(q[0]), abs(q[1])) > MAX_COORDINATE:
        raise NhplanError(f"coordinates within +-{MAX_COORDINATE:.0e} m (a map's local frame), got "
                          f"{max(abs(q[0]), abs(q[1])):.3g}", entry=entry)
    from nhplan.vehicles import Vehicle
    return Vehicle.preset("car").input_state(q)        # headings of any size wrapped


def check_curve(p, q0, q1, S, s, step) -> str | None:
    """Why a steered curve is not a solution (None when it is): its closed-form end must be the
    goal, its length finite and its samples finite, ``step`` apart, from q0 to q1."""
    import numpy as np
    from nhplan.geometry import wrap_angle
    if not math.isfinite(p.length) or not np.all(np.isfinite(S)):
        return f"the length or the samples are not finite (length {p.length!r})"
    e = p.end()
    scale = 1.0 + max(abs(q0[0]), abs(q0[1]), abs(q1[0]), abs(q1[1]))
    pos, ang = math.hypot(e[0] - q1[0], e[1] - q1[1]), abs(float(wrap_angle(e[2] - q1[2])))
    if pos > 1e-6 * scale or ang > 1e-6:
        return f"the curve ends {pos:.3g} m and {math.degrees(ang):.3g} deg from the goal"
    if len(S) < 1 or np.max(np.abs(S[0, :2] - q0[:2])) > 1e-9 * scale:
        return "the samples do not start at the start"
    gaps = np.hypot(*np.diff(S[:, :2], axis=0).T) if len(S) > 1 else np.zeros(0)
    if gaps.size and gaps.max() > step * (1 + 1e-6) + 1e-9 * scale:
        return f"samples {gaps.max():.3g} m apart (more than --step {step:g})"
    return None


def _steer_system(ctx, system_name, method, from_, to, json_out, png, svg, time_limit):
    """Sinusoidal steering of a chained-form system or one of the thesis' examples, within
    ``time_limit`` and checked on the true system before it is called solved."""
    import time

    from nhplan.analysis.systems import get_system
    from nhplan.budget import BudgetExceeded, time_budget
    sysm = get_system(system_name)
    names, ang = sysm.state_names, sysm.angle_states
    q0 = parse_state(from_, "--from", sysm.n, ang)
    q1 = parse_state(to, "--to", sysm.n, ang)
    example = system_name.partition(":")[0] in ("hopper", "rolling-sphere", "brockett", "chained-canonical")
    tol = 1e-8 if system_name == "rolling-sphere" else SYSTEM_TOL
    if system_name == "rolling-sphere":
        from nhplan.steering.examples import warm_up
        warm_up()                                 # its kernels' compile is not the steering's time
    t0 = time.perf_counter()
    try:
        with time_budget(time_limit + 1.0):      # a backstop: the rolling sphere stops on its own deadline
            if example:
                doc, p, describe = _example(system_name, sysm, q0, q1, t0 + time_limit)
            else:
                doc, p, describe = _chained(system_name, sysm, method, q0, q1)
            err = doc["goal_error"]
    except BudgetExceeded:
        msg = f"not done within --time {time_limit:g} s"
        if json_out:
            from nhplan.export import path_json
            dump_json(path_json([], [], [], [], names, status="timeout", extra={"system": sysm.name,
                                                                                "message": msg}), json_out)
        click.echo(f"Error: {sysm.name}: timeout: {msg}", err=True)
        ctx.exit(1)
    ok = math.isfinite(err) and err <= tol and bool(np.all(np.isfinite(doc["samples"])))
    status = "solved" if ok else "not-converged"
    message = "" if ok else f"not converged: final error {err:.3g} > tolerance {tol:g}"
    if not ok and getattr(p, "notes", None) and "not converged" in p.notes[-1]:
        message = p.notes[-1]
    if json_out:
        doc["status"] = status
        doc["message"] = message
        dump_json(doc, json_out)
    if json_out != "-":
        echo(ctx, f"{sysm.name}, {method}: {fmt_pose(q0, ang)} -> {fmt_pose(q1, ang)}")
        for line in describe:
            echo(ctx, line)
        echo(ctx, f"duration {p.duration:.4g}, final error {err:.2e} (max over the state; tolerance {tol:g})")
    for path in (png, svg):
        if path:
            from nhplan.plotting import plot_open_loop, plot_sinusoid, save_figure
            if example:
                fig = plot_open_loop(p, names, sysm.input_names, ang,
                                     f"{sysm.name}: duration {p.duration:.3g}, goal error {err:.1e}")
            else:
                veh = None
                if getattr(p, "_planar", False):
                    from nhplan.vehicles import Vehicle
                    veh = Vehicle.preset("car")
                fig = plot_sinusoid(p, names, sysm.input_names, ang, veh)
            save_figure(fig, path)
            if json_out != "-":
                echo(ctx, f"wrote    {path}")
    if not ok:
        click.echo(f"Error: {sysm.name}: {message}", err=True)
        ctx.exit(1)


def _chained(system_name, sysm, method, q0, q1):
    """Chained-form steering: the JSON document, the path, and the lines that describe its stages."""
    from nhplan.steering.chained import SinusoidSteering, chain_for
    chain = chain_for(system_name)
    st = SinusoidSteering(chain, "onestep" if method == "sinusoid-onestep" else "sinusoid")
    p = st.path(q0, q1)
    p._planar = chain.planar
    doc = p.to_json(sysm, method)
    doc["locally_controllable"] = st.locally_controllable
    describe = [f"stage {i + 1}  {stg.describe()}" for i, stg in enumerate(p.chained.stages)]
    return doc, p, describe


def _example(system_name, sysm, q0, q1, deadline):
    """The thesis' free-space examples: hopper, rolling sphere (with correction), Brockett's
    system, chained canonical systems."""
    from nhplan.steering.examples import steer_example
    p = steer_example(system_name, q0, q1, deadline=deadline)
    doc = p.to_json(per_stage=max(4, min(200, 20000 // max(1, len(p.stages)))))
    describe = [f"stage {i + 1}  {st.describe(sysm.input_names)}" for i, st in enumerate(p.stages)]
    if len(describe) > 12:
        describe = describe[:8] + [f"... ({len(describe) - 10} more stages)"] + describe[-2:]
    describe += [f"note     {n}" for n in p.notes]
    return doc, p, describe
