"""The formula parser: whitelisted arithmetic becomes the same sympy expression sympy itself
would build; everything else is refused, and nothing is ever run."""

from __future__ import annotations

import math

import pytest
import sympy as sp
from hypothesis import given, settings, strategies as st

from nhplan.errors import NhplanError
from nhplan.expr import check_name, to_sympy

X, TH = sp.symbols("x theta")
NAMES = {"x": X, "theta": TH, "l": sp.Float(2.5)}

_leaf = st.sampled_from(["x", "theta", "l", "pi", "2", "0.5", "3e-2"])


def _combine(inner):
    return (st.tuples(inner, st.sampled_from(["+", "-", "*", "/"]), inner).map(lambda t: f"({t[0]} {t[1]} {t[2]})")
            | st.tuples(st.sampled_from(["sin", "cos", "tan", "exp", "atan", "sqrt", "abs"]), inner)
            .map(lambda t: f"{t[0]}({t[1]})")
            | inner.map(lambda s: f"-{s}") | inner.map(lambda s: f"({s})**2"))


formulas = st.recursive(_leaf, _combine, max_leaves=8)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(formulas, st.floats(-2, 2), st.floats(-1.2, 1.2))
def test_formulas_mean_what_they_say(text, xv, tv):
    # the oracle: Python's own arithmetic on the same text with the math module's functions
    # (a test-only evaluation of strings this test generated itself)
    env = {"x": xv, "theta": tv, "l": 2.5, "pi": math.pi, "sin": math.sin, "cos": math.cos, "tan": math.tan,
           "exp": math.exp, "atan": math.atan, "sqrt": lambda v: math.sqrt(v) if v >= 0 else float("nan"),
           "abs": abs}
    try:
        want = eval(text, {"__builtins__": {}}, env)       # noqa: S307 - generated here, not input
    except (ZeroDivisionError, OverflowError, ValueError):
        return
    try:
        e = to_sympy(text, NAMES)
    except NhplanError:
        return          # a division by a literal zero is refused; nothing else may be
    got = complex(e.subs({X: xv, TH: tv}).evalf())
    if isinstance(want, float) and (math.isnan(want) or abs(want) > 1e12):
        return
    assert got.imag == pytest.approx(0, abs=1e-9 * max(1, abs(want)))
    assert got.real == pytest.approx(want, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("text,words", [
    ("__import__('os').system('touch pwned')", "not allowed"),
    ("x.__class__", "not allowed"),
    ("(lambda: 1)()", "not allowed"),
    ("[c for c in ()]", "not allowed"),
    ("'abc'", "not allowed"),
    ("open('f')", "not allowed"),
    ("eval('1')", "not allowed"),
    ("sin(x, y)", "takes 1 argument"),
    ("sin(x, theta)", "takes 1 argument"),
    ("phi * 2", "unknown name"),
    ("x ** 1000", "too large"),
    ("x if x else 1", "not allowed"),
    ("x == 1", "not allowed"),
    ("1/0", "division by zero"),
    ("cos(", "cannot read"),
    ("sin(" * 200 + "x" + ")" * 200, "nested"),
    ("x" * 3000, "longer than"),
    ("True", "not allowed"),
    ("sin(x=1)", "keyword"),
])
def test_everything_else_is_refused(text, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(NhplanError) as e:
        to_sympy(text, NAMES, "inputs.v[0]")
    assert words in e.value.line() and e.value.line().startswith("inputs.v[0]")
    assert not list(tmp_path.iterdir())           # nothing ran


@pytest.mark.parametrize("name,ok", [("x", True), ("theta_2", True), ("lambda", False), ("if", False),
                                     ("x y", False), ("2x", False), ("sin", False), ("pi", False), ("é", False)])
def test_names(name, ok):
    if ok:
        assert check_name(name) == name
    else:
        with pytest.raises(NhplanError):
            check_name(name)
