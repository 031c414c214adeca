"""Brockett's condition: fails, satisfied, inconclusive - never a guess."""

import sympy as sp

from nhplan.analysis import brockett_condition, get_system
from nhplan.analysis.systems import System


def test_driftless_underactuated_fails_with_a_reason():
    b = brockett_condition(get_system("unicycle"), [0, 0, 0])
    assert b["verdict"] == "fails" and "Corollary 5.5.2" in b["reason"] and "feedback" in b["advice"]


def test_system_with_controllable_linearisation_satisfies_it():
    # double integrator with a nonlinear term: x1' = x2, x2' = sin(x1) + u
    x1, x2 = sp.symbols("x1 x2")
    s = System("pendulum", (x1, x2), [sp.Matrix([0, 1])], drift=sp.Matrix([x2, sp.sin(x1)]))
    assert brockett_condition(s, [0, 0])["verdict"] == "satisfied"


def test_rank_deficient_jacobian_is_inconclusive():
    # x1' = x2^2, x2' = u: [A, B] = [[0, 0, 0], [0, 0, 1]] has rank 1 < 2
    x1, x2 = sp.symbols("x1 x2")
    s = System("cubic", (x1, x2), [sp.Matrix([0, 1])], drift=sp.Matrix([x2 ** 2, 0]))
    b = brockett_condition(s, [0, 0])
    assert b["verdict"] == "inconclusive" and "rank 1" in b["reason"]


def test_not_an_equilibrium_is_inconclusive():
    x1, x2 = sp.symbols("x1 x2")
    s = System("push", (x1, x2), [sp.Matrix([0, 1])], drift=sp.Matrix([1, 0]))
    b = brockett_condition(s, [0, 0])
    assert b["verdict"] == "inconclusive" and "not an equilibrium" in b["reason"]


def test_fully_actuated_driftless_satisfies_it():
    x1, x2 = sp.symbols("x1 x2")
    s = System("holonomic", (x1, x2), [sp.Matrix([1, 0]), sp.Matrix([0, 1])])
    assert brockett_condition(s, [0, 0])["verdict"] == "satisfied"
