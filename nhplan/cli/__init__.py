"""The ``nhplan`` command line: a click group, one module per command (rasterio's ``rio`` style).

Commands parse their arguments, call the library and print; no algorithms live here.
"""

from __future__ import annotations

import sys
import traceback

import click

from nhplan import __version__
from nhplan.errors import NhplanError


class NhplanGroup(click.Group):
    """Turns the project's errors into one line on stderr and exit status 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except NhplanError as e:
            if ctx.obj and ctx.obj.get("verbose"):
                traceback.print_exc()
            click.echo(f"Error: {e.line()}", err=True)
            sys.exit(2)


@click.group(cls=NhplanGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="nhplan")
@click.option("-v", "--verbose", is_flag=True, help="Show more detail (and tracebacks on errors).")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
@click.pass_context
def main(ctx, verbose, quiet):
    """Motion planning for nonholonomic vehicles.

    Angles on the command line and in map files are in degrees (unless a map says
    `angles: rad`); lengths in metres. Poses are x,y,yaw of the rear-axle centre.

    \b
    Examples:
      nhplan plan --map maps/parking.yaml --query park --png park.png
      nhplan check maps/parking.yaml --png parking.png
      nhplan analyze --system trailers:2
      nhplan check maps/deadend.yaml --vehicle tpcap --json
      nhplan steer --from 0,0,0 --to 0,2,0 --png sideways.png
    """
    ctx.ensure_object(dict)
    ctx.obj["verbose"] = verbose
    ctx.obj["quiet"] = quiet
    import warnings
    if not verbose:
        warnings.simplefilter("ignore")


from nhplan.cli import analyze, check, plan, steer  # noqa: E402,F401

main.add_command(check.check)
main.add_command(steer.steer)
main.add_command(plan.plan)
main.add_command(analyze.analyze)
