"""``nhplan stabilize``: time-varying feedback that stabilises a point Brockett says no static one can."""

from __future__ import annotations

import click

from nhplan.cli.options import Number, check_outputs, dump_json, echo, figure_options, parse_state, verbosity_options
from nhplan.control.stabilize import LAWS


@click.command()
@verbosity_options
@click.option("--system", "system_name", metavar="NAME", default="car", show_default=True,
              help="chained:N (3 <= N <= 8), car (x, y, yaw) or car-steer (x, y, yaw, steer).")
@click.option("--from", "start", metavar="STATE", required=True,
              help="Initial state in the system's order (angles in degrees; chained:N has none).")
@click.option("--law", type=click.Choice(LAWS), default=None,
              help="homogeneous (M'Closkey & Murray 1997; three states) or sampled (any chained form). "
                   "Default: homogeneous for three states, else sampled.")
@click.option("--time", "time_s", type=Number(0, 10000, lo_open=True), default=40.0, show_default=True,
              help="Simulated seconds.")
@click.option("--period", type=Number(0.01, 1000, lo_open=True), default=4.0, show_default=True,
              help="The sampled law's period (s).")
@click.option("--json", "json_out", metavar="FILE|-", default=None, help="Write the run as JSON (FILE or '-').")
@figure_options
@click.pass_context
def stabilize(ctx, system_name, start, law, time_s, period, json_out, png, svg):
    """Stabilise a point of a nonholonomic system by time-varying feedback.

    Brockett's condition (see `nhplan analyze`) fails for these systems: no
    continuous static feedback u = k(x) makes a point asymptotically stable.
    Feedback that also depends on time can; the run shows it converge, with
    Brockett's verdict beside it.

    \b
    Laws (on the chained form z1' = v1, z2' = v2, zk' = z(k-1) v1):
      homogeneous  M'Closkey & Murray (IEEE TAC 1997): time-periodic,
                   homogeneous of degree one, exponentially stable
                   (chained:3 and the car through z = (x, tan yaw, y))
      sampled      every --period: v1 held while the least-energy v2 takes
                   (z2..zn) to 0, then v1 takes z1 to 0 (any chained form,
                   car-steer through its chained coordinates)

    Exit status: 0 the state reached 1e-3 of the origin, 1 it did not, 2 bad input.

    \b
    Examples:
      nhplan stabilize --system car --from 1,0.5,20 --png car.png
      nhplan stabilize --system chained:3 --from 0.5,-0.3,0.4 --json -
      nhplan stabilize --system car-steer --from 0.8,-0.5,15,5 --law sampled
    """
    check_outputs({"--json": json_out, "--png": png, "--svg": svg},
                  {"--png": (".png", ".svg"), "--svg": (".png", ".svg")})
    from nhplan.control.stabilize import ChainedCoordinates, stabilize as run
    co = ChainedCoordinates(system_name)
    q0 = parse_state(start, "--from", co.n, co.angles)
    r = run(system_name, q0, law=law, time=time_s, period=period)
    to_stdout = json_out == "-"
    say = (lambda text: click.echo(text, err=True) if not ctx.obj.get("quiet") else None) if to_stdout \
        else (lambda text: echo(ctx, text))
    say(r.headline())
    say(f"  Brockett: {r.brockett_reason}")
    if json_out:
        dump_json(r.to_json(), json_out)
    for f in (png, svg):
        if f:
            from nhplan.plotting import save_figure
            say(f"  wrote {save_figure(r.plot(), f)}")
    ctx.exit(0 if r.reached else 1)
