"""``nhplan steer``: one local path between two poses."""

from __future__ import annotations

import math

import click

from nhplan.cli.options import verbosity_options, dump_json, echo, figure_options, fmt_pose, parse_state


@click.command()
@verbosity_options
@click.option("--model", "model", type=click.Choice(["reeds-shepp", "dubins"]), default="reeds-shepp",
              show_default=True, help="Steering method. Dubins is forward only and NOT locally "
                                      "controllable (no small-time local controllability: sideways steps "
                                      "need loops).")
@click.option("--radius", type=float, default=None,
              help="Turning radius in metres. Default: the vehicle's minimum turning radius.")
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
@click.option("--step", type=float, default=0.05, show_default=True, help="Sample spacing (m) for --json.")
@click.option("--json", "json_out", metavar="FILE|-", default=None,
              help="Write the path (nhplan-path/1) to FILE, or '-' for stdout.")
@figure_options
@click.pass_context
def steer(ctx, model, system_name, method, radius, from_, to, vehicle, step, json_out, png, svg):
    """Steer between two states: Reeds-Shepp/Dubins curves, or sinusoids (--system).

    Curves: prints the word (L/S/R with + forward, - reverse), the signed segment
    lengths and the total length, and draws the curve with the car's footprint along it.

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
    from nhplan.errors import NhplanError
    from nhplan.steering import make_steering
    from nhplan.vehicles import load_vehicle

    if system_name is not None and method not in ("reeds-shepp", "dubins"):
        return _steer_system(ctx, system_name, method or "sinusoid", from_, to, json_out, png, svg)
    if method in ("reeds-shepp", "dubins"):
        model = method

    veh = load_vehicle(vehicle)
    r = veh.min_turning_radius if radius is None else radius
    if not (r > 0 and math.isfinite(r)):
        raise NhplanError(f"must be a positive number, got {radius!r}", entry="--radius")
    if not step > 0:
        raise NhplanError(f"must be positive, got {step!r}", entry="--step")
    q0 = parse_state(from_, "--from", 3)
    q1 = parse_state(to, "--to", 3)
    st = make_steering(model, r)
    p = st.path(q0, q1)
    S, gear, s = p.sample(step)
    if json_out:
        from nhplan.export import path_json
        dump_json(path_json(samples=S, direction=gear, s=s, segments=[p.segments()], state_names=["x", "y", "yaw"],
                            status="solved", extra={"model": model, "radius": r,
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


def _steer_system(ctx, system_name, method, from_, to, json_out, png, svg):
    """Sinusoidal steering of a chained-form system (thesis chapter 6)."""
    import numpy as np
    from nhplan.analysis.systems import get_system
    from nhplan.steering.chained import SinusoidSteering, chain_for
    if system_name.partition(":")[0] in ("hopper", "rolling-sphere", "brockett", "chained-canonical"):
        return _steer_example(ctx, system_name, from_, to, json_out, png, svg)
    chain = chain_for(system_name)
    sysm = get_system(system_name)
    names, ang = sysm.state_names, sysm.angle_states
    q0 = parse_state(from_, "--from", sysm.n, ang)
    q1 = parse_state(to, "--to", sysm.n, ang)
    st = SinusoidSteering(chain, "onestep" if method == "sinusoid-onestep" else "sinusoid")
    p = st.path(q0, q1)
    t, Q, u, z = p.sample()
    if json_out:
        from nhplan.export import path_json
        if getattr(chain, "planar", False):
            ds = np.hypot(*np.diff(Q[:, :2], axis=0).T)
        else:
            ds = np.linalg.norm(np.diff(Q, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(ds)])
        gear = np.where(u[:, 0] >= 0, 1, -1)
        segs = [{"steer": method, "T": stg.T, "omega": stg.omega, "a0": stg.a0, "a1": stg.a1, "b0": stg.b0,
                 "b": [float(v) for v in stg.b]} for stg in p.chained.stages]
        doc = path_json(Q, gear, s, segs, names, status="solved",
                        metrics={"duration": p.duration, "goal_error": p.goal_error},
                        extra={"system": sysm.name, "method": method, "t": t.tolist(), "inputs": u.tolist(),
                               "input_names": list(sysm.input_names), "goal_error": p.goal_error,
                               "angle_unit": "rad", "locally_controllable": st.locally_controllable})
        dump_json(doc, json_out)
    if json_out != "-":
        echo(ctx, f"{sysm.name}, {method}: {fmt_pose(q0, ang)} -> {fmt_pose(q1, ang)}")
        for i, stg in enumerate(p.chained.stages):
            echo(ctx, f"stage {i + 1}  {stg.describe()}")
        echo(ctx, f"duration {p.duration:.4g}, final error {p.goal_error:.2e} (max over the state)")
    for path in (png, svg):
        if path:
            from nhplan.plotting import plot_sinusoid, save_figure
            veh = None
            if getattr(chain, "planar", False):
                from nhplan.vehicles import Vehicle
                veh = Vehicle.preset("car")
            save_figure(plot_sinusoid(p, names, sysm.input_names, ang, veh), path)
            if json_out != "-":
                echo(ctx, f"wrote    {path}")


def _steer_example(ctx, system_name, from_, to, json_out, png, svg):
    """The thesis' free-space examples: hopper, rolling sphere (with correction), Brockett's system."""
    import numpy as np
    from nhplan.analysis.systems import get_system
    from nhplan.steering.examples import steer_example
    sysm = get_system(system_name)
    names, ang = sysm.state_names, sysm.angle_states
    q0 = parse_state(from_, "--from", sysm.n, ang)
    q1 = parse_state(to, "--to", sysm.n, ang)
    p = steer_example(system_name, q0, q1)
    t, Q, U = p.simulate()
    if json_out:
        from nhplan.export import path_json
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Q, axis=0), axis=1))])
        segs = [{"steer": "sinusoid", "T": st.T, "terms": [
            {"input": sysm.input_names[i], "kind": k, "amplitude": a, "frequency": kk * 2 * np.pi / st.T,
             "phase": ph} for i, k, a, kk, ph in st.terms]} for st in p.stages]
        doc = path_json(Q, np.ones(len(Q), dtype=int), s, segs, names, status="solved",
                        metrics={"duration": p.duration, "goal_error": p.goal_error},
                        extra={"system": sysm.name, "method": "sinusoid", "t": t.tolist(), "inputs": U.tolist(),
                               "input_names": list(sysm.input_names), "goal_error": p.goal_error,
                               "notes": p.notes})
        dump_json(doc, json_out)
    if json_out != "-":
        echo(ctx, f"{sysm.name}, sinusoid: {fmt_pose(q0, ang)} -> {fmt_pose(q1, ang)}")
        for i, st in enumerate(p.stages):
            echo(ctx, f"stage {i + 1}  {st.describe(sysm.input_names)}")
        for n in p.notes:
            echo(ctx, f"note     {n}")
        echo(ctx, f"duration {p.duration:.4g}, final error {p.goal_error:.2e} (max over the state)")
    for path in (png, svg):
        if path:
            from nhplan.plotting import plot_open_loop, save_figure
            save_figure(plot_open_loop(p, names, sysm.input_names, ang,
                                       f"{sysm.name}: duration {p.duration:.3g}, goal error {p.goal_error:.1e}"),
                        path)
            if json_out != "-":
                echo(ctx, f"wrote    {path}")
