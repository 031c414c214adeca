"""Options and parsers shared by the commands."""

from __future__ import annotations

import json
import math
import sys

import click
import numpy as np

from nhplan.errors import NhplanError


def set_verbosity(ctx, verbose=None, quiet=None):
    """Record -v/-q in the root context's object (they may stand before or after the command)."""
    root = ctx.find_root()
    root.ensure_object(dict)
    if verbose is not None:
        root.obj["verbose"] = root.obj.get("verbose", False) or bool(verbose)
    if quiet is not None:
        root.obj["quiet"] = root.obj.get("quiet", False) or bool(quiet)
    import warnings
    if not root.obj.get("verbose"):
        warnings.simplefilter("ignore")
    else:
        warnings.simplefilter("default")
    if ctx.obj is None:
        ctx.obj = root.obj


def verbosity_options(f):
    """``-q/--quiet`` and ``-v/--verbose`` after the command too (``nhplan plan ... -q``)."""
    f = click.option("-v", "--verbose", is_flag=True, expose_value=False, is_eager=True,
                     callback=lambda ctx, p, v: set_verbosity(ctx, verbose=v) if v else None,
                     help="Show more detail (and tracebacks on errors).")(f)
    f = click.option("-q", "--quiet", is_flag=True, expose_value=False, is_eager=True,
                     callback=lambda ctx, p, v: set_verbosity(ctx, quiet=v) if v else None,
                     help="Print nothing but errors.")(f)
    return f


def vehicle_option(f):
    return click.option("--vehicle", "vehicle", metavar="NAME|FILE", default=None,
                        help="A preset (car, tpcap, dubins, car-steer, truck-trailer, car-2-trailers, "
                             "point) or a YAML vehicle file. Default: the map's vehicle, else 'car'.")(f)


def figure_options(f):
    f = click.option("--svg", "svg", type=click.Path(dir_okay=False), default=None,
                     help="Draw the figure to this SVG file.")(f)
    f = click.option("--png", "png", type=click.Path(dir_okay=False), default=None,
                     help="Draw the figure to this PNG file.")(f)
    return f


def parse_state(text: str, name: str = "pose", n: int | None = None, angle_idx=None) -> np.ndarray:
    """``"x,y,yaw[,...]"`` with angles in degrees -> state in radians.

    ``angle_idx`` lists which entries are angles (default: all but x and y).
    """
    try:
        vals = [float(t) for t in text.replace(" ", "").split(",") if t != ""]
    except ValueError:
        raise NhplanError(f"expected numbers separated by commas, got {text!r}", entry=name) from None
    if not all(math.isfinite(v) for v in vals):
        raise NhplanError(f"expected finite numbers, got {text!r}", entry=name)
    if n is not None and len(vals) != n:
        raise NhplanError(f"expected {n} numbers, got {len(vals)}", entry=name)
    if len(vals) < 3 and n is None:
        raise NhplanError(f"expected at least x,y,yaw, got {len(vals)} number(s)", entry=name)
    idx = range(2, len(vals)) if angle_idx is None else angle_idx
    for i in idx:
        if i < len(vals):
            vals[i] = math.radians(vals[i])
    return np.array(vals)


def fmt_pose(s, angle_idx=None) -> str:
    s = np.asarray(s, dtype=float)
    idx = set(range(2, len(s)) if angle_idx is None else angle_idx)
    return "(" + ", ".join(f"{math.degrees(v):.1f}°" if i in idx else f"{v:.2f}" for i, v in enumerate(s)) + ")"


def echo(ctx, text: str = "", **kw):
    """Print unless --quiet."""
    if not (ctx.obj or {}).get("quiet"):
        click.echo(text, **kw)


def dump_json(obj, dest: str | None):
    """JSON to a file, or to stdout for ``-``."""
    text = json.dumps(obj, indent=1, default=_default)
    if dest in (None, "-"):
        sys.stdout.write(text + "\n")
    else:
        with open(dest, "w") as f:
            f.write(text + "\n")


def _default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o).__name__)
