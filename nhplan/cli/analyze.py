"""``nhplan analyze``: what a system can do (Lie algebra) and what feedback cannot (Brockett)."""

from __future__ import annotations

import math

import click

from nhplan.cli.options import Number, dump_json, echo, parse_state, verbosity_options


@click.command()
@verbosity_options
@click.option("--system", "system_name", metavar="NAME|FILE", default=None,
              help="unicycle, car, dubins, car-steer[:front], trailers:N, trailers-steer:N, hopper, "
                   "rolling-sphere, chained:n, brockett:m, nilpotent:k, or a YAML file of vector fields.")
@click.option("--at", "at", metavar="STATE", default=None,
              help="The configuration, in the order of the system's states (angles in degrees). "
                   "Default: a regular configuration of the system.")
@click.option("--depth", type=int, default=None,
              help="Longest Lie bracket to compute. Default n - m + 1.")
@click.option("--hall", nargs=2, type=int, metavar="M K", default=None,
              help="Print a P. Hall basis on M generators up to length K instead.")
@click.option("--symbolic", is_flag=True,
              help="Also compute the generic growth vector symbolically (sympy; slow beyond ~5 states).")
@click.option("--max-brackets", type=Number(1, 10 ** 7, integer=True), default=5000, show_default=True,
              help="Refuse to compute more Hall-basis brackets than this (symbolic fields; their cost grows "
                   "quickly with length and dimension).")
@click.option("--time", "time_limit", type=Number(0, 86400, lo_open=True), default=8.0, show_default=True,
              help="Time budget in seconds; an analysis not done by then ends with exit status 1.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON on stdout.")
@click.pass_context
def analyze(ctx, system_name, at, depth, hall, symbolic, max_brackets, time_limit, as_json):
    """Controllability of a nonholonomic system: growth vector, degree of
    nonholonomy, regularity, the Lie-algebra rank condition, and Brockett's
    necessary condition for stabilising a point by continuous feedback.

    Ranks are numerical (singular values, the threshold printed); a point is
    called regular when the growth vector is the same at random points close
    by. The degree of nonholonomy counts bracket levels beyond the inputs, as
    in Murray (1990): the car-with-steering is 2; texts that count the inputs'
    level too say 3.

    \b
    Examples:
      nhplan analyze --system car-steer
      nhplan analyze --system trailers:2 --at 0,0,0,90,180 --depth 6
      nhplan analyze --system rolling-sphere --json
      nhplan analyze --hall 2 5
    """
    from nhplan.errors import NhplanError
    if hall is not None:
        from nhplan.analysis import hall_basis, sizes, to_string
        from nhplan.analysis.hall import witt_dimension
        m, k = hall
        if m < 1 or k < 1 or m > 9 or k > 12:
            raise NhplanError(f"needs 1 <= M <= 9 generators and 1 <= K <= 12, got {m} {k}", entry="--hall")
        count = sum(witt_dimension(m, L) for L in range(1, k + 1))
        if count > max_brackets * 20:
            raise NhplanError(f"a P. Hall basis on {m} generators up to length {k} has {count:,} elements, more "
                              f"than the limit of {max_brackets * 20:,} (20 x --max-brackets)", entry="--hall")
        basis = hall_basis(m, k)
        names = [to_string(w) for w in basis]
        if as_json:
            dump_json({"m": m, "k": k, "basis": names, "sizes": sizes(basis)}, "-")
        else:
            for i, s in enumerate(names):
                echo(ctx, f"B{i + 1:<4d} {s}")
            echo(ctx, f"sizes by length: {sizes(basis)} ({len(basis)} elements)")
        return
    if system_name is None:
        raise NhplanError("give --system NAME (or --hall M K)", entry="--system")
    from nhplan.analysis import analyze as run, get_system
    sysm = get_system(system_name)
    point = None
    if at is not None:
        point = parse_state(at, "--at", sysm.n, sysm.angle_states)
    if depth is not None and not 1 <= depth <= 12:
        raise NhplanError(f"must be between 1 and 12, got {depth}", entry="--depth")
    from nhplan.budget import BudgetExceeded, time_budget
    try:
        with time_budget(time_limit):
            a = run(sysm, point, depth, symbolic=symbolic, max_brackets=max_brackets)
    except BudgetExceeded:
        click.echo(f"Error: {sysm.name}: the analysis was not done within --time {time_limit:g} s "
                   f"(raise --time, lower --depth, or leave out --symbolic)", err=True)
        ctx.exit(1)
    if as_json:
        dump_json(a.to_json(), "-")
        return
    deg = set(sysm.angle_states)
    pt = ", ".join(f"{nm}={math.degrees(v):.4g}°" if i in deg else f"{nm}={v:.4g}"
                   for i, (nm, v) in enumerate(zip(sysm.state_names, a.point)))
    echo(ctx, f"system      {sysm.name}: {sysm.description}")
    echo(ctx, f"            n = {sysm.n} states ({', '.join(sysm.state_names)}), m = {sysm.m} inputs "
              f"({', '.join(sysm.input_names)}){', with drift' if sysm.drift is not None else ', driftless'}")
    echo(ctx, f"at          {pt}")
    echo(ctx, f"growth      {tuple(a.growth_vector)} (relative {tuple(a.relative_growth_vector)}); generic "
              f"{tuple(a.generic_growth_vector)} (max ranks at 5 random points)")
    if a.symbolic_growth_vector is not None:
        echo(ctx, f"symbolic    {tuple(a.symbolic_growth_vector)} (generic ranks by sympy)")
    echo(ctx, f"brackets    {', '.join(a.spanning)}")
    if a.degree_of_nonholonomy is not None:
        echo(ctx, f"degree      {a.degree_of_nonholonomy} (bracket levels beyond the inputs; some texts count "
                  f"{a.degree_of_nonholonomy + 1})")
    echo(ctx, f"controllable {'yes: the Lie-algebra rank condition holds here (Chow)' if a.controllable else 'not shown'}")
    echo(ctx, f"regular     {'yes' if a.regular else 'no'}: {a.regular_reason}")
    echo(ctx, f"rank tol    {a.tol:g} x the largest singular value")
    b = a.brockett
    echo(ctx, f"Brockett    {b['verdict']}: {b['reason']}")
    if b.get("advice"):
        echo(ctx, f"            {b['advice']}")
    for n in a.notes:
        echo(ctx, f"note        {n}")
