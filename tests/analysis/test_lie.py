"""Growth vectors of the thesis' systems, brackets against hand-computed ones, singular points."""

import math

import numpy as np
import pytest
import sympy as sp

from nhplan.analysis import analyze, get_system, lie_bracket, numerical_rank
from nhplan.errors import NhplanError

KNOWN = [
    ("unicycle", [2, 3]), ("car", [2, 3]), ("dubins", [2, 3]),
    ("car-steer", [2, 3, 4]), ("car-steer:front", [2, 3, 4]),
    ("hopper", [2, 3]), ("rolling-sphere", [2, 3, 5]),
    ("brockett:2", [2, 3]), ("brockett:3", [3, 6]), ("brockett:4", [4, 10]),
] + [(f"chained:{n}", list(range(2, n + 1))) for n in (3, 4, 6)] \
  + [(f"trailers:{N}", list(range(2, N + 4))) for N in (1, 2, 3)] \
  + [(f"trailers-steer:{N}", list(range(2, N + 5))) for N in (1, 2)]


@pytest.mark.parametrize("name,growth", KNOWN)
def test_growth_vectors(name, growth):
    a = analyze(get_system(name))
    assert a.growth_vector == growth
    assert a.generic_growth_vector == growth
    assert a.controllable and a.regular
    assert a.degree_of_nonholonomy == len(growth) - 1       # levels beyond the inputs (Murray)
    assert a.relative_growth_vector == [growth[0]] + list(np.diff(growth))
    assert a.brockett["verdict"] == "fails"                 # all driftless with m < n


def test_brackets_by_hand():
    # thesis §5.3, car with steering: g3 = [g1, g2] = -1/(l cos^2 phi) d/dtheta
    x, y, th, phi, l = sp.symbols("x y theta phi l")
    g1 = sp.Matrix([sp.cos(th), sp.sin(th), sp.tan(phi) / l, 0])
    g2 = sp.Matrix([0, 0, 0, 1])
    g3 = lie_bracket(g1, g2, (x, y, th, phi))
    assert sp.simplify(g3 - sp.Matrix([0, 0, -1 / (l * sp.cos(phi) ** 2), 0])) == sp.zeros(4, 1)
    g4 = lie_bracket(g1, g3, (x, y, th, phi))
    expect = sp.Matrix([-sp.sin(th), sp.cos(th), 0, 0]) / (l * sp.cos(phi) ** 2)
    assert sp.simplify(g4 - expect) == sp.zeros(4, 1)


def test_hopper_bracket_matches_the_thesis():
    # thesis §5.3: [g1, g2] = 2 m (l + 1) / (1 + m (l + 1)^2)^2 d/dtheta, m = 1
    s = get_system("hopper")
    from nhplan.analysis.lie import Brackets
    br = Brackets(s, 2)
    for lval in (0.0, 0.3, -0.4):
        M = br.evaluate([0.2, lval, 0.1])
        k = 2 * (lval + 1) / (1 + (lval + 1) ** 2) ** 2
        assert np.allclose(np.abs(M[:, 2]), [0, 0, k], atol=1e-12)


@pytest.mark.parametrize("N", [2, 3])
def test_trailer_singular_configuration_is_not_regular(N):
    # every trailer perpendicular to the one before (Jean 1996): ranks drop, more levels needed
    s = get_system(f"trailers:{N}")
    p = [0.0, 0.0, 0.0] + [-(i + 1) * math.pi / 2 for i in range(N)]
    a = analyze(s, p, depth=N + 3)
    assert not a.regular
    regular = list(range(2, N + 4))
    assert a.growth_vector[:len(regular)] != regular
    assert a.generic_growth_vector == regular


def test_one_trailer_has_no_singular_configuration():
    a = analyze(get_system("trailers:1"), [0, 0, 0, -math.pi / 2])
    assert a.regular and a.growth_vector == [2, 3, 4]


def test_numerical_rank_reports_its_tolerance():
    M = np.diag([1.0, 1e-3, 1e-12])
    r, thr, kept, dropped = numerical_rank(M, 1e-8)
    assert r == 2 and thr == pytest.approx(1e-8) and kept == pytest.approx(1e-3) and dropped == pytest.approx(1e-12)


def test_user_system_from_yaml(tmp_path):
    f = tmp_path / "mine.yaml"
    f.write_text("states: [x, y, theta]\nangles: [theta]\nparameters: {k: 2}\n"
                 "inputs:\n  v: [cos(theta), sin(theta), 0]\n  w: [0, 0, k]\n")
    a = analyze(get_system(str(f)))
    assert a.growth_vector == [2, 3] and a.system.angle_states == (2,)


@pytest.mark.parametrize("text,needle", [
    ("states: [x, y]\ninputs:\n  v: [1]\n", "needs 2 expressions"),
    ("states: [x, y]\ninputs:\n  v: [1, q]\n", "unknown name(s) q"),
    ("states: [x, y]\ninputs:\n  v: [1, 'cos(']\n", "cannot read"),
    ("states: [x, y]\ninput:\n  v: [1, 0]\n", "did you mean"),
])
def test_user_system_errors(tmp_path, text, needle):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(NhplanError, match=None) as e:
        get_system(str(f))
    assert needle in e.value.line() and "bad.yaml" in e.value.line()


def test_unknown_system():
    with pytest.raises(NhplanError, match="unknown system"):
        get_system("boat")
    with pytest.raises(NhplanError, match="integer"):
        get_system("trailers:x")


@pytest.mark.parametrize("name,growth", [("car", [2, 3]), ("car-steer", [2, 3, 4]), ("hopper", [2, 3]),
                                         ("rolling-sphere", [2, 3, 5]), ("trailers:1", [2, 3, 4]),
                                         ("chained:5", [2, 3, 4, 5]), ("brockett:3", [3, 6])])
def test_symbolic_generic_growth_agrees(name, growth):
    a = analyze(get_system(name), symbolic=True)
    assert a.symbolic_growth_vector == growth == a.generic_growth_vector
