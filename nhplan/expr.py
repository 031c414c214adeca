"""Formulas from files, read as data: a whitelist parser that builds sympy expressions.

A formula such as ``tan(phi)/l * cos(theta)`` is parsed by Python's own parser into a syntax tree
(parsing runs nothing) and the tree is walked node by node: numbers, the declared names,
``+ - * / **``, unary signs, parentheses and calls of the functions in :data:`FUNCTIONS` become
the matching sympy objects; anything else (attributes, subscripts, strings, keywords, lambdas,
comprehensions, unknown names...) is refused with a message. Nothing is passed to ``eval``,
``sympify`` or ``parse_expr``.

Example
-------
>>> import sympy as sp
>>> x, th = sp.symbols("x theta")
>>> to_sympy("x * cos(theta) + 2**-1", {"x": x, "theta": th})
x*cos(theta) + 1/2
"""

from __future__ import annotations

import ast
import keyword
import math

from nhplan.errors import NhplanError

#: the longest formula read (characters)
MAX_LENGTH = 2000
#: the deepest syntax tree walked
MAX_DEPTH = 50
#: the largest constant exponent (a power like (x + y)**100000 would make every bracket explode)
MAX_EXPONENT = 64


def _functions():
    import sympy as sp
    return {"sin": (sp.sin, 1), "cos": (sp.cos, 1), "tan": (sp.tan, 1), "asin": (sp.asin, 1),
            "acos": (sp.acos, 1), "atan": (sp.atan, 1), "atan2": (sp.atan2, 2), "sinh": (sp.sinh, 1),
            "cosh": (sp.cosh, 1), "tanh": (sp.tanh, 1), "sqrt": (sp.sqrt, 1), "exp": (sp.exp, 1),
            "log": (sp.log, 1), "abs": (sp.Abs, 1), "sign": (sp.sign, 1)}


#: function names a formula may call (name -> number of arguments)
FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "sqrt", "exp",
             "log", "abs", "sign")
#: constants a formula may name
CONSTANTS = ("pi", "E")


def check_name(name: str, entry: str | None = None) -> str:
    """A state, input or parameter name: an identifier that is not a keyword, function or constant."""
    if not isinstance(name, str) or not name.isidentifier() or not name.isascii():
        raise NhplanError(f"{name!r} is not a valid name (letters, digits and _, not starting with a digit)",
                          entry=entry)
    if keyword.iskeyword(name) or name in FUNCTIONS or name in CONSTANTS:
        raise NhplanError(f"{name!r} is a reserved word and cannot be a name", entry=entry)
    return name


def to_sympy(text, names: dict, entry: str | None = None):
    """Turn one formula (a string or a number) into a sympy expression.

    Parameters
    ----------
    text : str, int or float
        The formula.
    names : dict
        Allowed names -> sympy objects (states' symbols, parameters' values).
    entry : str, optional
        Where the formula stands, for error messages.

    Raises
    ------
    NhplanError
        One line saying what in the formula is not allowed.
    """
    import sympy as sp
    if isinstance(text, bool):
        raise NhplanError(f"expected a formula or a number, got {text!r}", entry=entry)
    if isinstance(text, (int, float)):
        if not math.isfinite(float(text)) or abs(float(text)) > 1e300:
            raise NhplanError(f"expected a finite number, got {text!r}", entry=entry)
        return sp.Integer(text) if isinstance(text, int) else sp.Float(text)
    if not isinstance(text, str):
        raise NhplanError(f"expected a formula or a number, got {type(text).__name__}", entry=entry)
    if len(text) > MAX_LENGTH:
        raise NhplanError(f"formula longer than {MAX_LENGTH} characters", entry=entry)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as e:
        msg = getattr(e, "msg", None) or str(e) or type(e).__name__
        raise NhplanError(f"cannot read formula {text!r}: {msg}", entry=entry) from None
    funcs = _functions()
    consts = {"pi": sp.pi, "E": sp.E}

    def bad(what):
        raise NhplanError(f"{what} is not allowed in a formula ({text!r}); allowed: numbers, names, "
                          f"+ - * / **, and {', '.join(FUNCTIONS)}", entry=entry)

    def walk(node, depth):
        if depth > MAX_DEPTH:
            raise NhplanError(f"formula nested deeper than {MAX_DEPTH} levels", entry=entry)
        if isinstance(node, ast.Expression):
            return walk(node.body, depth + 1)
        if isinstance(node, ast.Constant):
            v = node.value
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                bad(f"the constant {v!r}")
            if isinstance(v, int):
                if abs(v) > 10 ** 300:
                    raise NhplanError(f"number too large in {text!r}", entry=entry)
                return sp.Integer(v)
            if not math.isfinite(v):
                raise NhplanError(f"number too large in {text!r}", entry=entry)
            return sp.Float(v)
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            if node.id in consts:
                return consts[node.id]
            raise NhplanError(f"unknown name(s) {node.id} in {text!r}", entry=entry)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.UAdd, ast.USub)):
            v = walk(node.operand, depth + 1)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp):
            a, b = walk(node.left, depth + 1), walk(node.right, depth + 1)
            op = node.op
            if isinstance(op, ast.Add):
                return a + b
            if isinstance(op, ast.Sub):
                return a - b
            if isinstance(op, ast.Mult):
                return a * b
            if isinstance(op, ast.Div):
                if b == 0:
                    raise NhplanError(f"division by zero in {text!r}", entry=entry)
                return a / b
            if isinstance(op, ast.Pow):
                if b.is_number and (not b.is_finite or abs(complex(b.evalf())) > MAX_EXPONENT):
                    raise NhplanError(f"exponent {b} too large in {text!r} (at most {MAX_EXPONENT})",
                                      entry=entry)
                if a.is_number and b.is_number:
                    mag, ex = abs(complex(a.evalf())), abs(complex(b.evalf()))
                    if ex * math.log10(max(mag, 1.0) + 1) > 300:
                        raise NhplanError(f"number too large in {text!r}", entry=entry)
                return a ** b
            bad(f"the operator {type(op).__name__}")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in funcs:
                fname = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)[:40]
                bad(f"calling {fname!r}")
            if node.keywords:
                bad("a keyword argument")
            f, nargs = funcs[node.func.id]
            if len(node.args) != nargs:
                raise NhplanError(f"{node.func.id} takes {nargs} argument(s), got {len(node.args)} in {text!r}",
                                  entry=entry)
            return f(*(walk(a, depth + 1) for a in node.args))
        bad(f"a {type(node).__name__}")

    try:
        return walk(tree, 0)
    except RecursionError:
        raise NhplanError(f"formula nested too deeply: {text[:60]!r}", entry=entry) from None
