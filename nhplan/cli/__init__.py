"""The ``nhplan`` command line: a click group, one module per command (rasterio's ``rio`` style).

Commands parse their arguments, call the library and print; no algorithms live here.
"""

from __future__ import annotations

import sys
import traceback

import click

from nhplan import __version__
from nhplan.errors import NhplanError
from nhplan.cli.options import set_verbosity


class NhplanGroup(click.Group):
    """Every way a command can end becomes one line on stderr and an exit status.

    0 done, 1 no result (a status, e.g. no path), 2 bad input (``NhplanError``, click's usage
    errors), 3 an internal error (a bug: the traceback with ``-v``), 130 interrupted.
    """

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        argv = sys.argv[1:] if args is None else list(args)
        verbose = any(a in ("-v", "--verbose") for a in argv)
        try:
            rv = super().main(args, prog_name or "nhplan", complete_var, standalone_mode=False, **extra)
        except click.exceptions.UsageError as e:
            where = e.ctx.command_path if e.ctx is not None else "nhplan"
            msg = " ".join(e.format_message().split())
            click.echo(f"Error: {where}: {msg} (see '{where} --help')", err=True)
            sys.exit(2)
        except click.exceptions.ClickException as e:
            click.echo(f"Error: {' '.join(e.format_message().split())}", err=True)
            sys.exit(2)
        except NhplanError as e:
            if verbose:
                traceback.print_exc()
            click.echo(f"Error: {e.line()}", err=True)
            sys.exit(2)
        except (click.exceptions.Abort, KeyboardInterrupt):
            click.echo("Error: interrupted", err=True)
            sys.exit(130)
        except Exception as e:   # noqa: BLE001 - a bug; the user still gets one line
            if verbose:
                traceback.print_exc()
            click.echo(f"Error: {internal_error_line(e)}", err=True)
            sys.exit(3)
        sys.exit(rv if isinstance(rv, int) else 0)


    def list_commands(self, ctx):
        return list(COMMANDS) + [c for c in super().list_commands(ctx) if c not in COMMANDS]

    def get_command(self, ctx, name):
        if name in COMMANDS and name not in self.commands:
            import importlib
            module, attr = COMMANDS[name]
            self.add_command(getattr(importlib.import_module(f"nhplan.cli.{module}"), attr), name)
        return super().get_command(ctx, name)

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except NhplanError as e:
            cmd = self.get_command(ctx, ctx.invoked_subcommand) if ctx.invoked_subcommand else None
            raise as_option_error(e, cmd) from e.__cause__


#: library argument names -> the option that carries them, where the names differ
OPTION_ALIASES = {"steer": {"start": "--from", "goal": "--to", "system": "--system"},
                  "analyze": {"point": "--at", "system": "--system"},
                  "plan": {"query": "--query", "start": "--start", "goal": "--goal", "animation": "--animate"},
                  "track": {"query": "--query", "start": "--start", "goal": "--goal", "animation": "--animate",
                            "controller": "--controller", "steer_reserve": "--steer-reserve", "plan": "--plan"},
                  "stabilize": {"system": "--system", "start": "--from", "law": "--law", "time": "--time"},
                  "check": {}}


def as_option_error(e: NhplanError, cmd) -> NhplanError:
    """The library names what is wrong by its argument (``time_limit``, ``goal[2]``, ``system``);
    on the command line, say the option (``--time``, ``--to[2]``, ``--system``). Errors about a
    file keep their entries (``queries[park].start``), but for an argument that picked something
    in it (``query``: ``map.yaml: --query: no query named ...``)."""
    if cmd is None or not e.entry or e.entry.startswith("-"):
        return e
    head = e.entry.split(".")[0].split("[")[0]
    opt = OPTION_ALIASES.get(cmd.name, {}).get(head)
    if e.file and (opt is None or head != e.entry):   # a file's own entries stay (queries[park].start)
        return e
    if opt is None:
        opt = next((p.opts[-1] for p in cmd.params if p.name == head and getattr(p, "opts", None)), None)
    if opt is not None:
        e.entry = opt + e.entry[len(head):]
        e.args = (e.line(),)
    return e


def internal_error_line(e: BaseException) -> str:
    """``internal error: KIND: message, run with -v for the traceback`` on one line."""
    text = " ".join(str(e).split())[:300]
    return f"internal error: {type(e).__name__}" + (f": {text}" if text else "") + \
        ", run with -v for the traceback"


@click.group(cls=NhplanGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="nhplan")
@click.option("-v", "--verbose", is_flag=True, help="Show more detail (and tracebacks on errors); also after "
                                                   "the command.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors; also after the command.")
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
      nhplan track --map maps/parking-car-steer.yaml --initial-steer 3 --png fig71.png
      nhplan stabilize --system car --from 1,0.5,20 --png car.png
      nhplan batch maps/ --planner nhplan --planner ompl:rrtconnect --seeds 3
    """
    ctx.ensure_object(dict)
    set_verbosity(ctx, verbose=verbose, quiet=quiet)


#: the commands, in the order ``--help`` lists them: (module, function) each, imported when used,
#: so that ``nhplan plan`` does not pay for what ``nhplan analyze`` needs (sympy, scipy's linalg)
COMMANDS = {"check": ("check", "check"), "steer": ("steer", "steer"), "plan": ("plan", "plan"),
            "analyze": ("analyze", "analyze"), "track": ("track", "track"),
            "stabilize": ("stabilize", "stabilize"), "batch": ("batch", "batch")}
