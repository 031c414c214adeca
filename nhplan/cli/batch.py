"""``nhplan batch``: evaluate planners over benchmark sets into a results database;
``nhplan batch report``: its tables and figures."""

from __future__ import annotations

import os

import click

from nhplan.cli.options import Number, check_outputs, echo, verbosity_options


class _DefaultRun(click.Group):
    """``nhplan batch SCENARIO...`` means ``nhplan batch run SCENARIO...``."""

    def parse_args(self, ctx, args):
        if not args or (args[0] not in self.commands and args[0] not in ("-h", "--help")):
            args.insert(0, "run")
        return super().parse_args(ctx, args)


@click.group(cls=_DefaultRun)
def batch():
    """Evaluate planners over many scenarios: one run per (scenario, query, vehicle,
    planner, seed), recorded in a SQLite database as each finishes.

    \b
    nhplan batch SCENARIO... [options]   run a study (the 'run' command)
    nhplan batch report DB [--md F ...]  tables and figures of a database

    \b
    Examples:
      nhplan batch maps/ --planner nhplan --planner ompl:rrtconnect --seeds 3
      nhplan batch streets/Berlin_0_256.map --sample 200 --vehicle car --time 10
      nhplan batch study.yaml --workers 8 --db study.db
      nhplan batch report study.db --md table.md --png study.png --html study.html
    """


@batch.command("run")
@verbosity_options
@click.argument("scenarios", nargs=-1, metavar="SCENARIO...")
@click.option("--scen", metavar="FILE.scen", default=None,
              help="MovingAI scenarios for the one .map given (default: MAP.scen beside it).")
@click.option("--limit", type=Number(1, 10 ** 9, integer=True), default=None,
              help="The first N queries of each scenario.")
@click.option("--sample", type=Number(1, 10 ** 9, integer=True), default=None,
              help="N queries of each scenario drawn at random (a fixed draw: the same N, the same queries).")
@click.option("--vehicle", "vehicles", multiple=True, metavar="NAME|FILE",
              help="A preset or a YAML vehicle (repeatable). Default: each map's own vehicle.")
@click.option("--planner", "planners", multiple=True, metavar="CONFIG",
              help="Repeatable. 'nhplan' (the pipeline) or 'nhplan:OPTION=VALUE,...' (restarts, planner, "
                   "optimize, cusp_cost, margin, resolution, rounds, patience, optimize_time, max_depth); "
                   "'ompl:PLANNER' (rrtconnect, rrtstar, bitstar, ...) planned directly in the vehicle's "
                   "Reeds-Shepp (Dubins) space, certified the same way. Default: nhplan.")
@click.option("--seeds", type=Number(1, 10 ** 6, integer=True), default=None,
              help="Seeds 0..K-1 for every run  [default: 1].")
@click.option("--seed-list", default=None, metavar="S1,S2,...", help="These seeds instead of --seeds.")
@click.option("--time", "time_limit", type=Number(0, 86400, lo_open=True), default=None,
              help="Seconds per run (killed at 1.25 x this + 2 s and recorded 'timeout')  [default: 5].")
@click.option("--workers", type=Number(1, 1024, integer=True), default=None,
              help="Local worker processes  [default: the number of cores].")
@click.option("--dask", metavar="ADDRESS", default=None,
              help="Run on a Dask distributed cluster (tcp://HOST:8786); the maps go with the tasks.")
@click.option("--db", "db_path", default="nhplan-batch.db", show_default=True, metavar="FILE",
              help="The results database (SQLite, OMPL's benchmark schema).")
@click.option("--resume/--fresh", default=True, show_default=True,
              help="Skip the runs the database has recorded, or clear it first.")
@click.option("--store-paths", is_flag=True, default=None,
              help="Keep each certified path (nhplan-path/1 JSON, zlib-compressed) in the database.")
@click.pass_context
def run(ctx, scenarios, scen, limit, sample, vehicles, planners, seeds, seed_list, time_limit, workers, dask,
        db_path, resume, store_paths):
    """Run a study: SCENARIO is a map file (nhplan or ROS YAML, MovingAI .map, TPCAP .csv,
    Bench-MR .svg), a directory of them, a glob, or one batch file (YAML with
    'nhplan-batch: 1'; options given here override it).

    Every scenario is loaded and checked before the first run. Each run is a
    process forked from a warmed-up worker: seeded on its own, killed at its
    time limit ('timeout'), recorded 'crashed' if it dies. Results are
    committed one row per run: a batch stopped at any moment (Ctrl-C, kill)
    keeps every finished run, and the same command resumes it.

    Statuses: solved (certified), no-path, timeout, invalid-start,
    invalid-goal, error, crashed.

    Exit status: 0 the study is done, 2 bad input (nothing ran), 130 stopped
    by Ctrl-C (what finished is kept).

    \b
    Examples:
      nhplan batch maps/ --seeds 3                       # every bundled map, 3 seeds
      nhplan batch maps/parking.yaml --planner nhplan --planner "nhplan:restarts=0" \\
          --planner ompl:rrtconnect --planner ompl:rrtstar --time 10
      nhplan batch Berlin_0_256.map --sample 200 --vehicle car --seeds 3
      nhplan batch study.yaml --dask tcp://scheduler:8786 --db study.db
    """
    from nhplan.batch import load_study, make_study
    from nhplan.batch.study import StudyError, is_study_file
    if seeds is not None and seed_list is not None:
        raise StudyError("give --seeds or --seed-list, not both", entry="--seed-list")
    seed_values = None
    if seed_list is not None:
        try:
            seed_values = [int(p.strip()) for p in seed_list.split(",")]
        except ValueError:
            raise StudyError(f"expected whole numbers separated by commas, got {seed_list!r}",
                             entry="--seed-list") from None
    elif seeds is not None:
        seed_values = list(range(int(seeds)))
    if len(scenarios) == 1 and is_study_file(scenarios[0]):
        if scen or limit or sample:
            raise StudyError("--scen/--limit/--sample go in the batch file's scenario sets", entry="--scen")
        study = load_study(scenarios[0], vehicles=list(vehicles) or None, planners=list(planners) or None,
                           seeds=seed_values, time_limit=time_limit, store_paths=store_paths)
    else:
        study = make_study(list(scenarios), vehicles=list(vehicles) or [None], planners=list(planners) or ["nhplan"],
                           seeds=seed_values or [0], time_limit=time_limit or 5.0, scen=scen,
                           limit=None if limit is None else int(limit), sample=None if sample is None else int(sample),
                           store_paths=bool(store_paths))
    quiet = bool(ctx.obj.get("quiet"))
    for veh, label, why in study.skipped:
        echo(ctx, f"note: {label} is not run for {veh}: {why}", err=True)
    client = None
    if dask:
        from nhplan.batch.runner import connect_dask
        client = connect_dask(dask)          # before the database: an unreachable cluster leaves nothing
    try:
        summary = _run(ctx, study, db_path, resume, workers, dask, client, quiet)
    finally:
        if client is not None:
            client.close()
    done = ", ".join(f"{v} {k}" for k, v in sorted(summary.statuses.items(), key=lambda kv: -kv[1])) or "nothing new"
    echo(ctx, f"{summary.finished} runs recorded in {summary.wall_s:.1f} s ({done}); {summary.skipped} were "
              f"recorded before")
    if summary.rows:
        echo(ctx, summary.table())
    if summary.interrupted:
        left = summary.planned - summary.skipped - summary.finished
        click.echo(f"interrupted: {summary.finished} runs recorded, {left} not run; the same command resumes",
                   err=True)
        ctx.exit(130)


def _run(ctx, study, db_path, resume, workers, dask, client, quiet):
    from nhplan.batch import ResultsDB, run_study
    with ResultsDB(db_path, fresh=not resume) as db:
        n = len(study.runs())
        echo(ctx, f"{len(study.scenarios)} scenario file(s), {sum(len(s.queries) for s in study.scenarios)} "
                  f"queries, {n} runs -> {db_path}" + (f" (Dask at {dask})" if dask else ""), err=True)
        return run_study(study, db, workers=None if workers is None else int(workers), dask=client, quiet=quiet)


@batch.command("report")
@verbosity_options
@click.argument("db_path", metavar="DB", type=click.Path(dir_okay=False))
@click.option("--csv", "csv_out", metavar="FILE", default=None, help="Every run as CSV.")
@click.option("--md", "md_out", metavar="FILE", default=None, help="The summary table in Markdown.")
@click.option("--png", metavar="FILE", default=None, help="The figure (success, time ECDF, length ratios) as PNG.")
@click.option("--svg", metavar="FILE", default=None, help="The figure as SVG.")
@click.option("--html", "html_out", metavar="FILE", default=None, help="A self-contained page: table and figure.")
@click.pass_context
def report(ctx, db_path, csv_out, md_out, png, svg, html_out):
    """Tables and figures of a results database: per planner and scenario
    file, solved %, median and 90th-percentile time to the first certified
    path, median length relative to the best certified path of the same
    query, median cusps. Prints the table (Markdown) unless -q.

    \b
    Example:
      nhplan batch report nhplan-batch.db --md table.md --png report.png
    """
    from nhplan.batch import ResultsDB
    from nhplan.batch.db import DatabaseError
    from nhplan.batch import report as rep
    if not os.path.exists(db_path):
        raise DatabaseError("no such file", file=db_path)
    check_outputs({"--csv": csv_out, "--md": md_out, "--png": png, "--svg": svg, "--html": html_out},
                  {"--png": (".png",), "--svg": (".svg",), "--html": (".html", ".htm")})
    with ResultsDB(db_path, lock=False) as db:
        rows = db.rows()
    if not rows:
        raise DatabaseError("has no runs yet", file=db_path)
    table = rep.markdown(rows)
    echo(ctx, table)
    if csv_out:
        echo(ctx, f"wrote {rep.write_csv(rows, csv_out)}", err=True)
    if md_out:
        with open(md_out, "w") as fh:
            fh.write(table + "\n")
        echo(ctx, f"wrote {md_out}", err=True)
    for f in (png, svg):
        if f:
            from nhplan.plotting import save_figure
            echo(ctx, f"wrote {save_figure(rep.figure(rows), f)}", err=True)
    if html_out:
        echo(ctx, f"wrote {rep.write_html(rows, html_out)}", err=True)
