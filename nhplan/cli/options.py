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


def parse_numbers(text: str, n: int, name: str, lo: float | None = None) -> list[float]:
    """``"a,b[,...]"``: exactly ``n`` finite numbers (each ``>= lo`` when given)."""
    try:
        vals = [float(t) for t in str(text).replace(" ", "").split(",") if t != ""]
    except ValueError:
        raise NhplanError(f"expected {n} numbers separated by commas, got {text!r}", entry=name) from None
    if len(vals) != n:
        raise NhplanError(f"expected {n} numbers separated by commas, got {len(vals)}", entry=name)
    if not all(math.isfinite(v) for v in vals):
        raise NhplanError(f"expected finite numbers, got {text!r}", entry=name)
    if lo is not None and any(v < lo for v in vals):
        raise NhplanError(f"expected numbers >= {lo:g}, got {text!r}", entry=name)
    return vals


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
    from nhplan.export import plain
    text = json.dumps(plain(obj), indent=1, allow_nan=False)
    if dest in (None, "-"):
        sys.stdout.write(text + "\n")
    else:
        try:
            with open(dest, "w") as f:
                f.write(text + "\n")
        except OSError as e:
            raise NhplanError(f"cannot write {dest!r}: {e.strerror}", entry="--json") from None


# ------------------------------------------------------------------ validated numbers
class Number(click.ParamType):
    """A finite number in a range (click's FloatRange lets NaN through: NaN compares false)."""

    name = "number"

    def __init__(self, lo=None, hi=None, lo_open=False, integer=False):
        self.lo, self.hi, self.lo_open, self.integer = lo, hi, lo_open, integer
        self.name = "integer" if integer else "number"

    def fail(self, message, param=None, ctx=None):
        # one line naming the option, like every other bad input
        raise NhplanError(message, entry=param.opts[-1] if param is not None and param.opts else None)

    def convert(self, value, param, ctx):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            v = value
        else:
            text = str(value).strip()
            try:
                v = int(text) if self.integer else float(text)
            except ValueError:
                self.fail(f"expected {'an integer' if self.integer else 'a number'}, got {text[:40]!r}", param, ctx)
        if not math.isfinite(v):
            self.fail(f"expected a finite number, got {value!r}", param, ctx)
        lo, hi = self.lo, self.hi
        if (lo is not None and (v < lo or (self.lo_open and v == lo))) or (hi is not None and v > hi):
            f = (lambda x: str(int(x))) if self.integer else (lambda x: f"{x:g}")
            rng = (f"{'>' if self.lo_open else '>='} {f(lo)}" if lo is not None else "") + \
                  (" and " if lo is not None and hi is not None else "") + (f"<= {f(hi)}" if hi is not None else "")
            self.fail(f"must be {rng}, got {v:g}", param, ctx)
        return v


# ------------------------------------------------------------------ output files
def check_outputs(outputs: dict, suffixes: dict | None = None) -> None:
    """Before any work: every output file can be written, and no two options write one file.

    ``outputs`` maps an option (``"--json"``) to a file name or a list of them (``-`` is stdout and
    is skipped); ``suffixes`` maps an option to the suffixes it accepts. Nothing is left behind:
    a file created to test the directory is removed again.
    """
    import os
    seen = {}
    for opt, names in outputs.items():
        if names is None:
            continue
        for name in ([names] if isinstance(names, str) else names):
            if name in (None, "-"):
                continue
            ok = (suffixes or {}).get(opt)
            if ok and os.path.splitext(name)[1].lower() not in ok:
                raise NhplanError(f"{name!r} must end in {' or '.join(ok)}", entry=opt)
            key = os.path.realpath(name)
            if key in seen:
                raise NhplanError(f"{name!r} is also the file of {seen[key]}; give each output its own file",
                                  entry=opt)
            seen[key] = opt
            _writable(name, opt)


def _writable(name: str, opt: str) -> None:
    import os
    if os.path.isdir(name):
        raise NhplanError(f"{name!r} is a directory; give a file name", entry=opt)
    if os.path.exists(name):
        if not os.access(name, os.W_OK):
            raise NhplanError(f"cannot write {name!r}: permission denied", entry=opt)
        return
    parent = os.path.dirname(os.path.abspath(name))
    anc = parent
    while not os.path.exists(anc):
        anc = os.path.dirname(anc)
    if not os.path.isdir(anc):
        raise NhplanError(f"cannot write {name!r}: {anc!r} is not a directory", entry=opt)
    if anc != parent:       # the writer makes the missing folders; the nearest one must be writable
        if not os.access(anc, os.W_OK):
            raise NhplanError(f"cannot write {name!r}: {anc!r} is not writable", entry=opt)
        return
    try:
        fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except OSError as e:
        raise NhplanError(f"cannot write {name!r}: {e.strerror}", entry=opt) from None
    os.close(fd)
    os.unlink(name)
